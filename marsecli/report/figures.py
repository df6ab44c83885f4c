"""Figures for the report, drawn with matplotlib's object interface (no pyplot, no display:
a PNG each, rendered by Agg). matplotlib is imported when a figure is drawn, so that commands
that draw none start without it."""

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from marsecli.io.images import save_png

__all__ = ["figure"]


@contextmanager
def figure(path: Path, rows: int = 1, cols: int = 1, size=(8.0, 4.5)) -> Iterator:
    """The axes (``rows`` × ``cols``) of a new figure, saved to ``path`` (PNG, 110 dpi) when
    the block ends without error. Text is drawn as it is, never parsed as mathtext (a ``$`` in
    an artifact's name is a dollar sign, not a formula to fail on)."""
    from matplotlib import rc_context  # here: matplotlib is most of a command's start-up
    from matplotlib.figure import Figure

    with rc_context({"text.parse_math": False}):
        fig = Figure(figsize=size, layout="constrained")
        axes = fig.subplots(rows, cols, squeeze=False)
        yield axes
        save_png(fig, path, dpi=110)
