"""Hypothesis fuzzing of configs, robot files, layout descriptions, trials' JSON attributes, TOML
nested deep and numeric options (issues 22 and 31): every run ends with exit 0 and a complete,
finite output, exit 1 and one ``error:`` line, or exit 2 and a usage error (a value the parser
refuses: the usage, then one ``error:`` line); never a traceback, and no file other than the
output changes. A misspelt key or a nesting beyond the readers' depth is always refused."""

import contextlib
import hashlib
import io
import itertools
import json
import math
import re
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from marsecli.cli.app import run
from marsecli.io.artifacts import read_artifact
from marsecli.io.jsontext import MAX_DEPTH
from marsecli.robot.arm import ets_marse
from marsecli.robot.arm_toml import arm_from_toml
from marsecli.sim.plant import PlantSettings
from tests.cli.test_cli import assert_usage_error

FUZZ = settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
number_text = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "-1", "0", "2.5", "1e308", "1e-320", "", "x", "7"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**12), 10**12).map(str),
)
value = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**9), 10**9),
    st.booleans(),
    st.text(max_size=5),
    st.lists(st.floats(-10, 10), max_size=8),
    st.lists(st.integers(-5, 5), min_size=7, max_size=7),
)


#: The last run's standard error.
_LAST: list[str] = [""]


def _snapshot(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in root.rglob("*")
        if p.is_file()
    }


def _run(args: list[str], root: Path, outputs: tuple[Path, ...]) -> int:
    """Run the command line in-process; check the promise of the module docstring; the exit
    status (the ``error:`` line, if any, is in :data:`_LAST`)."""
    before = _snapshot(root)
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        code = run([str(a) for a in args])
    assert code in (0, 1, 2), (args, code, stderr.getvalue())
    _LAST[:] = [stderr.getvalue()]
    said = subprocess.CompletedProcess(args, code, "", stderr.getvalue())
    if code == 1:
        lines = stderr.getvalue().strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), (args, stderr.getvalue())
    if code == 2:
        words = itertools.takewhile(lambda a: isinstance(a, str) and a[:1] != "-", args)
        assert_usage_error(said, " ".join(["marse", *words]), "")
    after = _snapshot(root)
    changed = {name for name in set(before) | set(after) if before.get(name) != after.get(name)}
    allowed = {str(o.relative_to(root)) for o in outputs}
    assert all(any(c == a or c.startswith(a + ".") for a in allowed) for c in changed), changed
    if code == 0:
        for out in outputs:
            if out.suffix == ".h5" and out.exists():
                artifact = read_artifact(out, read_artifact_schema(out))
                for name, data in artifact.data.items():
                    if np.asarray(data).dtype.kind == "f":
                        assert np.all(np.isfinite(data)), name
    return code


def read_artifact_schema(path: Path) -> str:
    import h5py

    with h5py.File(path, "r") as h5:
        return str(h5.attrs["schema"])


@FUZZ
@given(key=st.sampled_from([*PlantSettings.__dataclass_fields__, "frction"]), item=value)
def test_plant_section(tmp_path_factory, key, item):
    root = tmp_path_factory.mktemp("plant")
    config = root / "c.toml"
    config.write_text(tomli_w.dumps({"plant": {key: item}}))
    out = root / "t.h5"
    _run(["simulate", "--trajectory", "elbow-flexion", "--controller", "smc", "--config",
          config, "--duration", "0.02", "--out", out], root, (out,))  # fmt: skip


@FUZZ
@given(
    section=st.sampled_from(["trial", "control", "safety", "fxt", "ism", "trail"]),
    key=st.sampled_from(["limits", "discretisation", "torque_slew_share", "k", "preset", "x"]),
    item=value,
)
def test_other_trial_sections(tmp_path_factory, section, key, item):
    root = tmp_path_factory.mktemp("sections")
    config = root / "c.toml"
    config.write_text(tomli_w.dumps({section: {key: item}}))
    out = root / "t.h5"
    controller = "fxt-sta-ppc" if section == "fxt" else "smc"
    _run(["simulate", "--trajectory", "elbow-flexion", "--controller", controller,
          "--config", config, "--duration", "0.02", "--out", out, "--supervisor"],
         root, (out,))  # fmt: skip


def _robot_edits():
    data = ets_marse().to_dict()["arm"]
    paths = [("gravity",), ("name",), ("mdh",), ("links",), ("limits", "joint")]
    for group in ("mdh", "links", "limits"):
        for key, entry in data[group].items():
            if isinstance(entry, list):
                paths.append((group, key))
    return paths


def _keys(table: dict, prefix: tuple = ()) -> list[tuple]:
    """The path of every key of a nested table."""
    found = []
    for key, entry in table.items():
        found.append((*prefix, key))
        if isinstance(entry, dict):
            found += _keys(entry, (*prefix, key))
    return found


robot_value = st.one_of(
    value,
    st.floats(1e3, 1e308),
    st.dictionaries(st.sampled_from(["lower", "upper", "x"]), value, max_size=2),
    st.lists(st.lists(st.floats(allow_nan=True), max_size=7), max_size=7),
)


