"""One validation layer for configs, robot files and command-line values (docs/files.md).

Settings are frozen dataclasses. :func:`build_settings` makes one from a config table and
checks every value against its field before the class's own checks run:

* the table must be a table, and hold every field without a default; unknown keys (and, with
  :func:`check_sections`, unknown tables) are refused with the nearest valid name (``[trail]`` →
  did you mean ``[trial]``?);
* a value must have its field's type: ``bool`` is true or false; ``int`` a whole number (never a
  float truncated: ``horizon = 2.5`` is refused); ``float`` a finite number; ``str`` text; a tuple
  the stated number of such values; ``Literal`` one of its choices;
* a field's ``metadata`` may bound it: ``min`` and ``max`` (inclusive), ``above`` (exclusive)
  — physical sense (positive masses and time constants, friction ≥ 0) and resource bounds
  (horizon, delay, workers) are stated where the field is declared.

:func:`number` checks one value the same way (a command-line option's, named by the quantity; its
``remedy`` key lets the command line name the option, :mod:`marsecli.cli.remedies`).
"""

import dataclasses
import difflib
import math
import types
import typing
from collections.abc import Iterable, Mapping
from typing import Any

from marsecli.errors import InputError

__all__ = ["MAX_SEED", "bounded", "build_settings", "check_sections", "did_you_mean", "number"]

#: The largest random seed anywhere (a config's, an option's, a sweep's): 32 bits.
MAX_SEED = 2**32 - 1


def bounded(default: Any = dataclasses.MISSING, *, min: float | None = None,
            max: float | None = None, above: float | None = None) -> Any:  # fmt: skip
    """A dataclass field with bounds for :func:`build_settings` (and :func:`number`); without
    ``default`` a required one."""
    metadata = {k: v for k, v in (("min", min), ("max", max), ("above", above)) if v is not None}
    if isinstance(default, list | dict | set):
        raise TypeError("mutable defaults are not settings")
    return dataclasses.field(default=default, metadata=metadata)


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the choice nearest to ``name``, or ``""``."""
    near = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    return f"; did you mean '{near[0]}'?" if near else ""


def check_sections(config: Mapping, allowed: Iterable[str], where: str) -> None:
    """Refuse tables of ``config`` that are not in ``allowed``, naming the nearest."""
    allowed = list(allowed)
    for name in config:
        if name not in allowed:
            raise InputError(
                f"{where}: unknown section [{name}]{did_you_mean(name, allowed)} "
                f"(known: {', '.join(f'[{a}]' for a in allowed)})"
            )


def number(
    value: float,
    name: str,
    *,
    integer: bool = False,
    min: float | None = None,
    max: float | None = None,
    above: float | None = None,
    remedy: str | None = None,
) -> float:
    """``value`` of the quantity or key ``name`` if it is a finite number (whole with
    ``integer``) within the bounds; else one clear refusal, whose ``remedy`` key says what
    fixes it (:class:`~marsecli.errors.MarseError`: the command line names its option)."""

    def show(x: float) -> str:  # a whole int exactly (a seed), else as %g
        return str(x) if isinstance(x, int) and not isinstance(x, bool) else f"{x:g}"

    limits = [f"> {show(above)}"] if above is not None else []
    limits += [f">= {show(min)}"] if min is not None and above is None else []
    limits += [f"<= {show(max)}"] if max is not None else []
    valid = f"; valid: {' and '.join(limits)}" if limits else ""

    def refuse(problem: str) -> InputError:
        return InputError(f"{name} must be {problem}{valid}", remedy=remedy)

    if isinstance(value, bool) or not isinstance(value, int | float):
        raise refuse(f"a number, not {value!r}")
    if not math.isfinite(value):
        raise refuse(f"a finite number, not {value}")
    if integer and value != int(value):
        raise refuse(f"a whole number, not {value}")
    if min is not None and value < min:
        raise refuse(f"at least {show(min)}, not {show(value)}")
    if max is not None and value > max:
        raise refuse(f"at most {show(max)}, not {show(value)}")
    if above is not None and value <= above:
        raise refuse(f"greater than {show(above)}, not {show(value)}")
    return int(value) if integer else float(value)


def _convert(value: Any, kind: Any, name: str, bounds: Mapping) -> Any:
    origin = typing.get_origin(kind)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(kind)
        if value is None and type(None) in options:
            return None
        kinds = [k for k in options if k is not type(None)]
        if len(kinds) == 1:
            return _convert(value, kinds[0], name, bounds)
        for option in kinds:
            try:
                return _convert(value, option, name, bounds)
            except InputError:
                continue
        names = ", ".join(getattr(k, "__name__", str(k)) for k in kinds)
        raise InputError(f"{name} = {value!r} is none of {names}")
    if origin is typing.Literal:
        choices = typing.get_args(kind)
        if value not in choices:
            raise InputError(
                f"{name} = {value!r} is not one of {', '.join(map(repr, choices))}"
                + (did_you_mean(value, choices) if isinstance(value, str) else "")
            )
        return value
    if origin is tuple:
        args = typing.get_args(kind)
        if not isinstance(value, list | tuple):
            raise InputError(f"{name} must be a list, not {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{name}[{k}]", bounds) for k, v in enumerate(value))
        if len(value) != len(args):
            raise InputError(f"{name} needs {len(args)} values, not {len(value)}")
        return tuple(
            _convert(v, a, f"{name}[{k}]", bounds)
            for k, (v, a) in enumerate(zip(value, args, strict=True))
        )
    if kind is bool:
        if not isinstance(value, bool):
            raise InputError(f"{name} must be true or false, not {value!r}")
        return value
    if kind is int:
        return number(value, name, integer=True, **bounds)
    if kind is float:
        return number(value, name, **bounds)
    if kind is str:
        if not isinstance(value, str):
            raise InputError(f"{name} must be text, not {value!r}")
        return value
    return value


def build_settings(
    cls: type, section: Mapping, where: str, *, extra: Iterable[str] = (), base: Any = None
) -> Any:
    """A ``cls`` (a settings dataclass) from the table ``section`` of ``where`` (module
    docstring); keys in ``extra`` are allowed but left to the caller; with ``base`` (an instance,
    e.g. a preset) the table's values replace its fields."""
    if not isinstance(section, Mapping):
        raise InputError(f"{where} must be a table of keys, not {section!r:.40}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    known = [*fields, *extra]
    for key in section:
        if key not in known:
            raise InputError(f"{where}: unknown key '{key}'{did_you_mean(key, known)}")
    if base is None:
        for name, spec in fields.items():
            required = spec.default is dataclasses.MISSING
            if required and spec.default_factory is dataclasses.MISSING and name not in section:
                raise InputError(f"{where}: missing key '{name}'")
    hints = typing.get_type_hints(cls)
    values = {
        key: _convert(value, hints[key], f"{where}: {key}", fields[key].metadata)
        for key, value in section.items()
        if key in fields
    }
    try:
        return cls(**values) if base is None else dataclasses.replace(base, **values)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}: {exc}") from None
