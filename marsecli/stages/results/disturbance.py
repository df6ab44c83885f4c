"""``marse train-disturbance``'s result (:func:`marsecli.stages.disturbance.train`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact, quantity


@dataclass(frozen=True, kw_only=True)
class DisturbanceResult(Result):
    """The disturbance GP: its data, its held-out fit per joint, the residual it leaves."""

    out: str = fact()
    trials: int = fact()
    samples: int = fact()
    points: int = fact()
    r2_held_out: list[float] = fact("R² held out")
    r2_random_points: list[float] = fact("R² random points")
    residual_max_velocity_rad_s: float = quantity("rad/s")
