"""The report's document model and its two renderings: Markdown (``report.md``, figures beside
it) and one self-contained HTML page (``index.html``, figures embedded, opens without a
server). A report is a list of :class:`Section`, each a title and blocks: paragraphs, tables,
figures and links to pages beside the report."""

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import quote

from marsecli.io.images import image_bytes
from marsecli.io.textout import write_text

__all__ = ["Figure", "Link", "Section", "Table", "write_report"]


@dataclass(frozen=True)
class Table:
    """A table: a header and rows of cell texts (plain text)."""

    header: list[str]
    rows: list[list[str]]
    caption: str = ""


@dataclass(frozen=True)
class Figure:
    """A PNG beside the report, with its caption."""

    path: Path
    caption: str


@dataclass(frozen=True)
class Link:
    """A paragraph ``text`` followed by a link to ``href``, a file beside the report."""

    text: str
    href: str
    label: str


@dataclass
class Section:
    """A titled part of the report: paragraphs (plain text), tables and figures, in order."""

    title: str
    blocks: list[str | Table | Figure | Link] = field(default_factory=list)


#: Characters that start Markdown markup anywhere in a line (``_`` unless inside a word).
_MARKUP = re.compile(r"[\\`*\[\]|~]|(?<!\w)_|_(?!\w)")
#: What starts a heading, a quote or a list at the beginning of a paragraph.
_LINE_START = re.compile(r"^[#+>-]|^\d{1,9}[.)](?=\s|$)")


def _md(text: str, paragraph: bool = False) -> str:
    """Plain text (an artifact's names and values among it) as Markdown that shows it as it
    is: on one line, no HTML (``&`` and ``<`` as entities), markup characters backslash-escaped
    (and, for a ``paragraph``, a heading's, quote's or list's mark at its start)."""
    text = " ".join(str(text).split()).replace("&", "&amp;").replace("<", "&lt;")
    text = _MARKUP.sub(lambda m: "\\" + m.group(), text)
    if not paragraph:
        return text
    return _LINE_START.sub(lambda m: m.group()[:-1] + "\\" + m.group()[-1], text)


def _markdown(sections: list[Section], title: str) -> str:
    parts = [f"# {_md(title)}"]
    for section in sections:
        parts.append(f"## {_md(section.title)}")
        for block in section.blocks:
            if isinstance(block, Table):
                lines = [
                    "| " + " | ".join(map(_md, block.header)) + " |",
                    "|" + "---|" * len(block.header),
                    *("| " + " | ".join(map(_md, row)) + " |" for row in block.rows),
                ]
                caption = f"\n\n*{_md(block.caption)}*" if block.caption else ""
                parts.append("\n".join(lines) + caption)
            elif isinstance(block, Figure):
                caption = _md(block.caption)
                parts.append(f"![{caption}]({quote(block.path.name)})\n\n*{caption}*")
            elif isinstance(block, Link):
                text = _md(block.text, paragraph=True)
                parts.append(f"{text} [{_md(block.label)}]({quote(block.href)})")
            else:
                parts.append(_md(block, paragraph=True))
    return "\n\n".join(parts) + "\n"


_STYLE = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.45}table{border-collapse:collapse;margin:1em 0;font-size:0.9em}
td,th{border:1px solid #bbb;padding:3px 7px;text-align:left}th{background:#eee}
img{max-width:100%;border:1px solid #ddd}figcaption,.caption{font-size:0.85em;color:#555}
h2{border-bottom:1px solid #ccc;margin-top:2em}nav a{margin-right:1em}"""


def _html(sections: list[Section], title: str) -> str:
    esc = html.escape
    nav = " ".join(f'<a href="#s{i}">{esc(s.title)}</a>' for i, s in enumerate(sections))
    body = [f"<h1>{esc(title)}</h1>", f"<nav>{nav}</nav>"]
    for i, section in enumerate(sections):
        body.append(f'<h2 id="s{i}">{esc(section.title)}</h2>')
        for block in section.blocks:
            if isinstance(block, Table):
                head = "".join(f"<th>{esc(h)}</th>" for h in block.header)
                rows = "".join(
                    "<tr>" + "".join(f"<td>{esc(c)}</td>" for c in row) + "</tr>"
                    for row in block.rows
                )
                caption = f'<p class="caption">{esc(block.caption)}</p>' if block.caption else ""
                body.append(f"<table><tr>{head}</tr>{rows}</table>{caption}")
            elif isinstance(block, Figure):
                data = base64.b64encode(image_bytes(block.path)).decode("ascii")
                body.append(
                    f'<figure><img alt="{esc(block.caption)}" '
                    f'src="data:image/png;base64,{data}"><figcaption>{esc(block.caption)}'
                    "</figcaption></figure>"
                )
            elif isinstance(block, Link):
                body.append(
                    f'<p>{esc(block.text)} <a href="{esc(block.href)}">{esc(block.label)}</a></p>'
                )
            else:
                body.append(f"<p>{esc(block)}</p>")
    return (
        f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{esc(title)}'
        f"</title><style>{_STYLE}</style></head><body>{''.join(body)}</body></html>\n"
    )


def write_report(folder: Path, sections: list[Section], title: str) -> tuple[Path, Path]:
    """Write ``report.md`` and ``index.html`` into ``folder`` (the figures must be there
    already); returns their paths."""
    folder = Path(folder)
    md, page = folder / "report.md", folder / "index.html"
    write_text(md, _markdown(sections, title))
    write_text(page, _html(sections, title))
    return md, page