@FUZZ
@given(path=st.sampled_from(_robot_edits()), index=st.integers(0, 6), item=robot_value)
def test_robot_files(tmp_path_factory, path, index, item):
    root = tmp_path_factory.mktemp("robot")
    data = ets_marse().to_dict()
    target = data["arm"]
    for part in path[:-1]:
        target = target[part]
    if isinstance(target[path[-1]], list) and not isinstance(item, list):
        entry = target[path[-1]]
        if isinstance(entry[index], list):
            entry[index][0] = item
        else:
            entry[index] = item
    else:
        target[path[-1]] = item
    try:
        text = tomli_w.dumps(data)
    except (TypeError, ValueError):  # a value TOML cannot hold: no file to give marse
        return
    robot = root / "arm.toml"
    robot.write_text(text)
    out = root / "m.urdf"
    if _run(["model", "export-urdf", "--robot", robot, "--out", out], root, (out,)) == 0:
        # Accepted: then read exactly as written (nothing replaced by a default), and sane.
        arm = arm_from_toml(robot)
        assert arm.to_dict() == tomllib.loads(robot.read_text())
        assert 0 <= arm.gravity <= 100 and max(arm.mass) <= 100


@FUZZ
@given(path=st.sampled_from(_keys(ets_marse().to_dict())), where=st.integers(0, 30),
       mutation=st.sampled_from(["drop", "double", "swap", "suffix"]))  # fmt: skip
def test_robot_file_misspelt_keys(tmp_path_factory, path, where, mutation):
    """Every misspelt key of a robot file, in any of its tables, is refused; never a default."""
    root = tmp_path_factory.mktemp("robot-keys")
    data = ets_marse().to_dict()
    table = data
    for part in path[:-1]:
        table = table[part]
    key = path[-1]
    k = where % len(key)
    wrong = {
        "drop": key[:k] + key[k + 1 :],
        "double": key[:k] + key[k] + key[k:],
        "swap": key[:k] + key[k + 1 : k + 2] + key[k] + key[k + 2 :],
        "suffix": key + "s",
    }[mutation]
    if wrong == key or wrong in table or path[-2:-1] == ("joint",):
        return  # not a misspelling (or a joint box's name, which is the user's)
    table[wrong] = table.pop(key)
    robot = root / "arm.toml"
    robot.write_text(tomli_w.dumps(data))
    out = root / "m.urdf"
    assert _run(["model", "export-urdf", "--robot", robot, "--out", out], root, (out,)) == 1
    assert f"'{wrong}'" in _LAST[0] or f"[{'.'.join((*path[:-1], wrong))}]" in _LAST[0]


layout_value = st.one_of(
    value,
    st.sampled_from(["conf", "levels", "none", "s", "ms", "datetime", "m", "mm", "Time", ""]),
    st.lists(st.one_of(st.text(max_size=3), st.integers(-2, 40)), max_size=5),
    st.dictionaries(st.sampled_from(["ShoulderRight", "ElbowRight", "Hand", "x"]),
                    st.lists(st.one_of(st.text(max_size=3), st.integers(-2, 40)), max_size=5),
                    max_size=4),
)  # fmt: skip
layout_keys = st.sampled_from(
    ["header", "time", "time_unit", "rate", "state", "position_unit", "joints", "tme", "Joints"]
)


@FUZZ
@given(layout=st.dictionaries(layout_keys, layout_value, max_size=5))
def test_layout_descriptions(tmp_path_factory, layout):
    root = tmp_path_factory.mktemp("layout")
    (root / "in.csv").write_text("Time,a,b,c\n0,1,2,3\n0.033,1,2,3\n")
    spec = root / "layout.toml"
    spec.write_text(tomli_w.dumps(layout))
    out = root / "w.h5"
    args = ["ingest", "kinect", root / "in.csv", "--layout", spec, "--split", "none", "--out", out]
    code = _run(args, root, (out,))
    if any(key in layout for key in ("tme", "Joints")):
        assert code == 1 and re.search("unknown (key|section)", _LAST[0]), _LAST[0]


json_value = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-(2**40), 2**40), st.floats(),
              st.text(max_size=4)),
    lambda inner: st.one_of(st.lists(inner, max_size=3),
                            st.dictionaries(st.text(max_size=4), inner, max_size=3)),
    max_leaves=20,
)  # fmt: skip
trial_keys = st.sampled_from(
    ["controller", "trajectory", "subject", "seed", "limits", "diverged", "fallbacks", "plant",
     "events", "supervisor", "protective_stop_s", "offset_deg", "arm_fingerprint", "x"]
)  # fmt: skip


def _supervised_trial(tmp_path_factory) -> Path:
    """A supervised trial of marse's own, made once for the session's fuzz tests."""
    source = tmp_path_factory.getbasetemp() / "trial.h5"
    if not source.exists():
        assert run(["simulate", "--trajectory", "elbow-flexion", "--controller", "smc",
                    "--duration", "0.05", "--supervisor", "--out", str(source)]) == 0  # fmt: skip
    return source


