"""Implicit (backward-Euler) against explicit discretisation of the switching terms, on the
scalar double integrator they are derived for (marsecli.control.sliding's docstring): the
implicit law reaches its surface in finitely many steps and then holds it — exactly without a
disturbance, within Δt·sup|w| under a matched one below the gain — where the explicit law
chatters with an amplitude ~Δt·gain; far from the surface both laws are the same."""

import numpy as np
import pytest
from numpy.typing import NDArray

from marsecli.control.catalogue import make_controller
from marsecli.control.controllers import ControlSettings
from marsecli.control.sliding import (
    ErlGains,
    IntegralSlidingMode,
    SlidingMode,
    check_discretisation,
    effect_horizon,
)
from marsecli.errors import InputError

DT = 1e-3
LAM, K = 20.0, 50.0  # 1/s, rad/s²
W = 10.0  # the matched disturbance's bound, a fifth of the gain (rad/s²)
ERL = ErlGains(k=(K,) * 7)


def _disturbance(k: int, bound: float) -> float:
    return bound * np.sin(2 * np.pi * 2.0 * k * DT)


def _smc_run(discretisation: str, erl: ErlGains | None, w: float, steps: int = 1500):
    """s_k of the SMC on q̈ = ν + w (scalar, stepped exactly with ν and w held over Δt), from
    an error of 0.2 rad, 1 rad/s; the reference q_d = 0."""
    law = SlidingMode(np.full(7, LAM), np.full(7, K), erl, DT, discretisation)
    e, de, s = 0.2, 1.0, []
    zero = np.zeros(7)
    for k in range(steps):
        nu, sk = law.nu(np.full(7, e), np.full(7, de), zero)
        s.append(sk[0])
        a = nu[0] + _disturbance(k, w)
        e, de = e + DT * de + 0.5 * DT * DT * a, de + DT * a
    return np.array(s)


def _ism_run(discretisation: str, w: float, steps: int = 1500):
    """ς_k of the ISM on q̈ = ν_outer + ν_ISM + w under a PD outer control, started with a
    velocity kick of 0.5 rad/s after its reset (ς_0 = 0.5 rad/s)."""
    ism = IntegralSlidingMode(ERL, DT, discretisation)
    z = np.zeros(2)
    ism.reset(np.zeros(7))
    z[1] = 0.5
    sigma = []
    for k in range(steps):
        nu_outer = -25.0 * z[0] - 10.0 * z[1]
        nu_ism, sg = ism.nu(np.full(7, z[1]), np.full(7, nu_outer), np.zeros(7))
        sigma.append(sg[0])
        a = nu_outer + nu_ism[0] + _disturbance(k, w)
        z = np.array([z[0] + DT * z[1] + 0.5 * DT * DT * a, z[1] + DT * a])
    return np.array(sigma)


def _beta(lam: float) -> float:
    return DT * (1 + 0.5 * lam * DT)


def _reached(s: NDArray, band: float) -> int:
    """The first step from which |s| stays within ``band``."""
    outside = np.flatnonzero(np.abs(s) > band)
    return int(outside[-1] + 1) if outside.size else 0


CASES = [
    ("smc", lambda d, w: _smc_run(d, None, w), _beta(LAM)),
    ("smc-erl", lambda d, w: _smc_run(d, ERL, w), _beta(LAM)),
    ("ism", _ism_run, DT),
]


@pytest.mark.parametrize(("name", "run", "beta"), CASES, ids=[c[0] for c in CASES])
def test_implicit_reaches_the_surface_in_finite_steps_and_holds_it_exactly(name, run, beta):
    s = run("implicit", 0.0)
    reached = _reached(s, 1e-12)
    assert 0 < reached < 500  # finitely many steps from the initial error
    assert np.all(s[reached:] == pytest.approx(0.0, abs=1e-12))
    # before, it approached at the gain's rate at least (K(s) >= k): no crossing, no chatter
    assert np.all(np.sign(s[:reached]) == np.sign(s[0]))


@pytest.mark.parametrize(("name", "run", "beta"), CASES, ids=[c[0] for c in CASES])
def test_explicit_law_chatters_by_about_dt_times_the_gain(name, run, beta):
    s = run("explicit", 0.0)[-500:]
    assert np.abs(s).max() > 0.5 * beta * K  # the band the forward-Euler sign keeps
    assert np.mean(np.diff(np.sign(s)) != 0) > 0.3  # switching at every other step or more


