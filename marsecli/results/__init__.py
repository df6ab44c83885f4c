"""A command's result, typed: a frozen dataclass per command whose fields carry their units.

A stage returns a :class:`Result`; the command line prints it for a person from its fields
(``marsecli/cli/show.py``: each field's label and unit from here) or with ``--json`` whole, at
full precision (:meth:`Result.as_json`). A field is declared with :func:`quantity` (a number or
numbers in a unit) or :func:`fact` (a count, a name, a path, a flag, a nested result); its JSON
key is its name unless ``key`` spells one a Python name cannot. Only :func:`spread` holds
free-form items (a reader's counts), each shown with the unit its key's suffix names. Results
nest (a field's value may be a result, or a list or dict of them). Code reads a result's fields
by name (``result.steps``); a result is also the mapping ``--json`` prints, its JSON keys to its
values, which is how the JSON writer below it (:func:`marsecli.io.jsontext.plain`) takes it.

The results ``marse report`` reads back are here too, one class each, with their ``from_json``
(:mod:`.evaluation`, :mod:`.emg`, :mod:`.swivel`, :mod:`.sweep`).
"""

import dataclasses
from collections.abc import Iterator, Mapping
from dataclasses import MISSING, dataclass
from typing import Any, NamedTuple

from marsecli.io.jsontext import plain

__all__ = ["FRACTION", "Entry", "Result", "fact", "quantity", "spread"]

#: The unit of a fraction (0-1), shown to a person in percent.
FRACTION = "fraction"


def quantity(
    unit: str, label: str | None = None, *, key: str | None = None, optional: bool = False
) -> Any:
    """A field holding a number (or a list or dict of them) in ``unit``, shown as ``label`` (by
    default its key's words, a unit spelled at its end dropped); ``optional``: absent (``None``)
    unless given, and then left out of the JSON."""
    return _field(unit, label, key, optional, False)


def fact(
    label: str | None = None,
    *,
    key: str | None = None,
    optional: bool = False,
    json_only: bool = False,
) -> Any:
    """A field without a unit (a count, a name, a path, a flag, a nested result), shown as
    ``label`` (by default its key's words); ``json_only``: in the JSON, not in the lines for a
    person (who reads it otherwise, e.g. on stderr)."""
    return _field("", label, key, optional, json_only)


def spread() -> Any:
    """A dict whose items are fields of the result itself, each under its own key (counts a
    reader reports, free-form): in the JSON beside the other fields, shown with the unit its
    key's suffix names."""
    return dataclasses.field(default_factory=dict, metadata={"spread": True})


def _field(unit: str, label: str | None, key: str | None, optional: bool, json_only: bool) -> Any:
    metadata = {"unit": unit, "label": label, "key": key, "optional": optional}
    metadata["json_only"] = json_only
    return dataclasses.field(default=None if optional else MISSING, metadata=metadata)


class Entry(NamedTuple):
    """One field of a result as it is shown: its JSON key, label (``None``: the key's words),
    unit (``None``: the one its key's suffix names, a :func:`spread` item's) and value."""

    key: str
    label: str | None
    unit: str | None
    value: Any


@dataclass(frozen=True, kw_only=True)
class Result(Mapping[str, Any]):
    """The base of every command's result: its fields in order, as entries and as JSON."""

    def entries(self, person: bool = False) -> Iterator[Entry]:
        """The fields given, in their order (an optional field left unset is not; for a
        ``person``, no field that is for the JSON only)."""
        for f in dataclasses.fields(self):
            if person and f.metadata.get("json_only"):
                continue
            value = getattr(self, f.name)
            if f.metadata.get("spread"):
                yield from (Entry(str(k), None, None, v) for k, v in value.items())
                continue
            if value is None and f.metadata.get("optional"):
                continue
            meta = f.metadata
            yield Entry(meta.get("key") or f.name, meta.get("label"), meta.get("unit", ""), value)

    def as_json(self) -> dict[str, Any]:
        """The plain value ``--json`` prints (:func:`marsecli.io.jsontext.plain`): every field
        given, nested results as dicts."""
        return plain(self)

    def __getitem__(self, key: str) -> Any:
        for entry in self.entries():
            if entry.key == key:
                return entry.value
        raise KeyError(key)

    def __iter__(self) -> Iterator[str]:
        return (e.key for e in self.entries())

    def __len__(self) -> int:
        return sum(1 for _ in self.entries())
