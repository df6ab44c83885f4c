"""Hypothesis fuzzing of configs, robot files and numeric options (issue 22): every run ends with
exit 0 and a complete, finite output, or exit 1 and one ``error:`` line; never a traceback, and
no file other than the output changes."""

import contextlib
import hashlib
import io
import math
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from marsecli.cli.app import run
from marsecli.io.artifacts import read_artifact
from marsecli.robot.arm import ets_marse
from marsecli.sim.plant import PlantSettings

FUZZ = settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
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


def _snapshot(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in root.rglob("*")
        if p.is_file()
    }


def _run(args: list[str], root: Path, outputs: tuple[Path, ...]) -> int:
    """Run the command line in-process; check the promise of the module docstring."""
    before = _snapshot(root)
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        code = run([str(a) for a in args])
    assert code in (0, 1), (args, code, stderr.getvalue())
    if code == 1:
        lines = stderr.getvalue().strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), (args, stderr.getvalue())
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
    paths = [("gravity",)]
    for group in ("mdh", "links", "limits"):
        for key, entry in data[group].items():
            if isinstance(entry, list):
                paths.append((group, key))
    return paths


@FUZZ
@given(path=st.sampled_from(_robot_edits()), index=st.integers(0, 6), item=value)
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
    _run(["model", "export-urdf", "--robot", robot, "--out", out], root, (out,))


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
