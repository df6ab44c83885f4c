"""The examples of the README and docs/: their fenced code blocks, the commands in them, the
output they show, and a tolerant comparison of shown output with what a command printed.

How a page marks its blocks (an HTML comment on the line before the fence, which a reader of
the rendered page does not see):

- ``<!-- not run: REASON -->``: the block is not run (a synopsis with placeholders, a make
  target, a live session); the reason is required.
- ``<!-- file: NAME -->``: the block's text is a file the later blocks read; it is written to
  NAME in the project folder.

A ``console`` block's commands start with ``$ `` (a trailing ``\\`` continues one on the next
line) and the lines after one are the output it shows; a ``sh`` block is commands only (``#``
starts a comment); a ``python`` block is run as a script. In shown output ``…`` stands for any
text, and every number matches a printed number within :data:`REL_TOL`.
"""

import math
import re
import shlex
from dataclasses import dataclass, field
from pathlib import Path

#: The fenced blocks the test reads, by their info string.
LANGUAGES = ("sh", "console", "python")
#: How far a printed number may be from the one a page shows, relative to the larger.
REL_TOL = 0.05

_FENCE = re.compile(r"^```(\S*)\s*$")
_MARK = re.compile(r"^<!--\s*(not run|file):\s*(.*?)\s*-->\s*$")
_NUMBER = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"


@dataclass(frozen=True)
class Command:
    """One command of a block: its words (a ``> FILE`` redirection apart) and the output shown
    after it (``console`` blocks only)."""

    words: tuple[str, ...]
    stdout_to: str | None = None
    shown: tuple[str, ...] = ()


@dataclass(frozen=True)
class Block:
    """A fenced block of a page: where it starts, its language, its text and its mark."""

    page: Path
    line: int
    language: str
    text: str
    not_run: str | None = None
    file: str | None = None
    commands: tuple[Command, ...] = field(default=())

    @property
    def where(self) -> str:
        return f"{self.page.name}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """Every fenced block of a Markdown page, in order, with the mark on the line before it."""
    lines = page.read_text(encoding="utf-8").splitlines()
    found, i = [], 0
    while i < len(lines):
        fence = _FENCE.match(lines[i])
        if not fence:
            i += 1
            continue
        end = next(j for j in range(i + 1, len(lines)) if lines[j].startswith("```"))
        mark = _MARK.match(lines[i - 1]) if i else None
        kind, value = mark.groups() if mark else (None, None)
        language, text = fence.group(1), "\n".join(lines[i + 1 : end]) + "\n"
        commands = tuple(_commands(language, text)) if language in ("sh", "console") else ()
        found.append(
            Block(
                page,
                i + 1,
                language,
                text,
                not_run=value if kind == "not run" else None,
                file=value if kind == "file" else None,
                commands=commands,
            )
        )
        i = end + 1
    return found


def _commands(language: str, text: str) -> list[Command]:
    """The commands of a ``sh`` or ``console`` block, each with the output shown after it."""
    commands: list[Command] = []
    pending: list[str] = []
    for raw in text.splitlines():
        line = raw.rstrip()
        if pending or language == "sh" or line.startswith("$ "):
            part = line[2:] if not pending and language == "console" else line
            if language == "sh":
                part = re.sub(r"(^|\s)#.*$", "", part)
            pending.append(part.removesuffix("\\"))
            if not line.endswith("\\"):
                joined = " ".join(pending).strip()
                pending = []
                if joined:
                    commands.append(_command(joined))
        elif line.strip() and commands:
            last = commands[-1]
            commands[-1] = Command(last.words, last.stdout_to, (*last.shown, line.strip()))
    return commands


def _command(line: str) -> Command:
    words = shlex.split(line)
    if len(words) > 2 and words[-2] == ">":
        return Command(tuple(words[:-2]), stdout_to=words[-1])
    return Command(tuple(words))


def _pattern(shown: str) -> tuple[re.Pattern, list[float]]:
    """A shown line as a regular expression (``…`` any text, each number captured) and the
    numbers it shows."""
    parts, numbers = [], []
    for piece in re.split(f"(…|{_NUMBER})", shown):
        if piece == "…":
            parts.append(".*?")
        elif piece and re.fullmatch(_NUMBER, piece):
            parts.append(f"({_NUMBER})")
            numbers.append(float(piece))
        elif piece:
            parts.append(r"\s+".join(re.escape(word) for word in piece.split(" ")))
    return re.compile("".join(parts)), numbers


def _close(shown: float, printed: float) -> bool:
    return math.isclose(shown, printed, rel_tol=REL_TOL, abs_tol=1e-12)


def matches(shown: str, printed: str) -> bool:
    """Whether a printed line is the shown one: the text alike (``…`` any text, whitespace
    runs alike), every number within :data:`REL_TOL` of the shown one."""
    pattern, numbers = _pattern(shown)
    found = pattern.fullmatch(printed.strip())
    if found is None:
        return False
    return all(_close(a, float(b)) for a, b in zip(numbers, found.groups(), strict=True))


def missing(shown: tuple[str, ...], printed: str) -> list[str]:
    """The shown lines that no printed line matches (:func:`matches`)."""
    lines = printed.splitlines()
    return [line for line in shown if not any(matches(line, p) for p in lines)]
