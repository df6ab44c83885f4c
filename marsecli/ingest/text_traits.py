"""What a table's text shows of how it is written, told from its lines alone: the comment prefix,
the separator, the decimal mark, the preamble, the header rows (and which names joints and which
axes) and the data rows; the ``[text]`` table of a layout description
(:mod:`marsecli.ingest.layout`) as far as the text tells it. Pure: lines in, traits out.
"""

import csv
import re
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

from marsecli.errors import InputError

__all__ = ["TextTraits", "is_numeric", "split", "text_traits"]

_COMMENTS = ("#", "//", "%")
_SEPARATORS = {"tab": "\t", ";": ";", ",": ","}
#: Rows looked at to tell the separator and the width (the last ones: data, not a header).
_SAMPLE = 50
#: Data rows kept for the columns' statistics.
_ROWS = 2000
_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf)$", re.I)
_COMMA_DECIMAL = re.compile(r"^[+-]?\d*,\d+([eE][+-]?\d+)?$")
_AXES = ("x", "y", "z", "w")
_TIME_NAMES = {"t", "ts", "timespan", "timestamp", "datetime", "relativetime", "elapsed"}


def is_numeric(field: str) -> bool:
    """Whether a field is a number as recorders write it (decimal point or comma)."""
    return bool(_NUMBER.match(field.strip()))


@dataclass(frozen=True)
class TextTraits:
    """What the text tells: ``separator`` (a ``[text]`` value: ``","``, ``";"``, ``"tab"``,
    ``"whitespace"``), ``decimal`` (``""``: integers only; None: both marks written),
    ``comment``, ``skip`` (lines before the header that are neither comments nor data), the
    ``header`` rows as written, the ``names`` they give each column (composed
    ``"<joint> <axis>"`` under two rows),
    ``joint_row``/``axis_row`` (from 1), the data ``rows`` (up to a few thousand, split) and
    every data row's ``texts``, the
    ``width`` (fields per data row), ``first_line``, the first data row's line (from 1), and
    the ``name : value`` pairs of the lines above the header (``meta``)."""

    separator: str
    decimal: str | None
    comment: str
    skip: int
    header: tuple[tuple[str, ...], ...]
    names: tuple[str, ...]
    joint_row: int | None
    axis_row: int | None
    rows: tuple[tuple[str, ...], ...]
    texts: tuple[str, ...]
    width: int
    first_line: int
    meta: dict[str, str]

    def column(self, k: int) -> list[str]:
        """The fields of column ``k`` (from 0) in the rows kept."""
        return [r[k].strip() if k < len(r) else "" for r in self.rows]

    def numbers(self, k: int) -> list[float]:
        """Column ``k``'s fields that are numbers, as floats (a decimal comma read)."""
        return [_float(f) for f in self.column(k) if is_numeric(f)]

    def distinct(self, k: int, limit: int) -> list[str] | None:
        """The values column ``k`` holds over every data row, sorted, or None when there are
        more than ``limit``."""
        seen: set[str] = set()
        for text in self.texts:
            fields = split(text, self.separator)
            if k < len(fields) and fields[k]:
                seen.add(fields[k])
                if len(seen) > limit:
                    return None
        return sorted(seen, key=lambda v: (0, _float(v), v) if is_numeric(v) else (1, 0.0, v))

    def is_int(self, k: int, low: float, high: float) -> bool:
        """Whether every field of column ``k`` is a whole number within ``low``…``high``."""
        values = self.numbers(k)
        return len(values) == len(self.rows) > 0 and all(
            low <= v <= high and v == int(v) for v in values
        )  # the range first: an infinite field has no int

    def time_named(self) -> int | None:
        """The first column whose name says time (``Timestamp``, ``time_ms``, ``TimeSpan``)."""
        for k, name in enumerate(self.names):
            f = _fold(name)
            if f in _TIME_NAMES or f.startswith("time") or f.endswith("timestamp"):
                return k
        return None


def _float(field: str) -> float:
    return float(field.replace(",", "."))


def split(line: str, separator: str) -> list[str]:
    """A line's fields under a ``[text]`` separator (quotes honoured; one trailing separator
    dropped)."""
    if separator == "whitespace":
        return line.split()
    try:
        fields = next(csv.reader([line], delimiter=_SEPARATORS[separator]), [])
    except csv.Error:  # a field over the csv module's size limit: split it plainly
        fields = line.split(_SEPARATORS[separator])
    if len(fields) > 1 and not fields[-1].strip():
        fields.pop()
    return [f.strip() for f in fields]


