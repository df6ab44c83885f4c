"""Sliding-mode virtual controls on the feedback-linearised arm.

* :class:`SlidingMode` — conventional SMC (Fallaha et al. 2011): surface s = ė + λe, virtual
  control ν = q̈_d − λė − k sign(s) (2.49)–(2.53);
* the same with the exponential reaching law (SMC-ERL, Fallaha et al. 2011): the switching gain
  k/(δ + (1 − δ)e^{−α|s|^p}) of (3.67) replaces k;
* :class:`IntegralSlidingMode` — the ISM of (3.63)–(3.68) with Ξ = [0, I]: the surface integrates
  the nominal closed loop under the outer control, ς = Ξ[e(t) − e(0) − ∫(Az + Bν_outer − ż_d)],
  and ν_ISM = (ΞB)⁻¹[−K(ς) sign(ς)] with the reaching law (3.67).

Gains (T3.5, T4.3) are in rad/s² (they act on accelerations after linearisation).

Discretisation (:data:`DISCRETISATIONS`). The control runs at a fixed period Δt, its command held
over the period. Evaluating sign(s_k) at the sample (``"explicit"``, forward Euler) makes the
discrete loop chatter around the surface with an amplitude ~Δt·k even without a disturbance: a
step −Δt·k·sign(s_k) overshoots a surface closer than Δt·k, and the sign flips every step.
``"implicit"`` (the default) is the backward-Euler discretisation of Acary & Brogliato (2010) and
Huber, Acary & Brogliato (2016): the set-valued sign is evaluated at the *next* sample,
u_k ∈ −k Sgn(s_{k+1}). Per joint the surface moves over one step as
s_{k+1} = s̃_{k+1} + β(u_k + w_k), s̃_{k+1} its prediction without the switching term and w the
matched disturbance, so the inclusion (without w) is solved in closed form by a projection onto
the gain's interval::

    u_k = −k proj_[−1, 1](s̃_{k+1} / (k β)) = −proj_[−k, k](s̃_{k+1} / β).

Far from the surface (|s̃_{k+1}| > kβ) this is −k sign(s̃_{k+1}), the explicit law; within kβ of
it, the input that puts s_{k+1} on the surface. So, with the thesis's gains unchanged, the
surface is reached in finitely many steps and then held — s_k = 0 exactly without a disturbance,
|s_k| ≤ β sup|w| under a matched disturbance |w| < k, instead of a band ~βk.

* SMC, SMC-ERL. With ν = q̈_d − λė + u (the equivalent control (2.52) kept) on the nominal
  q̈ = ν and q̈_d held over the step, the exact zero-order-hold step of e and ė gives
  s_{k+1} = s_k − (λΔt)²/2 ė_k + β u_k with β = Δt(1 + λΔt/2): s̃_{k+1} = s_k − (λΔt)²/2 ė_k.
* ISM. With Ξ = [0, I] and the integral of (3.63) advanced by Δt(ν_outer − q̈_d) per step,
  ė_{k+1} − ė_k = Δt(ν_outer + ν_ISM − q̈_d + ω) gives exactly ς_{k+1} = ς_k + Δt(ν_ISM + ω):
  s̃_{k+1} = ς_k and β = Δt.
* The reaching law's state-dependent gain K(s) of (3.67) is taken semi-implicitly: the gain at
  the sample, K_k = K(s_k), the sign implicit, u_k = −proj_[−K_k, K_k](s̃_{k+1}/β). It is closed
  form, has the same fixed point (s_{k+1} = 0 wherever |s̃_{k+1}| ≤ K_k β, and K_k ≥ k) and never
  crosses the surface from outside (|s̃_{k+1}| − βK_k > 0 there); the fully implicit
  K(s_{k+1}) would only lower, by K(s_k) − K(s_{k+1}), the gain of a step that does not reach it.

The step to the command's effect (``lag``, ``horizon``). Near the surface the one-period step
is the linear feedback u = −s̃/Δt, a one-step cancellation. On a plant whose reading is δ
periods old and whose drive lags by T_a it is not: that loop limit-cycles (about 125 Hz with
the one-period delay alone, 50–60 Hz with the 3 ms lag as well) and the reaching law escalates
its gain towards k/δ. The controller knows its drive as it knows its armature, so the step is
solved instead for the surface at the time H = Δt(1 + δ) + T_a (:func:`effect_horizon`) when
the command shows in the reading, with the acceleration already in flight through the lag
counted: with â the nominal delivered switching acceleration (ȧ = (u − a)/T_a, tracked from the
commands) and c = 1 − e^{−H/T_a}, holding u over H moves the surface by T_a c â + (H − T_a c) u,
so

    s̃ = s̃_{k+1} + T_a c â_k,  β = H − T_a c  (SMC: + ½λΔt²),  u_k = −proj_[−K, K](s̃/β),

the same projection, closed form, with finite-time reaching (|s̃| > Kβ gives the explicit
law) and a near-surface gain 1/β ≈ 390/s instead of 1/Δt for the 5 ms of the trial plant: a
well-damped loop (the linearised eigenvalues within 0.71 with the delay predicted, 0.80 with
it not) that holds |s| within about H·sup|w|. The ISM's nominal loop (3.63) integrates the
outer control through the same lag (its ZOH step), so ς measures the disturbance only. With T_a
= 0 and δ = 0 this is exactly the one-period step above. This extends the implicit
discretisation to a known input delay as a Smith predictor does (the velocity and position the
law sees are the observer's prediction to the present, :mod:`marsecli.control.estimator`);
Acary, Brogliato & Orlov (2012) combine the implicit law with a state observer, not with a
delay. Whatever the nominal prediction misses (the model error, the wearer) acts as w.

References: V. Acary and B. Brogliato, "Implicit Euler numerical scheme and chattering-free
implementation of sliding mode systems", Systems & Control Letters 59(5), 284–293, 2010;
O. Huber, V. Acary and B. Brogliato, "Lyapunov stability and performance analysis of the
implicit discrete sliding mode control", IEEE Transactions on Automatic Control 61(10),
3016–3030, 2016; V. Acary, B. Brogliato and Y. Orlov, "Chattering-free digital sliding-mode
control with state observer and disturbance rejection", IEEE Transactions on Automatic Control
57(5), 1087–1101, 2012; O. J. M. Smith, "Closer control of loops with dead time", Chemical
Engineering Progress 53(5), 217–219, 1957.
"""

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numba import njit
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS
from marsecli.settings import bounded

