"""The artifact contracts: one home for every schema name, and typed reading and writing."""

import re
from pathlib import Path

import numpy as np
import pytest

import marsecli
from marsecli.errors import InputError, SchemaError
from marsecli.io import contracts
from marsecli.io.artifacts import Artifact, write_artifact
from marsecli.io.contracts import CONTRACTS, EMG, TRIAL, Contract, load_artifact

PACKAGE = Path(marsecli.__file__).parent
SCHEMA_NAME = re.compile(r"marse\.[a-z0-9_-]+/\d+")


def test_every_contract_is_listed_once_with_a_well_formed_schema():
    defined = [v for v in vars(contracts).values() if isinstance(v, Contract)]
    assert sorted(c.schema for c in defined) == sorted(c.schema for c in CONTRACTS)
    assert len({c.schema for c in CONTRACTS}) == len(CONTRACTS)
    assert len({c.name for c in CONTRACTS}) == len(CONTRACTS)
    for contract in CONTRACTS:
        assert SCHEMA_NAME.fullmatch(contract.schema)
        assert contract.description.strip()


def test_no_module_but_contracts_spells_a_schema_name():
    spelled = [
        f"{path.relative_to(PACKAGE.parent)}:{number}: {line.strip()}"
        for path in sorted(PACKAGE.rglob("*.py"))
        if path.name != "contracts.py" or path.parent.name != "io"
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
        if SCHEMA_NAME.search(line)
    ]
    assert spelled == [], "schema names outside marsecli/io/contracts.py:\n" + "\n".join(spelled)


def test_write_then_read_gives_the_same_artifact(tmp_path):
    path = tmp_path / "trial.h5"
    data = {"t": np.linspace(0.0, 1.0, 5), "q": np.ones((5, 7))}
    units = {"t": "s", "q": "rad"}
    write_artifact(path, Artifact(TRIAL.schema, data, units, {"seed": 3}, config="a = 1\n"))
    back = TRIAL.read(path)
    assert back.schema == "marse.trial/1"
    assert back.attrs["seed"] == 3 and back.config == "a = 1\n"
    np.testing.assert_array_equal(back.data["q"], data["q"])
    assert back.units == {"t": "s", "q": "rad"}


def test_a_contract_refuses_another_kind_and_another_version(tmp_path):
    path = tmp_path / "emg.h5"
    write_artifact(path, Artifact(EMG.schema, {"x": np.zeros(2)}, {"x": "-"}))
    with pytest.raises(SchemaError, match=r"'marse\.trial/1' is needed"):
        TRIAL.read(path)
    with pytest.raises(SchemaError, match=r"version 1 of 'marse\.emg'"):
        Contract("emg", 2, "a later layout").read(path)


def test_load_artifact_reads_any_kind_and_refuses_a_file_of_none(tmp_path):
    for contract in (TRIAL, EMG):
        path = tmp_path / f"{contract.name}.h5"
        write_artifact(path, Artifact(contract.schema, {"x": np.zeros(2)}, {"x": "-"}))
        assert load_artifact(path).schema == contract.schema
    other = tmp_path / "other.h5"
    other.write_bytes(b"not hdf5")
    with pytest.raises(InputError):
        load_artifact(other)
