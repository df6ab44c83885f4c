"""Tracking states as Kinect v2 loggers write them, mapped to the SDK's 0 / 1 / 2.

Encodings (docs/formats.md, Kinect):

* ``conf`` — LSL-Kinect's ``_Conf``: 0, 0.5, 1 (the state over 2);
* ``levels`` — ``_TrackingState``, ``_State`` or a bare state column: 0, 1, 2;
* ``inferred`` — ``_inferred``: 0 tracked, 1 inferred, an empty field not tracked;
* ``text`` — ``Tracked``, ``Inferred``, ``NotTracked`` (any case);
* ``none`` — no state column: every joint is taken as Tracked, and the artifact says so.

A "filtered" copy of a data set low-pass filters the states with the positions (0.95 between
levels). Such values are refused, unless ``threshold`` is given: then, with the value as a fraction
v of Tracked's level, a joint is Tracked when v ≥ threshold, Inferred when v ≥ threshold / 2, and
NotTracked below.
"""

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.ingest.kinect_sdk import INFERRED, NOT_TRACKED, TRACKED

__all__ = ["ENCODINGS", "states_from_numbers", "states_from_text"]

ENCODINGS = ("conf", "levels", "inferred", "text", "none")
_TOP = {"conf": 1.0, "levels": 2.0, "inferred": 1.0}
_TEXT = {"tracked": TRACKED, "inferred": INFERRED, "nottracked": NOT_TRACKED, "": NOT_TRACKED}


def _describe(encoding: str) -> str:
    return {"conf": "0, 0.5, 1", "levels": "0, 1, 2", "inferred": "0, 1 or empty"}[encoding]


def states_from_numbers(
    values: NDArray,
    encoding: str,
    *,
    threshold: float | None = None,
    where=None,
    column=None,
) -> NDArray[np.int64]:
    """SDK states ``(F, J)`` of numeric state fields ``values`` ``(F, J)`` in ``encoding``.

    ``where(row)`` and ``column(j)`` name a refused value's line and column.
    """
    values = np.asarray(values, float)
    if encoding == "inferred":
        # 0 = tracked, 1 = inferred, NaN (empty) = not tracked.
        out = np.where(np.isnan(values), NOT_TRACKED, np.where(values == 1, INFERRED, TRACKED))
        valid = np.isnan(values) | (values == 0) | (values == 1)
        return _checked(out, values, valid, encoding, threshold, where, column)
    scaled = values * (2.0 / _TOP[encoding])
    valid = np.isin(scaled, (0.0, 1.0, 2.0))
    return _checked(
        np.rint(np.nan_to_num(scaled)).astype(np.int64),
        values,
        valid,
        encoding,
        threshold,
        where,
        column,
    )


def _checked(out, values, valid, encoding, threshold, where, column) -> NDArray[np.int64]:
    if valid.all():
        return out.astype(np.int64)
    if threshold is None:
        row, j = (int(x) for x in np.argwhere(~valid)[0])
        place = f"{where(row)}: column {column(j)}" if where else "a state"
        filtered = bool(np.isfinite(values[row, j]))
        raise InputError(
            f"{place}: {values[row, j]:g} is not a tracking state ({_describe(encoding)})"
            + ("; this looks like a filtered copy" if filtered else ""),
            remedy="state_threshold" if filtered else None,
        )
    if not 0 < threshold <= 1:
        raise InputError(
            f"the state threshold must lie in (0, 1], not {threshold}", remedy="state_threshold"
        )
    level = np.nan_to_num(values) / _TOP[encoding]
    if encoding == "inferred":
        # 0 is tracked here: invert so that 1 means tracked.
        level = np.where(np.isnan(values), 0.0, 1.0 - 0.5 * level)
    mapped = np.where(
        level >= threshold, TRACKED, np.where(level >= threshold / 2, INFERRED, NOT_TRACKED)
    )
    return mapped.astype(np.int64)


def states_from_text(texts: list[list[str]], *, where=None, column=None) -> NDArray[np.int64]:
    """SDK states ``(F, J)`` of state names (``Tracked``, ``Inferred``, ``NotTracked``)."""
    out = np.empty((len(texts), len(texts[0]) if texts else 0), dtype=np.int64)
    for row, fields in enumerate(texts):
        for j, text in enumerate(fields):
            key = text.strip().lower().replace(" ", "").replace("_", "")
            if key not in _TEXT:
                place = f"{where(row)}: column {column(j)}" if where else "a state"
                raise InputError(
                    f"{place}: '{text}' is not a tracking state (Tracked, Inferred, NotTracked)"
                )
            out[row, j] = _TEXT[key]
    return out
