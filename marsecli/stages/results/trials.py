"""``marse simulate``'s result (:func:`marsecli.stages.trials.simulate`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact, quantity


@dataclass(frozen=True, kw_only=True)
class TrialResult(Result):
    """One simulated trial: where it is written, how long it ran, how well it tracked."""

    emg_saturated_s: dict[str, float] | None = quantity("s", optional=True)
    mirror_swivel: dict | None = fact(optional=True)
    out: str = fact()
    steps: int = fact()
    diverged: bool = fact()
    fallbacks: int = fact()
    relaxed: int = fact()
    mean_rms_rad: float = quantity("rad")
