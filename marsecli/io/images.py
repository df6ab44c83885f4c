"""The report's images: a matplotlib figure saved as a PNG, and a PNG read back to embed in a
page (a file marse wrote)."""

from pathlib import Path
from typing import Any

from marsecli.io.outputs import atomic_path

__all__ = ["image_bytes", "save_png"]


def save_png(fig: Any, path: Path, dpi: int = 110) -> None:
    """The matplotlib figure ``fig`` as a PNG at ``path``, replaced only once complete."""
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)


def image_bytes(path: Path) -> bytes:
    """The bytes of the image ``path``."""
    return Path(path).read_bytes()
