"""Kinect v2 skeleton files as real loggers write them → raw frames of one arm.

Every file is read through one path driven by a layout description
(:mod:`marsecli.ingest.layout`, its ``[kinect]`` table :mod:`marsecli.ingest.kinect_layout`):
the user's ``--layout FILE.toml``, or else the first built-in layout
(``marsecli/ingest/layouts/kinect/*.toml``, in file name order) whose ``[match]`` holds and whose
columns the file has (:func:`recognise`): the layouts are data, never code (docs/formats.md,
Kinect). The frames themselves are read by :mod:`marsecli.ingest.kinect_frames`.
"""

from pathlib import Path

from marsecli.errors import InputError
from marsecli.ingest.kinect_columns import ArmColumns, locate
from marsecli.ingest.kinect_diagnose import explain, nearest_layout
from marsecli.ingest.kinect_frames import KinectFrames, ReadOptions, read_frames
from marsecli.ingest.layout import Layout, TextSpec, builtin_layouts
from marsecli.io.csvtable import CsvTable, read_csv

__all__ = ["KinectFrames", "ReadOptions", "read_kinect", "recognise"]


class _Tables:
    """The file read once per distinct ``[text]`` the layouts tried give (a failure kept as
    the layout's reason not to hold)."""

    def __init__(self, path: Path) -> None:
        self.path, self.done = Path(path), {}

    def get(self, text: TextSpec) -> CsvTable | InputError:
        if text not in self.done:
            try:
                self.done[text] = read_csv(self.path, text=text)
            except InputError as exc:
                self.done[text] = exc
        return self.done[text]


def _match_holds(layout: Layout, table: CsvTable) -> str | None:
    """What of ``layout``'s ``[match]`` the table shows ("" when it has none), or None."""
    match, said = layout.match, []
    if match.header:
        if not table.header or not match.header_matches(table.header):
            return None
        said.append(f"header {', '.join(match.header)}, …")
    if match.width:
        if table.header or table.width not in match.width:
            return None
        said.append(f"{table.width} fields a row, no header")
    if match.counter:
        if not match.counter_holds(table):
            return None
        said.append(f"column {', '.join(map(str, match.counter))}: whole numbers rising")
    if match.preamble:
        if not any(match.preamble.lower() in text.lower() for _, text in table.preamble):
            return None
        said.append(f"'{match.preamble}' in its preamble")
    return "; ".join(said)


def _other_separator(text: TextSpec, plain: CsvTable | InputError) -> bool:
    """Whether ``text`` states a separator other than the one the file's lines show."""
    return (
        text.separator is not None
        and isinstance(plain, CsvTable)
        and plain.delimiter != text.delimiter
    )


def holds(layout: Layout, table: CsvTable, arm: str) -> tuple[ArmColumns, str] | None:
    """The arm's columns and the evidence when ``table`` is of ``layout``, else None."""
    said = _match_holds(layout, table)
    if said is None or not table.rows:
        return None
    columns = locate(layout, table, arm)
    if columns is None:
        return None
    kind = "built-in layout" if layout.builtin else "layout"
    return columns, f"{kind} {layout.name}: {'; '.join(p for p in (said, columns.found) if p)}"


def recognise(path: Path, arm: str = "right") -> tuple[Layout, CsvTable, ArmColumns, str]:
    """The first built-in layout ``path`` is of (its ``file`` pattern, when it has one, fits
    the name), the table as it reads it, the arm's columns and the evidence; else a refusal
    naming what the file shows and the nearest layout."""
    tables = _Tables(path)
    plain = tables.get(TextSpec())
    for layout in builtin_layouts("kinect"):
        if _other_separator(layout.text, plain) or layout.session_of(Path(path).name) is None:
            continue  # the file is not written or named so: not read again to see it
        table = tables.get(layout.text)
        if isinstance(table, CsvTable):
            found = holds(layout, table, arm)
            if found is not None:
                return layout, table, *found
    table = plain
    if isinstance(table, InputError):
        raise table
    if not table.rows:
        raise InputError(f"{table.where()}: no frames after the header")
    near = nearest_layout(table.header, table.width, arm)
    if table.header:
        raise InputError(
            f"{table.path}:{table.header_line}: unknown layout: the header names no "
            f"Shoulder{arm.capitalize()}_X/_Y/_Z columns; {near}",
            remedy="layout",
        )
    raise InputError(
        f"{table.where(0)}: unknown layout: {table.width} numbers per row and no header; {near}",
        remedy="layout",
    )


#: Remedies of refusals met once the text was read: an option the file cannot give.
_OPTION_REMEDIES = ("rate", "real_rate", "time_unit", "clock", "state_threshold")


def read_kinect(path: Path, options: ReadOptions | None = None) -> KinectFrames:
    """One arm's raw frames of a Kinect v2 skeleton file (``marse ingest kinect`` reads it so).

    Parameters
    ----------
    path
        A CSV or text file of any layout marse knows (docs/formats.md), recognised from its
        content, or of the layout ``options.layout`` describes.
    options
        Which arm, and what the file cannot say itself (frame rate, time unit, body id).

    Returns
    -------
    KinectFrames
        Times, camera-frame joint positions and tracking states, as the file holds them.

    Raises
    ------
    InputError
        The file cannot be read; the message names the cause its text shows.
    """
    options = options or ReadOptions()
    if options.arm not in ("right", "left"):
        raise InputError(f"the arm must be right or left, not '{options.arm}'", remedy="arm")
    try:
        layout, table, columns, evidence = _layout_of(path, options)
    except InputError as exc:
        if options.layout is not None and exc.remedy in _OPTION_REMEDIES:
            raise  # read as the user's description says: only an option is missing
        raise explain(exc, path, options.arm) from None
    return read_frames(layout, table, columns, options, evidence)


def _layout_of(path: Path, options: ReadOptions) -> tuple[Layout, CsvTable, ArmColumns, str]:
    """The layout ``path`` is read as (recognised, or the user's), its table, the arm's
    columns and the evidence."""
    if options.layout is None:
        return recognise(path, options.arm)
    layout = options.layout
    table = read_csv(Path(path), text=layout.text)
    if not table.rows:
        raise InputError(f"{table.where()}: no frames after the header")
    columns = locate(layout, table, options.arm)
    if columns is None:
        raise InputError(_not_found(layout, table, options.arm), remedy="layout")
    return layout, table, columns, f"the layout description {layout.source}"


def _not_found(layout: Layout, table: CsvTable, arm: str) -> str:
    """Why a user's layout finds none of the arm's columns in ``table``."""
    spec = layout.device_spec
    if spec.table in ("positional", "groups"):
        size, count = len(spec.fields), len(spec.joint_order())
        return (
            f"{table.where(0)}: {table.width} fields a row, where {layout.source} describes "
            f"{count} joints x {size} fields ({', '.join(spec.fields)}): {count * size}"
            + (" after the other columns, named so in the header" if spec.table == "groups"
               else "")
            + (f", {arm} arm included" if spec.order != "sdk" else "")
        )  # fmt: skip
    return (
        f"{layout.source}: {table.path} has none of the {arm} arm's columns this layout names "
        f"(x = {', '.join(map(str, spec.columns('x')))})"
    )
