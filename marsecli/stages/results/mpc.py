"""``marse tune-mpc``'s and ``marse build-tube``'s results (:mod:`marsecli.stages.mpc`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact, quantity


@dataclass(frozen=True, kw_only=True)
class TuneMpcResult(Result):
    """The terminal ingredients (3.83)-(3.87): eta, the terminal level, P's diagonal blocks
    beside the thesis's."""

    out: str = fact()
    eta: float = fact()
    alpha: float = fact("terminal level")
    terminal_set: str = fact()
    checks: dict = fact()
    P11: list[float] = fact("P11")
    P12: list[float] = fact("P12")
    P22: list[float] = fact("P22")
    published_P: dict = fact("P in the thesis")


@dataclass(frozen=True, kw_only=True)
class TubeResult(Result):
    """The tube set (2.75) from the measured model mismatch."""

    out: str = fact()
    samples: int = fact()
    max_position_mismatch_rad: float = quantity("rad")
    max_velocity_mismatch_rad_s: float = quantity("rad/s")
    input_margin_lost: list[float] = fact()
