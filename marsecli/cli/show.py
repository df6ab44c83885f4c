"""How a command's result reads for a person: the one formatter every command prints through.

A result (a :class:`~marsecli.results.Result`, as ``--json`` prints it whole and at full
precision) is shown as an aligned block, one field a line: a readable label, the value at four
significant digits (integers as integers; below 0.001 or from a million on in engineering form,
``47.27e-6``), its unit, and the thesis's figure beside ours where the result carries one (a
``thesis`` dict beside the fields it matches, or an ``ours``/``thesis`` pair). Lists read as
short comma lists (a long one by its length and range), results and dicts nested in it as
indented blocks, booleans as yes/no, ``None`` as "none", paths as written.

A typed result's field brings its unit and label (:func:`~marsecli.results.quantity`). A
free-form dict nested in one (a table of recordings, a check's figures) falls back on the
suffix rule: a key's unit comes from its last words (:data:`UNITS`): ``t_s`` is "t" in s,
``slew_max_nm_per_ms`` in N m/ms, and before a statistic's name, ``lateness_ms_p99`` is
"lateness p99" in ms; a ``_share`` (a fraction, 0-1) is shown in %. Its keys without a unit of
their own take the unit of the field the dict is under (``emg_saturated_s: {upperarm: 0.0}`` is
in s).
"""

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import typer

from marsecli.io.jsontext import dumps
from marsecli.io.results import write_json
from marsecli.report.document import Table
from marsecli.results import FRACTION, Entry, Result

__all__ = [
    "UNITS",
    "echo_result",
    "echo_table",
    "label",
    "listing",
    "number",
    "quantity",
    "result_lines",
    "yes_no",
]

#: Key suffixes and the unit each stands for, the longest first (a key ends in one at most).
UNITS: tuple[tuple[str, str], ...] = (
    ("_nm_per_ms", "N m/ms"),
    ("_rad_s2", "rad/s²"),
    ("_rad_s", "rad/s"),
    ("_deg_s", "deg/s"),
    ("_percent", "%"),
    ("_share", "%"),
    ("_bytes", "bytes"),
    ("_pct", "%"),
    ("_ppm", "ppm"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_kg", "kg"),
    ("_hz", "Hz"),
    ("_nm", "N m"),
    ("_ms", "ms"),
    ("_us", "µs"),
    ("_ns", "ns"),
    ("_mm", "mm"),
    ("_s", "s"),
    ("_m", "m"),
)
#: Whole keys that are a unit's name.
_NAMED = {"seconds": ("duration", "s"), "bytes": ("size", "bytes")}
#: Statistics a key may name after its unit (``lateness_ms_p99``: "lateness p99" in ms).
_STATISTICS = {"p50", "p95", "p99", "min", "max", "mean", "median", "total"}
#: Words a label spells in capitals.
_ACRONYMS = {
    w: w.upper() for w in ("rms", "emg", "imu", "gp", "mpc", "lml", "lsl", "cnn", "ism", "fk", "ik")
}
#: Most items a list shows one by one (seven joints fit).
SHORT_LIST = 8
#: Most fields of a dict of scalars shown on one line (``upperarm 0 s, forearm 0 s``).
_INLINE = 4
_SHARE = "_share"


def yes_no(flag: bool) -> str:
    """A boolean as a person says it."""
    return "yes" if flag else "no"


def number(value: float) -> str:
    """A number at four significant digits: an integer as it is; a float from 0.001 to under
    10 000 in plain form (``0.1192``, ``14.65``), to under a million rounded to a whole number,
    beyond in engineering form (``47.27e-6``, ``1.5e6``)."""
    if isinstance(value, bool | np.bool_):
        return yes_no(bool(value))
    if isinstance(value, int | np.integer):
        return str(int(value))
    x = float(value)
    if not math.isfinite(x):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")
    rounded = float(f"{x:.4g}")
    size = abs(rounded)
    if size == 0:
        return "0"
    if 1e-3 <= size < 1e4:
        return f"{rounded:.4g}"
    if 1e4 <= size < 1e6:
        return f"{x:.0f}"
    exponent = 3 * math.floor(math.log10(size) / 3)
    mantissa = float(f"{x / 10**exponent:.4g}")
    if abs(mantissa) >= 1000:
        exponent, mantissa = exponent + 3, float(f"{mantissa / 1000:.4g}")
    return f"{mantissa:.4g}e{exponent}"


def _with_unit(text: str, unit: str) -> str:
    return f"{text} {unit}" if unit and text not in ("none", "yes", "no") else text


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.number) and not isinstance(value, bool | np.bool_)


