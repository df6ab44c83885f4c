"""Trial references: the rest posture, and the infinity exercise without a start-up spike."""

import numpy as np

from marsecli.sim.references import make_reference


def test_rest_holds_a_posture(arm):
    reference = make_reference(arm, "rest")
    assert len(reference.q) == 3001
    assert np.ptp(reference.q, 0).max() == 0 and not reference.dq.any() and not reference.ddq.any()


def test_infinity_is_a_smooth_closed_path(arm):
    """The exercise closes on itself, so its spline is periodic: no clamped end forcing q̇ = 0
    onto a moving path (which put ~10² rad/s² spikes at the start)."""
    reference = make_reference(arm, "infinity")
    np.testing.assert_allclose(reference.q[0], reference.q[-1], atol=1e-9)
    np.testing.assert_allclose(reference.dq[0], reference.dq[-1], atol=1e-6)
    assert np.abs(reference.ddq).max() < 5.0
    assert np.abs(reference.dq[0]).max() > 0.1  # it is moving at the start
