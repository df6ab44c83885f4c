"""train-gp, tune-discomfort, eval-hik, ik --swivel sources and bench from the command line."""

import json

import numpy as np
import pytest

from marsecli.io.tables import read_table
from marsecli.stages.kinect import ingest_kinect, synth_kinect
from tests.cli.test_cli import TARGET_HEADER, assert_one_line_error, marse


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    from marsecli.robot.arm import ets_marse

    root = tmp_path_factory.mktemp("swivel")
    raw = root / "k.csv"
    synth_kinect(raw, subject="subject-1", motion="reaching", seed=1, duration=40)
    data = root / "swivel.h5"
    ingest_kinect([raw], data, ets_marse(), split=(0.4, 0.2), seed=0)
    gp, dis = root / "gp.h5", root / "dis.h5"
    assert marse("train-gp", data, "--out", gp, "--iterations", 100).returncode == 0
    result = marse("tune-discomfort", data, "--out", dis, "--iterations", 50, "--json")
    assert json.loads(result.stdout)["points"] == 300
    motion_raw, motion = root / "m.csv", root / "pick-and-place.h5"
    synth_kinect(motion_raw, subject="subject-1", motion="pick-and-place", seed=3, duration=1)
    ingest_kinect([motion_raw], motion, ets_marse(), split=None)
    return {"root": root, "data": data, "gp": gp, "dis": dis, "motion": motion}


def test_eval_hik_prints_ours_beside_the_thesis(trained, tmp_path):
    out = tmp_path / "hik.json"
    result = marse(
        "eval-hik",
        trained["motion"],
        "--gp",
        trained["gp"],
        "--discomfort",
        trained["dis"],
        "--out",
        out,
    )
    assert result.returncode == 0, result.stderr
    assert "pick-and-place" in result.stdout and "/ 0.2154" in result.stdout
    assert "synthetic" in result.stdout
    saved = json.loads(out.read_text())
    assert saved["T3.6_rms_rad"]["pick-and-place"]["thesis"]["jacobian"] == 0.5082
    assert "warm-up" in saved["T3.3_method"] and "median" in saved["T3.3_method"]
    assert "T3.3: time per online query" in result.stdout and "warm queries" in result.stdout