def text_traits(lines: Sequence[str], where: str) -> TextTraits:
    """The traits of a table's ``lines`` (module docstring); ``where`` names it in a refusal."""
    comment = _comment_prefix(lines)
    content = [
        (k + 1, text)
        for k, text in enumerate(lines)
        if text.strip() and not text.lstrip().startswith(comment)
    ]
    if not content:
        raise InputError(f"{where}: no rows (every line is blank or a {comment!r} comment)")
    separator = _separator([t for _, t in content[-_SAMPLE:]])
    width = Counter(len(split(t, separator)) for _, t in content[-_SAMPLE:]).most_common(1)[0][0]
    # Only the lines down to the first data rows are split, and a few thousand of those.
    split_rows = []
    first = None
    for k, (n, text) in enumerate(content):
        split_rows.append((n, split(text, separator)))
        if first is None and len(split_rows[-1][1]) == width and _is_data(split_rows[-1][1]):
            first = k
        if first is not None and k - first >= _ROWS:
            break
    if first is None:
        raise InputError(f"{where}: no row of numbers ({width} fields) to describe")
    _check_header_width(split_rows[:first], width, where)
    start = first
    while (
        start > 0
        and first - start < 3
        and abs(len(split_rows[start - 1][1]) - width) <= 1
        and not _is_data(split_rows[start - 1][1])
        and not _is_pair_line(split_rows[start - 1][1])
    ):
        start -= 1
    header = tuple(tuple(f) for _, f in split_rows[start:first])
    joint_row, axis_row = _rows_of(header)
    data = [f for _, f in split_rows[first:] if len(f) == width][:_ROWS]
    return TextTraits(
        separator=separator,
        decimal=_decimal(data, separator),
        comment=comment,
        skip=content[start][0] - 1 if start > 0 else 0,
        header=header,
        names=_names(header, width, joint_row, axis_row),
        joint_row=joint_row,
        axis_row=axis_row,
        rows=tuple(tuple(r) for r in data),
        texts=tuple(t for _, t in content[first:]),
        width=width,
        first_line=content[first][0],
        meta=_meta(lines[: content[start][0] - 1], comment),
    )


def _check_header_width(above: list[tuple[int, list[str]]], width: int, where: str) -> None:
    """Refuse a header of names over fewer fields than the rows have (up to twice as many):
    numbers written with a decimal comma inside comma-separated fields, which the text alone
    cannot split back."""
    if not above:
        return
    line, fields = above[-1]
    if width // 2 <= len(fields) < width - 1 and not any(is_numeric(f) for f in fields if f):
        raise InputError(
            f"{where}:{line}: {width} fields a row where the header above names {len(fields)}: "
            "numbers written with a decimal comma between commas? (the text alone cannot tell "
            "which commas part the fields)"
        )


def _comment_prefix(lines: Sequence[str]) -> str:
    starts = Counter(
        next((p for p in _COMMENTS if t.lstrip().startswith(p)), "") for t in lines if t.strip()
    )
    starts.pop("", None)
    return starts.most_common(1)[0][0] if starts else "#"


def _separator(sample: list[str]) -> str:
    """The separator under which most sampled lines (a header's may differ) have one field
    count above 1 (tab, then ``;``, ``,``, runs of whitespace); ``,`` for a single column."""
    for name in (*_SEPARATORS, "whitespace"):
        count, lines = Counter(len(split(t, name)) for t in sample).most_common(1)[0]
        if count > 1 and lines >= 0.6 * len(sample):
            return name
    return ","


def _is_data(fields: list[str]) -> bool:
    """A row of data: most of its non-empty fields are numbers."""
    full = [f for f in fields if f.strip()]
    return bool(full) and 2 * sum(is_numeric(f) for f in full) > len(full)


def _is_pair_line(fields: list[str]) -> bool:
    """A preamble line of ``name : value`` pairs (LSL-Kinect's first line)."""
    full = [f for f in fields if f.strip()]
    return bool(full) and all(":" in f and f.partition(":")[0].strip() for f in full)


def _meta(lines: Sequence[str], comment: str) -> dict[str, str]:
    """The ``name : value`` pairs of the lines above the header (comments included)."""
    meta = {}
    for text in lines:
        for part in text.strip().removeprefix(comment).split(","):
            key, sep, value = part.partition(":")
            if sep and key.strip() and value.strip():
                meta[key.strip()] = value.strip()
    return meta


def _decimal(rows: list[list[str]], separator: str) -> str | None:
    """``.`` or ``,`` when the numbers write that mark, ``""`` when none does (integers only),
    None when both are written (LSL-Kinect: a quoted locale stamp beside point decimals)."""
    fields = [f for r in rows[:200] for f in r if is_numeric(f)]
    marks = {m for m, seen in ((",", any(_COMMA_DECIMAL.match(f) for f in fields)),
                               (".", any("." in f for f in fields))) if seen}  # fmt: skip
    if len(marks) == 2:
        return None
    return marks.pop() if marks else ""


def _fold(text: str) -> str:
    return "".join(c for c in text.lower() if c.isalnum())


def _rows_of(header: tuple[tuple[str, ...], ...]) -> tuple[int | None, int | None]:
    """With several header rows: the one naming axes (most cells x, y, z or w) and the one
    above it naming the joints (from 1)."""
    if len(header) < 2:
        return None, None
    share = [sum(_fold(c) in _AXES for c in row) / max(len(row), 1) for row in header]
    axis = max(range(len(header)), key=lambda k: share[k])
    if share[axis] < 0.5 or axis == 0:
        return None, None
    return axis, axis + 1


def _names(header, width: int, joint_row: int | None, axis_row: int | None) -> tuple[str, ...]:
    """Each column's name: the last header row's, or ``"<joint> <axis>"`` with a joint row
    whose names span the empty cells after them."""
    if not header:
        return ()
    if joint_row is None or axis_row is None:
        last = list(header[-1]) + [""] * width
        return tuple(last[:width])
    joints = list(header[joint_row - 1]) + [""] * width
    axes = list(header[axis_row - 1]) + [""] * width
    names, current = [], ""
    for k in range(width):
        current = joints[k].strip() or current
        names.append(f"{current} {axes[k].strip()}".strip())
    return tuple(names)
