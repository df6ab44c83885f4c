"""The input layer's limits (issue 31, findings 11 and 13): HDF5 files whose datasets declare
more than the file can hold in total, damaged object headers, text where numbers go, trial
attributes of the wrong kind, JSON and TOML nested without end; each is one ``error:`` line."""

import contextlib
import io
import json
import math
import struct
import zlib
from pathlib import Path

import h5py
import numpy as np
import pytest

from marsecli.cli.app import run
from marsecli.errors import InputError, SchemaError
from marsecli.io.artifacts import Artifact, write_artifact
from marsecli.io.contracts import CONTRACTS, TRIAL
from marsecli.io.inputs import open_hdf5, read_toml
from marsecli.io.jsontext import MAX_DEPTH, loads
from marsecli.io.sweeptable import SweepTable, read_journal
from marsecli.stages.sweep_journal import _CHANGES, resume


def _trial(path, **attrs):
    """A small trial artifact with ``attrs`` over the usual ones."""
    artifact = Artifact(
        TRIAL.schema,
        {"t": np.arange(50) / 1000.0, "q": np.zeros((50, 7))},
        {"t": "s", "q": "rad"},
        attrs={"controller": "smc", "trajectory": "elbow-flexion", "seed": 0, **attrs},
    )
    write_artifact(path, artifact)
    return path


def _error_line(args) -> str:
    """The one ``error:`` line of a command that must fail (exit 1, no traceback)."""
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        code = run([str(a) for a in args])
    lines = stderr.getvalue().strip().splitlines()
    assert code == 1 and len(lines) == 1 and lines[0].startswith("error: "), stderr.getvalue()
    return lines[0]


def test_datasets_bounded_in_total(tmp_path):
    # Twelve fill-only datasets, each within the bound for one, together far beyond it.
    path = _trial(tmp_path / "t.h5")
    with h5py.File(path, "a") as h5:
        for k in range(12):
            h5.create_dataset(f"fill{k}", shape=(915 << 17,), dtype="f8", fillvalue=1.0)
    assert path.stat().st_size < 1 << 20
    with pytest.raises(InputError, match="together"):
        open_hdf5(path)
    assert "together" in _error_line(["evaluate", path, "--out", tmp_path / "e.json"])


def _mat_declaring(path, rows: int) -> None:
    """A MATLAB 5 file of one compressed variable 'emg' that declares ``rows`` x 8 doubles and
    holds 4 kB of them (its header is what a zlib bomb's would be)."""
    body = (
        struct.pack("<8I", 6, 8, 6, 0, 5, 8, rows, 8) + struct.pack("<II", 1, 3) + b"emg" + bytes(5)
    )
    body += struct.pack("<II", 9, rows * 64 & 0xFFFFFFFF) + bytes(4096)
    packed = zlib.compress(struct.pack("<II", 14, len(body) - 4096 + rows * 64 & 0xFFFFFFFF) + body)
    header = b"MATLAB 5.0 MAT-file".ljust(116) + bytes(8) + struct.pack("<H", 0x0100) + b"IM"
    path.write_bytes(header + struct.pack("<II", 15, len(packed)) + packed)


def test_mat_variables_bounded_before_they_are_read(tmp_path):
    # 1.2 GiB declared in a file of 200 bytes: refused on the headers, before SciPy reads it.
    path = tmp_path / "S1_E2_A1.mat"
    _mat_declaring(path, 20_000_000)
    line = _error_line(["ingest", "ninapro", path, "--out", tmp_path / "e.h5"])
    assert "variables declare 1221 MiB" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


def test_damaged_object_header_is_one_line(tmp_path, supervised):
    # Overwriting the root group's B-tree and local heap (just after the superblock) makes h5py
    # raise RuntimeError while the opener walks the file: refused in one line, never raised.
    raw = supervised.read_bytes()
    refused = []
    for offset in range(96, 400, 8):
        bad = tmp_path / f"bad{offset}.h5"
        bad.write_bytes(raw[:offset] + b"\xff" * 8 + raw[offset + 8 :])
        try:
            TRIAL.read(bad)
        except (InputError, SchemaError):
            refused.append(bad)
    assert refused
    _error_line(["evaluate", refused[0], "--out", tmp_path / "e.json"])


