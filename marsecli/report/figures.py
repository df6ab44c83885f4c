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
    the block ends without error. The text the block draws is drawn as it is, never parsed as
    mathtext (a ``$`` in an artifact's name is a dollar sign, not a formula to fail on, also as
    a tick's name); numeric tick labels keep matplotlib's mathtext (a log axis writes its
    decades with it)."""
    from matplotlib.figure import Figure  # here: matplotlib is most of a command's start-up
    from matplotlib.text import Text
    from matplotlib.ticker import LogFormatter, ScalarFormatter

    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    yield axes
    texts = fig.findobj(Text)  # first: it makes every tick the axes will draw
    numeric = (LogFormatter, ScalarFormatter)  # numbers it writes, not names from a file
    ticks = {
        id(label)
        for ax in fig.axes
        for axis in (ax.xaxis, ax.yaxis)
        for kind, formatter in (
            (axis.majorTicks, axis.get_major_formatter()),
            (axis.minorTicks, axis.get_minor_formatter()),
        )
        if isinstance(formatter, numeric)
        for tick in kind
        for label in (tick.label1, tick.label2)
    }
    for text in texts:
        if id(text) not in ticks:
            text.set_parse_math(False)
    save_png(fig, path, dpi=110)