@pytest.mark.parametrize("source", ["gp", "discomfort", "jacobian"])
def test_ik_with_each_swivel_source(trained, tmp_path, source):
    targets = tmp_path / "t.csv"
    targets.write_text(
        TARGET_HEADER + "\n0,0.32,0.18,0.36,3.1416,0.05,0.05\n0.1,0.33,0.18,0.36,3.1416,0.05,0.05\n"
    )
    spec = {
        "gp": f"gp:{trained['gp']}",
        "discomfort": f"discomfort:{trained['dis']}",
        "jacobian": "jacobian",
    }[source]
    out = tmp_path / "q.csv"
    result = marse("ik", targets, "--out", out, "--swivel", spec, "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["swivel_source"].startswith(source)
    table = read_table(out, ["t", "q1", "psi"])
    assert ("psi_std" in table) == (source == "gp")


def test_gp_std_flags_targets_outside_the_data(tmp_path):
    """A GP whose data lie around the first target is sure there and unsure 0.15 m away."""
    from marsecli.swivel.gp import SwivelGP
    from marsecli.swivel.store import save_gp

    rng = np.random.default_rng(0)
    x = np.array([0.32, 0.18, 0.36, 3.1416, 0.05, 0.05]) + rng.normal(0, 0.01, (20, 6))
    theta = np.r_[np.log(0.5), np.log([0.03, 0.03, 0.03, 1.0, 1.0, 1.0]), np.log(0.05)]
    gp = tmp_path / "gp.h5"
    save_gp(gp, SwivelGP.from_data(x, np.full(20, -0.3), theta), {}, [])
    targets = tmp_path / "t.csv"
    near = "0,0.32,0.18,0.36,3.1416,0.05,0.05"
    far = "1,0.32,0.18,0.21,3.1416,0.05,0.05"
    targets.write_text(f"{TARGET_HEADER}\n{near}\n{far}\n")
    result = marse(
        "ik", targets, "--out", tmp_path / "q.csv", "--swivel", f"gp:{gp}", "--std-max", 0.3
    )
    assert result.returncode == 0, result.stderr
    table = read_table(tmp_path / "q.csv", ["psi_std"])
    assert table["psi_std"][0] < 0.3 < table["psi_std"][1]
    assert "warning: 1 targets have a GP swivel std above 0.3 rad" in result.stderr
    assert "first lines: 3" in result.stderr


def test_bad_swivel_inputs(trained, tmp_path):
    small = tmp_path / "small.h5"
    raw = tmp_path / "k.csv"
    synth_kinect(raw, subject="subject-1", motion="elbow-flexion", seed=0, duration=1)
    from marsecli.robot.arm import ets_marse

    ingest_kinect([raw], small, ets_marse(), split=(10, 10), seed=0)
    assert_one_line_error(
        marse("train-gp", small, "--out", tmp_path / "gp.h5"), "fewer than the 20 GP points"
    )
    assert_one_line_error(
        marse("train-gp", trained["gp"], "--out", tmp_path / "gp.h5"), "'marse.kinect/1' is needed"
    )
    targets = tmp_path / "t.csv"
    targets.write_text(TARGET_HEADER + "\n0,0.32,0.18,0.36,3.1416,0.05,0.05\n")
    assert_one_line_error(
        marse("ik", targets, "--out", tmp_path / "q.csv", "--swivel", f"gp:{trained['dis']}"),
        "'marse.swivel-gp/1' is needed",
    )
    assert_one_line_error(
        marse("ik", targets, "--out", tmp_path / "q.csv", "--swivel", "gp:"),
        "unknown swivel source",
    )
    far = tmp_path / "far.csv"
    far.write_text(TARGET_HEADER + "\n0,0.9,0.1,0.3,3.1416,0,0\n")
    assert_one_line_error(
        marse("ik", far, "--out", tmp_path / "q.csv", "--swivel", f"gp:{trained['gp']}"),
        "far.csv:2: the wrist target",
    )
    nan = tmp_path / "nan.csv"
    nan.write_text(TARGET_HEADER + "\n0,nan,0.1,0.3,3.1416,0,0\n")
    assert_one_line_error(
        marse("ik", nan, "--out", tmp_path / "q.csv", "--swivel", f"gp:{trained['gp']}"),
        "nan is not a finite number",
    )
    assert not (tmp_path / "q.csv").exists() and not (tmp_path / "gp.h5").exists()


_KINECT_CASES = {
    "no-frame": ("h", lambda a: a[:0], "dataset 'h' has shape (0, 6)"),
    "psi-short": ("psi", lambda a: a[:5], "has shape"),
    "psi-nan": ("psi", lambda a: np.full(a.shape, np.nan), "dataset 'psi' holds NaN"),
    "split-beyond": (
        "split/test",
        lambda a: a - 10**9,
        "'split/test' holds indices that are not rows",
    ),
    "split-nan": ("split/test", lambda a: np.full(a.shape, np.nan), "'split/test' holds indices"),
}


@pytest.mark.parametrize(
    ("case", "command"),
    [
        (case, command)
        for case, (name, _, _) in _KINECT_CASES.items()
        for command in ("train-gp", "tune-discomfort", "eval-hik")
        if command != "eval-hik" or not name.startswith("split")  # eval-hik reads no split
    ],
)
def test_malformed_kinect_sets(trained, tmp_path, case, command):
    """Every reader of an ingested Kinect set checks it in one place (stages.swivel._motion)."""
    import h5py

    name, change, message = _KINECT_CASES[case]
    data = tmp_path / "swivel.h5"
    data.write_bytes(trained["data"].read_bytes())
    with h5py.File(data, "a") as h5:
        values = change(h5[name][()])
        del h5[name]
        h5[name] = values
    out = tmp_path / "out.h5"
    args = {
        "train-gp": ["train-gp", data, "--out", out],
        "tune-discomfort": ["tune-discomfort", data, "--out", out],
        "eval-hik": ["eval-hik", data, "--gp", trained["gp"], "--discomfort", trained["dis"]],
    }[command]
    assert_one_line_error(marse(*args), message)
    assert not out.exists()


def test_bench_reports_ratios():
    result = marse("bench", "--quick", "--json")
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout)
    names = ("gp_single_query", "gp_batch_throughput", "gp_training", "online_ik_vs_gp")
    control = ("control_step_mpc-ism", "control_step_lbmpc-ism", "mpc_vs_clarabel_A_cold")
    for name in (*names, *control, "real_time_factor_mpc_ism"):
        assert rows[name]["ratio"] > 0 and rows[name]["reference_s"] > 0


