"""CSV files as recorders write them: one reader for every table marse ingests.

:func:`read_csv` splits a file into its parts, keeping every row's real line number (counted
from 1, as an editor shows it):

* **preamble** — the non-blank lines before the header: ``#`` comments and lines whose every
  field is a ``name : value`` pair (LSL-Kinect's first line); :meth:`CsvTable.meta` gives them
  as a dictionary;
* **header** — the first other line when one of its fields is not a number (a header-less file,
  whose first line is data, has none);
* **rows** — the rest; blank lines are skipped.

Tolerated as real files have them: a UTF-8 byte-order mark, ``\\r\\n`` or ``\\r`` line ends,
fields quoted with ``"`` (``""`` inside is a quote), a ``;`` separator (sniffed from the
header), numbers written with a decimal comma (inside quotes, or unquoted with ``;``), and
exactly one trailing separator: rows one field longer than the header whose last field is
empty, or a header one field longer whose last name is empty (:attr:`CsvTable.trailing` says
which). Anything else about the field count is refused, naming the line.

Numbers are parsed by NumPy's C reader (:func:`numpy.loadtxt`, which honours quotes) over the
columns asked for only; the Python :mod:`csv` module re-reads a block only to explain a failure
(the line, the column's name and the value). A 1-hour, 101-column Kinect file (80 MB) parses in
well under two seconds this way, against about five with :mod:`csv` alone.
"""

import csv
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.io.inputs import read_text

__all__ = ["CsvTable", "is_number", "read_csv", "read_text_lines"]

_BLOCK = 20_000
_QUOTED = re.compile(r'"(?:[^"]|"")*"')
_NUMBER = re.compile(
    r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf|infinity)$", re.I
)


def read_text_lines(path: Path) -> list[str]:
    """Every line of a text file without its line end (:func:`~marsecli.io.inputs.read_text`:
    a regular UTF-8 file within the size bounds), or one clear refusal."""
    return read_text(Path(path)).splitlines()


def is_number(field: str) -> bool:
    """Whether a field is a number as recorders write it (decimal point or comma, exponent,
    nan, inf)."""
    return bool(_NUMBER.match(field.strip()))


def _split(line: str, delimiter: str) -> list[str]:
    return next(csv.reader([line], delimiter=delimiter, skipinitialspace=True), [])


def _is_preamble(line: str, delimiter: str) -> bool:
    stripped = line.strip()
    if stripped.startswith("#"):
        return True
    fields = [f for f in _split(stripped, delimiter) if f.strip()]
    return bool(fields) and all(
        ":" in f and f.partition(":")[0].strip() and not is_number(f.partition(":")[0])
        for f in fields
    )


def _sniff(line: str) -> str:
    bare = _QUOTED.sub("", line)
    return ";" if bare.count(";") > bare.count(",") else ","


