"""A run's time series checked as one: what every reader of a trial or a live session's log
(:mod:`marsecli.io.trial`, :mod:`marsecli.io.runs`) and a run held in memory are held to."""

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError

__all__ = ["N_JOINTS", "checked_series"]

#: The arm's joints (shoulder 3, elbow 1, forearm 1, wrist 2): every series' columns.
N_JOINTS = 7


def checked_series(
    data: dict[str, NDArray], where: object, min_steps: int = 1
) -> dict[str, NDArray]:
    """A trial's time series ``data``, checked: at least ``min_steps`` steps, times increasing,
    one row per step, seven joints, finite values, step times not negative; ``where`` (a file,
    or what the series are) names them in the refusal."""
    t = data["t"]
    if t.ndim != 1 or len(t) < min_steps:
        raise InputError(
            f"{where}: dataset 't' has shape {t.shape}, not (steps,) with at least {min_steps}"
        )
    steps = len(t)
    for name, values in data.items():
        shape = (steps,) if name in ("t", "step_time") else (steps, N_JOINTS)
        if values.shape != shape:
            raise InputError(f"{where}: dataset '{name}' has shape {values.shape}, not {shape}")
        if not np.all(np.isfinite(values)):
            raise InputError(
                f"{where}: dataset '{name}' holds NaN or infinite values; not a trial marse wrote"
            )
    if np.any(np.diff(t) <= 0) or np.any(data.get("step_time", 0.0) < 0):
        raise InputError(
            f"{where}: its times do not increase, or a step took negative time; "
            "not a trial marse wrote"
        )
    return data
