"""Figures for the report, drawn with matplotlib's object interface (no pyplot, no display:
a PNG each, rendered by Agg)."""

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from matplotlib.figure import Figure

from marsecli.io.artifacts import atomic_path

__all__ = ["figure"]


@contextmanager
def figure(path: Path, rows: int = 1, cols: int = 1, size=(8.0, 4.5)) -> Iterator:
    """The axes (``rows`` × ``cols``) of a new figure, saved to ``path`` (PNG, 110 dpi) when
    the block ends without error."""
    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    yield axes
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