def test_the_gp_is_the_default_swivel_source(trained, tmp_path):
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "swivel_gp.h5").write_bytes(trained["gp"].read_bytes())
    (tmp_path / "t.csv").write_text(TARGET_HEADER + "\n0,0.32,0.18,0.36,3.1416,0.05,0.05\n")
    result = marse("ik", "t.csv", "--out", "q.csv", "--json", cwd=tmp_path)
    found = tmp_path.resolve() / "models" / "swivel_gp.h5"
    assert json.loads(result.stdout)["swivel_source"] == f"gp:{found}"
    (tmp_path / "models" / "swivel_gp.h5").unlink()
    refused = marse("ik", "t.csv", "--out", "q2.csv", cwd=tmp_path)
    assert_one_line_error(refused, "no psi column, and no swivel GP given")
    assert "give --swivel" in refused.stderr and "marse train-gp" in refused.stderr


def test_infinity_exercise_with_the_gp_swivel(trained, tmp_path):
    out = tmp_path / "inf.csv"
    result = marse(
        "trajectory", "infinity", "--rate", 20, "--swivel", f"gp:{trained['gp']}", "--out", out
    )
    assert result.returncode == 0, result.stderr
    psi = read_table(out, ["psi"])["psi"]
    assert np.ptp(psi) > 0  # the model chose, not the fixed -10 deg


@pytest.fixture(scope="module")
def natural(tmp_path_factory):
    """Unseen natural reaching (subject 2, its own seed) kept where the posture is inside the
    robot's workspace limits: targets by FK of those postures on the robot."""
    from marsecli.human.anthropometry import subject_by_name
    from marsecli.human.motion import generate_motion
    from marsecli.robot.arm import ets_marse
    from marsecli.robot.hik import limit_excess
    from marsecli.robot.kinematics import forward_kinematics, rotation_to_euler
    from marsecli.targets import write_targets
    from marsecli.trajectories import TaskTrajectory

    robot = ets_marse()
    rng = np.random.default_rng(22)
    motion = generate_motion(subject_by_name("subject-2", 22), "reaching", rng, duration=20)
    q = motion.q[::4]
    q = q[limit_excess(q, robot.limits("workspace")).max(1) == 0]
    pose = forward_kinematics(robot, q)
    path = tmp_path_factory.mktemp("natural") / "targets.csv"
    t = np.arange(len(q)) * 0.04
    write_targets(path, TaskTrajectory(t, pose.wrist, rotation_to_euler(pose.rotation), None))
    return path, pose


