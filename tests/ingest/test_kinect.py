"""Kinect ingest: hand-written fixtures in both layouts, the synthetic round trip, refusals."""

import dataclasses

import numpy as np
import pytest

from marsecli.errors import InputError
from marsecli.ingest.kinect import process_frames
from marsecli.ingest.kinect_read import ReadOptions, read_kinect
from marsecli.ingest.kinect_sdk import CAMERA_FROM_BODY, JOINT_NAMES
from marsecli.robot.hik import swivel_angle
from marsecli.robot.kinematics import forward_kinematics
from marsecli.stages.kinect import ingest_kinect, synth_kinect

SHOULDER_CAM = np.array([0.17, 0.41, 2.2])
POSTURES = np.radians(
    [
        [30, 60, -20, 80, 0, 0, 0],
        [20, 45, -10, 60, 10, 0, 0],
        [50, 70, -40, 30, 0, 5, 0],
        [10, 90, 0, 45, 0, 0, 0],
    ]
)


def _arm_points(arm, q, side="right"):
    """Shoulder, elbow, wrist, hand of postures q in camera space (a person of the robot's size)."""
    pose = forward_kinematics(arm, q)
    body = np.stack(
        [pose.shoulder, pose.elbow, pose.wrist, pose.wrist + 0.08 * pose.rotation[:, :, 0]], 1
    )
    body = body - arm.shoulder
    if side == "left":
        body[..., 1] *= -1
    return SHOULDER_CAM + body @ CAMERA_FROM_BODY.T


def _wide_text(points, side="right", config=True, states=None, suffix="_Conf", eol="\r\n"):
    frames = len(points)
    states = np.full((frames, 4), 2) if states is None else states
    header = ["Timestamp"]
    for name in JOINT_NAMES:
        header += [f"{name}_X", f"{name}_Y", f"{name}_Z", f"{name}{suffix}"]
    rows = []
    arm_names = [f"{j}{side.capitalize()}" for j in ("Shoulder", "Elbow", "Wrist", "Hand")]
    for f in range(frames):
        row = [f"{1700000000.0 + f / 30:.6f}"]
        for name in JOINT_NAMES:
            if name in arm_names:
                k = arm_names.index(name)
                state = states[f, k]
                value = state / 2 if suffix == "_Conf" else state
                row += [f"{v:.9f}" for v in points[f, k]] + [f"{value:g}"]
            else:
                row += ["0.1", "0.2", "2.0", "1" if suffix == "_Conf" else "2"]
        rows.append(",".join(row))
    head = ("subject : fixture, arm : right" + eol + eol) if config else ""
    return head + ",".join(header) + eol + eol.join(rows) + eol


def _long_text(points, side="right"):
    lines = [
        "# timestamp, jointType, position.X, position.Y, position.Z, "
        "orientation.X, orientation.Y, orientation.Z, orientation.W, state"
    ]
    index = [
        JOINT_NAMES.index(f"{j}{side.capitalize()}") for j in ("Shoulder", "Elbow", "Wrist", "Hand")
    ]
    for f in range(len(points)):
        for joint in range(25):
            xyz = points[f, index.index(joint)] if joint in index else (0.1, 0.2, 2.0)
            lines.append(
                f"{f * 33.333:.3f},{joint}," + ",".join(f"{v:.9f}" for v in xyz) + ",0,0,0,1,2"
            )
    return "\n".join(lines) + "\n"


def _check(frames, arm, side="right"):
    result = process_frames(frames, arm, arm=side, limits="workspace")
    pose = forward_kinematics(arm, POSTURES)
    np.testing.assert_allclose(
        result.psi, swivel_angle(pose.shoulder, pose.elbow, pose.wrist), atol=1e-7
    )
    np.testing.assert_allclose(result.target, pose.wrist, atol=1e-8)
    np.testing.assert_allclose(result.q[:, :4], POSTURES[:, :4], atol=1e-6)
    return result


@pytest.mark.parametrize("config", [True, False])
@pytest.mark.parametrize("suffix", ["_Conf", "_TrackingState"])
def test_wide_layout_variants(tmp_path, arm, config, suffix):
    path = tmp_path / "wide.csv"
    path.write_text(
        _wide_text(_arm_points(arm, POSTURES), config=config, suffix=suffix), newline=""
    )
    frames = read_kinect(path)
    assert frames.layout == "kinect-wide"
    assert (frames.meta.get("subject") == "fixture") is config
    _check(frames, arm)


def test_long_layout_gives_the_same_frames(tmp_path, arm):
    path = tmp_path / "long.csv"
    path.write_text(_long_text(_arm_points(arm, POSTURES)))
    frames = read_kinect(path)
    assert frames.layout == "dump-kinect-skeleton"
    np.testing.assert_allclose(np.diff(frames.t), 0.033333, atol=1e-9)
    _check(frames, arm)


def test_left_arm_is_mirrored_onto_the_right(tmp_path, arm):
    path = tmp_path / "left.csv"
    path.write_text(_wide_text(_arm_points(arm, POSTURES, "left"), side="left"))
    _check(read_kinect(path, ReadOptions(arm="left")), arm, side="left")


def test_untracked_and_inferred_frames_are_dropped_and_counted(tmp_path, arm):
    states = np.full((4, 4), 2)
    states[1, 2] = 0
    states[2, 3] = 1
    path = tmp_path / "states.csv"
    path.write_text(_wide_text(_arm_points(arm, POSTURES), states=states))
    frames = read_kinect(path)
    strict = process_frames(frames, arm, limits="workspace")
    assert strict.counts["dropped_not_tracked"] == 1 and strict.counts["dropped_inferred"] == 1
    assert len(strict.t) == 2
    loose = process_frames(frames, arm, limits="workspace", accept_inferred=True)
    assert loose.counts["kept_inferred"] == 1 and len(loose.t) == 3


