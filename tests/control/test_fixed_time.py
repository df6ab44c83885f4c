"""fxt-sta-ppc (5.41)–(5.57): the funnel and the error transformation against finite
differences, the fixed-time bounds of Lemmas 1 and 2 against measured settling, the edge
handling, the published parameters' checks, and the closed loop on the nominal arm."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from marsecli.control.catalogue import make_controller
from marsecli.control.fixed_time import (
    EDGE,
    REAL_TIME,
    SIMULATION,
    funnel,
    reaching_bound,
    settling_bound,
    sliding_bound,
    transform,
)
from marsecli.errors import InputError
from marsecli.human.anthropometry import extreme_subjects
from marsecli.robot.model import build_model
from marsecli.sim.plant import Plant, PlantSettings
from marsecli.sim.references import make_reference
from marsecli.sim.trial import run_trial
from marsecli.sim.wearer import add_wearer


def test_funnel_derivatives_match_finite_differences():
    s, h = SIMULATION, 1e-5
    for t in (0.0, 0.4, 3.0):
        eta = lambda x: funnel(x, s.eta0, s.eta_inf, s.l)[0]  # noqa: E731
        _, d1, d2 = funnel(t, s.eta0, s.eta_inf, s.l)
        assert d1 == pytest.approx((eta(t + h) - eta(t - h)) / (2 * h), rel=1e-6)
        assert d2 == pytest.approx((eta(t + h) - 2 * eta(t) + eta(t - h)) / h**2, rel=1e-4)
    assert funnel(0.0, s.eta0, s.eta_inf, s.l)[0] == s.eta0


def test_transformation_and_its_derivatives_match_finite_differences():
    s, h = REAL_TIME, 1e-5
    amplitude = np.linspace(0.2, 0.9, 7)

    def error(t):  # a smooth error inside the funnel
        eta = funnel(t, s.eta0, s.eta_inf, s.l)[0]
        return amplitude * eta * np.sin((2.0 + np.arange(7)) * t)

    def z_of(t):
        de = (error(t + 1e-7) - error(t - 1e-7)) / 2e-7
        return transform(error(t), de, t, s)

    for t in (0.3, 1.1):
        e = error(t)
        de = (error(t + h) - error(t - h)) / (2 * h)
        dde = (error(t + h) - 2 * e + error(t - h)) / h**2
        at = transform(e, de, t, s)
        assert np.allclose(at["z"], np.arctanh(e / funnel(t, s.eta0, s.eta_inf, s.l)[0]))
        z_plus, z_minus = z_of(t + h)["z"], z_of(t - h)["z"]
        assert np.allclose(at["dz"], (z_plus - z_minus) / (2 * h), rtol=1e-5, atol=1e-6)
        ddz = at["dr"] * at["h1"] + at["r"] * (dde + at["h2"])  # (5.43)
        fd = (z_plus - 2 * at["z"] + z_minus) / h**2
        assert np.allclose(ddz, fd, rtol=1e-3, atol=1e-3)
        dr = (z_of(t + h)["r"] - z_of(t - h)["r"]) / (2 * h)
        assert np.allclose(at["dr"], dr, rtol=1e-4, atol=1e-4)


def test_an_error_at_the_funnel_edge_is_held_finite_and_flagged():
    s = SIMULATION
    eta = funnel(0.0, s.eta0, s.eta_inf, s.l)[0]
    at = transform(np.array([eta, -2 * eta, 0.5 * eta, 0, 0, 0, 0]), np.ones(7), 0.0, s)
    assert at["held"][:2].all() and not at["held"][2:].any()
    assert np.all(np.isfinite([at[k] for k in ("z", "dz", "r", "dr")]))
    assert at["z"][0] == pytest.approx(np.arctanh(1 - EDGE)) and at["z"][1] == -at["z"][0]


def test_the_sliding_bound_holds_on_the_scalar_surface():
    s = SIMULATION  # ż = −λ₁sig^{α₁}(z) − λ₂sig^{α₂}(z) on s = 0: (5.50)
    bound = sliding_bound(s)
    assert bound == pytest.approx(
        1 / (s.lam1 * 2 ** ((s.alpha1 - 1) / 2) * (s.alpha1 - 1))
        - 1 / (s.lam2 * 2 ** ((s.alpha2 - 1) / 2) * (s.alpha2 - 1))
    )  # (5.51)'s sliding part, written out

    def rhs(t, z):
        return -s.lam1 * np.sign(z) * abs(z) ** s.alpha1 - s.lam2 * np.sign(z) * abs(z) ** s.alpha2

    def settled(t, z):
        return abs(z[0]) - 1e-9

    settled.terminal = True
    times = []
    for z0 in (0.1, 10.0, 1e3, 1e6):
        run = solve_ivp(rhs, (0, 10), [z0], events=settled, rtol=1e-10, atol=1e-14, method="LSODA")
        times.append(run.t_events[0][0])
    assert max(times) < bound and max(times) > 0.3 * bound  # fixed time: bounded in z0


def test_the_reaching_bound_holds_for_the_super_twisting_loop():
    # (5.55) on one joint: ṡ = −K₁sig^½(s) − K₂sig^p(s) + y, ẏ = −K₃sign(s) + ẇ, y(0) = w(0),
    # with w = W₀cos(ωt), |ẇ| ≤ W₀ω < W < K₃.
    settings = dataclasses.replace(SIMULATION, k1=(1.0,) * 7, k2=(1.0,) * 7, k3=(10.0,) * 7)
    w0, omega = 2.0, 2.0
    w = 0.5 * settings.k3[0]
    bound = reaching_bound(settings, w, w0)[0]
    k1, k2, k3, p = 1.0, 1.0, 10.0, settings.p
    dt = 1e-5
    for s0 in (0.5, 5.0, 50.0):
        s, y, t = s0, w0, 0.0
        while abs(s) > 1e-3 and t < 2 * bound:
            sign = np.sign(s)
            ds = -k1 * np.sqrt(abs(s)) * sign - k2 * abs(s) ** p * sign + y
            dy = -k3 * sign - w0 * omega * np.sin(omega * t)
            s, y, t = s + dt * ds, y + dt * dy, t + dt
        assert t < bound, (s0, t, bound)


def test_published_bounds_and_parameter_checks():
    # With W = W0 = 0, (5.51) gives T5.4's 15.2 s for the joints with K1 = 0.2 (joints 1, 2, 4).
    published = dataclasses.replace(SIMULATION, k3=tuple(10 * k for k in SIMULATION.k1))
    assert np.allclose(settling_bound(published, 0.0, 0.0)[[0, 1, 3]], 15.2, atol=0.05)
    with pytest.raises(InputError, match="alpha2"):
        dataclasses.replace(SIMULATION, alpha2=1.3)  # the list's other value (docs/deviations.md)
    with pytest.raises(InputError, match="K3 > W"):
        reaching_bound(published, 5.0, 0.0)


def test_closed_loop_on_the_nominal_arm_stays_in_its_funnel(arm):
    model = build_model(arm)
    reference = make_reference(arm, "elbow-flexion")
    law = make_controller("fxt-sta-ppc", model, reference, fixed_time=REAL_TIME)
    plant = Plant(model, PlantSettings.ideal(), arm.torque_min, arm.torque_max)
    q0 = reference.q[0] + np.radians(3.0)  # inside η₀ = 0.1 rad
    log = run_trial(law, plant, reference, q0, 3000, reference.dq[0])
    error = np.abs(log.q - log.q_ref)
    eta = log.signals["eta"]
    assert law.funnel_exits == 0 and np.all(error < eta)
    assert np.all(error[-500:] < REAL_TIME.eta_inf) and not log.diverged


def _wearer_trial(arm, subject, exercise, steps, settings=SIMULATION):
    """The first ``steps`` of ``exercise`` with fxt-sta-ppc on the nominal model and the true
    plant carrying ``subject`` (friction, lag, the drive and the wearer's 10 N push of the
    pipelines' configs): the law and its log."""
    model = build_model(arm)
    limits = "workspace" if exercise == "infinity" else "exercise"
    reference = make_reference(arm, exercise, limits=limits)
    plant_settings = PlantSettings(wearer_force=10.0, current_bandwidth=1e3, torque_slew_share=0.1)
    true = add_wearer(model, arm, subject)
    plant = Plant(true, plant_settings, arm.torque_min, arm.torque_max)
    law = make_controller("fxt-sta-ppc", model, reference, fixed_time=settings)
    log = run_trial(law, plant, reference, reference.q[0], steps, reference.dq[0])
    return law, log


@pytest.mark.parametrize("which", [0, 1], ids=["heaviest", "lightest"])
def test_the_population_extremes_stay_in_their_funnel(arm, which):
    # With the thesis's r⁻¹ on the integral (5.53) the heaviest adult leaves the funnel at 4.3 s
    # of the infinity exercise (the integral cannot follow r·w_u, module docstring).
    law, log = _wearer_trial(arm, extreme_subjects()[which], "infinity", 6000)
    error, eta = np.abs(log.q - log.q_ref), log.signals["eta"]
    assert law.funnel_exits == 0 and not log.diverged
    assert np.all(error < 0.8 * eta)


def _disturbance_rate(arm, subject, exercise, every=5):
    """max over ``exercise`` of |ẇ_u| (5.36) per joint for ``subject``, w_u = M₀⁻¹τ_u along the
    reference with τ_u the wearer's segments, the viscous friction and the wearer's push of
    :func:`_wearer_trial` (not the Coulomb friction's sign flips); ẇ_u by differences over
    ``every`` ms."""
    model = build_model(arm)
    true = add_wearer(model, arm, subject)
    nominal, data, true_data = model.createData(), model.createData(), true.createData()
    limits = "workspace" if exercise == "infinity" else "exercise"
    reference = make_reference(arm, exercise, limits=limits)
    viscous = np.asarray(PlantSettings().viscous)
    forearm = true.getJointId("j5_fps")
    lever = true.inertias[forearm].lever
    w = []
    for k in range(0, len(reference.q), every):
        q, dq, ddq = reference.q[k], reference.dq[k], reference.ddq[k]
        torque = pin.rnea(model, nominal, q, dq, ddq) - pin.rnea(true, true_data, q, dq, ddq)
        pin.computeJointJacobians(true, true_data, q)
        jacobian = pin.getJointJacobian(true, true_data, forearm, pin.LOCAL_WORLD_ALIGNED)
        arm_to_point = true_data.oMi[forearm].rotation @ lever
        at_point = jacobian[:3] - pin.skew(arm_to_point) @ jacobian[3:]
        push = 10.0 * (1 + 0.5 * np.sin(2 * np.pi * 0.3 * k * 1e-3))
        torque += at_point.T @ np.array([0.0, 0.0, push]) - viscous * dq
        w.append(np.linalg.solve(pin.crba(model, data, q), torque))
    return np.abs(np.diff(w, axis=0)).max(0) / (every * 1e-3)


def test_k3_exceeds_the_population_disturbance_rate(arm):
    # Lemma 2 (5.56) needs K₃ > W, |ẇ_u| < W (5.36), over every wearer the population holds; the
    # published 10K₁ misses it on joints 1, 2, 4 and 6 for the heaviest.
    rate = np.max(
        [
            _disturbance_rate(arm, subject, exercise)
            for subject in extreme_subjects()
            for exercise in ("infinity", "elbow-flexion", "pick-and-place")
        ],
        axis=0,
    )
    assert np.all(np.asarray(SIMULATION.k3) > 1.2 * rate), rate
    assert np.any(10 * np.asarray(SIMULATION.k1) < rate)
