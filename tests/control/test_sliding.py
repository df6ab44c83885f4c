"""Sliding-mode controls: convergence on the nominal plant, ISM disturbance rejection."""

import numpy as np
import pinocchio as pin
import pytest

from marsecli.control.base import FeedbackLinearisation, double_integrator
from marsecli.control.catalogue import make_controller
from marsecli.control.sliding import ErlGains, IntegralSlidingMode, reaching_gain
from marsecli.robot.model import build_model
from marsecli.sim.plant import Plant, PlantSettings
from marsecli.sim.references import make_reference
from marsecli.sim.trial import run_trial

IDEAL = PlantSettings.ideal()  # the plant as the nominal model sees it


def test_feedback_linearisation_gives_double_integrators(arm):
    model = build_model(arm)
    fl = FeedbackLinearisation(model)
    data = model.createData()
    q, dq, nu = np.full(7, 0.3), np.linspace(-0.5, 0.5, 7), np.linspace(1, 2, 7)
    np.testing.assert_allclose(pin.aba(model, data, q, dq, fl.torque(q, dq, nu)), nu, atol=1e-10)
    a, b = double_integrator()
    assert a.shape == (14, 14) and b.shape == (14, 7) and np.all(a[:7, 7:] == np.eye(7))


@pytest.mark.parametrize("name", ["smc", "smc-erl"])
def test_sliding_modes_converge_to_their_band_on_the_nominal_plant(arm, name):
    """From a 10° offset the error falls into the discrete-time quasi-sliding band |s| ≲ k Δt,
    i.e. |e| ≲ k Δt / λ per joint, and stays there."""
    from marsecli.control import catalogue

    model = build_model(arm)
    reference = make_reference(arm, "elbow-flexion")
    plant = Plant(model, IDEAL, np.full(7, -1e4), np.full(7, 1e4))
    q0 = reference.q[0] + np.radians(10.0)
    log = run_trial(make_controller(name, model, reference), plant, reference, q0, len(reference.q))
    error = np.abs(log.q - log.q_ref)
    settings = catalogue.entry(name).settings
    band = np.asarray(settings.k) * 1e-3 / np.asarray(settings.lam)
    assert np.all(error[-2000:].max(0) < 3 * band + 1e-4)
    assert np.all(error[-2000:].max(0) < np.radians(10.0))


def test_reaching_law_bounds():
    gains = ErlGains(k=(10.0,) * 7, delta=(0.1,) * 7)
    assert np.allclose(reaching_gain(gains, np.zeros(7)), 10.0)
    assert np.allclose(reaching_gain(gains, np.full(7, 10.0)), 100.0)


def test_ism_surface_stays_near_zero_under_a_matched_disturbance():
    """On q̈ = ν_outer + ν_ISM + ω with |ω| below the gain, ς stays within the chattering band."""
    dt = 1e-3
    ism = IntegralSlidingMode(ErlGains(k=(20.0,) * 7), dt)
    z = np.zeros(14)
    ism.reset(z[7:])
    sigmas = []
    for k in range(3000):
        t = k * dt
        omega = 8.0 * np.sin(2 * np.pi * 0.5 * t + np.arange(7))
        nu_outer = -25.0 * z[:7] - 10.0 * z[7:]
        nu_ism, sigma = ism.nu(z[7:], nu_outer, np.zeros(7))
        sigmas.append(sigma)
        acc = nu_outer + nu_ism + omega
        z = np.r_[z[:7] + dt * z[7:], z[7:] + dt * acc]
    assert np.abs(np.array(sigmas)).max() < 5 * 20.0 * dt
