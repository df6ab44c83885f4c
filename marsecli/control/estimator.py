"""The controllers' joint state estimate from the encoder: a delay-compensating observer.

The plant's readings (:mod:`marsecli.sim.plant`) are positions quantised by an 18-bit encoder
(one count 2.4·10⁻⁵ rad) and their backward difference, ``delay`` periods old. One count per
period is 0.024 rad/s of velocity: at the 1/Δt-order near-surface gain of an implicit sliding
mode, or through the MPC's K₂, that is a torque jump of several N m every period. A servo
drive's encoder interface does not differentiate raw counts; it estimates velocity with an
observer (R. D. Lorenz and K. W. Van Patten, "High-resolution velocity estimation for
all-digital, AC servo drives", IEEE Transactions on Industry Applications 27(4), 701–705, 1991),
which is what the controllers do here, per joint, on the positions alone:

* model, per joint, with the nominal feedback linearisation (3.58): q̈ = a + d, where a is the
  acceleration the drive delivers of the commanded ν through the drive's lag T_a (known to the
  controller, as its armature is: ȧ = (ν − a)/T_a, a = ν if T_a = 0) and d is everything the
  nominal model misses (wearer, friction, model error), constant between steps; the exact
  zero-order-hold step of x = [q, q̇, a, d] under ν held over the period is x⁺ = F x + G ν;
* a current (filter-form) estimator on the delayed reading y_k = q(t_{k−δ}) (δ = ``delay``),
  ξ⁺ = ξ⁻ + L (y_k − ξ⁻_q), whose error (q, q̇, d) obeys e⁺ = (I − L C) F₃ e⁺; L by
  Ackermann's formula with the three eigenvalues at exp(−2π f_o Δt) (f_o the bandwidth, Hz);
  a is not corrected (it is the known input's response);
* the delay compensated as a Smith predictor does: the corrected ξ⁺ is propagated over the δ
  commands sent since that reading (the nominal model, d held), giving the estimate at t_k;
  then ξ⁻ for the next reading is F ξ⁺ + G ν_{k−δ}.

The observer's d and a are what the sliding laws use to predict where their surface will be
when a command takes effect (:mod:`marsecli.control.sliding`).
"""

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.linalg import expm

from marsecli.control.base import FeedbackLinearisation
from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS

__all__ = [
    "JointObserver",
    "ObserverSettings",
    "drive_start",
    "observed_torque",
    "observer_matrices",
]


@dataclass(frozen=True)
class ObserverSettings:
    """The observer of the module docstring."""

    bandwidth: float = 25.0
    """Hz: the error eigenvalues, all three at exp(−2π f Δt)."""
    delay: int = 1
    """Periods between the sample and the reading the controller receives (the plant's)."""
    actuator_lag: float = 0.003
    """s: the drive's lag from command to delivered torque, as the controller knows it."""

    def __post_init__(self) -> None:
        if self.bandwidth <= 0 or self.delay < 0 or self.actuator_lag < 0:
            raise InputError(
                "observer: bandwidth > 0 (Hz), delay >= 0 (periods) and actuator_lag >= 0 (s)"
            )


def observer_matrices(settings: ObserverSettings, dt: float) -> tuple[NDArray, NDArray, NDArray]:
    """F (4, 4), G (4,) of the zero-order-hold step of [q, q̇, a, d] under ν, and the filter
    gain L (4,) (L_a = 0) placing the eigenvalues of (I − L C) F₃ at exp(−2π f Δt)."""
    lag = settings.actuator_lag
    a = np.zeros((5, 5))  # [q, v, a, d, ν] with ν held
    a[0, 1] = 1.0
    if lag > 0:
        a[1, 2] = a[1, 3] = 1.0
        a[2, 2], a[2, 4] = -1.0 / lag, 1.0 / lag
    else:  # a = ν: q̈ = ν + d, the a row copies ν at the step's end
        a[1, 4] = a[1, 3] = 1.0
    step = expm(a * dt)
    f, g = step[:4, :4], step[:4, 4]
    if lag == 0:
        f[2], g[2] = 0.0, 1.0
    idx = [0, 1, 3]  # the corrected states q, v, d
    f3 = f[np.ix_(idx, idx)]
    c = np.array([1.0, 0.0, 0.0])
    z = np.exp(-2 * np.pi * settings.bandwidth * dt)
    # Ackermann (filter form): L = p(F₃) [C F₃; C F₃²; C F₃³]⁻¹ e₃, p(z) = (z − z₀)³
    eye = np.eye(3)
    poly = (f3 - z * eye) @ (f3 - z * eye) @ (f3 - z * eye)
    obs = np.stack([c @ np.linalg.matrix_power(f3, i) for i in (1, 2, 3)])
    l3 = poly @ np.linalg.solve(obs, np.array([0.0, 0.0, 1.0]))
    gain = np.zeros(4)
    gain[idx] = l3
    return f, g, gain


