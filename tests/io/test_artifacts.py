"""HDF5 artifacts: round trip with provenance, schema checks, atomic writes."""

import h5py
import numpy as np
import pytest

from marsecli import __version__
from marsecli.errors import InputError, SchemaError
from marsecli.io.artifacts import (
    Artifact,
    file_sha256,
    input_records,
    read_artifact,
    write_artifact,
)


def _artifact(tmp_path, **extra):
    source = tmp_path / "source.csv"
    source.write_text("t\n0\n")
    return Artifact(
        schema="marse.trial/1",
        data={"t": np.arange(5.0), "q": np.ones((5, 7)), "ctrl/sigma": np.zeros((5, 7))},
        units={"t": "s", "q": "rad", "ctrl/sigma": "rad/s"},
        attrs={"synthetic": True, "seed": 3, "generator": "test"},
        config="[trial]\nseed = 3\n",
        inputs=input_records([source]),
        **extra,
    )


def test_round_trip_keeps_data_units_and_provenance(tmp_path):
    path = tmp_path / "trial.h5"
    original = _artifact(tmp_path)
    write_artifact(path, original)
    back = read_artifact(path, "marse.trial/1")
    for name, values in original.data.items():
        np.testing.assert_array_equal(back.data[name], values)
    assert back.units == original.units
    assert back.attrs == original.attrs
    assert back.config == original.config
    assert back.inputs == original.inputs
    assert back.inputs[0]["sha256"] == file_sha256(tmp_path / "source.csv")
    assert back.marse_version == __version__
    assert back.created.endswith("+00:00")
    with h5py.File(path) as h5:
        assert h5["q"].attrs["units"] == "rad"
        assert h5.attrs["schema"] == "marse.trial/1"


def test_wrong_kind_or_version_is_refused(tmp_path):
    path = tmp_path / "trial.h5"
    write_artifact(path, _artifact(tmp_path))
    with pytest.raises(SchemaError, match=r"'marse\.joints/1' is needed"):
        read_artifact(path, "marse.joints/1")
    with pytest.raises(SchemaError, match=r"schema version 1 .* reads version 2"):
        read_artifact(path, "marse.trial/2")


def test_foreign_and_missing_files(tmp_path):
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as h5:
        h5["x"] = [1, 2]
    with pytest.raises(SchemaError, match="not a marse artifact"):
        read_artifact(foreign, "marse.trial/1")
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5 at all")
    with pytest.raises(InputError, match="not a readable HDF5"):
        read_artifact(junk, "marse.trial/1")
    with pytest.raises(InputError, match="no such file"):
        read_artifact(tmp_path / "absent.h5", "marse.trial/1")


def test_units_are_required(tmp_path):
    bad = Artifact(schema="marse.trial/1", data={"t": np.zeros(2)}, units={})
    with pytest.raises(ValueError, match="without units"):
        write_artifact(tmp_path / "x.h5", bad)
    with pytest.raises(SchemaError, match="malformed schema"):
        write_artifact(tmp_path / "x.h5", Artifact(schema="trial", data={}, units={}))


def test_failed_write_leaves_the_earlier_file_intact(tmp_path):
    path = tmp_path / "trial.h5"
    write_artifact(path, _artifact(tmp_path))
    before = path.read_bytes()
    broken = Artifact(
        schema="marse.trial/1",
        data={"t": np.zeros(2), "obj": np.array([object()])},
        units={"t": "s", "obj": "-"},
    )
    with pytest.raises(TypeError):
        write_artifact(path, broken)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".part")] == []
