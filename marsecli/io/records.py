"""Artifacts as typed records: a record class's dataset fields carry their units (field metadata),
so the one module that defines a record both writes and reads its file with them.

A record's datasets are its fields declared ``field(metadata=units(...))``, in declaration order
(the order they are written in); a field whose value is None is not written (an optional
dataset).
Its other fields are the attributes and provenance its module maps to the file itself.
"""

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from numpy.typing import NDArray

from marsecli.io.artifacts import Artifact, write_artifact

__all__ = ["dataset_units", "units", "write_record"]


def units(text: str, name: str | None = None) -> dict[str, Any]:
    """The metadata of a record field stored as a dataset of units ``text``, named ``name`` in
    the file (default the field's own name): ``x: NDArray = field(metadata=units("rad"))``."""
    return {"units": text, "dataset": name}


def _dataset_fields(record_type: type) -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(record_type) if "units" in f.metadata]


def _name(f: dataclasses.Field) -> str:
    return f.metadata.get("dataset") or f.name


def dataset_units(record_type: type) -> dict[str, str]:
    """The units of every dataset of ``record_type``, by the dataset's name in the file."""
    return {_name(f): f.metadata["units"] for f in _dataset_fields(record_type)}


def _datasets(record: Any) -> tuple[dict[str, NDArray], dict[str, str]]:
    """The datasets of ``record`` (those not None) and their units, by name, in field order."""
    data, units = {}, {}
    for f in _dataset_fields(type(record)):
        value = getattr(record, f.name)
        if value is not None:
            data[_name(f)], units[_name(f)] = value, f.metadata["units"]
    return data, units


def write_record(
    path: Path,
    record: Any,
    schema: str,
    attrs: Mapping[str, Any],
    more: Mapping[str, tuple[NDArray, str]] | None = None,
    config: str = "",
) -> None:
    """Write ``record``'s datasets, then ``more`` (name: values and units), with ``attrs``,
    ``config`` and the record's ``inputs`` as an artifact of ``schema`` at ``path``
    (atomically, :func:`~marsecli.io.artifacts.write_artifact`)."""
    data, data_units = _datasets(record)
    for name, (values, unit) in (more or {}).items():
        data[name], data_units[name] = values, unit
    write_artifact(
        path, Artifact(schema, data, data_units, dict(attrs), config, list(record.inputs))
    )