def _scaled(value: Any, unit: str) -> Any:
    """A share (0-1) in percent; any other value as it is."""
    return 100 * value if unit == FRACTION and _is_number(value) else value


def _unit_shown(unit: str) -> str:
    return "%" if unit == FRACTION else unit


def quantity(value: Any, unit: str = "") -> str:
    """One scalar as a person reads it, with its unit (:data:`~marsecli.results.FRACTION` for a
    fraction shown in %)."""
    if value is None:
        return "none"
    if isinstance(value, bool | np.bool_):
        return yes_no(bool(value))
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, str):
        return value
    if _is_number(value):
        return _with_unit(number(_scaled(value, unit)), _unit_shown(unit))
    return str(value)


def listing(values: Sequence[Any], unit: str = "") -> str:
    """A list of scalars as a short comma list with its unit once, or, longer than
    :data:`SHORT_LIST`, by its length and range (numbers) or its first items (others)."""
    values = list(values)
    if not values:
        return "none"
    numeric = all(map(_is_number, values))
    shown = _unit_shown(unit)
    if numeric:
        scaled = [_scaled(v, unit) for v in values]
        if len(values) <= SHORT_LIST:
            return _with_unit(", ".join(number(v) for v in scaled), shown)
        finite = [float(v) for v in scaled if math.isfinite(float(v))]
        span = f"{number(min(finite))} to {number(max(finite))}" if finite else "none finite"
        return _with_unit(f"{len(values)} values, {span}", shown)
    texts = [quantity(v, unit) for v in values]
    if len(texts) <= SHORT_LIST:
        return ", ".join(texts)
    return ", ".join(texts[:3]) + f", … ({len(texts)} in all)"


def label(key: str, unit: str = "") -> tuple[str, str]:
    """A key's readable label and its unit: the suffix of :data:`UNITS` it ends in (or the
    ``unit`` it inherits), underscores as spaces, acronyms in capitals."""
    if key in _NAMED:
        return _NAMED[key]
    stem, _, last = key.rpartition("_")
    statistic = last if stem and last in _STATISTICS else ""
    stem = stem if statistic else key
    for suffix, name in UNITS:
        if stem.endswith(suffix) and len(stem) > len(suffix):
            stem, unit = stem[: -len(suffix)], name
            if suffix == _SHARE:  # a fraction: the word stays, the value is shown in %
                stem, unit = f"{stem}{_SHARE}", FRACTION
            key = f"{stem}_{statistic}" if statistic else stem
            break
    words = [_ACRONYMS.get(w.lower(), w) for w in key.split("_") if w]
    return " ".join(words), unit


def _is_scalar(value: Any) -> bool:
    return not isinstance(value, Mapping | list | tuple | np.ndarray)


def _plain(value: Any) -> Any:
    return value.tolist() if isinstance(value, np.ndarray) else value


def _entries(result: Mapping, units: Mapping[str, str]) -> list[Entry]:
    """A result's fields with their labels and units: a :class:`~marsecli.results.Result`'s
    as it declares them; a free-form dict's by the suffix rule (:func:`label`), ``units``
    naming those of keys without a suffix (its ``""`` entry: the unit one inherits)."""
    if isinstance(result, Result):
        return [
            Entry(e.key, *label(e.key), e.value)
            if e.unit is None
            else e._replace(label=e.label or label(e.key, e.unit)[0])
            for e in result.entries(person=True)
        ]
    inherited = units.get("", "")
    return [
        Entry(str(key), *label(str(key), units.get(str(key), inherited)), value)
        for key, value in result.items()
    ]


def _inline(value: Mapping, unit: str) -> str:
    """A small dict of scalars on one line: ``upperarm 0 s, forearm 0 s``."""
    parts = []
    for _, name, own, item in _entries(value, {"": unit}):
        joint = ": " if name[:1].isdigit() else " "  # a number as a key: "2: 6400"
        parts.append(f"{name}{joint}{quantity(item, own)}")
    return ", ".join(parts)


def _beside(ours: str, theirs: Any, unit: str) -> str:
    if isinstance(theirs, list | tuple):
        return f"{ours}  (thesis {listing(theirs, unit)})"
    return f"{ours}  (thesis {quantity(theirs, unit)})"


def _bare(value: Any, unit: str) -> str:
    """A scalar without its unit (said once after its list)."""
    return number(_scaled(value, unit)) if _is_number(value) else quantity(value)