__all__ = [
    "DISCRETISATIONS",
    "ErlGains",
    "IntegralSlidingMode",
    "SlidingMode",
    "check_discretisation",
    "constant_gain",
    "effect_horizon",
    "ism",
    "ism_delivered",
    "reaching_gain",
    "smc",
]

#: How the switching terms are discretised (module docstring): forward or backward Euler.
DISCRETISATIONS = ("explicit", "implicit")


@dataclass(frozen=True)
class ErlGains:
    """k (rad/s²), δ ∈ [0, 1], α > 0 and p > 0 of the exponential reaching law (3.67), per joint."""

    k: tuple[float, ...] = bounded(max=1e6)
    delta: tuple[float, ...] = (0.1,) * N_JOINTS
    alpha: tuple[float, ...] = bounded((20.0,) * N_JOINTS, max=1e6)
    p: tuple[float, ...] = bounded((1.0,) * N_JOINTS, max=100.0)

    def __post_init__(self) -> None:
        arrays = [np.asarray(x, float) for x in (self.k, self.delta, self.alpha, self.p)]
        if any(a.shape != (N_JOINTS,) for a in arrays):
            raise InputError(f"reaching-law gains need {N_JOINTS} values each")
        k, delta, alpha, p = arrays
        if (
            np.any(k <= 0)
            or np.any((delta < 0) | (delta > 1))
            or np.any(alpha <= 0)
            or np.any(p <= 0)
        ):
            raise InputError("reaching law (3.67) needs k > 0, 0 <= delta <= 1, alpha > 0, p > 0")

    @cached_property
    def table(self) -> NDArray:
        """k, δ, α and p as the rows of one array (4, 7)."""
        return np.array([self.k, self.delta, self.alpha, self.p], float)


def reaching_gain(gains: ErlGains, s: NDArray) -> NDArray:
    """K(s) of (3.67), per joint."""
    s, table = np.asarray(s, float), gains.table
    return np.array([_gain(s[i], table, i) for i in range(s.size)])


def constant_gain(k: NDArray) -> NDArray:
    """A reaching-law table (4, n) whose K(s) = k for every s (δ = 1): the conventional SMC."""
    k = np.asarray(k, float)
    return np.stack([k, np.ones_like(k), np.ones_like(k), np.ones_like(k)])


