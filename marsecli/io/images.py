"""The report's images: a matplotlib figure saved as a PNG, and a PNG read back to embed in a
page or copied into the report's folder (both files marse wrote)."""

from pathlib import Path
from typing import Any

from marsecli.io.outputs import atomic_path

__all__ = ["copy_image", "image_bytes", "save_png"]


def save_png(fig: Any, path: Path, dpi: int = 110) -> None:
    """The matplotlib figure ``fig`` as a PNG at ``path``, replaced only once complete."""
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)


def image_bytes(path: Path) -> bytes:
    """The bytes of the image ``path``."""
    return Path(path).read_bytes()


def copy_image(source: Path, path: Path) -> None:
    """A copy of the image ``source`` at ``path``, replaced only once complete."""
    data = image_bytes(source)
    with atomic_path(Path(path)) as tmp:
        tmp.write_bytes(data)
