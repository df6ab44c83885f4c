"""The ISM's torque share (ism_step.share_torque): within the limits, consistent with the ν it
reports, and no leak of one joint's saturation into its neighbours."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from marsecli.control.mpc.ism_step import share_torque
from marsecli.robot.arm import ets_marse
from marsecli.robot.model import build_model, mass_matrix

ARM = ets_marse()
MODEL = build_model(ARM)
LO, HI = np.asarray(ARM.torque_min, float), np.asarray(ARM.torque_max, float)


def _mass(seed: int) -> np.ndarray:
    box = ARM.limits("workspace")
    q = np.random.default_rng(seed).uniform(box.lower, box.upper)
    return mass_matrix(MODEL, MODEL.createData(), q)


@settings(max_examples=200, deadline=None)
@given(
    st.integers(0, 10_000),
    st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    st.lists(st.floats(-2000.0, 2000.0), min_size=7, max_size=7),
)
def test_the_command_stays_within_the_limits_and_matches_its_nu(seed, share, v_ism):
    mass = _mass(seed)
    tau_mpc = np.where(np.asarray(share) > 0, HI, -LO) * np.asarray(share)  # inside the limits
    total, applied = share_torque(tau_mpc, mass, np.asarray(v_ism), LO, HI)
    assert np.all(total >= LO - 1e-9) and np.all(total <= HI + 1e-9)
    np.testing.assert_allclose(total, tau_mpc + mass @ applied, atol=1e-9)


def test_nothing_is_changed_when_no_limit_binds():
    mass = _mass(1)
    v = np.full(7, 0.5)
    total, applied = share_torque(np.zeros(7), mass, v, LO, HI)
    np.testing.assert_allclose(total, mass @ v)
    np.testing.assert_array_equal(applied, v)


def test_a_saturated_joint_does_not_push_its_neighbours():
    """Joint 2 asks for far more than its torque allows; the others get exactly the
    acceleration they asked for (clipping joint 2's torque alone would not give them that)."""
    mass = _mass(2)
    v = np.full(7, 1.0)
    v[1] = 1e4
    _, applied = share_torque(np.zeros(7), mass, v, LO, HI)
    np.testing.assert_allclose(np.delete(applied, 1), 1.0, rtol=1e-12)
    assert 0 < applied[1] < 1e4
    naive = np.clip(mass @ v, LO, HI)
    leak = np.linalg.solve(mass, naive)
    assert np.abs(np.delete(leak, 1) - 1.0).max() > 0.1  # what the naive clipping would do