def check_discretisation(name: str) -> bool:
    """True for ``"implicit"``, False for ``"explicit"``; any other name is refused."""
    if name not in DISCRETISATIONS:
        raise InputError(
            f"discretisation must be one of {', '.join(DISCRETISATIONS)}, not '{name}'"
        )
    return name == "implicit"


@njit(cache=True)
def smc(e, de, ddq_d, lam, gains, dt, implicit, delivered, lag, horizon):
    """ν and s of the SMC (2.49)–(2.53), gain K(s) from the table ``gains`` (4, n) of (3.67)
    (:func:`constant_gain` for the conventional law), explicit or implicit (module docstring).
    ``delivered`` (n,) is the nominal acceleration the drive delivers now, advanced in place
    with ν through the lag ``lag`` (s); the implicit step looks ``horizon`` (s) ahead."""
    n = e.size
    nu, s = np.empty(n), np.empty(n)
    for i in range(n):
        s[i] = de[i] + lam[i] * e[i]
        gain = _gain(s[i], gains, i)
        nu_eq = ddq_d[i] - lam[i] * de[i]
        if implicit:  # s̃ and β of the step to the command's effect (module docstring)
            h = lam[i] * dt
            inflight, beta = _lag_terms(lag, horizon)
            prediction = s[i] - 0.5 * h * h * de[i] + inflight * (delivered[i] - nu_eq)
            u = _project(prediction, beta + 0.5 * h * dt, gain)
        else:
            u = -gain * np.sign(s[i])
        nu[i] = nu_eq + u
        delivered[i] = _lagged(delivered[i], nu[i], lag, dt)
    return nu, s


@njit(cache=True)
def ism(de, state, nu_outer, ddq_d, dt, gains, implicit, lag, horizon):
    """ς and ν_ISM of :meth:`IntegralSlidingMode.nu` from the surface's ``state`` (4, n): ė(0),
    the integral, and the nominal delivered accelerations of the ISM's and of the outer
    control's commands (the lag ``lag``, s); the integral and the outer one advance in place,
    the ISM's by :func:`ism_delivered` once its command is known. ``gains`` is
    :attr:`ErlGains.table`; explicit or implicit (the step to ``horizon``, s, ahead: s̃ = ς_k +
    T_a c â_ISM, β = H − T_a c; without a lag ς_{k+1} = ς_k + Δt ν_ISM, s̃ = ς_k, β = Δt)."""
    n = de.size
    nu, sigma = np.empty(n), np.empty(n)
    inflight, beta = _lag_terms(lag, horizon)
    for i in range(n):
        sigma[i] = de[i] - state[0, i] - state[1, i]
        gain = _gain(sigma[i], gains, i)
        # (ΞB)⁻¹ = I (3.68)
        if implicit:
            nu[i] = _project(sigma[i] + inflight * state[2, i], beta, gain)
        else:
            nu[i] = -gain * np.sign(sigma[i])
        # (3.63)'s integral of the nominal loop, the outer command through the drive's lag
        state[1, i] += _lag_integral(state[3, i], nu_outer[i], lag, dt) - dt * ddq_d[i]
        state[3, i] = _lagged(state[3, i], nu_outer[i], lag, dt)
    return nu, sigma


@njit(cache=True)
def ism_delivered(state, nu_ism, lag, dt):
    """Advance the ISM's nominal delivered acceleration (``state`` row 2) by the applied ν_ISM."""
    for i in range(nu_ism.size):
        state[2, i] = _lagged(state[2, i], nu_ism[i], lag, dt)


@dataclass
class SlidingMode:
    """Conventional SMC (``erl=None``) or SMC-ERL at the period ``dt`` (s), explicit or
    implicit; ``nu(e, de, ddq_d)`` is the virtual control."""

    lam: NDArray
    k: NDArray
    erl: ErlGains | None = None
    dt: float = 1e-3
    discretisation: str = "implicit"
    lag: float = 0.0
    """s: the drive's lag as the controller knows it (0: none)."""
    horizon: float | None = None
    """s: how far ahead the implicit step looks (:func:`effect_horizon`; Δt without a lag)."""
    gains: NDArray = field(init=False, repr=False)
    implicit: bool = field(init=False, repr=False)
    delivered: NDArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.implicit = check_discretisation(self.discretisation)
        self.lam = np.asarray(self.lam, float)
        self.gains = constant_gain(self.k) if self.erl is None else self.erl.table
        self.horizon = self.dt if self.horizon is None else self.horizon
        self.delivered = np.zeros(self.lam.size)

    def reset(self, delivered: NDArray) -> None:
        """Start with the drive delivering ``delivered`` (rad/s², the zero torque's at rest)."""
        self.delivered[:] = delivered

    def nu(self, e: NDArray, de: NDArray, ddq_d: NDArray) -> tuple[NDArray, NDArray]:
        return smc(
            e,
            de,
            ddq_d,
            self.lam,
            self.gains,
            self.dt,
            self.implicit,
            self.delivered,
            self.lag,
            self.horizon,
        )