@pytest.mark.parametrize("source", ["gp", "discomfort", "jacobian", "number"])
def test_ik_answers_every_natural_target_inside_the_limits(trained, natural, tmp_path, source):
    """Issue 18: every swivel source gives a posture for every target whose true posture is
    inside the limits, inside them, with FK(q) = target to 1e-9; the status names every
    projection."""
    from marsecli.io.artifacts import read_artifact
    from marsecli.robot.arm import ets_marse
    from marsecli.robot.hik import limit_excess
    from marsecli.robot.kinematics import forward_kinematics

    targets, pose = natural
    spec = {
        "gp": f"gp:{trained['gp']}",
        "discomfort": f"discomfort:{trained['dis']}",
        "jacobian": "jacobian",
        "number": "1.2",  # an elbow far up and out: infeasible for many targets
    }[source]
    out = tmp_path / "q.h5"
    result = marse("ik", targets, "--out", out, "--swivel", spec, "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    art = read_artifact(out, "marse.joints/1")
    q, status, shift = art.data["q"], art.data["status"].astype(int), art.data["psi_shift"]
    assert summary["rows"] == summary["targets_in"] == len(pose.wrist) == len(q)
    arm = ets_marse()
    assert limit_excess(q, arm.limits("workspace")).max() == 0.0
    back = forward_kinematics(arm, q)
    assert np.abs(back.wrist - pose.wrist).max() < 1e-9
    assert np.abs(back.rotation - pose.rotation).max() < 1e-9
    # Every projection is named, in the file and in --json, and nothing else is.
    np.testing.assert_array_equal((status & 1) != 0, shift != 0)
    listed = {row["line"] for row in summary["targets"] if "projected" in row["status"]}
    assert listed == {int(i) + 2 for i in np.flatnonzero(shift)}
    assert summary["status_counts"]["projected"] == len(listed)
    np.testing.assert_allclose(art.data["psi"] - art.data["psi_pref"], shift, atol=1e-12)
    if source == "number":
        assert listed, "a constant 1.2 rad should need projection somewhere"


def test_refuse_skip_and_unreachable_targets(tmp_path):
    """refuse keeps today's error; skip leaves targets out by name; an unreachable target is
    refused with its reason under project. The first target's feasible set is about
    [-1.03, 0.42] rad: psi = -0.3 is feasible there, 1.5 is not."""
    pose = "0.32,0.18,0.36,3.1416,0.05,0.05"
    targets = tmp_path / "t.csv"
    targets.write_text(
        f"{TARGET_HEADER},psi\n0,{pose},-0.3\n1,0.9,0.1,0.3,3.1416,0,0,0\n2,{pose},1.5\n"
    )
    out = tmp_path / "q.csv"
    assert_one_line_error(marse("ik", targets, "--out", out), "t.csv:3: the wrist target is")
    assert not out.exists()
    result = marse("ik", targets, "--out", out, "--on-infeasible", "skip", "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    rows = {row["line"]: row for row in summary["targets"]}
    assert set(rows) == {3, 4} and summary["rows"] == 1
    assert rows[3]["reason"] == "out-of-reach" and "unreachable" in rows[3]["status"]
    assert "but the arm reaches" in rows[3]["detail"]
    assert rows[4]["status"] == ["skipped"] and rows[4]["shift_rad"] < -1.0
    assert read_table(out, ["t"])["t"].tolist() == [0.0]
    text = marse("ik", targets, "--out", out, "--on-infeasible", "skip")
    assert "warning: 2 targets left out, first: 3 (out-of-reach), 4" in text.stderr
    one = tmp_path / "one.csv"
    one.write_text(f"{TARGET_HEADER},psi\n0,{pose},-0.3\n1,{pose},1.5\n")
    assert_one_line_error(
        marse("ik", one, "--out", out, "--on-infeasible", "refuse"), "one.csv:3: joint"
    )
    projected = marse("ik", one, "--out", out, "--json")
    row = json.loads(projected.stdout)["targets"][0]
    assert row["line"] == 3 and row["status"] == ["projected"]
    assert row["shift_rad"] == pytest.approx(0.42283 - 1.5, abs=1e-4)


def test_a_jump_between_swivel_bands_is_flagged(tmp_path):
    """A target held still whose feasible set is two arcs, about [-0.93, -0.17] and
    [1.29, 1.89] rad, while the preferred swivel sweeps from one to the other through the gap:
    one discontinuity, at the gap's middle, of the gap's size; with --swivel-rate the angle
    stays in its band instead (none)."""
    from marsecli.robot.arm import ets_marse
    from marsecli.robot.feasible import MARGIN, feasible_swivel
    from marsecli.robot.kinematics import forward_kinematics, rotation_to_euler

    arm = ets_marse()
    q = np.radians([88.0, 75.1, -21.7, 94.9, 63.5, -21.0, -35.0])
    pose = forward_kinematics(arm, q)
    sets = feasible_swivel(arm, pose.wrist[None], pose.rotation[None], arm.limits("workspace"))
    (a0, a1), (b0, b1) = sets.arcs(0)
    psi = np.linspace(0.5 * (a0 + a1), 0.5 * (b0 + b1), 41)
    euler = rotation_to_euler(pose.rotation)
    cells = ",".join(repr(float(v)) for v in (*pose.wrist, *euler))
    targets = tmp_path / "gap.csv"
    rows = [f"{i * 0.01},{cells},{float(p)!r}" for i, p in enumerate(psi)]
    targets.write_text(f"{TARGET_HEADER},psi\n" + "\n".join(rows) + "\n")
    result = marse("ik", targets, "--out", tmp_path / "q.csv", "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    jumps = [row for row in summary["targets"] if "discontinuity" in row["status"]]
    assert len(jumps) == summary["status_counts"]["discontinuity"] == 1
    i = jumps[0]["line"] - 2
    assert psi[i - 1] <= 0.5 * (a1 + b0) < psi[i]
    assert jumps[0]["jump_rad"] == pytest.approx(b0 - a1 + 2 * MARGIN, abs=1e-9)
    table = read_table(tmp_path / "q.csv", ["psi_jump", "status"])
    assert table["psi_jump"][i] == pytest.approx(jumps[0]["jump_rad"])
    assert int(table["status"][i]) & 4
    text = marse("ik", targets, "--out", tmp_path / "q.csv")
    assert f"warning: 1 targets jump between feasible swivel bands, first: {i + 2}" in text.stderr
    smooth = marse("ik", targets, "--out", tmp_path / "s.csv", "--swivel-rate", "2.0", "--json")
    assert json.loads(smooth.stdout)["status_counts"]["discontinuity"] == 0
    held = read_table(tmp_path / "s.csv", ["psi"])["psi"]
    assert np.all(np.abs(np.diff(held)) <= 2.0 * 0.01 + 1e-12)
    assert held[-1] == pytest.approx(a1 - MARGIN)
