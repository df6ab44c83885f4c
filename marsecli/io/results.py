"""The stages' JSON result files: their one reader and atomic writer (docs/files.md); the
typed results read back are :mod:`marsecli.results`' (``from_json`` names the first missing or
mistyped field and the reader the file, so a file that is not the result expected is refused in
one line)."""

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from marsecli.errors import InputError
from marsecli.io.inputs import read_text
from marsecli.io.jsontext import dumps, loads
from marsecli.io.outputs import atomic_path

__all__ = ["METHODS", "read_json", "write_json"]

#: Three swivel-angle methods, in the order of T3.3 and T3.6.
METHODS = ("jacobian", "discomfort", "gp")


def read_json(path: Path, what: str = "result file") -> dict:
    """A stage's JSON result (through the input layer), which must be a JSON object."""
    try:
        value = loads(read_text(Path(path), what))
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not JSON ({exc.msg})") from None
    if not isinstance(value, dict):
        raise InputError(f"{path}: not a result of a marse stage (a JSON object is expected)")
    return value


def write_json(path: Path, value: Mapping[str, Any]) -> None:
    """Write a stage's result as indented strict JSON, atomically (docs/files.md)."""
    with atomic_path(Path(path)) as tmp:
        tmp.write_text(dumps(value, indent=2) + "\n", encoding="utf-8")