@pytest.mark.parametrize(("name", "run", "beta"), CASES, ids=[c[0] for c in CASES])
def test_implicit_keeps_a_matched_disturbance_within_dt_times_its_bound(name, run, beta):
    s = run("implicit", W)
    tail = np.abs(s[500:])
    assert tail.max() <= beta * W * (1 + 1e-9)  # |s_{k+1}| = β|w_k| once on the surface
    assert tail.max() > 0.5 * beta * W  # the bound is attained: the test can see w
    explicit = np.abs(run("explicit", W)[500:]).max()
    assert explicit > 0.5 * beta * K > 1.5 * tail.max()


def test_the_laws_agree_far_from_the_surface():
    rng = np.random.default_rng(3)
    count = np.zeros(2, int)  # joints far from and near the surface
    lam = np.asarray([32.0, 26.0, 13.0, 38.0, 13.0, 5.0, 4.0])
    for erl in (None, ErlGains(k=(145.0, 155.0, 160.0, 45.0, 180.0, 55.0, 30.0))):
        k = np.asarray([600.0, 600.0, 600.0, 200.0, 800.0, 200.0, 100.0])
        laws = [SlidingMode(lam, k, erl, DT, d) for d in ("explicit", "implicit")]
        for _ in range(50):
            e, de, ddq = rng.normal(0, 0.5, 7), rng.normal(0, 5.0, 7), rng.normal(0, 2.0, 7)
            s = de + lam * e
            far = np.abs(s) > 2 * (10 if erl else 1) * k * DT  # beyond K(s)·β for any s
            count += far.sum(), (~far).sum()
            (nu_x, s_x), (nu_i, s_i) = (law.nu(e, de, ddq) for law in laws)
            np.testing.assert_array_equal(s_x, s_i)
            np.testing.assert_allclose(nu_i[far], nu_x[far], rtol=1e-12)
            assert np.all(np.abs(nu_i - (ddq - lam * de)) <= np.abs(nu_x - (ddq - lam * de)))
    assert np.all(count > 50)
    isms = [IntegralSlidingMode(ERL, DT, d) for d in ("explicit", "implicit")]
    for ism in isms:
        ism.reset(np.zeros(7))
    de = np.array([-2.0, -1.5, -1.0, 0.8, 1.0, 1.5, 2.0])  # |ς| > K(ς)Δt <= 10 kΔt = 0.5
    (v_x, _), (v_i, _) = (ism.nu(de, np.zeros(7), np.zeros(7)) for ism in isms)
    np.testing.assert_allclose(v_i, v_x, rtol=1e-12)


def test_the_setting_is_checked_and_reaches_the_controllers(arm):
    from marsecli.robot.model import build_model
    from marsecli.sim.references import make_reference

    with pytest.raises(InputError, match="explicit, implicit"):
        check_discretisation("backward")
    with pytest.raises(InputError, match="explicit, implicit"):
        ControlSettings(discretisation="Implicit")
    model, reference = build_model(arm), make_reference(arm, "elbow-flexion")
    for d in ("explicit", "implicit"):
        law = make_controller("smc-erl", model, reference, control=ControlSettings(d))
        assert law.law.implicit == (d == "implicit") and law.law.dt == reference.dt
    assert make_controller("smc", model, reference).law.implicit  # the default


