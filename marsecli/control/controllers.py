"""The controllers a trial can run, each built from (nominal model, settings) and implementing
:class:`~marsecli.control.protocol.Controller`: ``reset(steps)`` before a trial and
``step(k, q, dq) -> τ`` once per period; the signals each logs per step (:class:`SignalLog`)
are read back with ``signals(steps)``. :mod:`marsecli.control.catalogue` builds them by name.

Here: :class:`SlidingModeController` (``smc``, conventional SMC, T3.5 gains; ``smc-erl``, SMC
with the exponential reaching law, T4.3 gains) and :class:`MpcController` (the robust MPC
(3.76)–(3.82), alone or plus the ISM (3.61)–(3.68), T3.5 gains; the learning-based MPC
(4.34)–(4.40) with a trained GP disturbance model, alone or plus the ISM (4.11)–(4.16) with the
T4.3 gains), both on the feedback-linearised nominal model (3.58); the fixed-time law
``fxt-sta-ppc`` is :mod:`~marsecli.control.fixed_time`'s.

The switching terms of ``smc``, ``smc-erl`` and the ISM are discretised implicitly by default
(backward Euler, Acary & Brogliato 2010: chattering-free at the thesis's gains) or explicitly
(the sign at the sample), by :class:`ControlSettings` (a trial config's ``[control]`` section);
the equations are in :mod:`marsecli.control.sliding`.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from marsecli.control.base import FeedbackLinearisation, Reference, SignalLog
from marsecli.control.estimator import JointObserver, ObserverSettings, drive_start, observed_torque
from marsecli.control.mpc import MpcProblem, TubeMpc
from marsecli.control.mpc.ism_step import IsmLaw, IsmStep, ism_command
from marsecli.control.protocol import Controller, MpcStatus, WithoutSolver
from marsecli.control.sliding import (
    ErlGains,
    IntegralSlidingMode,
    SlidingMode,
    check_discretisation,
    effect_horizon,
)
from marsecli.disturbance.model import DisturbanceGP
from marsecli.disturbance.prediction import LearnedPrediction
from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS
from marsecli.settings import bounded

__all__ = [
    "ControlSettings",
    "MpcController",
    "SlidingModeController",
    "SmcSettings",
]

#: λ of the SMC surfaces (T3.5, T4.3), 1/s.
LAMBDA = (32.0, 26.0, 13.0, 38.0, 13.0, 5.0, 4.0)


@dataclass(frozen=True)
class ControlSettings:
    """The ``[control]`` section of a trial config: settings shared by the controllers."""

    discretisation: str = "implicit"
    """How the switching terms of smc, smc-erl and the ISM are discretised: ``"implicit"``
    (backward Euler, the sign at the next sample, solved as a projection onto the gain's
    interval) or ``"explicit"`` (forward Euler, the sign at the sample), as
    :mod:`marsecli.control.sliding` derives; the gains are the same."""

    velocity: str = "observer"
    """Where the controllers' state comes from: ``"observer"`` (the default), the
    delay-compensating velocity observer on the encoder's positions
    (:mod:`marsecli.control.estimator`), or ``"encoder"``, the plant's readings as they come
    (delayed positions and their backward difference)."""
    observer_bandwidth: float = bounded(15.0, above=0.0, max=500.0)
    """Hz: the observer's error eigenvalues (all three at exp(−2π f Δt)); 15 Hz, four times the
    MPC's fastest closed loop, keeps the encoder's quantisation out of the torque
    (``pipelines/chapter3.toml`` gives the measurements)."""
    reading_delay: int | None = bounded(None, min=0, max=1000)
    """Periods between a sample and its reading, as the controller knows it: the observer
    predicts over them and the implicit step's horizon includes them. None (the default): the
    plant's ``delay``, filled in by :meth:`knowing` where a trial meets its plant."""
    drive_lag: float | None = bounded(None, min=0.0, max=1.0)
    """s: the drive's lag from command to torque, as the controller knows it: the observer's
    model, the ISM's nominal loop (3.63) and the implicit step's horizon include it
    (:mod:`marsecli.control.sliding`). None (the default): the plant's ``actuator_lag``
    (:meth:`knowing`). With 0 and ``reading_delay`` 0 the implicit step is Acary & Brogliato's
    one-period step."""
    implicit_horizon: float = bounded(0.0, min=0.0, max=1.0)
    """s: the implicit step's horizon H if > 0; 0 (default) takes the time from a command to
    its effect in the reading, Δt (1 + ``reading_delay``) + ``drive_lag``."""

    def __post_init__(self) -> None:
        check_discretisation(self.discretisation)
        if self.velocity not in VELOCITY_SOURCES:
            raise InputError(
                f"control: velocity must be one of {', '.join(VELOCITY_SOURCES)}, "
                f"not '{self.velocity}'"
            )
        ObserverSettings(self.observer_bandwidth, self.delay, self.lag)
        if self.implicit_horizon < 0:
            raise InputError("control: implicit_horizon must be >= 0 s (0: the default)")

    def knowing(self, delay: int, lag: float) -> "ControlSettings":
        """These settings with the reading delay and the drive lag not given taken from the
        plant the controller runs on (its ``delay``, periods, and ``actuator_lag``, s)."""
        return dataclasses.replace(
            self,
            reading_delay=delay if self.reading_delay is None else self.reading_delay,
            drive_lag=lag if self.drive_lag is None else self.drive_lag,
        )

    @property
    def delay(self) -> int:
        """The reading delay the controller assumes (periods; 0 if not known, no plant)."""
        return self.reading_delay or 0

    @property
    def lag(self) -> float:
        """The drive lag the controller assumes (s; 0 if not known, no plant)."""
        return self.drive_lag or 0.0

    def horizon(self, dt: float) -> float:
        """The implicit step's horizon (s): :func:`~marsecli.control.sliding.effect_horizon`."""
        if self.implicit_horizon > 0:
            return self.implicit_horizon
        return effect_horizon(dt, self.delay, self.lag)

    def observer(self, dt: float) -> JointObserver | None:
        """The velocity observer these settings ask for, or None (the encoder's readings)."""
        if self.velocity != "observer":
            return None
        return JointObserver(ObserverSettings(self.observer_bandwidth, self.delay, self.lag), dt)


