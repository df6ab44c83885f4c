"""JSON that every reader accepts: results and reports written by marse never hold ``NaN`` or
``Infinity`` (not JSON); an undefined number (a settling time never reached, a metric of an
empty set) is written as ``null``, and NumPy numbers and arrays as plain JSON."""

import json
import math
from typing import Any

import numpy as np

__all__ = ["dumps"]


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return _plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value: Any, **options: Any) -> str:
    """``json.dumps`` of ``value`` with non-finite numbers as null (strict JSON)."""
    return json.dumps(_plain(value), allow_nan=False, default=str, **options)
