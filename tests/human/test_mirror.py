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
from marsecli.mirror import hand_frame, human_type_ik, humeral_rotation, mirror_joints
from marsecli.robot.hik import position_joints
from marsecli.robot.kinematics import elbow_position, link_transforms, wrist_position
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
    motion = mirror_joints(arm, data, WristCnn(), "wl_wl", 40, 10)
    truth = read_artifact(session / "truth.h5", "marse.myo-truth/1")
    clock = data.imu_t[0] - (1_704_067_200.0 + 3600.0 * 6)  # the synthetic clock of seed 6
    index = np.clip(np.searchsorted(truth.data["emg_t"], motion.t + clock), 0, None)
    error = np.degrees(np.abs(motion.q - truth.data["q"][index]))
    assert np.all(np.median(error[:, :4], 0) < 1.0) and np.all(error[:, :4].max(0) < 4.0)
    assert motion.latency == 0.05 and motion.q.shape == (len(data.imu_t), 7)
