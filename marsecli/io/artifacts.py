"""HDF5 artifacts with provenance (docs/artifacts.md), written atomically.

Every artifact carries the root attributes ``marse_version``, ``schema`` (``marse.<kind>/<n>``),
``created`` (ISO 8601, UTC), ``config`` (the TOML text used) and ``inputs`` (JSON list of
``{"path", "sha256"}``). Every dataset carries ``units``. Arrays are time-major.

Writes go through the output layer (:mod:`marsecli.io.outputs`): a temporary file beside the
destination, renamed over it only once complete, so a failed run leaves no partial file and
never damages an earlier one.
"""

import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import h5py
import numpy as np
from numpy.typing import NDArray

from marsecli import __version__
from marsecli.errors import InputError, SchemaError
from marsecli.io.hdf5_file import new_hdf5
from marsecli.io.inputs import HDF5_DAMAGE, open_hdf5
from marsecli.io.jsontext import loads
from marsecli.io.manifest import file_sha256
from marsecli.io.outputs import atomic_dir, atomic_path, current_arm

__all__ = [
    "Artifact",
    "atomic_dir",
    "atomic_path",
    "file_sha256",
    "input_records",
    "read_artifact",
    "require",
    "require_indices",
    "require_shaped",
    "write_artifact",
]

_SCHEMA = re.compile(r"^(marse\.[a-z0-9_.-]+)/(\d+)$")
#: The longest JSON attribute read (a trial's is a few kB).
MAX_ATTRIBUTE_CHARS = 16 << 20
#: The kinds of dataset read as numbers: booleans, integers and floats.
_NUMERIC = "biuf"


@dataclass(frozen=True)
class Artifact:
    """An artifact's content in memory.

    Attributes
    ----------
    schema
        ``"marse.<kind>/<version>"``.
    data
        Datasets by name (``/``-separated for groups).
    units
        Units of every dataset, by name.
    attrs
        Further root attributes (JSON-serialisable values), e.g. ``synthetic``, ``seed``.
    config
        The TOML text of the configuration used ("" when none).
    inputs
        ``[{"path": …, "sha256": …}]`` of the files it was made from.
    created, marse_version
        Filled in when read back.
    """

    schema: str
    data: Mapping[str, NDArray]
    units: Mapping[str, str]
    attrs: Mapping[str, Any] = field(default_factory=dict)
    config: str = ""
    inputs: Sequence[Mapping[str, str]] = ()
    created: str = ""
    marse_version: str = ""


def _parse_schema(schema: str) -> tuple[str, int]:
    match = _SCHEMA.match(schema)
    if not match:
        raise SchemaError(f"malformed schema name '{schema}'; expected 'marse.<kind>/<version>'")
    return match.group(1), int(match.group(2))


def input_records(paths: Sequence[Path]) -> list[dict[str, str]]:
    """Provenance records ``{"path", "sha256"}`` for input files."""
    return [{"path": str(p), "sha256": file_sha256(Path(p))} for p in paths]


def write_artifact(path: Path, artifact: Artifact) -> None:
    """Write ``artifact`` to ``path`` atomically. Every dataset must have units."""
    _parse_schema(artifact.schema)
    missing = sorted(set(artifact.data) - set(artifact.units))
    if missing:
        raise ValueError(f"datasets without units: {missing}")
    with atomic_path(path) as tmp, new_hdf5(tmp) as h5:
        h5.attrs["marse_version"] = __version__
        h5.attrs["schema"] = artifact.schema
        h5.attrs["created"] = datetime.now(UTC).isoformat(timespec="seconds")
        h5.attrs["config"] = artifact.config
        h5.attrs["inputs"] = json.dumps(list(artifact.inputs))
        attrs = dict(artifact.attrs)
        arm = current_arm()
        if arm is not None:
            attrs.setdefault("arm_fingerprint", arm)
        h5.attrs["attrs"] = json.dumps(attrs)
        for name, values in artifact.data.items():
            arr = np.asarray(values)
            dset = h5.create_dataset(
                name, data=arr, compression="gzip" if arr.size > 4096 else None
            )
            dset.attrs["units"] = artifact.units[name]


def read_artifact(path: Path, schema: str | Sequence[str]) -> Artifact:
    """Read an artifact, refusing one whose schema kind or version differs from ``schema`` (or
    from each of several), one whose attributes are not text (or JSON of the right kind), and
    one holding a dataset that is not numbers."""
    path = Path(path)
    wanted = [schema] if isinstance(schema, str) else list(schema)
    with open_hdf5(path) as h5:
        found = _text_attr(h5, "schema", path)
        if not found:
            raise SchemaError(f"{path}: not a marse artifact (no 'schema' attribute)")
        found_kind, found_version = _parse_schema(found)
        kinds = {_parse_schema(s)[0]: s for s in wanted}
        if found_kind not in kinds:
            needed = " or ".join(f"'{s}'" for s in wanted)
            raise SchemaError(f"{path}: holds '{found}', but {needed} is needed here")
        schema = kinds[found_kind]
        kind, version = _parse_schema(schema)
        if found_version != version:
            raise SchemaError(
                f"{path}: schema version {found_version} of '{kind}', but this marse reads "
                f"version {version}; regenerate the file with this version of marse"
            )
        attrs = _json_attr(h5, "attrs", {}, path)
        _check_arm(attrs, path)
        data, units = _datasets(h5, path)
        return Artifact(
            schema=found,
            data=data,
            units=units,
            attrs=attrs,
            config=_text_attr(h5, "config", path),
            inputs=_json_attr(h5, "inputs", [], path),
            created=_text_attr(h5, "created", path),
            marse_version=_text_attr(h5, "marse_version", path),
        )


