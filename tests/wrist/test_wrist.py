"""The wrist estimator of Fig. 5.4: the CNN's size and training, the admittance filter (5.19)
against its ODE, the wrist frame (5.20), T5.2's per-pair accuracy, and streaming = offline."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from marsecli.human.motion import segment_frames
from marsecli.robot.kinematics import link_transforms
from marsecli.wrist.cnn import WristCnn, train_cnn
from marsecli.wrist.emg import MOVEMENTS, feature_pairs, window_features
from marsecli.wrist.estimator import EFFORT, admittance, wrist_orientation
from marsecli.wrist.metrics import confusion, pair_accuracy
from marsecli.wrist.stream import WristStream


def test_the_cnn_has_313_trainable_parameters_and_42_features():
    model = WristCnn()
    assert model.parameters_count() == 313
    assert model.conv.weight.numel() + model.conv.bias.numel() == 12
    assert model.fc.in_features == 42 and model.fc.out_features == 7
    assert model.predict(np.zeros((5, 16))).shape == (5,)


def _separable(rng, n):
    """Windows whose 16 values carry their class in which input is raised."""
    y = rng.integers(0, 7, n)
    x = rng.normal(0, 0.3, (n, 16)) + 5.0
    x[np.arange(n), 2 * y] += 3.0
    return x, y


def test_training_learns_a_separable_set_and_is_seeded():
    rng = np.random.default_rng(0)
    (xt, yt), (xv, yv), (xs, ys) = (_separable(rng, n) for n in (700, 150, 150))
    model, info = train_cnn(xt, yt, xv, yv, seed=3, iterations=300)
    assert np.mean(model.predict(xs) == ys) > 0.95 and info.val_accuracy > 0.95
    again, _ = train_cnn(xt, yt, xv, yv, seed=3, iterations=300)
    assert np.array_equal(again.predict(xs), model.predict(xs))


def test_admittance_follows_its_ode():
    a1, a2 = np.array([5.0, 4.0, 2.0]), np.array([0.1, 0.5, 1.0])
    classes = [MOVEMENTS.index(m) for m in ("pronation", "ulnar_deviation", "rest")] * 40
    step = 0.05
    delta = admittance(classes, step, a1, a2)
    t_end = step * len(classes)

    def rhs(t, d):
        tau = EFFORT[classes[min(int(t / step), len(classes) - 1)]]
        return tau / a1 - a2 / a1**2 * d

    ode = solve_ivp(rhs, (0, t_end), np.zeros(3), rtol=1e-10, atol=1e-12, max_step=step / 20)
    assert np.allclose(delta[-1], ode.y[:, -1], atol=1e-6)


def test_a_held_flexion_turns_the_wrist_at_a_fifth_of_a_radian_per_second():
    delta = admittance([MOVEMENTS.index("wrist_flexion")] * 20, 0.05)  # 1 s, A1 = 5, A2 = 0.1
    assert delta[-1, 2] == pytest.approx(0.2, rel=2e-3) and np.all(delta[:, :2] == 0)


def test_wrist_orientation_turns_the_forearm_as_the_robots_wrist_joints(arm):
    rng = np.random.default_rng(1)
    q = rng.uniform(-0.8, 0.8, 7)
    _, forearm = segment_frames(arm, q)  # the ulna's frame: q5 does not turn it
    frame7 = link_transforms(arm, q)[6, :3, :3]
    hand = wrist_orientation(forearm, q[4:])
    zero = q.copy()
    zero[4:] = 0.0
    offset = segment_frames(arm, zero)[1].T @ link_transforms(arm, zero)[6, :3, :3]
    assert np.allclose(hand @ offset, frame7)


def test_pair_accuracy_counts_each_movement_pair_alone():
    flex, ext, rest = (MOVEMENTS.index(m) for m in ("wrist_flexion", "wrist_extension", "rest"))
    y_true = np.array([flex, flex, ext, ext, rest])
    y_pred = np.array([flex, ext, ext, ext, flex])
    acc = pair_accuracy(y_true, y_pred)
    assert acc["flexion_extension"] == 75.0 and acc["all"] == 60.0
    assert acc["ulnar_radial"] is None
    assert confusion(y_true, y_pred)[flex, ext] == 1


def test_streaming_in_any_chunks_matches_the_offline_windows():
    rng = np.random.default_rng(4)
    emg = rng.normal(0, 20, (2000, 8)).round()
    model = WristCnn()
    stream = WristStream(model, "wl_mav", window=40, step=10, rate=200.0)
    classes, start = [], 0
    while start < len(emg):
        size = int(rng.integers(1, 50))
        c, _ = stream.push(emg[start : start + size])
        classes.append(c)
        start += size
    mav, wl = window_features(emg, 40, 10)
    expected = model.predict(feature_pairs(mav, wl)["wl_mav"])
    assert np.array_equal(np.concatenate(classes), expected)