def test_text_where_numbers_go(tmp_path):
    path = _trial(tmp_path / "t.h5")
    with h5py.File(path, "a") as h5:
        del h5["t"]
        h5["t"] = np.array([b"a"] * 50)
    with pytest.raises(SchemaError, match=r"dataset 't'.*not numbers"):
        TRIAL.read(path)
    assert "dataset 't'" in _error_line(["evaluate", path, "--out", tmp_path / "e.json"])


@pytest.mark.parametrize(
    ("key", "value"), [("seed", "abc"), ("subject", ["a", "b"]), ("diverged", 1), ("seed", 1.5)]
)
def test_trial_attributes_of_the_wrong_kind(tmp_path, key, value):
    path = _trial(tmp_path / "t.h5", **{key: value})
    line = _error_line(["evaluate", path, "--out", tmp_path / "e.json"])
    assert f"'{key}'" in line


@pytest.mark.parametrize("raw", ["[" * 100_000 + "]" * 100_000, "[" * 900 + "]" * 900])
def test_json_attribute_nested_deep(tmp_path, raw):
    path = _trial(tmp_path / "t.h5")
    with h5py.File(path, "a") as h5:
        h5.attrs["attrs"] = raw
    assert "nested deeper" in _error_line(["evaluate", path, "--out", tmp_path / "e.json"])


@pytest.mark.parametrize("raw", [np.int64(5), np.array([1.0, 2.0])])
def test_json_attribute_that_is_no_text(tmp_path, raw):
    path = _trial(tmp_path / "t.h5")
    with h5py.File(path, "a") as h5:
        h5.attrs["attrs"] = raw
    assert "'attrs' attribute is not text" in _error_line(
        ["evaluate", path, "--out", tmp_path / "e.json"]
    )


def test_loads_bounds_depth_and_size():
    assert loads(json.dumps([[[1]]])) == [[[1]]]
    nested = "[" * MAX_DEPTH + "]" * MAX_DEPTH
    assert loads(nested)
    with pytest.raises(json.JSONDecodeError, match="deeper"):
        loads("[" + nested + "]")
    with pytest.raises(json.JSONDecodeError, match="longer"):
        loads('"' + "x" * 100 + '"', max_chars=10)
    with pytest.raises(json.JSONDecodeError, match="no JSON text"):
        loads(5)


@pytest.mark.parametrize(
    "text",
    [
        "a = " + "[" * 100_000 + "]" * 100_000,
        "a = " + "{b = " * 5000 + "1" + "}" * 5000,
        "a" + ".a" * 100_000 + " = 1",
        "[a" + ".a" * 100_000 + "]",
        "[" + ".".join(["a"] * 20) + "]\n" + "b" + ".b" * 20 + " = 1\n",
    ],
    ids=["arrays", "inline-tables", "dotted-key", "table-header", "header-and-key"],
)
def test_toml_nested_deep(tmp_path, text):
    path = tmp_path / "c.toml"
    path.write_text(text)
    with pytest.raises(InputError, match="nest deeper"):
        read_toml(path)


def test_toml_depth_scan_ignores_strings_and_comments(tmp_path):
    path = tmp_path / "c.toml"
    deep = "[" * 100 + "a.b" * 50
    path.write_text(f'a = "{deep}"\nb = \'{deep}\'\n# {deep}\nc = """\n{deep}\n"""\n')
    data, _ = read_toml(path)
    assert data["a"] == deep