def _rows(rows: list, unit: str) -> str:
    """A list of short lists (time spans, pairs) on one line, the unit once; a long one by
    its first rows and its length."""
    shown = [", ".join(_bare(v, unit) for v in row) for row in rows]
    if len(shown) > SHORT_LIST:
        shown = [*shown[:3], f"… ({len(rows)} in all)"]
    return _with_unit("; ".join(shown), _unit_shown(unit))


def _value(value: Any, unit: str) -> str | None:
    """A field's value on its own line, or None if it needs a block of its own."""
    value = _plain(value)
    if isinstance(value, Mapping):
        if not value:
            return "none"
        if set(value) == {"ours", "thesis"} and not isinstance(value["thesis"], Mapping):
            ours = value["ours"]
            text = quantity(ours, unit) if _is_scalar(ours) else _value(ours, unit)
            return None if text is None else _beside(text, value["thesis"], unit)
        if len(value) <= _INLINE and all(map(_is_scalar, value.values())):
            return _inline(value, unit)
        return None
    if isinstance(value, list | tuple):
        if all(_is_scalar(v) for v in value):
            return listing(value, unit)
        if all(isinstance(v, list | tuple) and all(map(_is_scalar, v)) for v in value):
            return _rows(value, unit)
        if len(value) == 1:
            return _value(value[0], unit)
        return None
    return quantity(value, unit)


def result_lines(
    result: Mapping, units: Mapping[str, str] | None = None, indent: int = 0
) -> list[str]:
    """The lines of ``result`` for a person: an aligned block, nested results, dicts and lists
    of them indented below their label. ``units`` names the unit of a free-form dict's keys
    without a suffix (its ``""`` entry: the unit a field without one inherits)."""
    units = dict(units or {})
    entries = _entries(result, units)
    thesis = next((e for e in entries if e.key == "thesis"), None)
    theirs = dict(thesis.value) if thesis and isinstance(thesis.value, Mapping) else {}
    if thesis and isinstance(thesis.value, Mapping):
        entries = [e for e in entries if e.key != "thesis"]
    inherited = units.get("", "")
    rows: list[tuple[str, str | None, Any, Mapping[str, str]]] = []
    for key, name, unit, value in entries:
        value = _plain(value)
        if isinstance(value, Mapping) and isinstance(theirs.get(key), Mapping):
            value = {**value, "thesis": theirs.pop(key)}
        text = _value(value, unit)
        if text is not None and key in theirs and not isinstance(theirs[key], Mapping):
            text = _beside(text, theirs.pop(key), unit)
        rows.append((name, text, value, {**units, "": unit}))
    if theirs:  # the thesis's figures of no field here: in their own unit (that of the field
        own = {e.key: e.unit for e in entries if e.unit}  # of the same key, else the thesis's)
        rows.append(("thesis", None, theirs, {**own, **units, "": thesis.unit or inherited}))
    width = max((len(name) for name, text, _, _ in rows if text is not None), default=0) + 1
    pad = " " * indent
    lines = []
    for name, text, value, inner in rows:
        if text is not None:
            lines.append(f"{pad}{name + ':':<{width}} {text}".rstrip())
            continue
        lines.append(f"{pad}{name}:")
        if isinstance(value, Result):
            lines += result_lines(value, indent=indent + 2)
            continue
        if not isinstance(value, Mapping):
            value = {str(k + 1): item for k, item in enumerate(value[:SHORT_LIST])} | (
                {"…": f"{len(value)} in all"} if len(value) > SHORT_LIST else {}
            )
        lines += result_lines(value, inner, indent + 2)
    return lines


def echo_result(result: Mapping, as_json: bool) -> None:
    """Print a result for a person (:func:`result_lines`), or whole as JSON at full
    precision."""
    if as_json:
        typer.echo(dumps(result))
    else:
        typer.echo("\n".join(result_lines(result)))


def saved_or_dumped(
    result: Mapping, out: Path | None, as_json: bool, indent: int | None = 2
) -> bool:
    """Write ``result`` to the JSON file ``out`` when one is given, and print it whole as JSON
    with ``--json``; whether that printed it (the command's own lines for a person are not
    owed then)."""
    if out is not None:
        write_json(out, result)
    if as_json:
        typer.echo(dumps(result, indent=indent))
    return as_json


def echo_table(table: Table) -> None:
    """Print a result table (:mod:`marsecli.report.tables`) as text: its caption, then the
    header and the rows in aligned columns."""
    typer.echo(f"{table.caption}:")
    lines = [table.header, *table.rows]
    widths = [max(len(row[k]) for row in lines) for k in range(len(table.header))]
    for row in lines:
        typer.echo("  " + "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
