"""Terminal ingredients: (3.85) holds, Ω_α is invariant under the terminal controller within U."""

import numpy as np
import pytest

from marsecli.control.base import double_integrator
from marsecli.control.terminal import terminal_ingredients, virtual_input_box
from marsecli.errors import InputError
from marsecli.robot.model import build_model, mass_matrix

K1 = -np.array([253, 547, 99, 492, 252, 70, 31.0])
K2 = -np.array([30, 33, 14, 32, 23, 12, 8.0])
Q = np.array([660, 3100, 100, 2500, 650, 50, 10] + [1] * 7, float)
R = np.full(7, 0.01)
NU = np.full(7, 20.0)


def test_the_published_eta_is_refused_with_the_bound():
    with pytest.raises(InputError, match=r"eta = 18.61 violates eta < .* = 4 \(slowest joint 7"):
        terminal_ingredients(K1, K2, Q, R, NU, eta=18.61)
    repaired = terminal_ingredients(K1, K2, Q, R, NU, eta=18.61, repair=True)
    assert repaired.eta == pytest.approx(3.6)
    assert repaired.checks["repaired"]["eta"] == {"given": 18.61, "used": pytest.approx(3.6)}
    assert repaired.checks["real_eigenvalues_3_84"]["failing_joints"] == [1, 2, 3, 4, 5, 6, 7]


def test_p_satisfies_3_85():
    t = terminal_ingredients(K1, K2, Q, R, NU, eta=2.0)
    a, b = double_integrator()
    a_eta = a + b @ t.k + t.eta * np.eye(14)
    lhs = a_eta.T @ t.p + t.p @ a_eta + t.q + t.k.T @ t.r @ t.k
    assert np.abs(lhs).max() < 1e-8 * np.abs(t.p).max()
    assert np.linalg.eigvalsh(t.p).min() > 0


def test_terminal_region_is_invariant_and_respects_the_input_bound():
    t = terminal_ingredients(K1, K2, Q, R, NU, eta=2.0)
    a, b = double_integrator()
    rng = np.random.default_rng(0)
    closed = a + b @ t.k
    step = np.eye(14) + 1e-4 * closed  # the terminal controller, integrated finely
    for _ in range(200):
        e = rng.normal(size=14)
        e *= np.sqrt(t.alpha * rng.uniform(0.2, 1.0) / (e @ t.p @ e))
        level = e @ t.p @ e
        for _ in range(300):
            assert np.all(np.abs(t.k @ e) <= t.nu_max + 1e-9)
            e = step @ e
            assert e @ t.p @ e <= level * (1 + 1e-9)
            level = e @ t.p @ e
    # The bound is tight: some point on the boundary of Ω_α reaches ν_max on some joint.
    p_inv = np.linalg.inv(t.p)
    reach = np.sqrt(t.alpha * np.einsum("ij,jk,ik->i", t.k, p_inv, t.k))
    assert reach.max() == pytest.approx(t.nu_max[np.argmax(reach / t.nu_max)], rel=1e-9)


def test_unstable_gain_and_bad_weights():
    with pytest.raises(InputError, match=r"does not stabilise joint\(s\) \[3\]"):
        terminal_ingredients(K1, np.r_[K2[:2], 1.0, K2[3:]], Q, R, NU)
    with pytest.raises(InputError, match="positive diagonal"):
        terminal_ingredients(K1, K2, -Q, R, NU)


def _corners_fit(arm, model, nu_max, seed):
    """Random corners of the box at fresh random states keep the torques within the limits
    (5 % for the states the box's samples did not see)."""
    import pinocchio as pin

    data = model.createData()
    rng = np.random.default_rng(seed)
    box = arm.limits("exercise")
    for _ in range(300):
        q = rng.uniform(box.lower, box.upper)
        dq = rng.uniform(-1, 1, 7) * np.asarray(arm.velocity_max)
        nu = nu_max * rng.choice([-1.0, 1.0], 7)
        tau = mass_matrix(model, data, q) @ nu + pin.nonLinearEffects(model, data, q, dq)
        assert np.all(tau <= np.asarray(arm.torque_max) * 1.05)
        assert np.all(tau >= np.asarray(arm.torque_min) * 1.05)


def test_input_box_keeps_torques_within_limits(arm):
    model = build_model(arm)
    _corners_fit(arm, model, virtual_input_box(arm, model, samples=300), seed=1)


