"""JSON that every reader accepts: results and reports written by marse never hold ``NaN`` or
``Infinity`` (not JSON); an undefined number (a settling time never reached, a metric of an
empty set) is written as ``null``, and NumPy numbers and arrays as plain JSON. Read back, such
JSON is strict too (:func:`loads`), and its fields are taken with their kinds checked
(:func:`field`, :func:`numbers`, :func:`entries`)."""

import json
import math
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

import numpy as np

from marsecli.errors import InputError

T = TypeVar("T")

__all__ = ["MAYBE", "NUMBER", "dumps", "entries", "field", "loads", "numbers"]


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return _plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value: Any, **options: Any) -> str:
    """``json.dumps`` of ``value`` with non-finite numbers as null (strict JSON)."""
    return json.dumps(_plain(value), allow_nan=False, default=str, **options)


def _refuse(constant: str) -> None:
    raise json.JSONDecodeError(f"{constant} is not JSON", constant, 0)


def loads(text: str) -> Any:
    """``json.loads`` of strict JSON: ``NaN`` and ``Infinity`` are refused (not JSON)."""
    return json.loads(text, parse_constant=_refuse)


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