class JointObserver:
    """Per joint the observer of the module docstring: ``reset(q, v, a)``, then once per period
    ``estimate(y) -> (q̂, q̂̇)`` with the delayed encoder reading y (7,) and, after the
    command, ``record(ν)`` with the acceleration it asks of the nominal model."""

    def __init__(self, settings: ObserverSettings, dt: float) -> None:
        self.settings, self.dt = settings, dt
        self.f, self.g, self.gain = observer_matrices(settings, dt)
        self.prior = np.zeros((N_JOINTS, 4))
        self.now = np.zeros((4, N_JOINTS))  # the estimate at t_k, by rows (q, q̇, a, d)
        self.sent = np.zeros((settings.delay + 1, N_JOINTS))  # ν_{k−δ}, …, ν_{k−1}, then ν_k
        self._fresh = True

    def reset(self, q: NDArray, v: NDArray, a: NDArray) -> None:
        """Start at (q, v) with the delivered acceleration a (the zero torque's, at rest), d = 0,
        as if every earlier command had been a."""
        self.prior[:, 0], self.prior[:, 1], self.prior[:, 2], self.prior[:, 3] = q, v, a, 0.0
        self.sent[:] = a
        self._fresh = False

    @property
    def started(self) -> bool:
        return not self._fresh

    def estimate(self, y: NDArray) -> tuple[NDArray, NDArray]:
        """(q̂, q̂̇) at this period from the reading y (7,), ``delay`` periods old."""
        observe(self.prior, self.now, self.sent, self.f, self.g, self.gain, y)
        return self.now[0], self.now[1]

    @property
    def delivered(self) -> NDArray:
        """â (7,): the acceleration the drive delivers now, nominally (the lag's state)."""
        return self.now[2]

    def record(self, nu: NDArray) -> None:
        """This period's ν (7,); advances the prior to the next reading's sample time."""
        advance(self.prior, self.sent, self.f, self.g, nu)


def observed_torque(
    fl: FeedbackLinearisation,
    observer: JointObserver | None,
    limits: tuple[NDArray, NDArray] | None,
    q: NDArray,
    dq: NDArray,
    nu: NDArray,
    *,
    hold: bool = False,
) -> NDArray:
    """Γ = M₀ν + h₀ (3.58) at the state (q, q̇); the observer, if any, is told the acceleration
    the drive delivers: ν, or where the drive saturates at ``limits`` (min, max), N m, that of
    the saturated torque; with ``hold`` the command is that saturated torque itself."""
    if observer is None and not hold:
        return fl.torque(q, dq, nu)
    mass, bias = fl.terms(q, dq)
    tau = mass @ nu + bias
    if limits is not None:
        lo, hi = limits
        held = np.minimum(np.maximum(tau, lo), hi)  # np.clip's result, without its overhead
        if np.count_nonzero(held != tau):  # the drive saturates: the acceleration it delivers
            if observer is not None:
                observer.record(nu + np.linalg.solve(mass, held - tau))
            return held if hold else tau
    if observer is not None:
        observer.record(nu)
    return tau


def drive_start(fl: FeedbackLinearisation, observer: JointObserver | None, q, dq) -> NDArray:
    """The acceleration the drive delivers at the start (7,): the zero torque's, −M₀⁻¹h₀ (the
    plant starts with its motors off); the observer starts there."""
    mass, bias = fl.terms(q, dq)
    start = -np.linalg.solve(mass, bias)
    if observer is not None:
        observer.reset(q, dq, start)
    return start


@njit(cache=True)
def _step(x, f, g, nu):
    out = np.empty(4)
    for r in range(4):
        acc = g[r] * nu
        for c in range(4):
            acc += f[r, c] * x[c]
        out[r] = acc
    return out


@njit(cache=True)
def observe(prior, now, sent, f, g, gain, y):
    """Correct ``prior`` (7, 4) with the reading y in place, and write into ``now`` (4, 7) its
    prediction over the commands ``sent[:-1]`` (the δ sent since the reading's sample)."""
    joints, delay = prior.shape[0], sent.shape[0] - 1
    for j in range(joints):
        innovation = y[j] - prior[j, 0]
        for r in range(4):
            prior[j, r] += gain[r] * innovation
        x = prior[j].copy()
        for i in range(delay):
            x = _step(x, f, g, sent[i, j])
        now[:, j] = x


@njit(cache=True)
def advance(prior, sent, f, g, nu):
    """Store ν_k, and move ``prior`` (7, 4) on by the oldest command ν_{k−δ}."""
    joints, delay = prior.shape[0], sent.shape[0] - 1
    for j in range(joints):
        sent[delay, j] = nu[j]
        prior[j] = _step(prior[j], f, g, sent[0, j])
        for i in range(delay):
            sent[i, j] = sent[i + 1, j]