def test_input_box_carries_the_reserve_and_maximises_alpha(arm):
    """With the terminal shape and a reserve, K Ω_α + reserve fits the box, tightly, and the
    box's corners keep the torques within the limits at the sampled states."""
    from marsecli.control.terminal import terminal_shape

    model = build_model(arm)
    reserve = np.array([5.5, 4.5, 4.5, 7.0, 8.5, 5.5, 6.0])
    t = terminal_ingredients(
        K1,
        K2,
        Q,
        R,
        lambda shape: virtual_input_box(arm, model, samples=300, shape=shape, reserve=reserve),
        eta=2.0,
        reserve=reserve,
    )
    reach = np.sqrt(t.alpha) * terminal_shape(t.k, t.p)
    np.testing.assert_allclose(reach + reserve, t.nu_max, rtol=1e-9)  # every joint binds
    _corners_fit(arm, model, t.nu_max, seed=4)
    with pytest.raises(InputError, match="cannot carry the reserved"):
        virtual_input_box(arm, model, samples=50, reserve=np.full(7, 100.0))


@pytest.fixture(scope="module")
def enlarged():
    from marsecli.control.terminal import enlarged_terminal_set

    box = np.radians([5] * 7 + [100] * 7)
    t = terminal_ingredients(K1, K2, Q, R, NU, eta=3.6, error_box=box, reserve=np.ones(7))
    room = NU - 1.0
    return t, enlarged_terminal_set(t, 1e-3, room, box, 1.2), room, box


def test_the_enlarged_terminal_set_is_invariant_and_within_the_boxes(enlarged):
    """Brute force on its boundary and inside: the discrete terminal controller keeps the level
    from growing, and K ē and ē stay within the input room and the error box."""
    from marsecli.control.base import joint_step

    t, s, room, box = enlarged
    assert s.checks["holds"] and s.alpha == 1.2
    ad, bd = joint_step(1e-3)
    rng = np.random.default_rng(1)
    for j in range(7):
        ix = [j, j + 7]
        pj, kj = s.p[np.ix_(ix, ix)], t.k[j, ix]
        chol = np.linalg.cholesky(np.linalg.inv(pj / s.alpha))  # boundary: ē = C [cos, sin]
        angle = np.linspace(0, 2 * np.pi, 20001)
        edge = chol @ np.stack([np.cos(angle), np.sin(angle)])
        inner = edge * rng.uniform(0, 1, angle.size)
        for e in (edge, inner):
            after = (ad + np.outer(bd, kj)) @ e
            level = np.einsum("ai,ab,bi->i", e, pj, e)
            assert np.all(np.einsum("ai,ab,bi->i", after, pj, after) <= level * (1 + 1e-12))
            assert np.all(np.abs(kj @ e) <= room[j] * (1 + 1e-7))
            assert np.all(np.abs(e) <= box[ix, None] * (1 + 1e-7))


def test_the_enlarged_terminal_set_contains_chen_allgower_and_satisfies_3_85(enlarged):
    from marsecli.control.terminal import contains

    t, s, _, _ = enlarged
    assert s.checks["contains_chen_allgower"] and contains(s.p, s.alpha, t.p, t.alpha)
    assert min(s.checks["volume_ratio"]) >= 1.0
    # Chen–Allgöwer's boundary points lie inside the enlarged set
    rng = np.random.default_rng(2)
    e = rng.standard_normal((14, 5000))
    e *= np.sqrt(t.alpha / np.einsum("ai,ab,bi->i", e, t.p, e))
    assert np.all(np.einsum("ai,ab,bi->i", e, s.p, e) <= s.alpha * (1 + 1e-7))
    a, b = double_integrator()
    a_eta = a + b @ t.k + t.eta * np.eye(14)
    lhs = a_eta.T @ s.p + s.p @ a_eta + t.q + t.k.T @ t.r @ t.k
    assert np.linalg.eigvalsh(lhs).max() <= 0


def test_a_level_at_chen_allgower_keeps_its_set(enlarged):
    from marsecli.control.terminal import enlarged_terminal_set

    t, _, room, box = enlarged
    s = enlarged_terminal_set(t, 1e-3, room, box, t.alpha / 2)
    assert s.alpha == t.alpha and np.array_equal(s.p, t.p)
    with pytest.raises(InputError, match="positive input room"):
        enlarged_terminal_set(t, 1e-3, -room, box, 1.2)