def _lagged_ism_run(horizon: float | None, lag_known: float, delay: int, steps: int = 3000):
    """ς_k and ν_ISM of the ISM on a joint whose drive lags (T_a = 3 ms) and whose reading is
    ``delay`` periods old, under the PD outer control and a slow matched disturbance (2 rad/s²,
    0.5 Hz); the exact lagged plant is stepped by zero-order hold."""
    lag = 0.003
    phi = np.exp(-DT / lag)
    ism = IntegralSlidingMode(ERL, DT, "implicit", lag_known, horizon)
    ism.reset(np.zeros(7))
    x = np.zeros(3)  # e, ė, delivered acceleration
    history = [x.copy()] * (delay + 1)
    sigma, nus = [], []
    for k in range(steps):
        seen = history[0]
        nu_outer = -25.0 * seen[0] - 10.0 * seen[1]
        nu_ism, sg = ism.nu(np.full(7, seen[1]), np.full(7, nu_outer), np.zeros(7))
        sigma.append(sg[0])
        nus.append(nu_ism[0])
        nu, w = nu_outer + nu_ism[0], 2.0 * np.sin(2 * np.pi * 0.5 * k * DT)
        share = lag * (1 - phi)  # ∫ of the lag's output over the step, per unit of a and ν
        dv = share * x[2] + (DT - share) * nu + DT * w
        dq = DT * x[1] + lag * (DT - share) * x[2] + (0.5 * DT**2 - lag * (DT - share)) * nu
        x = np.array([x[0] + dq + 0.5 * DT**2 * w, x[1] + dv, phi * x[2] + (1 - phi) * nu])
        history = [*history[1:], x.copy()]
    return np.array(sigma), np.array(nus)


def test_through_lag_and_delay_one_period_limit_cycles_the_step_to_the_effect_settles():
    """Near the surface the implicit law is the linear feedback ς̃/β: with β = Δt (one period)
    it limit-cycles through the drive's lag and the reading's delay; solved for the surface when
    the command shows (H = Δt(1 + δ) + T_a, the in-flight acceleration counted) it settles, with
    |ς| within a few Δt·(disturbance) and ν_ISM as smooth as the disturbance."""
    horizon = effect_horizon(DT, 1, 0.003)
    assert horizon == pytest.approx(0.005)
    one_period, nu_one = _lagged_ism_run(None, 0.0, 1)
    effect, nu_effect = _lagged_ism_run(horizon, 0.003, 1)
    tail = slice(1000, None)
    steps_one = np.abs(np.diff(nu_one[tail]))
    steps_effect = np.abs(np.diff(nu_effect[tail]))
    # a limit cycle of about 7 periods (~140 Hz) across the escalated gain (up to k/δ = 200)
    assert steps_one.max() > 100.0 and np.abs(one_period[tail]).max() > 0.5
    assert np.mean(np.diff(np.sign(one_period[tail])) != 0) > 0.1
    assert steps_effect.max() < 0.05  # 2 rad/s² at 0.5 Hz moves by 6 mrad/s² per period
    assert np.abs(effect[tail]).max() < 1.5 * horizon * 2.0  # ~H·sup|w|, as Δt·sup|w| above


def test_without_a_lag_or_delay_the_step_is_the_one_period_step():
    assert ControlSettings().horizon(DT) == DT  # made without a plant: no delay, no lag
    assert ControlSettings(velocity="encoder").observer(DT) is None
    settings = ControlSettings(velocity="observer", reading_delay=1, drive_lag=0.003)
    assert settings.horizon(DT) == pytest.approx(0.005)
    assert ControlSettings().knowing(1, 0.003) == settings  # the plant's, unless given
    assert settings.knowing(2, 0.01) == settings
    assert ControlSettings(reading_delay=0).knowing(1, 0.003).horizon(DT) == pytest.approx(0.004)
    assert ControlSettings(implicit_horizon=0.01).horizon(DT) == 0.01
    with pytest.raises(InputError, match="velocity must be one of encoder, observer"):
        ControlSettings(velocity="kalman")
    a, b = _ism_run("implicit", W), _lagged_ism_default(W)
    np.testing.assert_array_equal(a, b)


def _lagged_ism_default(w: float) -> NDArray:
    """_ism_run's implicit ISM built with lag 0 and the horizon Δt given explicitly."""
    ism = IntegralSlidingMode(ERL, DT, "implicit", 0.0, DT)
    z = np.zeros(2)
    ism.reset(np.zeros(7))
    z[1] = 0.5
    sigma = []
    for k in range(1500):
        nu_outer = -25.0 * z[0] - 10.0 * z[1]
        nu_ism, sg = ism.nu(np.full(7, z[1]), np.full(7, nu_outer), np.zeros(7))
        sigma.append(sg[0])
        a = nu_outer + nu_ism[0] + _disturbance(k, w)
        z = np.array([z[0] + DT * z[1] + 0.5 * DT * DT * a, z[1] + DT * a])
    return np.array(sigma)