def test_toml_size_bounded(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("# " + "x" * 1000 + "\n" + "a = 1\n" * 200_000)
    with pytest.raises(InputError, match="MiB"):
        read_toml(path)


@pytest.mark.parametrize("option", ["--config", "--robot"])
def test_deep_toml_on_the_command_line(tmp_path, option):
    path = tmp_path / "c.toml"
    path.write_text("a" + ".a" * 100_000 + " = 1\n")
    args = ["simulate", "--trajectory", "elbow-flexion", "--controller", "smc",
            "--duration", "0.01", option, path, "--out", tmp_path / "t.h5"]  # fmt: skip
    assert "nest deeper" in _error_line(args)


@pytest.fixture(scope="module")
def supervised(tmp_path_factory):
    """A supervised trial of marse's own (its events and supervisor attributes); a spasm makes
    the supervisor act, so the trial has events."""
    path = tmp_path_factory.mktemp("supervised") / "s.h5"
    args = ["simulate", "--trajectory", "elbow-flexion", "--controller", "smc",
            "--duration", "0.05", "--supervisor", "--faults", "spasm:2:0.01:0.02:200",
            "--out", str(path)]  # fmt: skip
    assert run(args) == 0
    return path


@pytest.mark.parametrize(
    ("key", "value"),
    [("supervisor", {}), ("supervisor", {"stop_time_s": "x"}), ("events", [1, 2]), ("events", [])],
)
def test_supervisor_attributes_that_do_not_match(tmp_path, supervised, key, value):
    path = tmp_path / "s.h5"
    path.write_bytes(supervised.read_bytes())
    with h5py.File(path, "a") as h5:
        attrs = json.loads(h5.attrs["attrs"])
        attrs[key] = value
        h5.attrs["attrs"] = json.dumps(attrs)
    assert "supervisor" in _error_line(["evaluate", path, "--out", tmp_path / "e.json"])


@pytest.mark.parametrize("depends", ["[" * 100_000, "not json", "[1, 2]", "NaN"])
def test_sweep_table_whose_depends_is_no_json_object(tmp_path, depends):
    table = tmp_path / "sw.h5"
    SweepTable([], {"config_hash": "old", "depends": depends}).write(table)
    header = {"config_hash": "new", "depends": dict.fromkeys(_CHANGES, "x")}
    with pytest.raises(InputError, match="unknown settings"):
        resume(table, tmp_path / "sw.journal", header, restart=False)


def test_sweep_journal_line_nested_deep(tmp_path):
    journal = tmp_path / "sw.journal"
    journal.write_text("[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(SchemaError, match="journal, so marse did not write it"):  # no header
        read_journal(journal)


def _wrong_value(kind):
    """A JSON value that is not of ``kind`` (a mapping of kinds: a JSON object)."""
    kinds = dict if isinstance(kind, dict) else kind
    return next(v for v in ({"x": 1}, "text", [1], 1.5) if not isinstance(v, kinds))


@pytest.mark.parametrize(
    ("contract", "key"),
    [(c, key) for c in CONTRACTS for key in c.attributes],
    ids=lambda x: getattr(x, "name", x),
)
def test_every_attribute_kind_is_checked(tmp_path, contract, key):
    path = tmp_path / "a.h5"
    attrs = {key: _wrong_value(contract.attributes[key])}
    write_artifact(path, Artifact(contract.schema, {"t": np.arange(3.0)}, {"t": "s"}, attrs))
    with pytest.raises(SchemaError, match=f"its attribute '{key}' is not"):
        contract.read(path)


def test_nan_in_attributes_as_json_dumps_writes_it(tmp_path):
    """Artifacts' attributes are written by json.dumps, which writes NaN: it is read back."""
    path = _trial(tmp_path / "t.h5", protective_stop_s=float("nan"))
    assert math.isnan(TRIAL.read(path).attrs["protective_stop_s"])


@pytest.mark.parametrize(("key", "inner"), [("plant", "delay"), ("supervisor", "stop_time_s")])
def test_nested_trial_attributes_checked(tmp_path, key, inner):
    path = _trial(tmp_path / "t.h5", **{key: {inner: "x"}})
    with pytest.raises(SchemaError, match=f"its attribute '{key}.{inner}' is not"):
        TRIAL.read(path)


def _rewrite(path, source, change) -> None:
    """``source`` copied to ``path`` with ``change(datasets)`` applied to its datasets."""
    path.write_bytes(source.read_bytes())
    with h5py.File(path, "a") as h5:
        data = {k: h5[k][()] for k in ("t", "step_time", "q_meas", "signals/nu")}
        for name, values in change(data).items():
            del h5[name]
            h5[name] = values


_SERIES_CASES = {
    "scalar-time": (lambda d: {"t": np.float64(0.0)}, ("evaluate", "view", "build-tube")),
    "time-decreasing": (lambda d: {"t": d["t"][::-1].copy()}, ("evaluate", "view", "build-tube")),
    "negative-step-time": (lambda d: {"step_time": -d["step_time"]}, ("evaluate",)),
    "one-step": (lambda d: {k: v[:1] for k, v in d.items()}, ("view", "build-tube")),
    "no-step": (lambda d: {k: v[:0] for k, v in d.items()}, ("evaluate", "view", "build-tube")),
}


@pytest.mark.parametrize(
    ("case", "command"),
    [(case, command) for case, (_, commands) in _SERIES_CASES.items() for command in commands],
)
def test_trial_time_series_malformed(tmp_path, supervised, tuned, case, command):
    """Every reader of a trial's series checks them in one place (io.series.checked_series)."""
    path = tmp_path / "s.h5"
    _rewrite(path, supervised, _SERIES_CASES[case][0])
    mpc = ["--mpc", tuned] if command == "build-tube" else []  # no default looked for
    line = _error_line([command, path, *mpc, "--out", tmp_path / "out"])
    assert "dataset 't'" in line or "times do not increase" in line, line
    assert not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    """A tuned MPC of marse's own (chapter 4's weights, eta repaired)."""
    path = tmp_path_factory.mktemp("mpc") / "mpc.h5"
    config = Path(__file__).parents[2] / "pipelines" / "chapter4.toml"
    assert run(["tune-mpc", "--config", str(config), "--repair", "--out", str(path)]) == 0
    return path


def _set(h5, name, value) -> None:
    """Dataset ``name`` of ``h5`` replaced by ``value``, or attribute ``alpha`` when so named."""
    if name == "alpha":
        h5.attrs["attrs"] = json.dumps({**json.loads(h5.attrs["attrs"]), "alpha": value})
        return
    del h5[name]
    h5[name] = value


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("K", np.full((7, 14), np.nan), "NaN or infinite"),
        ("K", np.zeros(14), "has shape (14,), not (7, 14)"),
        ("nu_max", np.zeros((0, 7)), "has shape (0, 7)"),
        ("horizon", 0, "not positive"),
        ("dt", -1e-3, "not positive"),
        ("alpha", float("nan"), "terminal level alpha"),
        ("R", -np.eye(7), "weights R > 0"),
    ],
)
@pytest.mark.parametrize("command", ["simulate", "build-tube"])
def test_tuned_mpc_malformed(tmp_path, tuned, supervised, name, value, message, command):
    """Every reader of a tuned MPC builds it in one place (control.tuned.mpc_problem)."""
    path = tmp_path / "mpc.h5"
    path.write_bytes(tuned.read_bytes())
    with h5py.File(path, "a") as h5:
        _set(h5, name, value)
    out = tmp_path / "out.h5"
    args = {
        "simulate": ["simulate", "--trajectory", "elbow-flexion", "--controller", "mpc",
                     "--duration", "0.01", "--mpc", path, "--out", out],
        "build-tube": ["build-tube", supervised, "--mpc", path, "--out", out],
    }[command]  # fmt: skip
    assert message in _error_line(args)
    assert not out.exists()


def test_evaluate_refuses_a_trial_given_twice(tmp_path, supervised):
    """Issue 31: its rows would be counted twice in the tables (here by a hard link)."""
    link = tmp_path / "again.h5"
    link.hardlink_to(supervised)
    out = tmp_path / "e.json"
    assert "the trial is given twice" in _error_line(["evaluate", supervised, link, "--out", out])
    assert not out.exists()
