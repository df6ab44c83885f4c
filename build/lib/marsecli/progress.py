"""Progress display for long work: a rich progress bar on stderr, shown only where it helps."""

from collections.abc import Iterator

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

__all__ = ["chunked"]

_console = Console(stderr=True)


def chunked(total: int, size: int, description: str) -> Iterator[slice]:
    """Slices covering ``range(total)`` in steps of ``size``, with a progress bar when there is
    more than one step and stderr is a terminal."""
    steps = [slice(start, min(start + size, total)) for start in range(0, total, size)]
    if len(steps) <= 1 or not _console.is_terminal:
        yield from steps
        return
    columns = (TextColumn("{task.description}"), BarColumn(), TimeRemainingColumn())
    with Progress(*columns, console=_console, transient=True) as bar:
        task = bar.add_task(description, total=total)
        for step in steps:
            yield step
            bar.advance(task, step.stop - step.start)