class IntegralSlidingMode:
    """The ISM of (3.63)–(3.68) with Ξ = [0, I]; call ``reset(de0)``, then ``nu(de, nu_outer,
    ddq_d)`` with ``de`` the velocity error ė (Ξ picks it from e = [e, ė]). Its memory is
    ``state`` (2, 7): ė(0) and the integral of the nominal closed loop."""

    def __init__(
        self,
        gains: ErlGains,
        dt: float,
        discretisation: str = "implicit",
        lag: float = 0.0,
        horizon: float | None = None,
    ) -> None:
        self.gains, self.dt = gains, dt
        self.discretisation = discretisation
        self.implicit = check_discretisation(discretisation)
        self.lag = lag
        self.horizon = dt if horizon is None else horizon
        self.state = np.zeros((4, N_JOINTS))

    def reset(self, de0: NDArray, delivered: NDArray | None = None) -> None:
        """Start with ς(0) = 0: the surface measures departure from the nominal closed loop;
        the drive delivering ``delivered`` of the outer control (0 if not given)."""
        self.state[0] = de0
        self.state[1] = self.state[2] = 0.0
        self.state[3] = 0.0 if delivered is None else delivered

    def nu(self, de: NDArray, nu_outer: NDArray, ddq_d: NDArray) -> tuple[NDArray, NDArray]:
        """ν_ISM and ς at this step; the integral advances with this step's outer control.

        With Ξ = [0, I], Ξ(Az + Bν − ż_d) = ν − q̈_d, so ς = ė − ė(0) − ∫(ν_outer − q̈_d).
        """
        nu, sigma = ism(
            de,
            self.state,
            nu_outer,
            ddq_d,
            self.dt,
            self.gains.table,
            self.implicit,
            self.lag,
            self.horizon,
        )
        ism_delivered(self.state, nu, self.lag, self.dt)
        return nu, sigma


@njit(cache=True)
def _gain(s, gains, i):
    """K(s) of (3.67) for joint i of the table (4, n): k/(δ + (1 − δ)e^{−α|s|^p})."""
    delta = gains[1, i]
    return gains[0, i] / (delta + (1 - delta) * np.exp(-gains[2, i] * abs(s) ** gains[3, i]))


@njit(cache=True)
def _project(prediction, beta, gain):
    """The implicit switching input u ∈ −gain Sgn(prediction + βu): −proj_[−gain, gain](s̃/β)."""
    return -min(max(prediction / beta, -gain), gain)


def effect_horizon(dt: float, delay: int, lag: float) -> float:
    """H = Δt (1 + δ) + T_a (s): from a command to its effect as the delayed reading shows it
    (one period held, δ periods of reading delay, the drive's lag)."""
    return dt * (1 + delay) + lag


@njit(cache=True)
def _lag_terms(lag, horizon):
    """T_a c and β = H − T_a c, c = 1 − e^{−H/T_a}: the surface's move over H from the
    acceleration already in flight (per unit of it) and from a command held over H."""
    if lag == 0.0:
        return 0.0, horizon
    inflight = lag * (1.0 - np.exp(-horizon / lag))
    return inflight, horizon - inflight


@njit(cache=True)
def _lagged(a, nu, lag, dt):
    """The lag's state after one step of ν from a (exact zero-order hold)."""
    if lag == 0.0:
        return nu
    phi = np.exp(-dt / lag)
    return phi * a + (1.0 - phi) * nu


@njit(cache=True)
def _lag_integral(a, nu, lag, dt):
    """∫ over one step of the lag's output from a under ν held: T_a(1 − φ)a + (Δt − T_a(1 − φ))ν."""
    if lag == 0.0:
        return dt * nu
    share = lag * (1.0 - np.exp(-dt / lag))
    return share * a + (dt - share) * nu
