"""The command line end to end: real files in, real files out, one-line errors."""

import contextlib
import io
import json
import re
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout

import click
import numpy as np
import pinocchio as pin
import pytest
import typer

from marsecli.cli.app import app, run
from marsecli.io.tables import read_joints
from marsecli.robot.kinematics import forward_kinematics
from marsecli.robot.model import build_model, model_from_urdf
from marsecli.targets import read_targets


def marse(*args: str, cwd=None) -> subprocess.CompletedProcess:
    """`marse ARGS` run in this process through the console script's own :func:`run`, its
    stdout and stderr captured: the installed command's code path without a new interpreter's
    seconds of imports. An exception that escapes it fails the test, as a traceback would.
    The console script itself runs as a subprocess in :func:`test_the_installed_command`."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(cwd or "."), redirect_stdout(out), redirect_stderr(err):
        code = run([str(a) for a in args])
    return subprocess.CompletedProcess(["marse", *args], code, out.getvalue(), err.getvalue())


def assert_one_line_error(result: subprocess.CompletedProcess, fragment: str) -> None:
    assert result.returncode == 1, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    assert fragment in lines[0]
    assert "Traceback" not in result.stderr


def assert_usage_error(result: subprocess.CompletedProcess, command: str, fragment: str) -> None:
    """A malformed command line of ``command`` (``marse simulate``): exit status 2, its usage
    line(s) on stderr, then one ``error:`` line with ``fragment`` that names its ``--help``;
    nothing on stdout, no traceback."""
    assert result.returncode == 2, result.stderr
    *usage, last = result.stderr.strip().splitlines()
    assert usage and usage[0].startswith(f"Usage: {command} ["), result.stderr
    assert not any(line.startswith("error:") for line in usage), result.stderr
    assert last.startswith("error: ") and last.endswith(f"(see {command} --help)"), last
    assert fragment in last
    assert result.stdout == "" and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("args", "command", "fragment"),
    [
        (["simulate", "--bogus"], "marse simulate", "No such option: --bogus"),
        (["fk", "--out", "q.csv"], "marse fk", "Missing argument 'joints'"),
        (["synth", "kinect", "--seed", "x"], "marse synth kinect", "should be a valid integer"),
        (["synth", "kinect", "--seed", "-1"], "marse synth kinect", "greater than or equal to 0"),
        (["simulate", "--controller", "pid"], "marse simulate", "'pid' is not one of 'smc'"),
        (["view", "t.h5", "--port", "70000"], "marse view", "Invalid value for '--port'"),
        (["ingest", "kinect", "k.csv", "--out"], "marse ingest kinect", "'--out' requires an"),
        (["nosuch"], "marse", "No such command 'nosuch'"),
        (["model", "nosuch"], "marse model", "No such command 'nosuch'"),
    ],
)
def test_a_malformed_command_line_is_a_usage_error(tmp_path, args, command, fragment):
    """An unknown option or command, a missing argument or value, a value of the wrong type,
    choice or range: the command's usage and one error line, exit 2, and nothing written."""
    assert_usage_error(marse(*args, cwd=tmp_path), command, fragment)
    assert list(tmp_path.iterdir()) == []


def test_a_command_group_without_its_command_shows_its_help():
    shown = marse("model")
    assert shown.returncode == 2 and "show" in shown.stdout and "export-urdf" in shown.stdout
    assert shown.stderr == ""


def test_split_none_is_defined_in_the_help_and_the_docs():
    """`ingest kinect --split none`, used in the README and docs/real-data.md, says what it
    does where it is offered."""
    kinect = typer.main.get_command(app).commands["ingest"].commands["kinect"]
    split = next(param for param in kinect.params if param.name == "split")
    assert "none: no split, every frame a test frame" in split.help
    docs = " ".join(open("docs/commands.md").read().split())
    assert "or `none` (no split: every frame in the test set and none for training" in docs


def test_help_and_version():
    top = marse("--help")
    assert top.returncode == 0
    for command in ("ik", "fk", "model", "trajectory"):
        assert command in top.stdout
    assert marse("ik", "--help").returncode == 0
    assert marse("--version").stdout.startswith("marse ")


def test_no_help_text_loses_a_bracketed_word():
    """Rich reads an unescaped ``[word]`` in a help text as markup and drops it (a config
    section would vanish from ``--help``): every such bracket is written ``\\[word]``."""

    def texts(command: click.Command, path: str):
        yield path, command.help or ""
        for param in command.params:
            yield f"{path} {param.name}", getattr(param, "help", None) or ""
        for name, sub in getattr(command, "commands", {}).items():
            yield from texts(sub, f"{path} {name}")

    eaten = [
        (where, text)
        for where, text in texts(typer.main.get_command(app), "marse")
        if re.search(r"(?<!\\)\[[A-Za-z_][\w.-]*\]", text)
    ]
    assert not eaten, eaten