def test_frames_outside_the_limits_are_discarded(tmp_path, arm):
    postures = POSTURES.copy()
    postures[0, 0] = np.radians(100)  # beyond the chapter-3 exercise limit of 70 deg on joint 1
    path = tmp_path / "limits.csv"
    path.write_text(_wide_text(_arm_points(arm, postures)))
    result = process_frames(read_kinect(path), arm, limits="exercise")
    assert result.counts["discarded_outside_limits"] == 1
    assert result.counts["kept"] == 3


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda text: "", r"empty file"),
        (lambda text: "hello world\n" + text, r"wide.csv:2: 2 fields where the header has 1"),
        (lambda text: text.replace("ElbowRight_X", "ElbowRite_X"), r":3: no column ElbowRight_X"),
        (lambda text: text.rsplit("\r\n", 2)[0][:-40] + "\r\n", r"wide.csv:6: \d+ fields"),
        (
            lambda text: text.replace("1700000000.033333", "nan"),
            r"wide.csv:5: column Timestamp: nan is not a finite number",
        ),
        (
            lambda text: text.replace("1700000000.066667", "1699999999.0"),
            r"wide.csv:6: time goes back",
        ),
    ],
)
def test_bad_kinect_files(tmp_path, arm, mutate, message):
    path = tmp_path / "wide.csv"
    path.write_text(mutate(_wide_text(_arm_points(arm, POSTURES))), newline="")
    with pytest.raises(InputError, match=message):
        read_kinect(path)


def test_bad_tracking_value(tmp_path, arm):
    text = _wide_text(_arm_points(arm, POSTURES))
    lines = text.split("\r\n")
    fields = lines[4].split(",")
    fields[4 * 8 + 4] = "0.7"  # ShoulderRight_Conf
    lines[4] = ",".join(fields)
    path = tmp_path / "conf.csv"
    path.write_text("\r\n".join(lines), newline="")
    with pytest.raises(
        InputError, match=r"conf.csv:5: column ShoulderRight_Conf: 0.7 is not a tracking state"
    ):
        read_kinect(path)


def _match(truth_t, t):
    idx = np.clip(np.searchsorted(truth_t, t), 1, len(truth_t) - 1)
    return np.where(np.abs(truth_t[idx - 1] - t) < np.abs(truth_t[idx] - t), idx - 1, idx)


def _true_target(arm, truth, idx):
    s, e, w = (truth.data[k][idx] for k in ("shoulder", "elbow", "wrist"))
    upper, fore = e - s, w - e
    cos = np.sum(upper * fore, 1) / np.linalg.norm(upper, axis=1) / np.linalg.norm(fore, axis=1)
    reach = np.sqrt(arm.d_e**2 + arm.d_w**2 + 2 * arm.d_e * arm.d_w * cos)
    return arm.shoulder + reach[:, None] * (w - s) / np.linalg.norm(w - s, axis=1)[:, None]


def test_thesis_split_sizes_need_enough_frames(tmp_path, arm):
    recording = tmp_path / "k.csv"
    synth_kinect(recording, subject="subject-1", motion="elbow-flexion", seed=0, duration=10)
    with pytest.raises(InputError, match="cannot split"):
        ingest_kinect([recording], tmp_path / "k.h5", arm)
    assert not (tmp_path / "k.h5").exists()


def test_another_robot_changes_the_targets(tmp_path, arm):
    path = tmp_path / "wide.csv"
    path.write_text(_wide_text(_arm_points(arm, POSTURES)))
    longer = dataclasses.replace(arm, d=(0.145, 0.0, 0.30, 0.0, 0.30, 0.0, 0.0))
    result = process_frames(read_kinect(path), longer, limits="workspace")
    reach = np.linalg.norm(result.target - longer.shoulder, axis=1)
    assert np.all(
        reach > np.linalg.norm(forward_kinematics(arm, POSTURES).wrist - arm.shoulder, axis=1)
    )


def test_calibration_replaces_the_default_rotation(tmp_path, arm):
    from marsecli.stages.kinect import read_calibration

    path = tmp_path / "wide.csv"
    yaw = np.radians(20.0)
    turn = np.array([[np.cos(yaw), 0, np.sin(yaw)], [0, 1, 0], [-np.sin(yaw), 0, np.cos(yaw)]])
    points = SHOULDER_CAM + (_arm_points(arm, POSTURES) - SHOULDER_CAM) @ turn.T  # sensor turned
    path.write_text(_wide_text(points))
    calibration = tmp_path / "cal.toml"
    rotation = CAMERA_FROM_BODY.T @ turn.T
    calibration.write_text("[camera]\nrotation = " + str(rotation.tolist()) + "\n")
    frames = read_kinect(path)
    result = process_frames(
        frames, arm, limits="workspace", camera_rotation=read_calibration(calibration)
    )
    np.testing.assert_allclose(result.q[:, :4], POSTURES[:, :4], atol=1e-6)
    calibration.write_text("[camera]\nrotation = [[1, 0, 0], [0, 1, 0], [0, 0, 2]]\n")
    with pytest.raises(InputError, match="proper 3x3 rotation"):
        read_calibration(calibration)