#: Where the controllers' joint velocities come from (:class:`ControlSettings`).
VELOCITY_SOURCES = ("encoder", "observer")


@dataclass(frozen=True)
class SmcSettings:
    """Surface slopes λ (1/s) and switching gains k (rad/s²); ``erl`` adds the reaching law;
    ``discretisation`` as :class:`ControlSettings`."""

    lam: tuple[float, ...] = LAMBDA
    k: tuple[float, ...] = (600.0, 600.0, 600.0, 200.0, 800.0, 200.0, 100.0)
    erl: ErlGains | None = None
    discretisation: str = "implicit"
    control: ControlSettings = ControlSettings()
    """The drive as the controller knows it and the velocity source."""


@dataclass
class SlidingModeController(SignalLog, WithoutSolver, Controller):
    """Γ = M₀ν + h₀ with ν from a sliding surface on the tracking error; logs ν and s."""

    model: pin.Model
    settings: SmcSettings
    reference: Reference
    torque_limits: tuple[NDArray, NDArray] | None = None
    """(min, max), N m: what the drive saturates at; the command is held within them (the start
    from rest with the motors off asks for more through the drive's lag), and the observer is
    told the acceleration of the held torque."""

    names = ("nu", "sigma")
    funnel_exits = 0

    def __post_init__(self) -> None:
        self.fl = FeedbackLinearisation(self.model)
        dt, control = self.reference.dt, self.settings.control
        self.law = SlidingMode(
            np.asarray(self.settings.lam, float),
            np.asarray(self.settings.k, float),
            self.settings.erl,
            dt,
            self.settings.discretisation,
            control.lag,
            control.horizon(dt),
        )
        self.observer = control.observer(dt)

    def reset(self, steps: int) -> None:
        """Room for ``steps`` logged steps; the drive's nominal state and the observer start
        at the first step."""
        self._started = False
        self._record(steps)

    def step(self, k: int, q: NDArray, dq: NDArray) -> NDArray:
        """The torque command at step ``k``."""
        if not self._started:
            start = drive_start(self.fl, self.observer, q, dq)
            self.law.reset(start)
            self._started = True
        if self.observer is not None:
            q, dq = self.observer.estimate(q)
        q_d, dq_d, ddq_d = self.reference.at(k)
        nu, s = self.law.nu(q - q_d, dq - dq_d, ddq_d)
        row = self.log[k]
        row[0], row[1] = nu, s
        return observed_torque(self.fl, self.observer, self.torque_limits, q, dq, nu, hold=True)


