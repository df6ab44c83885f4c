"""The mirror-therapy loop from the command line: a synthetic left-arm Myo session, a small
wrist classifier, and ``simulate --trajectory mirror`` with fxt-sta-ppc on the 160 % plant
started 90° off on joints 2 and 4 (the arm hanging, the elbow bent): the T5.4 checks; a
session whose mirrored elbow swings out of the limits (projected, named in the trial); and the
refusals."""

import json

import numpy as np
import pytest

from marsecli.io.artifacts import read_artifact
from tests.cli.test_cli import assert_one_line_error, marse


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("mirror")
    out = {"train": root / "train", "mirror": root / "mirror", "emg": root / "emg.h5"}
    out["model"] = root / "emg_cnn.h5"
    steps = [
        ("synth", "myo", "--script", "emg-training", "--repetitions", "2", "--out", out["train"]),
        ("ingest", "myo", out["train"], "--out", out["emg"]),
        ("train-emg", out["emg"], "--iterations", "100", "--out", out["model"]),
        ("synth", "myo", "--script", "mirror", "--seed", "6", "--out", out["mirror"]),
    ]
    for args in steps:
        result = marse(*args)
        assert result.returncode == 0, result.stderr
    return out


def _mirror(recording, model, *args):
    """``marse simulate`` of fxt-sta-ppc on the mirror trajectory of ``recording``."""
    mirror = ("--trajectory", "mirror", "--recording", recording, "--emg", model)
    return marse("simulate", "--controller", "fxt-sta-ppc", *mirror, *args)


def test_the_mirror_trial_runs_from_the_recording(files, tmp_path):
    trial = tmp_path / "t54.h5"
    offset = ("--scale", "1.6", "--offset", "0,-90,0,90,0,0,0")
    result = _mirror(files["mirror"], files["model"], *offset, "--out", trial)
    assert result.returncode == 0, result.stderr
    artifact = read_artifact(trial, "marse.trial/1")
    assert artifact.attrs["trajectory"] == "mirror" and artifact.attrs["funnel_exits"] == 0
    q_ref = artifact.data["q_ref"]
    assert abs(np.degrees(q_ref[0, 1]) - 90) < 3  # starts in the calibration pose
    assert len(q_ref) > 20_000  # 20 s and the 50 ms latency at 1 kHz
    assert any(p["path"] == str(files["model"]) for p in artifact.inputs)
    t54 = json.loads(marse("evaluate", trial, "--json").stdout)["tables"]["T5.4"]
    assert t54["outside_steps"] == 0 and t54["inside_after_settling"]
    assert t54["offset_joints"] == [2, 4] and t54["settles_within_bound"]
    swivel = artifact.attrs["mirror_swivel"]  # the session stays inside the limits as it is
    assert swivel["projected"] == 0 and swivel["samples"] == len(artifact.data["mirror/t"])


def test_refusals(files, tmp_path):
    out = tmp_path / "x.h5"
    base = ("simulate", "--controller", "fxt-sta-ppc", "--trajectory", "mirror", "--out", out)
    assert_one_line_error(marse(*base), "--recording")
    assert_one_line_error(marse(*base, "--recording", tmp_path / "none"), "none")
    no_model = ("--emg", tmp_path / "none.h5")
    result = marse(*base, "--recording", files["mirror"], *no_model)
    assert_one_line_error(result, "train-emg")
    assert_one_line_error(marse(*base[:-2], "--offset", "1,2", "--out", out), "--offset")
    assert not out.exists()


def _copy(session, root):
    import shutil

    target = root / "copy"
    shutil.copytree(session, target)
    return target


def test_bad_recordings(files, tmp_path):
    out = tmp_path / "x.h5"
    missing = _copy(files["mirror"], tmp_path / "a")
    for f in (missing / "forearm").glob("orientation-*.csv"):
        f.unlink()
    assert_one_line_error(_mirror(missing, files["model"], "--out", out), "no orientation file")
    gap = _copy(files["mirror"], tmp_path / "b")
    path = next((gap / "upperarm").glob("orientation-*.csv"))
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:300] + lines[330:]) + "\n")  # 0.6 s without orientation
    assert_one_line_error(_mirror(gap, files["model"], "--out", out), "stops for")
    railed = _copy(files["mirror"], tmp_path / "c")
    path = next((railed / "forearm").glob("emg-*.csv"))
    lines = path.read_text().splitlines()
    for i in range(1000, 1200):  # 1 s of channel 1 at -128
        cells = lines[i].split(",")
        lines[i] = ",".join([cells[0], "-128", *cells[2:]])
    path.write_text("\n".join(lines) + "\n")
    result = _mirror(railed, files["model"], "--out", out)
    assert result.returncode == 0, result.stderr
    assert "warning:" in result.stderr and "rails" in result.stderr
    assert read_artifact(out, "marse.trial/1").attrs["emg_saturated_s"]["forearm"] >= 0.9


