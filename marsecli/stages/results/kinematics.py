"""The kinematics commands' results: ``marse ik`` (:func:`marsecli.stages.kinematics.inverse`),
``marse fk`` (:func:`~marsecli.stages.kinematics.forward`) and ``marse trajectory excitation``
(:func:`marsecli.stages.excitation.write_excitation`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact, quantity

__all__ = ["ExcitationResult", "FkResult", "IkResult"]


@dataclass(frozen=True, kw_only=True)
class IkResult(Result):
    """What ``marse ik`` did: the targets written, the worst FK residuals of its own output,
    where the swivel angles came from, the targets the GP is unsure of (``psi_std`` above the
    bound), and what the projection onto the feasible swivel set did.

    ``status_counts`` counts the targets per status (a target may have several); ``targets``
    lists every target that is not ``ok``: its ``line`` (CSV line, or ``sample`` of an HDF5
    file), ``t``, ``status`` names, ``shift_rad`` (projection, signed), ``jump_rad``
    (discontinuity) and, when unreachable, ``reason`` and ``detail``."""

    out: str = fact()
    rows: int = fact("targets written")
    max_position_error_m: float = quantity("m", "FK position residual")
    max_orientation_error: float = fact("FK orientation residual")
    limits: str = fact()
    swivel_source: str = fact()
    max_psi_std: float | None = quantity("rad", "max GP swivel std")
    flagged: int = fact("GP-uncertain targets")
    flagged_lines: tuple[int, ...] = fact("first GP-uncertain lines")
    on_infeasible: str = fact()
    swivel_rate_max: float | None = quantity("rad/s", "swivel rate bound")
    targets_in: int = fact("targets read")
    status_counts: dict[str, int] = fact()
    max_shift_rad: float = quantity("rad", "largest swivel shift")
    rms_shift_rad: float = quantity("rad", "RMS swivel shift")
    targets: tuple[dict, ...] = fact("targets not ok")


@dataclass(frozen=True, kw_only=True)
class FkResult(Result):
    """What ``marse fk`` wrote: the configurations and the task-space CSV."""

    rows: int = fact("configurations")
    out: str = fact()


@dataclass(frozen=True, kw_only=True)
class ExcitationResult(Result):
    """The excitation ``marse trajectory excitation`` wrote: its targets, periods and the
    condition number of its base regressor (lower identifies the wearer better)."""

    out: str = fact()
    rows: int = fact("targets")
    periods: int = fact()
    period_s: float = quantity("s")
    harmonics: int = fact()
    condition: float = fact("base-regressor condition number")