def _datasets(h5: h5py.File, path: Path) -> tuple[dict[str, NDArray], dict[str, str]]:
    """Every dataset's values and units; a dataset of text (or records) is refused."""
    data, units = {}, {}

    def visit(name: str, obj: object) -> None:
        if isinstance(obj, h5py.Dataset):
            data[name] = obj[()]
            units[name] = str(obj.attrs.get("units", ""))

    try:
        h5.visititems(visit)
    except HDF5_DAMAGE as exc:
        raise InputError(f"{path}: not a readable HDF5 file ({exc})") from None
    for name, values in data.items():
        if np.asarray(values).dtype.kind not in _NUMERIC:
            raise SchemaError(
                f"{path}: dataset '{name}' holds {np.asarray(values).dtype}, not numbers"
            )
    return data, units


def _check_arm(attrs: dict, path: Path) -> None:
    """Refuse an artifact made for another arm than the running command's."""
    made, using = attrs.get("arm_fingerprint"), current_arm()
    if not isinstance(made, dict) or using is None:
        return
    if made.get("fingerprint") != using["fingerprint"]:
        raise SchemaError(
            f"{path}: made for the arm '{made.get('name')}' ({made.get('fingerprint')}), not "
            f"for this command's '{using['name']}' ({using['fingerprint']})",
            remedy="robot",
        )


def _attr(h5: h5py.File, name: str, path: Path) -> object:
    """A root attribute's value (None when absent); one line when it cannot be read."""
    try:
        return h5.attrs.get(name)
    except HDF5_DAMAGE as exc:
        raise SchemaError(f"{path}: its '{name}' attribute cannot be read ({exc})") from None


def _text_attr(h5: h5py.File, name: str, path: Path, absent: str | None = "") -> str | None:
    """A root attribute that holds text (``absent`` when absent); refused when it holds anything
    else."""
    raw = _attr(h5, name, path)
    if raw is None:
        return absent
    if isinstance(raw, bytes | np.bytes_):
        try:
            return bytes(raw).decode()
        except UnicodeDecodeError:
            raise SchemaError(f"{path}: its '{name}' attribute is not UTF-8 text") from None
    if not isinstance(raw, str):
        raise SchemaError(f"{path}: its '{name}' attribute is not text")
    return raw


def _json_attr(h5: h5py.File, name: str, default: object, path: Path) -> object:
    """A JSON root attribute, refused in one line when it is not valid JSON of the right kind
    (bounded JSON: :func:`~marsecli.io.jsontext.loads`; NaN as ``json.dumps`` writes it)."""
    text = _text_attr(h5, name, path, absent=None)
    if text is None:
        return default
    try:
        value = loads(text, MAX_ATTRIBUTE_CHARS, allow_nan=True)
    except json.JSONDecodeError as exc:
        raise SchemaError(f"{path}: its '{name}' attribute is not valid JSON ({exc.msg})") from None
    if not isinstance(value, type(default)):
        raise SchemaError(f"{path}: its '{name}' attribute is not a {type(default).__name__}")
    return value


def require(artifact: Artifact, name: str, shape_tail: tuple[int, ...] = ()) -> NDArray:
    """Dataset ``name`` of ``artifact`` as a float array whose trailing shape is ``shape_tail``."""
    if name not in artifact.data:
        raise SchemaError(f"artifact '{artifact.schema}' has no dataset '{name}'")
    if np.asarray(artifact.data[name]).dtype.kind not in _NUMERIC:
        raise SchemaError(f"dataset '{name}' of '{artifact.schema}' does not hold numbers")
    arr = np.asarray(artifact.data[name], dtype=float)
    if shape_tail and arr.shape[-len(shape_tail) :] != shape_tail:
        raise SchemaError(f"dataset '{name}' has shape {arr.shape}, expected (..., {shape_tail})")
    return arr


def require_shaped(
    artifact: Artifact, path: Path, shapes: Mapping[str, tuple[int, ...]]
) -> dict[str, NDArray]:
    """The datasets named in ``shapes`` as float arrays, each of exactly its shape and finite;
    refused in one line naming ``path`` otherwise."""
    data = {}
    for name, shape in shapes.items():
        values = require(artifact, name)
        if values.shape != shape:
            raise SchemaError(f"{path}: dataset '{name}' has shape {values.shape}, not {shape}")
        if not np.all(np.isfinite(values)):
            raise SchemaError(f"{path}: dataset '{name}' holds NaN or infinite values")
        data[name] = values
    return data


def require_indices(artifact: Artifact, path: Path, name: str, rows: int) -> NDArray:
    """Dataset ``name`` as integer indices of ``rows`` rows (a split of a training set): whole
    numbers 0 to ``rows`` - 1, one by one; refused in one line naming ``path`` otherwise."""
    index = require(artifact, name)
    if index.ndim != 1 or not np.all((index >= 0) & (index < rows) & (index == np.floor(index))):
        raise SchemaError(f"{path}: '{name}' holds indices that are not rows 0-{rows - 1}")
    return index.astype(np.int64)


def read_provenance(path: Path) -> dict[str, Any]:
    """What the HDF5 file ``path`` says of its origin, read through the checked opener: its
    root attributes ``simulated``, ``synthetic`` and ``seed`` where present, those of its JSON
    ``attrs`` over them."""
    path = Path(path)
    with open_hdf5(path) as h5:
        said = {k: h5.attrs[k] for k in ("synthetic", "seed", "simulated") if k in h5.attrs}
        said.update(_json_attr(h5, "attrs", {}, path))
    return said