def test_the_installed_command():
    """The console script as a user runs it: a new process, its exit status and its streams."""
    shown = subprocess.run(
        [sys.executable, "-m", "marsecli", "--version"], capture_output=True, text=True
    )
    assert shown.returncode == 0 and shown.stdout.startswith("marse ")
    bad = subprocess.run(
        [sys.executable, "-m", "marsecli", "fk", "missing.h5", "--out", "x.csv"],
        capture_output=True,
        text=True,
    )
    assert_one_line_error(bad, "missing.h5")
    usage = subprocess.run(
        [sys.executable, "-m", "marsecli", "fk", "--bogus"], capture_output=True, text=True
    )
    assert_usage_error(usage, "marse fk", "No such option: --bogus")


def test_a_name_with_a_line_break_or_an_escape_is_named_on_one_line(tmp_path):
    """The user's text in an error (a path, an option's value) cannot add a line or drive the
    terminal: its line breaks and escapes are shown as escapes."""
    name = tmp_path / "a\nerror: forged\x1b[31m.csv"
    assert_one_line_error(
        marse("fk", name, "--out", tmp_path / "q.csv"), r"a\nerror: forged\x1b[31m"
    )
    usage = marse("simulate", "--controller", "smc\r\nx", "--out", tmp_path / "t.h5")
    assert_usage_error(usage, "marse simulate", r"smc\r\nx")
    assert list(tmp_path.iterdir()) == []