#: The MPC's solution status and its logged code by the solver's word.
_STATUS = {status.name.lower(): (status, int(status)) for status in MpcStatus}

#: ISM gains of the proposed controllers, k with δ = 0.1, α = 20, p = 1: chapter 3's (T3.5) for
#: ``mpc-ism``, chapter 4's (T4.3) for ``lbmpc-ism``.
ISM_GAINS = ErlGains(k=(20.0, 25.0, 25.0, 15.0, 50.0, 45.0, 35.0))
ISM_GAINS_CH4 = ErlGains(k=(30.0, 30.0, 30.0, 10.0, 40.0, 10.0, 5.0))


@dataclass
class MpcController(SignalLog, Controller):
    """ν = v_mpc (+ ν_ISM): the first input of the MPC (3.82), plus the ISM (3.68) if enabled.

    Dual mode: outside the feasible region (no plan reaches Ω_α, certified) the MPC is solved
    without its terminal constraint, counted in ``relaxed`` (the thesis's remedy for such states,
    §3.5.5); if a solve fails the terminal controller K ē, saturated to the input box, is applied
    and counted in ``fallbacks``. Both are logged per step in ``mpc_status`` (codes
    :data:`MPC_STATUS`), with v_mpc, ν and, with the ISM, ν_ISM and ς; ``status`` holds the
    last step's code (what a safety supervisor watches).

    Torque limits. The MPC's input box keeps M₀v_mpc + h₀ within the torque limits over the
    exercise workspace (:func:`~marsecli.control.terminal.virtual_input_box`); the ISM's share
    is limited joint by joint to the acceleration the torque left at this state can deliver
    before M₀ is applied (:func:`~marsecli.control.mpc.ism_step.share_torque`), so the command never
    leaves the limits and no joint's saturation leaks into its neighbours through M₀'s
    coupling terms. What is cut acts on that joint's own surface as disturbance; (3.63) still
    integrates v_mpc only.
    """

    model: pin.Model
    problem: MpcProblem
    reference: Reference
    torque_limits: tuple[NDArray, NDArray]
    ism: ErlGains | None = None
    disturbance: DisturbanceGP | None = None
    cautious: float = 0.0
    discretisation: str = "implicit"
    control: ControlSettings = ControlSettings()
    built: TubeMpc | None = None
    """The MPC of ``problem`` already built (a sweep's worker builds it once); None: build it."""

    mpc_status = MpcStatus.OPTIMAL
    fallbacks = relaxed = funnel_exits = 0

    def __post_init__(self) -> None:
        self.fl = FeedbackLinearisation(self.model)
        dt = self.reference.dt
        self.observer = self.control.observer(dt)
        self._lag, self._horizon = self.control.lag, self.control.horizon(dt)
        learned = self.disturbance is not None
        self.mpc = self.built or TubeMpc(self.problem, learned=learned)
        if self.mpc.problem is not self.problem or self.mpc.learned != learned:
            raise ValueError("the MPC given was built for another problem")
        self.learned = (
            None
            if self.disturbance is None
            else LearnedPrediction(self.disturbance, self.problem.horizon, self.problem.dt)
        )
        self.sliding = (
            None
            if self.ism is None
            else IntegralSlidingMode(self.ism, dt, self.discretisation, self._lag, self._horizon)
        )
        n = self.problem.horizon
        self._rates = np.stack([self.reference.dq, self.reference.ddq], 1)  # (T, 2, 7), the ISM's
        z = np.stack([self.reference.q, self.reference.dq], -1)  # (T, 7, 2)
        self._zd = np.concatenate([z, np.repeat(z[-1:], n + 1, 0)])
        self._z0 = np.empty((N_JOINTS, 2))
        self._window = n + 1  # the reference's samples over the horizon
        limits = np.stack(self.torque_limits)
        sliding = self.sliding
        self._ism: IsmLaw | None = (  # what ism_command keeps over a trial
            None
            if sliding is None
            else (
                sliding.state,
                sliding.gains.table,
                sliding.dt,
                sliding.implicit,
                self._lag,
                self._horizon,
                limits,
            )
        )
        self.names = (
            ("v_mpc", "mpc_status", "nu")
            if self.sliding is None
            else ("v_mpc", "mpc_status", "v_ism", "sigma", "nu")
        )

    def reset(self, steps: int) -> None:
        """Forget the counts and the warm start, restart the ISM integral, and make room for
        ``steps`` logged steps."""
        self.fallbacks = self.relaxed = 0
        self.mpc_status = MpcStatus.OPTIMAL
        self.mpc.reset()
        if self.learned is not None:
            self.learned.reset()
        self._started = False
        self._record(steps)

    def step(self, k: int, q: NDArray, dq: NDArray) -> NDArray:
        """The torque command at step ``k``; the nominal MPC with the ISM takes one compiled
        call for the solve and the ISM (:meth:`~marsecli.control.mpc.TubeMpc.solve_ism`)."""
        if not self._started:
            self._start = drive_start(self.fl, self.observer, q, dq)
        if self.observer is not None:
            q, dq = self.observer.estimate(q)
        if not self._started and self.sliding is not None:
            self.sliding.reset(dq - self.reference.at(k)[1], self._start)
        self._started = True
        z0 = self._z0
        z0[:, 0], z0[:, 1] = q, dq
        zd = self._zd[k : k + self._window]
        mass, bias = self.fl.terms(q, dq)
        row = self.log[k]
        if self.sliding is not None and self.learned is None:
            step: IsmStep = (mass, bias, dq, self._rates, k, row)
            word, tau = self.mpc.solve_ism(z0, zd, step, self._ism)
            code = self._count(word)
            if code == MpcStatus.FALLBACK:  # tau holds the terminal controller's v₀
                tau = self._command(tau, code, k, dq, mass, bias, row)
        else:
            if self.learned is None:
                solution = self.mpc.solve(z0, zd, relax=True)
            else:
                dd, std = self.learned.offsets(z0, variance=self.cautious > 0)
                tighten = None if std is None else self.cautious * std
                solution = self.mpc.solve(z0, zd, dd, relax=True, tighten=tighten)
                self.learned.advance(z0, solution.inputs, solution.v0)
            code = self._count(solution.status)
            tau = self._command(solution.v0, code, k, dq, mass, bias, row)
        if self.observer is not None:
            self.observer.record(row[2] if self.sliding is None else row[4])
        return tau

    def _count(self, word: str) -> int:
        """The MPC's status of the solver's ``word`` kept and counted: its logged code."""
        status, code = _STATUS[word]
        self.mpc_status = status
        if status is not MpcStatus.OPTIMAL:
            self.relaxed += status is MpcStatus.RELAXED
            self.fallbacks += status is MpcStatus.FALLBACK
        return code

    def _command(
        self, v: NDArray, code: int, k: int, dq: NDArray, mass: NDArray, bias: NDArray, row: NDArray
    ) -> NDArray:
        """The torque of the MPC's input v, M₀v + h₀ (3.58), plus the ISM's (3.68) if enabled
        (:func:`~marsecli.control.mpc.ism_step.ism_command`); the step's signals into ``row``."""
        if self.sliding is None:
            row[0], row[1], row[2] = v, code, v
            return mass @ v + bias
        return ism_command(v, (mass, bias, dq, self._rates, k, row), self._ism, code)

    def set_solver_cap(self, cap: int | None) -> None:
        self.mpc.cap = cap

    def can_start(self, q0: NDArray, dq0: NDArray) -> bool:
        """Whether the MPC has a plan from (q0, q̇0) over the reference's first horizon, with
        its terminal constraint (the feasible region, Fig. 3.9); a reference shorter than the
        horizon is not checked."""
        n = self.problem.horizon
        horizon = np.stack([self.reference.q, self.reference.dq], -1)[: n + 1]
        if len(horizon) < n + 1:
            return True
        return self.mpc.solve(np.column_stack([q0, dq0]), horizon).ok