@dataclass(frozen=True)
class CsvTable:
    """One CSV file's parts (module docstring).

    Attributes
    ----------
    header
        Column names as written (stripped); empty for a header-less file.
    rows
        Text of each data row; ``lines`` ``(n,)`` their line numbers in the file.
    preamble
        ``(line, text)`` of each preamble line.
    trailing
        ``"rows"`` or ``"header"`` when that side carries one trailing separator, else ``""``.
    """

    path: Path
    header: tuple[str, ...]
    header_line: int
    rows: list[str]
    lines: NDArray[np.int64]
    preamble: tuple[tuple[int, str], ...]
    delimiter: str
    width: int
    trailing: str

    def meta(self) -> dict[str, str]:
        """``name : value`` pairs of the preamble (``#`` stripped)."""
        meta: dict[str, str] = {}
        for _, text in self.preamble:
            for part in _split(text.strip().lstrip("#").strip(), self.delimiter):
                key, sep, value = part.partition(":")
                if sep and key.strip():
                    meta[key.strip()] = value.strip()
        return meta

    def where(self, row: int = 0) -> str:
        """``file:line`` of data row ``row`` (of the header line when there are no rows)."""
        line = int(self.lines[row]) if len(self.lines) else max(self.header_line, 1)
        return f"{self.path}:{line}"

    def column(self, *names: str) -> int | None:
        """Index of the first of ``names`` in the header (case and spaces ignored), or None."""
        folded = [_fold(h) for h in self.header]
        for name in names:
            if _fold(name) in folded:
                return folded.index(_fold(name))
        return None

    def name(self, column: int) -> str:
        """The header's name of ``column`` (its number from 1 in a header-less file)."""
        return self.header[column] if column < len(self.header) else str(column + 1)

    def numbers(
        self,
        columns: Sequence[int],
        *,
        finite: bool = True,
        empty_is_nan: bool = False,
        rows: NDArray | None = None,
    ) -> NDArray[np.float64]:
        """``(n, len(columns))`` floats of those columns (of ``rows``, default all).

        Decimal commas are read where the file writes them. A field that is not a number is
        refused with its line, column name and value; with ``finite`` so is NaN or infinity;
        with ``empty_is_nan`` an empty field reads as NaN (a logger's "no value").
        """
        columns = list(columns)
        pick = np.arange(len(self.rows)) if rows is None else np.asarray(rows)
        if len(pick) == 0 or not columns:
            return np.empty((len(pick), len(columns)))
        texts = [self.rows[k] for k in pick]
        locale = {c: _comma_float for c in self._locale_columns(texts, columns)}
        # The C parser alone first; Python converters only for the blocks that need them.
        plans = [locale or None]
        if empty_is_nan:
            plans.append({c: _empty_or_float for c in columns})
        blocks = []
        for start in range(0, len(texts), _BLOCK):
            block = texts[start : start + _BLOCK]
            for converters in plans:
                try:
                    values = np.loadtxt(
                        block,
                        delimiter=self.delimiter,
                        quotechar='"',
                        usecols=columns,
                        converters=converters,
                        dtype=float,
                        ndmin=2,
                        comments=None,
                    )
                    if len(values) != len(block):
                        raise ValueError("a quoted field spans lines")
                    break
                except ValueError:
                    continue
            else:
                self._explain(pick[start : start + _BLOCK], columns, empty_is_nan)
                raise InputError(
                    f"{self.where(int(pick[start]))}: these rows cannot be read"
                ) from None
            blocks.append(values)
        values = np.concatenate(blocks)
        if finite:
            bad = ~np.isfinite(values)
            if bad.any():
                row, col = np.argwhere(bad)[0]
                raise InputError(
                    f"{self.where(int(pick[row]))}: column {self.name(columns[col])}: "
                    f"{values[row, col]} is not a finite number"
                )
        return values

    def text(self, column: int, rows: NDArray | None = None) -> list[str]:
        """The fields of one column as text (quotes removed, spaces stripped)."""
        pick = range(len(self.rows)) if rows is None else rows
        out = []
        for k in pick:
            fields = _split(self.rows[k], self.delimiter)
            out.append(fields[column].strip() if column < len(fields) else "")
        return out

    def _locale_columns(self, texts: list[str], columns: list[int]) -> list[int]:
        """Columns among ``columns`` whose sampled fields carry a decimal comma."""
        step = max(1, len(texts) // 200)
        found: set[int] = set()
        for text in texts[::step][:200]:
            if "," not in text or (self.delimiter == "," and '"' not in text):
                continue
            fields = _split(text, self.delimiter)
            found.update(
                c for c in columns if c < len(fields) and "," in fields[c] and is_number(fields[c])
            )
        return sorted(found)

    def _explain(self, rows: NDArray, columns: list[int], empty_is_nan: bool) -> None:
        parse = _empty_or_float if empty_is_nan else _comma_float
        for k in rows:
            fields = _split(self.rows[k], self.delimiter)
            for c in columns:
                value = fields[c].strip() if c < len(fields) else ""
                try:
                    parse(value)
                except ValueError:
                    shown = f"'{value}'" if value else "an empty field"
                    raise InputError(
                        f"{self.where(int(k))}: column {self.name(c)}: {shown} is not a number"
                    ) from None


def _fold(name: str) -> str:
    return name.strip().lower().replace(" ", "")


def _comma_float(text: str) -> float:
    """A number written with a decimal point or comma (no digit separators, no underscores)."""
    if "_" in text:
        raise ValueError(text)
    return float(text.replace(",", "."))


def _empty_or_float(text: str) -> float:
    return _comma_float(text) if text.strip() else float("nan")


def _field_counts(rows: list[str], delimiter: str) -> NDArray[np.int64]:
    """Fields per row; quoted fields may hold the delimiter."""
    return np.fromiter(
        ((_QUOTED.sub("", r) if '"' in r else r).count(delimiter) + 1 for r in rows),
        dtype=np.int64,
        count=len(rows),
    )


def read_csv(path: Path, *, header: bool | None = None) -> CsvTable:
    """Read ``path`` into its preamble, header and rows (module docstring).

    ``header`` forces (True) or forbids (False) a header line; by default the first line after
    the preamble is a header when one of its fields is not a number.
    """
    path = Path(path)
    lines = read_text_lines(path)
    numbered = [(k + 1, text) for k, text in enumerate(lines) if text.strip()]
    if not numbered:
        raise InputError(f"{path}:1: empty file")
    delimiter = _sniff(next((t for _, t in numbered if not _is_preamble(t, ",")), numbered[0][1]))
    start = 0
    while start < len(numbered) and _is_preamble(numbered[start][1], delimiter):
        start += 1
    preamble = tuple(numbered[:start])
    body = numbered[start:]
    names: tuple[str, ...] = ()
    header_line = 0
    if body:
        first = _split(body[0][1], delimiter)
        is_header = header if header is not None else not all(is_number(f) for f in first if f)
        if is_header:
            names = tuple(f.strip() for f in first)
            header_line = body[0][0]
            body = body[1:]
    rows = [text for _, text in body]
    line_no = np.array([n for n, _ in body], dtype=np.int64)
    table = CsvTable(path, names, header_line, rows, line_no, preamble, delimiter, 0, "")
    return _check_width(table)


def _check_width(table: CsvTable) -> CsvTable:
    """Fix the table's width from the header (or the first row), tolerating one trailing
    separator on either side; refuse any other difference in the number of fields."""
    rows, delimiter = table.rows, table.delimiter
    unbalanced = next((k for k, r in enumerate(rows) if r.count('"') % 2), None)
    if unbalanced is not None:
        raise InputError(f'{table.path}:{table.lines[unbalanced]}: a quote (") is not closed')
    counts = _field_counts(rows, delimiter)
    header, trailing = table.header, ""
    if len(header) > 1 and header[-1] == "":
        header, trailing = header[:-1], "header"
    if header:
        width = len(header)
    elif rows:
        width = int(counts[0]) - int(rows[0].rstrip().endswith(delimiter))
    else:
        raise InputError(f"{table.path}:1: no rows")
    longer = np.flatnonzero(counts == width + 1)
    if len(longer):
        empty_last = np.array([rows[k].rstrip().endswith(delimiter) for k in longer])
        if not empty_last.all():
            longer = longer[~empty_last][:1]
        else:
            trailing, longer = trailing or "rows", longer[:0]
    bad = np.flatnonzero((counts != width) & (counts != width + 1))
    bad = np.sort(np.r_[bad, longer]).astype(int)
    if len(bad):
        k = int(bad[0])
        side = "the header has" if header else "the first row has"
        raise InputError(f"{table.path}:{table.lines[k]}: {counts[k]} fields where {side} {width}")
    return CsvTable(
        table.path,
        header,
        table.header_line,
        rows,
        table.lines,
        table.preamble,
        delimiter,
        width,
        trailing,
    )
