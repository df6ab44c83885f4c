"""A sweep table is read through the checked HDF5 opener (marsecli/io/inputs.py): a table
whose column keeps its data in another file is refused, so no other file's bytes reach a
report (issue 31, finding 2)."""

import h5py

from marsecli.io.sweeptable import SweepTable
from tests.cli.test_cli import assert_one_line_error, marse


def _row(k: int) -> dict:
    return {
        "task": f"t{k}", "controller": "smc", "trajectory": "infinity", "subject": "random",
        "error": "", "seed": k, "violation_steps": 0, "mean_rms_rad": 0.01,
        "chattering_index": 0.1, "elapsed_s": 1.0, "rms_rad": [0.01] * 7,
        "interventions": 0, "stop_s": float("nan"),
    }  # fmt: skip


def test_a_sweep_table_with_an_external_column_is_refused_and_reports_nothing(tmp_path):
    table, secret = tmp_path / "sweep.h5", tmp_path / "secret.txt"
    SweepTable([_row(0), _row(1)], {"grid": "{}", "config_hash": "x"}).write(table)
    secret.write_bytes(b"PATIENT-SECRET-42".ljust(64, b"."))
    with h5py.File(table, "a") as h5:
        del h5["error"]  # its strings now read from secret.txt's bytes
        h5.create_dataset("error", shape=(2,), dtype="S32", external=[(str(secret), 0, 64)])
    out = tmp_path / "rep"
    result = marse("report", "--sweep", table, "--out", out)
    assert_one_line_error(result, "outside the file")
    assert not out.exists()
    assert "PATIENT-SECRET" not in result.stdout + result.stderr


def test_a_sweep_table_reads_back_its_rows_under_its_columns_units(tmp_path):
    """The table is one record (SweepTable, its columns' kinds and units SweepRow's fields):
    what it writes it reads back, row for row."""
    from dataclasses import fields

    import numpy as np

    from marsecli.io.sweeptable import SweepRow

    table = tmp_path / "sweep.h5"
    rows = [_row(0), {**_row(1), "error": "diverged", "stop_s": 1.5}]
    SweepTable(rows, {"grid": "{}", "config_hash": "x"}).write(table)
    back = SweepTable.read(table)
    assert back.attrs["config_hash"] == "x"
    np.testing.assert_equal(back.rows, rows)
    with h5py.File(table) as h5:
        for f in fields(SweepRow):
            assert h5[f.name].attrs.get("units") == f.metadata["units"], f.name
