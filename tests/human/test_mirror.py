"""Mirror therapy's geometry: the sagittal reflection, the armbands' calibration and forward
kinematics, the human-type inverse kinematics, and the whole recording → joints path against
the synthetic session's ground truth."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from marsecli.errors import InputError
from marsecli.human.armbands import calibrate, front_frames
from marsecli.human.mirror import mirror_frame, mirror_point
from marsecli.human.motion import segment_frames
from marsecli.ingest.myo import read_session
from marsecli.io.artifacts import read_artifact
from marsecli.robot.hik import position_joints
from marsecli.robot.kinematics import elbow_position, link_transforms, wrist_position
from marsecli.sim.mirror import hand_frame, human_type_ik, humeral_rotation, mirror_joints
from marsecli.stages.myo import synth_myo
from marsecli.wrist.cnn import WristCnn


def test_mirroring_is_a_proper_involution():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(5, 3))
    r = Rotation.random(5, random_state=1).as_matrix()
    assert np.allclose(mirror_point(mirror_point(p)), p)
    assert np.allclose(mirror_frame(mirror_frame(r)), r)
    assert np.allclose(np.linalg.det(mirror_frame(r)), 1.0)
    assert np.allclose(mirror_point(p)[:, 1], -p[:, 1])
    assert np.allclose(mirror_frame(r)[:, :, 0], mirror_point(r[:, :, 0]))  # axes as points


def _poses(arm, n, seed):
    box = arm.limits("exercise")
    rng = np.random.default_rng(seed)
    q = rng.uniform(np.asarray(box.lower) + 0.2, np.asarray(box.upper) - 0.2, (n, 7))
    return q[np.sin(q[:, 3]) > 0.2]  # elbow bent: (5.23) is defined


def test_human_type_ik_inverts_the_forward_kinematics(arm):
    q = _poses(arm, 200, 2)
    upper, forearm = segment_frames(arm, q)
    hand = link_transforms(arm, q)[:, 6, :3, :3]
    got = human_type_ik(arm, elbow_position(arm, q), wrist_position(arm, q), hand, upper)
    assert np.allclose(got, q, atol=1e-9)
    assert np.allclose(hand_frame(arm, forearm, q[:, 4:]), hand)  # (5.20) with δ = q5…q7


def test_humeral_rotation_agrees_with_5_23_where_that_is_defined(arm):
    q = _poses(arm, 200, 3)
    upper, _ = segment_frames(arm, q)
    from_w = position_joints(arm, elbow_position(arm, q), wrist_position(arm, q))[:, 2]
    assert np.allclose(humeral_rotation(arm, q[:, :2], upper), from_w, atol=1e-9)


def test_calibration_needs_a_still_start(arm):
    front = front_frames(arm, "left")
    turning = Rotation.from_euler("z", np.linspace(0, 0.5, 20)[:, None]).as_quat()
    still = np.repeat(Rotation.random(random_state=4).as_quat()[None], 20, 0)
    with pytest.raises(InputError, match="still"):
        calibrate({"upperarm": turning, "forearm": still}, front)


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    folder = tmp_path_factory.mktemp("myo") / "mirror"
    synth_myo(folder, subject="subject-ch45", script="mirror", seed=6)
    return folder


def test_the_recording_mirrors_onto_the_truth(arm, session):
    """Calibration, FK, reflection and IK recover the right arm's shoulder and elbow joints of
    the synthetic left-arm session to within its 0.3° orientation noise and 3° mounting tilt."""
    data = read_session(session)
    motion = mirror_joints(arm, data.armbands(), WristCnn(), "wl_wl", 40, 10)
    truth = read_artifact(session / "truth.h5", "marse.myo-truth/1")
    clock = data.imu_t[0] - (1_704_067_200.0 + 3600.0 * 6)  # the synthetic clock of seed 6
    index = np.clip(np.searchsorted(truth.data["emg_t"], motion.t + clock), 0, None)
    error = np.degrees(np.abs(motion.q - truth.data["q"][index]))
    assert np.all(np.median(error[:, :4], 0) < 1.0) and np.all(error[:, :4].max(0) < 4.0)
    assert motion.latency == 0.05 and motion.q.shape == (len(data.imu_t), 7)


def _swivelled(arm, q, turn):
    """Postures with the wrist pose of ``q`` (n, 7) and the elbow turned by ``turn`` (n,) rad
    about the shoulder–wrist axis (the HIK at ψ + turn), and that pose."""
    from marsecli.robot.hik import hik, swivel_angle
    from marsecli.robot.kinematics import forward_kinematics

    pose = forward_kinematics(arm, q)
    psi = swivel_angle(arm.shoulder, pose.elbow, pose.wrist)
    return hik(arm, pose.wrist, pose.rotation, psi + turn), pose


def test_a_mirrored_swivel_outside_the_limits_is_projected(arm):
    """Postures inside the exercise limits with their elbows swivelled 1.2 rad out, some
    leaving the limits that way: those, and only those, come back inside the limits with the
    same wrist pose (FK to 1e-9), named as projected with their shift; the others are kept
    bit for bit, and projecting again moves nothing."""
    from marsecli.robot.hik import check_joint_limits, limit_excess, swivel_angle
    from marsecli.robot.kinematics import forward_kinematics
    from marsecli.sim.mirror import project_mirrored

    box = arm.limits("exercise")
    q_in = _poses(arm, 300, 5)
    q, pose = _swivelled(arm, q_in, np.full(len(q_in), 1.2))
    outside = np.any(limit_excess(q, box) > 0, -1)
    assert 10 < outside.sum() < len(q) - 10
    t = 0.02 * np.arange(len(q))
    got, swivel = project_mirrored(arm, q, t, box)
    check_joint_limits(got, box)
    after = forward_kinematics(arm, got)
    np.testing.assert_allclose(after.wrist, pose.wrist, atol=1e-9)
    np.testing.assert_allclose(after.rotation, pose.rotation, atol=1e-9)
    assert np.array_equal(swivel.projected, outside)
    assert np.array_equal(got[~outside], q[~outside])
    used = swivel_angle(arm.shoulder, after.elbow, after.wrist)
    shift = np.angle(np.exp(1j * (used - swivel.psi)))
    np.testing.assert_allclose(shift, swivel.shift, atol=1e-9)
    assert np.all(swivel.shift[outside] != 0) and not np.any(swivel.shift[~outside])
    summary = swivel.summary(t)
    assert summary["projected"] == outside.sum()
    assert summary["projected_share"] == pytest.approx(outside.mean())
    assert summary["max_shift_rad"] == pytest.approx(np.abs(swivel.shift).max())
    assert set(summary["joints_left"]) == {
        f"q{j + 1}" for j in np.flatnonzero(limit_excess(q, box).max(0) > 0)
    }
    again, second = project_mirrored(arm, got, t, box)
    assert np.array_equal(again, got) and not second.projected.any()


def test_a_mirrored_swivel_crossing_a_gap_is_a_named_jump(arm):
    """A wrist pose held still whose feasible set (workspace limits) is two arcs while the
    mirrored elbow sweeps from one to the other through the gap: the stream stays on the
    nearer arc's edge, then leaps once, where the far arc becomes the nearer, by the gap."""
    from marsecli.robot.feasible import MARGIN, feasible_swivel
    from marsecli.robot.hik import hik
    from marsecli.robot.kinematics import forward_kinematics
    from marsecli.sim.mirror import project_mirrored

    box = arm.limits("workspace")
    pose = forward_kinematics(arm, np.radians([88.0, 75.1, -21.7, 94.9, 63.5, -21.0, -35.0]))
    (a0, a1), (b0, b1) = feasible_swivel(arm, pose.wrist[None], pose.rotation[None], box).arcs(0)
    psi = np.linspace(0.5 * (a0 + a1), 0.5 * (b0 + b1), 41)
    q = hik(arm, np.repeat(pose.wrist[None], 41, 0), np.repeat(pose.rotation[None], 41, 0), psi)
    t = 0.02 * np.arange(41)
    _, swivel = project_mirrored(arm, q, t, box)
    k = int(np.flatnonzero(psi > 0.5 * (a1 + b0))[0])
    assert np.flatnonzero(swivel.jump).tolist() == [k]
    assert swivel.jump[k] == pytest.approx(b0 - a1 + 2 * MARGIN, abs=1e-9)
    summary = swivel.summary(t)
    assert summary["discontinuities"] == 1
    assert summary["jumps"] == [{"t_s": t[k], "size_rad": swivel.jump[k]}]


def test_a_mirrored_pose_without_a_feasible_swivel_is_refused_by_time(arm):
    """The elbow bent past the exercise range (q4 = 118° > 115°): no swivel angle helps, and
    the posture is refused with its time and reason."""
    from marsecli.errors import UnreachableError
    from marsecli.sim.mirror import project_mirrored

    q = np.repeat(np.radians([[30.0, 60.0, 0.0, 90.0, 0.0, 0.0, 0.0]]), 10, 0)
    q[6:, 3] = np.radians(118.0)
    t = 0.02 * np.arange(10)
    with pytest.raises(UnreachableError, match=r"t = 0\.12 s .* q4 = 118\.00 deg") as info:
        project_mirrored(arm, q, t, arm.limits("exercise"))
    assert info.value.index == 6 and "4 samples in all" in str(info.value)