@FUZZ
@given(
    key=trial_keys,
    item=json_value,
    raw=st.one_of(
        st.none(),
        st.text(st.characters(exclude_characters="\0"), max_size=20),
        st.integers(1, 5000).map(lambda n: "[" * n),
    ),
)
def test_trial_attribute_json(tmp_path_factory, key, item, raw):
    """A trial whose JSON attributes hold anything (a value of any kind at a known key, text
    that is not JSON, nesting without end) is read or refused in one line by ``evaluate``."""
    import h5py

    source = _supervised_trial(tmp_path_factory)
    root = tmp_path_factory.mktemp("attrs")
    trial = root / "t.h5"
    trial.write_bytes(source.read_bytes())
    with h5py.File(trial, "a") as h5:
        if raw is None:
            attrs = json.loads(h5.attrs["attrs"])
            attrs[key] = item
            h5.attrs["attrs"] = json.dumps(attrs)
        else:
            h5.attrs["attrs"] = raw + "]" * raw.count("[") if raw.startswith("[") else raw
    out = root / "e.json"
    code = _run(["evaluate", trial, "--out", out], root, (out,))
    if raw is not None and raw.startswith("[") and raw.count("[") > MAX_DEPTH:
        assert code == 1 and "nested deeper" in _LAST[0]


@FUZZ
@given(
    kind=st.sampled_from(["array", "inline", "dotted", "header", "mixed"]),
    levels=st.integers(1, 5000),
    file=st.sampled_from(["config", "robot", "layout"]),
)
def test_toml_depth(tmp_path_factory, kind, levels, file):
    """TOML nested to any depth, in a config, robot or layout file: read or refused in one
    line (never a RecursionError, nor gigabytes for a long dotted key)."""
    root = tmp_path_factory.mktemp("depth")
    text = {
        "array": "a = " + "[" * levels + "]" * levels,
        "inline": "a = " + "{b = " * levels + "1" + "}" * levels,
        "dotted": "a" + ".a" * levels + " = 1",
        "header": "[a" + ".a" * levels + "]",
        "mixed": "[a" + ".a" * (levels // 2) + "]\nb = " + "[" * levels + "]" * levels,
    }[kind]
    path = root / "f.toml"
    path.write_text(text + "\n")
    out = root / "o.h5"
    args = {
        "config": ["simulate", "--trajectory", "elbow-flexion", "--controller", "smc",
                   "--duration", "0.01", "--config", path, "--out", out],
        "robot": ["model", "export-urdf", "--robot", path, "--out", out],
        "layout": ["ingest", "kinect", path, "--layout", path, "--out", out],
    }[file]  # fmt: skip
    code = _run(args, root, (out,))
    assert code == 1
    if levels > MAX_DEPTH:
        assert "nest deeper" in _LAST[0], _LAST[0]


COMMANDS = {
    "synth": lambda r, a, b: (["synth", "kinect", "--duration", a, "--noise", b,
                               "--out", r / "k.csv"], (r / "k.csv", r / "k.truth.h5")),
    "infinity": lambda r, a, b: (["trajectory", "infinity", "--period", a, "--rate", b,
                                  "--out", r / "i.csv"], (r / "i.csv",)),
    "simulate": lambda r, a, b: (["simulate", "--trajectory", "elbow-flexion", "--controller",
                                  "smc", "--duration", "0.02", "--offset", a, "--scale", b,
                                  "--out", r / "t.h5"], (r / "t.h5",)),
    "ingest": lambda r, a, b: (["ingest", "kinect", r / "in.csv", "--split", f"{a},{b}",
                                "--out", r / "w.h5"], (r / "w.h5",)),
}  # fmt: skip


@pytest.mark.parametrize("command", sorted(COMMANDS))
@FUZZ
@given(a=number_text, b=number_text)
def test_numeric_options(tmp_path_factory, command, a, b):
    root = tmp_path_factory.mktemp(command)
    if command == "ingest":
        source = tmp_path_factory.getbasetemp() / "in.csv"
        if not source.exists():
            assert run(["synth", "kinect", "--duration", "20", "--out", str(source)]) == 0
        (root / "in.csv").write_bytes(source.read_bytes())
    args, outputs = COMMANDS[command](root, a, b)
    if command == "infinity" and all(_finite(x) for x in (a, b)):
        if float(a) * float(b) > 20_000:
            return  # a valid but long exercise: not what this test is about
    if command == "synth" and _finite(a) and float(a) > 30:
        return
    _run(args, root, outputs)


def _finite(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


@FUZZ
@given(offset=st.integers(0, 6000), junk=st.binary(min_size=1, max_size=16))
def test_damaged_trials(tmp_path_factory, offset, junk):
    """A trial with bytes overwritten anywhere in its headers is read or refused in one line
    (h5py's RuntimeError, KeyError or SystemError while walking it never escapes)."""
    source = _supervised_trial(tmp_path_factory)
    root = tmp_path_factory.mktemp("damaged")
    raw = bytearray(source.read_bytes())
    raw[offset : offset + len(junk)] = junk
    (root / "t.h5").write_bytes(bytes(raw))
    out = root / "e.json"
    _run(["evaluate", root / "t.h5", "--out", out], root, (out,))
