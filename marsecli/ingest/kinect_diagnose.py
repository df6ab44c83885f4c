"""Why a Kinect file marse cannot read is unreadable, told from its text: the real cause
(separator, decimal comma, two header rows), its line, the nearest layout marse knows and the
fix, in place of the symptom a reader meets first ("the header names no ShoulderRight_X
columns", "column 57 is beyond the file's 1", "379 fields where the header has 232"); and
whether positions read are camera space in metres (not another unit, not relative)."""

import re
from itertools import pairwise
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.io.csvtable import read_text_lines

__all__ = ["check_camera_space", "explain"]

#: Lines looked at: enough to get past a preamble and see rows agree.
_SAMPLE = 40
_SEPARATORS = (("tabs", "\t"), ("spaces", None))
_WHOLE = re.compile(r"-?\d+")
#: Depth Z of a body in Kinect v2 camera space, m (the sensor reads 0.5-4.5 m; margin kept).
_DEPTH_M = (0.3, 8.0)
#: Units an upper arm's length may be in, with the factor to metres.
_UNITS = (("millimetres", 1e-3), ("centimetres", 1e-2), ("inches", 0.0254))
_AXES = {"x", "y", "z", "w", "positionx", "positiony", "positionz", "conf", "state"}


def explain(exc: InputError, path: Path, arm: str = "right") -> InputError:
    """``exc``, or a refusal naming the cause when the file's text shows a likelier one."""
    try:
        lines = read_text_lines(Path(path))
    except InputError:
        return exc
    sample = [(k + 1, t.strip()) for k, t in enumerate(lines[: _SAMPLE * 4]) if t.strip()]
    sample = [(k, t) for k, t in sample if not t.startswith("#")][:_SAMPLE]
    if len(sample) < 2:
        return exc
    for find in (_separator, _decimal_comma, _two_headers):
        cause = find(sample, arm.capitalize())
        if cause is not None:
            return InputError(f"{path}:{cause}")
    return exc


def _fold(name: str) -> str:
    return "".join(ch for ch in name.lower() if ch.isalnum())


def _nearest(fields: list[str], arm: str) -> str:
    """The built-in layout that fields of this count or these names would be."""
    folded = {_fold(f) for f in fields}
    if any(f.startswith(_fold(f"shoulder{arm}")) for f in folded):
        return "kinect-wide (a header of <Joint>_X/_Y/_Z columns)"
    if len(fields) == 100:
        return "kinect-positional (25 joints x x, y, z, state)"
    if len(fields) == 175:
        return (
            "kinect-positional, whose 25 joints are x, y, z, state (these rows hold 25 x 7: "
            "x, y, z and an orientation quaternion each, which a layout file must describe)"
        )
    return "kinect-wide"


def _separator(sample: list[tuple[int, str]], arm: str) -> str | None:
    """Fields separated by whitespace or tabs (no ``,`` or ``;`` anywhere): a consistent count
    of fields per line under that split."""
    if any("," in t or ";" in t for _, t in sample):
        return None
    rows = sample[-min(10, len(sample) - 1) :]
    for name, sep in _SEPARATORS:
        counts = {len(t.split(sep)) for _, t in rows}
        if len(counts) == 1 and (k := counts.pop()) > 1:
            first = next(((n, t) for n, t in sample if len(t.split(sep)) == k), rows[0])
            fields = first[1].split(sep)
            return (
                f"{first[0]}: the fields are separated by {name}, not by commas ({k} on each "
                f"line); marse reads ',' or ';' between fields: replace the {name} by commas. "
                f"The nearest layout marse knows: {_nearest(fields, arm)}"
            )
    return None


def _decimal_comma(sample: list[tuple[int, str]], arm: str) -> str | None:
    """Numbers written with a decimal comma in a comma-separated file: rows with more fields
    than the header (or than each other), every field of every row whole."""
    split = [(k, t.split(",")) for k, t in sample]
    whole = [all(_WHOLE.fullmatch(x.strip()) for x in f if x.strip()) for _, f in split]
    if True not in whole or not all(whole[whole.index(True) :]):
        return None
    start = whole.index(True)
    rows = split[start:]
    head = start - 1 if start else None
    widths = len(split[head][1]) if head is not None else len(rows[0][1])
    wider = [(k, f) for k, f in rows if len(f) > widths]
    if not wider or (head is None and len({len(f) for _, f in rows}) == 1):
        return None
    k, fields = wider[0]
    side = "the header has" if head is not None else "the first row has"
    return (
        f"{k}: {len(fields)} fields where {side} {widths}, and no field holds a decimal point: "
        "the numbers are written with a decimal comma ('0,123') in a comma-separated file; "
        "re-export with a decimal point, or with ';' between fields (marse then reads the "
        f"decimal comma). The nearest layout marse knows: {_nearest(split[head or 0][1], arm)}"
    )


def _two_headers(sample: list[tuple[int, str]], arm: str) -> str | None:
    """A joint-name row over an axis row (``ShoulderRight,,,`` then ``X,Y,Z,…``)."""
    for (k1, t1), (k2, t2) in pairwise(sample):
        sep = ";" if t1.count(";") > t1.count(",") else ","
        names = [_fold(f) for f in t1.split(sep)]
        axes = {_fold(f) for f in t2.split(sep) if f.strip()}
        if _fold(f"shoulder{arm}") in names and axes and axes <= _AXES:
            return (
                f"{k1}: two header rows (joint names on line {k1}, axes on line {k2}); marse "
                f"reads one: join them into one row of Shoulder{arm}_X, Shoulder{arm}_Y, … "
                "(the kinect-wide layout)"
            )
    return None


def check_camera_space(path, lines: NDArray, positions: NDArray) -> None:
    """Refuse positions ``(F, 4, 3)`` of fully tracked frames (file ``lines``) that are not Kinect
    camera space in metres: an upper arm of another unit, or a body at no camera's depth."""
    if not len(positions):
        return
    upper = float(np.median(np.linalg.norm(positions[:, 1] - positions[:, 0], axis=-1)))
    if not 0.1 <= upper <= 0.6:
        unit = next((u for u, f in _UNITS if 0.1 <= upper * f <= 0.6), None)
        raise InputError(
            f"{path}:{lines[0]}: the upper arm measures {upper:g} position units; Kinect camera "
            "space is in metres (0.2-0.4 m)"
            + (f"; these look like {unit}" if unit else "")
            + '; a file in millimetres needs a layout with position_unit = "mm"',
            remedy="layout",
        )
    depth = float(np.median(positions[:, 0, 2]))
    if not _DEPTH_M[0] <= depth <= _DEPTH_M[1]:
        raise InputError(
            f"{path}:{lines[0]}: the shoulder's depth Z is {depth:.3g} m, where the Kinect v2 "
            f"sees a body {_DEPTH_M[0]:g}-{_DEPTH_M[1]:g} m in front of it: these positions "
            "look relative (to a joint or the body), not the camera-space positions marse maps "
            "to the robot's base frame; export the camera-space positions (CameraSpacePoint)"
        )