def test_ik_on_the_infinity_exercise_retraces_it(tmp_path, arm):
    targets, joints = tmp_path / "inf.csv", tmp_path / "joints.csv"
    assert (
        marse("trajectory", "infinity", "--period", 16, "--rate", 250, "--out", targets).returncode
        == 0
    )
    result = marse("ik", targets, "--out", joints, "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["rows"] == 4001
    assert summary["max_position_error_m"] < 1e-9
    t, q = read_joints(joints)
    wanted = read_targets(targets)
    pose = forward_kinematics(arm, q)
    assert np.abs(pose.wrist - wanted.wrist).max() < 1e-9
    assert np.abs(pose.rotation - wanted.rotation).max() < 1e-9
    np.testing.assert_array_equal(t, wanted.t)


def test_fk_inverts_ik_through_hdf5(tmp_path):
    targets, joints, back = tmp_path / "inf.csv", tmp_path / "joints.h5", tmp_path / "back.csv"
    marse("trajectory", "infinity", "--rate", 50, "--out", targets)
    assert marse("ik", targets, "--out", joints).returncode == 0
    result = marse("fk", joints, "--out", back, "--json")
    assert json.loads(result.stdout)["rows"] == 801
    a, b = read_targets(targets), read_targets(back)
    np.testing.assert_allclose(b.wrist, a.wrist, atol=1e-12)
    np.testing.assert_allclose(b.psi, a.psi, atol=1e-9)


def test_constant_swivel_and_other_arm(tmp_path, arm):
    import dataclasses

    from marsecli.robot.arm import arm_to_toml

    arm_file = tmp_path / "tall.toml"
    arm_file.write_text(
        arm_to_toml(dataclasses.replace(arm, d=(0.145, 0.0, 0.30, 0.0, 0.29, 0.0, 0.0)))
    )
    targets = tmp_path / "t.csv"
    targets.write_text("t,wx,wy,wz,alpha,beta,gamma\n0,0.35,0.2,0.35,3.1416,0.05,0.05\n")
    out = tmp_path / "q.csv"
    assert marse("ik", targets, "--out", out, "--swivel", -0.3, "--robot", arm_file).returncode == 0
    shown = marse("model", "show", "--robot", arm_file, "--json")
    assert json.loads(shown.stdout)["mdh"][2]["d_m"] == 0.30


def test_model_show_and_urdf_export(tmp_path, arm):
    shown = marse("model", "show", "--json")
    check = json.loads(shown.stdout)["check"]
    assert check["fk_closed_form_vs_pinocchio"] < 1e-12
    assert check["urdf_mass_matrix_diff"] < 1e-12
    assert check["min_mass_matrix_eigenvalue"] > 0
    assert "ETS-MARSE" in marse("model", "show").stdout
    assert "[arm.mdh]" in marse("model", "show", "--toml").stdout
    urdf = tmp_path / "marse.urdf"
    assert marse("model", "export-urdf", "--out", urdf).returncode == 0
    loaded = model_from_urdf(urdf.read_text(), arm.gravity, arm.armature)
    model = build_model(arm)
    q = np.full(7, 0.3)
    np.testing.assert_allclose(
        pin.computeGeneralizedGravity(loaded, loaded.createData(), q),
        pin.computeGeneralizedGravity(model, model.createData(), q),
        atol=1e-12,
    )


TARGET_HEADER = "t,wx,wy,wz,alpha,beta,gamma"


@pytest.mark.parametrize(
    ("body", "args", "fragment"),
    [
        (None, ["ik", "absent.csv", "--out", "q.csv"], "absent.csv: no such file"),
        (
            TARGET_HEADER + "\n0,0.9,0,0.3,3.14,0,0\n",
            ["--swivel", "0"],
            "in.csv:2: the wrist target is 0.9",
        ),
        (
            TARGET_HEADER + "\n0,0,0,0.545,3.14,0,0\n",
            ["--swivel", "0"],
            "vertical axis through the shoulder",
        ),
        (
            TARGET_HEADER + "\n0,nan,0,0.3,3.14,0,0\n",
            ["--swivel", "0"],
            "nan is not a finite number",
        ),
        (TARGET_HEADER + "\n0,0.3,0.1,0.3,3.14,0,0\n", [], "no psi column"),
        (
            TARGET_HEADER + "\n0,0.3,0.1,0.3,3.14,0,0\n",
            ["--swivel", "nan"],
            "a column or a model; give --swivel",
        ),
        (
            TARGET_HEADER + "\n0,0.3,0.1,0.3,3.14,0,0\n",
            ["--swivel", "psi"],
            "missing column(s) psi",
        ),
        (
            TARGET_HEADER + "\n0,0.3,-0.1,0.3,3.14,0,0\n",
            ["--swivel", "1.5", "--on-infeasible", "refuse"],
            "outside the 'workspace' range",
        ),
        (
            TARGET_HEADER + "\n0,0.3,-0.1,0.3,3.14,0,0\n",
            ["--swivel", "1.5", "--on-infeasible", "ignore"],
            "unknown infeasibility policy 'ignore'",
        ),
        (
            TARGET_HEADER + "\n0,0.3,0.1,0.3,3.14,0,0\n",
            ["--swivel", "0", "--limits", "x"],
            "unknown joint limits",
        ),
        (
            TARGET_HEADER + "\n0,0.3,0.1,0.3,3.14,0,0\n",
            ["--swivel", "0", "--robot", "no.toml"],
            "no.toml: no such file",
        ),
        ("garbage\x00\xff", ["--swivel", "0"], "not a text file"),
    ],
)
def test_bad_input_gives_one_error_line(tmp_path, body, args, fragment):
    if body is None:
        result = marse(*args, cwd=tmp_path)
    else:
        (tmp_path / "in.csv").write_text(body)
        result = marse("ik", "in.csv", "--out", "q.csv", *args, cwd=tmp_path)
    assert_one_line_error(result, fragment)
    assert not (tmp_path / "q.csv").exists()


def test_failed_run_leaves_an_earlier_output_intact(tmp_path):
    good = tmp_path / "good.csv"
    good.write_text(TARGET_HEADER + ",psi\n0,0.3,0.15,0.35,3.1416,0.087,0.087,-0.17\n")
    out = tmp_path / "q.csv"
    assert marse("ik", good, "--out", out).returncode == 0
    before = out.read_bytes()
    bad = tmp_path / "bad.csv"
    bad.write_text(
        TARGET_HEADER + ",psi\n0,0.3,0.15,0.35,3.1416,0.087,0.087,-0.17\n1,0.9,0,0.3,3,0,0,0\n"
    )
    assert_one_line_error(marse("ik", bad, "--out", out), "bad.csv:3:")
    assert out.read_bytes() == before


def test_fk_refuses_a_trajectory_outside_the_limits(tmp_path):
    joints = tmp_path / "j.csv"
    joints.write_text("t,q1,q2,q3,q4,q5,q6,q7\n0,0,0.5,0,0.5,0,0,0\n1,0,0.5,0,2.5,0,0,0\n")
    assert_one_line_error(marse("fk", joints, "--out", tmp_path / "o.csv"), "j.csv:3: joint 4")


def test_published_infinity_is_refused_before_writing(tmp_path):
    out = tmp_path / "inf.csv"
    assert_one_line_error(
        marse("trajectory", "infinity", "--as-published", "--out", out), "does not fit"
    )
    assert not out.exists()
