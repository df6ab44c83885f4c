"""JSON that every reader accepts: results and reports written by marse never hold ``NaN`` or
``Infinity`` (not JSON); an undefined number (a settling time never reached, a metric of an
empty set) is written as ``null``, and NumPy numbers and arrays as plain JSON. Read back, such
JSON is strict too (:func:`loads`: no ``NaN``, nested at most :data:`MAX_DEPTH` deep, of bounded
size), and its fields are taken with their kinds checked (:func:`field`, :func:`numbers`,
:func:`entries`). Results, artifacts' attributes, sweep tables and journals are read through
:func:`loads`."""

import json
import math
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

import numpy as np

from marsecli.errors import InputError

T = TypeVar("T")

__all__ = [
    "MAX_DEPTH",
    "MAYBE",
    "NUMBER",
    "depth",
    "dumps",
    "entries",
    "field",
    "loads",
    "numbers",
    "plain",
]

#: The deepest nesting of objects and lists (or TOML tables) marse reads; its own files nest
#: at most six deep.
MAX_DEPTH = 32


def plain(value: Any) -> Any:
    """``value`` as the plain JSON value :func:`dumps` writes: mappings (a typed result too,
    :mod:`marsecli.results`) as dicts, tuples as lists, NumPy as Python, non-finite as None."""
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.generic):
        return plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value: Any, **options: Any) -> str:
    """``json.dumps`` of ``value`` with non-finite numbers as null (strict JSON)."""
    return json.dumps(plain(value), allow_nan=False, default=str, **options)


def _refuse(constant: str) -> None:
    raise json.JSONDecodeError(f"{constant} is not JSON", constant, 0)


def loads(text: str | bytes, max_chars: int | None = None, *, allow_nan: bool = False) -> Any:
    """``json.loads`` of strict JSON: ``NaN`` and ``Infinity`` (unless ``allow_nan``: what
    ``json.dumps`` writes, as artifacts' attributes and sweep journals hold), nesting deeper
    than :data:`MAX_DEPTH` and a text longer than ``max_chars`` are refused
    (:class:`json.JSONDecodeError`, a ``ValueError``); so is a value that is no text."""
    if not isinstance(text, str | bytes):
        raise json.JSONDecodeError(f"{type(text).__name__} is no JSON text", "", 0)
    if max_chars is not None and len(text) > max_chars:
        raise json.JSONDecodeError(f"longer than the {max_chars} characters read", "", 0)
    try:
        value = json.loads(text, parse_constant=None if allow_nan else _refuse)
        too_deep = depth(value) > MAX_DEPTH
    except RecursionError:
        too_deep = True
    if too_deep:
        raise json.JSONDecodeError(f"nested deeper than the {MAX_DEPTH} levels read", "", 0)
    return value


def depth(value: Any) -> int:
    """How deep lists and mappings nest in ``value`` (0 for a scalar), walked without recursion."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        item, level = stack.pop()
        if isinstance(item, Mapping):
            children = item.values()
        elif isinstance(item, list | tuple):
            children = item
        else:
            continue
        deepest = max(deepest, level)
        stack.extend((child, level + 1) for child in children)
    return deepest


def field(value: Any, key: str, kind: type | tuple[type, ...] = object) -> Any:
    """``value[key]`` of a parsed JSON object, which must be of ``kind`` (``NoneType`` in
    ``kind`` admits null; a boolean is no number); :class:`InputError` naming ``key`` if not."""
    if not isinstance(value, Mapping):
        raise InputError(f"a JSON object is expected where '{key}' is")
    if key not in value:
        raise InputError(f"no '{key}'")
    item = value[key]
    kinds = _kinds(kind)
    if not isinstance(item, kind) or (
        isinstance(item, bool) and int in kinds and bool not in kinds
    ):
        raise InputError(f"'{key}' is not {_kind_name(kind)}")
    return item


def _kinds(kind: type | tuple[type, ...]) -> tuple[type, ...]:
    return kind if isinstance(kind, tuple) else (kind,)


def _kind_name(kind: type | tuple[type, ...]) -> str:
    return " or ".join("null" if k is type(None) else k.__name__ for k in _kinds(kind))


#: The kinds of a JSON number, and of a number or null.
NUMBER = (int, float)
MAYBE = (int, float, type(None))


def numbers(values: Any, key: str, kind: tuple[type, ...] = NUMBER) -> tuple:
    """The JSON list ``values`` (of ``key``) as a tuple of numbers (``MAYBE``: or nulls)."""
    if not isinstance(values, list) or not all(
        isinstance(v, kind) and not isinstance(v, bool) for v in values
    ):
        raise InputError(f"'{key}' is not a list of numbers")
    return tuple(values)


def entries(value: Any, key: str, parse: Callable[[Any], T]) -> dict[str, T]:
    """Every entry of the object ``value[key]``, parsed."""
    return {name: parse(entry) for name, entry in field(value, key, dict).items()}