def test_a_mirrored_pose_out_of_reach_is_refused(files, tmp_path):
    """After the calibration the whole arm swings 100° about the vertical: the mirrored
    shoulder leaves joint 1's range, and the trial is refused before it runs."""
    from scipy.spatial.transform import Rotation

    session = _copy(files["mirror"], tmp_path / "d")
    turn = Rotation.from_euler("z", 100, degrees=True)
    for band in ("upperarm", "forearm"):
        path = next((session / band).glob("orientation-*.csv"))
        lines = path.read_text().splitlines()
        start = next(i for i, line in enumerate(lines) if line[:1].isdigit())
        first = int(lines[start].split(",")[0])
        for i in range(start, len(lines)):
            cells = lines[i].split(",")
            if int(cells[0]) - first > 3_000_000:  # after 3 s
                q = (turn * Rotation.from_quat([float(c) for c in cells[1:5]])).as_quat()
                lines[i] = ",".join([cells[0], *(f"{v:.7f}" for v in q)])
        path.write_text("\n".join(lines) + "\n")
    out = tmp_path / "x.h5"
    result = _mirror(session, files["model"], "--out", out)
    assert_one_line_error(result, "leaves the joint limits and no swivel angle brings it back")
    assert "t = 3.0" in result.stderr and "out-of-reach" in result.stderr
    assert not out.exists()


def _swivel_session(source, target, degrees):
    """A copy of the mirror session whose left elbow turns ``degrees`` about the shoulder–wrist
    axis from 6 to 9 s and back from 15.5 to 18 s: both armbands turned by that rotation (read
    in the calibrated base axes, carried to the armbands' world), the wrist where it was."""
    import shutil

    from scipy.spatial.transform import Rotation

    from marsecli.human.armbands import (
        CALIBRATION_S,
        arm_points,
        calibrate,
        front_frames,
        segment_orientations,
    )
    from marsecli.ingest.myo import read_session
    from marsecli.robot.arm import ets_marse

    arm = ets_marse()
    shutil.copytree(source, target)
    data = read_session(source)
    t = data.imu_t
    cal = calibrate(
        {b: q[t - t[0] < CALIBRATION_S] for b, q in data.quat.items()}, front_frames(arm, "left")
    )
    frames = segment_orientations(cal, data.quat)
    _, wrist = arm_points(frames["upperarm"], frames["forearm"], arm.d_e, arm.d_w)
    eta = wrist / np.linalg.norm(wrist, axis=-1, keepdims=True)

    def turn(s):
        ramp = np.clip((s - 6.0) / 3.0, 0, 1) - np.clip((s - 15.5) / 2.5, 0, 1)
        return np.radians(degrees) * ramp

    for band in ("upperarm", "forearm"):
        path = next((target / band).glob("orientation-*.csv"))
        lines = path.read_text().splitlines()
        start = next(i for i, line in enumerate(lines) if line[:1].isdigit())
        for i in range(start, len(lines)):
            cells = lines[i].split(",")
            stamp = int(cells[0]) * 1e-6
            k = min(int(np.searchsorted(t, stamp)), len(t) - 1)
            a = Rotation.from_rotvec(turn(stamp - t[0]) * eta[k]).as_matrix()
            world = Rotation.from_matrix(cal.world @ a @ cal.world.T)
            q = (world * Rotation.from_quat([float(c) for c in cells[1:5]])).as_quat()
            lines[i] = ",".join([cells[0], *(f"{v:.7f}" for v in q)])
        path.write_text("\n".join(lines) + "\n")
    return target


def test_a_mirrored_swivel_outside_the_limits_is_projected(files, tmp_path):
    """The elbow swung 45° out about the shoulder–wrist axis during the reach: the mirrored
    postures leave joint 1's exercise range while every wrist pose keeps a feasible swivel
    angle. The trial runs to the end inside the limits, with the projected samples, their
    spans, the joint left, the largest shift and no discontinuity named in its attributes,
    its per-sample datasets and the command's output."""
    from marsecli.ingest.myo import read_session
    from marsecli.robot.arm import ets_marse
    from marsecli.robot.feasible import feasible_swivel
    from marsecli.robot.hik import check_joint_limits, limit_excess
    from marsecli.robot.kinematics import forward_kinematics
    from marsecli.sim.mirror import mirror_joints
    from marsecli.stages.emg import load_wrist_cnn

    arm = ets_marse()
    box = arm.limits("exercise")
    session = _swivel_session(files["mirror"], tmp_path / "swung", 45.0)
    cnn, pair, attrs = load_wrist_cnn(files["model"])
    raw = mirror_joints(
        arm, read_session(session).armbands(), cnn, pair, attrs["window"], attrs["step"]
    )
    excess = limit_excess(raw.q, box)
    outside = np.any(excess > 0, -1)
    assert outside.sum() > 50 and np.flatnonzero(excess.max(0) > 0).tolist() == [0]
    pose = forward_kinematics(arm, raw.q[outside])
    assert not feasible_swivel(arm, pose.wrist, pose.rotation, box).empty.any()
    trial = tmp_path / "swung.h5"
    result = _mirror(session, files["model"], "--out", trial)
    assert result.returncode == 0, result.stderr
    assert "\nmirror swivel:\n" in result.stdout and "  projected share: " in result.stdout
    artifact = read_artifact(trial, "marse.trial/1")
    assert len(artifact.data["q_ref"]) > 20_000  # the whole 20 s
    check_joint_limits(artifact.data["q_ref"], box)
    swivel = artifact.attrs["mirror_swivel"]
    assert swivel["projected"] > 50 and swivel["projected_share"] > 0.05
    assert list(swivel["joints_left"]) == ["q1"] and swivel["discontinuities"] == 0
    assert all(6.0 <= a <= b <= 18.0 for a, b in swivel["projected_spans_s"])
    projected = artifact.data["mirror/projected"].astype(bool)
    shift = artifact.data["mirror/psi_shift"]
    assert projected.sum() == swivel["projected"] and not shift[~projected].any()
    assert swivel["max_shift_rad"] == pytest.approx(np.abs(shift).max())
    assert swivel["max_shift_rad"] > 0.05
    assert "rad" in artifact.units["mirror/psi_shift"]
