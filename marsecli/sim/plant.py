"""The true plant: what a controller faces, never what it knows (docs/robot.md).

State: joint positions q, velocities v and the motors' delivered torque τ_m (and, with the
drive model, the current loop's torque τ_i). Per control period Δt = 1 ms the commanded torque
is saturated at the torque limits and held; the motors follow it with a first-order lag (time
constant ``actuator_lag``); the arm obeys

    M(q) q̈ + h(q, v) = τ_m − F_c tanh(v / v_s) − F_v v + J_f(q)ᵀ f_w(t),

with the rigid-body model of robot + wearer (+ armature) evaluated by Pinocchio's ABA, Coulomb
(smoothed over v_s = 0.01 rad/s) and viscous joint friction, and the wearer's force f_w at the
forearm's centre along +z₀, ``f₀ (1 + ½ sin 2π f t)`` (held over each period). Integration:
classical RK4 with ``substeps`` per period (1 by default; the lag is integrated exactly);
the tests show it converges (relative energy drift ~1e-11 over 2 s at
one step per millisecond, and trials agree to within the sensor resolution with 8 sub-steps).

The drive (off by default, then the above is all): a current (torque) loop of closed-loop
bandwidth ``current_bandwidth`` (Hz, first order, T_c = 1/(2π f_c)) whose torque rises at most
at ``torque_slew_share`` of the joint's torque range (τ_max − τ_min) per millisecond, in series
with the lag (:mod:`marsecli.sim.drive`, solved exactly over each step). With both at 0 the
plant is the lagged one above, bit for bit. The values in ``pipelines/*.toml`` and why: 1 kHz,
what a PI current loop sampled at the thesis's 50 µs current-regulation period (§5.5.4, the
PXI-7813R's FPGA) reaches with its phase margin (about a twentieth of the sampling rate); 10 %
of the range per ms (the full range in 10 ms), a drive's configured current ramp: the windings'
own limit, bus voltage over inductance, is tens of times faster for motors of this class behind
a harmonic drive and never binds, while a step across a fifth of the range in a millisecond — a
jolt the issue's measurements count — would excite the harmonic drive's flexspline and the
wearer (``marsecli/report/deviations.md``).

Measurements: positions quantised by an encoder of ``encoder_bits`` per turn, velocities from the
quantised positions by backward difference plus Gaussian noise, both delayed by ``delay`` periods.

Each reading carries a packet counter (:attr:`Plant.sequence`), as a field bus's frames do: a
reading that repeats because no packet came keeps its number.

Faults (:mod:`marsecli.sim.faults`), when scheduled, act on the delivered torque (actuator loss,
saturation), add the wearer's spasms, change the link parameters (mismatch), and corrupt the
readings (drop-outs, frozen encoders, spikes).

Brakes: every joint has a spring-applied holding brake, engaged on command (``apply``'s
``brakes``); it holds up to ``brake_share`` times the joint's torque limit. Over each step an
engaged brake puts on its joint the torque that stops it within the step at the position where
it took hold (solved with the arm's inverse inertia over all engaged brakes, so the other joints
feel the reactions); beyond its holding torque it slips (its torque saturates and the hold
position follows the joint).
"""

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS
from marsecli.settings import MAX_SEED, bounded
from marsecli.sim import drive, rk4
from marsecli.sim.faults import Fault, FaultSchedule, scaled_inertias

__all__ = ["Plant", "PlantSettings"]


@dataclass(frozen=True)
class PlantSettings:
    """Unknown dynamics and sensors; every field is documented in the module docstring."""

    # Bounds (marsecli.settings): physical sense (friction >= 0, positive time constants) and
    # what keeps a trial a real-time one (delay, substeps, encoder resolution).
    coulomb: tuple[float, ...] = bounded((1.0, 1.0, 0.8, 0.8, 0.3, 0.2, 0.2), min=0.0, max=1e3)
    viscous: tuple[float, ...] = bounded((0.8, 0.8, 0.5, 0.5, 0.2, 0.1, 0.1), min=0.0, max=1e3)
    stribeck_velocity: float = bounded(0.01, above=0.0, max=10.0)
    actuator_lag: float = bounded(0.003, min=0.0, max=1.0)
    current_bandwidth: float = bounded(0.0, min=0.0, max=1e6)
    torque_slew_share: float = bounded(0.0, min=0.0, max=1e3)
    wearer_force: float = bounded(0.0, min=-1e3, max=1e3)
    wearer_force_frequency: float = bounded(0.3, min=0.0, max=100.0)
    encoder_bits: int = bounded(18, min=1, max=40)
    velocity_noise: float = bounded(0.002, min=0.0, max=10.0)
    delay: int = bounded(1, min=0, max=1000)
    substeps: int = bounded(1, min=1, max=1000)
    seed: int = bounded(0, min=0, max=MAX_SEED)
    brake_share: float = bounded(2.0, min=0.0, max=100.0)

    @classmethod
    def ideal(cls) -> "PlantSettings":
        """The plant as the nominal model sees it (given the nominal model): no friction, lag,
        delay or sensor noise, and a 40-bit encoder."""
        return cls(
            coulomb=(0.0,) * N_JOINTS,
            viscous=(0.0,) * N_JOINTS,
            actuator_lag=0.0,
            encoder_bits=40,
            velocity_noise=0.0,
            delay=0,
        )

    def __post_init__(self) -> None:
        if self.substeps < 1 or self.delay < 0 or self.actuator_lag < 0:
            raise InputError("plant: substeps >= 1, delay >= 0 and actuator_lag >= 0 are needed")
        if self.current_bandwidth < 0 or self.torque_slew_share < 0:
            raise InputError(
                "plant: current_bandwidth (Hz) and torque_slew_share (of the torque range per "
                "ms) must be >= 0; 0 leaves the drive ideal"
            )
        if len(self.coulomb) != N_JOINTS or len(self.viscous) != N_JOINTS:
            raise InputError(f"plant: coulomb and viscous friction need {N_JOINTS} values each")


class Plant:
    """The simulated arm. ``reset(q, v)``, then ``apply(τ_cmd)`` once per period; ``measure()``
    returns what the sensors report."""

    def __init__(
        self,
        model: pin.Model,
        settings: PlantSettings,
        torque_min,
        torque_max,
        dt: float = 1e-3,
        faults: tuple[Fault, ...] = (),
    ) -> None:
        self.model, self.settings, self.dt = model, settings, dt
        self.data = model.createData()
        self.torque_min = np.asarray(torque_min, float)
        self.torque_max = np.asarray(torque_max, float)
        self._forearm = model.getJointId("j5_fps")
        self._lever = model.inertias[self._forearm].lever.copy()
        self._resolution = 2 * np.pi / 2**settings.encoder_bits
        self._h = dt / settings.substeps
        lag = settings.actuator_lag
        self._decay = float(np.exp(-self._h / lag)) if lag > 0 else 0.0  # torque lag per step
        bandwidth, share = settings.current_bandwidth, settings.torque_slew_share
        self._drive = bandwidth > 0 or share > 0  # the current loop and slew (module docstring)
        self._loop = 1.0 / (2 * np.pi * bandwidth) if bandwidth > 0 else 0.0  # T_c, s
        span = (self.torque_max - self.torque_min) / 1e-3  # the range per ms, in N m/s
        self._slew = share * span if share > 0 else np.full(N_JOINTS, np.inf)
        inv_stribeck = np.full(N_JOINTS, 1.0 / settings.stribeck_velocity)
        friction = np.stack([settings.coulomb, settings.viscous, inv_stribeck])
        self._limits = np.stack([self.torque_min, self.torque_max])
        self.faults = FaultSchedule(faults, self.torque_min, self.torque_max) if faults else None
        self._inertias = None  # the nominal link inertias, kept when a mismatch changes them
        if any(f.kind == "mismatch" for f in faults):  # parameters change: a private copy
            self.model = model.copy()
            self.data = self.model.createData()
            self._inertias = [pin.Inertia(i) for i in model.inertias]
        self._holding = settings.brake_share * np.maximum(-self.torque_min, self.torque_max)
        self._zero = np.zeros(N_JOINTS)
        # the compiled step's workspace (marsecli.sim.rk4), allocated once, and its views: the
        # state, each RK4 stage's (q, v, net torque) for ABA, the applied torques
        self._work = np.zeros((rk4.ROWS, N_JOINTS))
        self._state = self._work[:4]  # q, v, motor torque, current-loop torque
        self.q, self.v, self.tau, self.current = self._state
        stages = self._work[rk4.STAGES : rk4.FORCES].reshape(4, 4, N_JOINTS)
        self._stage_views = [(s[0], s[1], s[2]) for s in stages]
        self._forces = self._work[rk4.FORCES :]
        self._forces[3:] = friction
        self._applied = self._forces[:3]  # at a step's start, middle and end
        # the readings on the bus: a ring of delay + 1 (q, v), the oldest at ``_oldest``
        self._reads = np.zeros((settings.delay + 1, 2, N_JOINTS))
        self._scratch = np.empty((2, N_JOINTS))  # a reading the bus may not deliver
        self._wearer = settings.wearer_force != 0.0
        self._external = np.zeros(N_JOINTS)  # the wearer's torque of the period

    def reset(self, q: NDArray, v: NDArray | None = None) -> None:
        """Start at rest (or at velocity ``v``) with zero motor torque."""
        self._state[0] = q
        self._state[1:] = 0.0
        if v is not None:
            self._state[1] = v
        self.t = 0.0
        self.rng = np.random.default_rng(self.settings.seed)
        self._noise = np.empty((0, N_JOINTS))  # velocity noise, drawn in blocks (one stream)
        self._drawn = 0  # rows of the block used
        self._last = self.q.copy()  # the encoder's last reading, delivered or not
        rk4.sense(self.q, self._last, self._resolution, self.dt, self._zero, self._scratch)
        self._reads[:, 0], self._reads[:, 1] = self._last, 0.0
        self._sequence = [0] * (self.settings.delay + 1)  # each reading's packet number
        self._oldest = 0
        self._packets = 0
        self._stuck: dict[int, float] = {}
        self._lock = np.full(N_JOINTS, np.nan)  # where each engaged brake holds its joint
        if self._inertias is not None:
            scaled_inertias(self.model, self._inertias, np.ones(N_JOINTS))

    def wearer_torque(self, q: NDArray, t: float) -> NDArray:
        """Joint torques of the wearer's force at the forearm (+z₀), in an array of the plant's
        that the next call overwrites."""
        if self.settings.wearer_force == 0.0:
            return self._zero
        s = self.settings
        force = s.wearer_force * (1 + 0.5 * np.sin(2 * np.pi * s.wearer_force_frequency * t))
        pin.computeJointJacobians(self.model, self.data, q)  # kinematics and every joint's J
        jac = pin.getJointJacobian(self.model, self.data, self._forearm, pin.LOCAL_WORLD_ALIGNED)
        r = self.data.oMi[self._forearm].rotation @ self._lever  # joint origin → forearm COM
        rk4.wearer(force, jac, r, self._external)  # τ = J_pᵀ f, f = (0, 0, F) at the COM
        return self._external

    def apply(self, tau_cmd: NDArray, brakes: NDArray | None = None) -> None:
        """Advance one period under the commanded torque ``tau_cmd`` (7,), N m, with the
        holding brakes of the joints flagged in ``brakes`` (7,) engaged."""
        h, model, data, work = self._h, self.model, self.data, self._work
        # held over the period, like the command
        external = self.wearer_torque(self.q, self.t) if self._wearer else self._zero
        limits = self._limits
        faults = self.faults
        if faults is not None:
            tau_cmd = faults.delivered(tau_cmd, self.t)
            external = external + faults.wearer(self.t)
            limits = faults.limits(self.t)
            scale = faults.mass_scale(self.t)
            if scale is not None:
                scaled_inertias(model, self._inertias, scale)
        (q1, v1, net1), (q2, v2, net2), (q3, v3, net3), (q4, v4, net4) = self._stage_views
        braked = brakes is not None and np.count_nonzero(brakes) > 0
        aba, stage = pin.aba, rk4.stage
        for _ in range(self.settings.substeps):
            if self._drive:
                drive.torques(
                    tau_cmd,
                    limits,
                    self.current,
                    self.tau,
                    self._loop,
                    self._slew,
                    self.settings.actuator_lag,
                    h,
                    external,
                    self._applied,
                )
            else:
                rk4.torques(tau_cmd, limits, self._decay, external, work)
            if braked:
                self._applied += self._brake(brakes, self._forces[0])
            rk4.first(work)
            stage(work, aba(model, data, q1, v1, net1), 1, 0.5 * h)
            stage(work, aba(model, data, q2, v2, net2), 2, 0.5 * h)
            stage(work, aba(model, data, q3, v3, net3), 3, h)
            if not rk4.combine(work, aba(model, data, q4, v4, net4), h):
                raise FloatingPointError("the plant state diverged")
            self.t += h
        if self._drawn == len(self._noise):
            self._noise = self.rng.normal(0.0, self.settings.velocity_noise, (1000, N_JOINTS))
            self._drawn = 0
        noise = self._noise[self._drawn]
        self._drawn += 1
        oldest = self._oldest
        if faults is None:  # the reading replaces the oldest on the bus
            rk4.sense(self.q, self._last, self._resolution, self.dt, noise, self._reads[oldest])
            self._packets += 1
            self._sequence[oldest] = self._packets
        else:
            self._faulty_reading(faults, noise, oldest)
        self._oldest = (oldest + 1) % len(self._sequence)

    def _faulty_reading(self, faults: FaultSchedule, noise: NDArray, oldest: int) -> None:
        """The sensors' reading under the faults (spikes, frozen encoders) into the bus's slot
        ``oldest``, or, when no packet comes, the newest reading repeated there."""
        q = self.q + faults.spike(self.t, self.dt)
        stuck = faults.frozen(self.t)
        self._stuck = {j: self._stuck.get(j, self._last[j]) for j in stuck}
        q[list(self._stuck)] = list(self._stuck.values())
        rk4.sense(q, self._last, self._resolution, self.dt, noise, self._scratch)
        if faults.dropped(self.t):  # no packet: the newest reading stays, with its number
            newest = oldest - 1
            self._reads[oldest] = self._reads[newest]
            self._sequence[oldest] = self._sequence[newest]
        else:
            self._packets += 1
            self._reads[oldest] = self._scratch
            self._sequence[oldest] = self._packets

    def _brake(self, engaged: NDArray, torque: NDArray) -> NDArray:
        """The engaged brakes' torque (7,) over the coming step: what stops each braked joint
        within the step at the position where it took hold, given the other torques
        (``torque``, before friction), each brake within its holding torque (module
        docstring); a brake at its limit slips, and its hold position follows the joint."""
        joints = np.flatnonzero(engaged)
        fresh = joints[np.isnan(self._lock[joints])]
        self._lock[fresh] = self.q[fresh]
        self._lock[~engaged] = np.nan
        q, v, h = self.q, self.v, self._h
        c, b, inv_s = self._forces[3:]
        free = pin.aba(self.model, self.data, q, v, torque - c * np.tanh(v * inv_s) - b * v)
        minv = pin.computeMinverse(self.model, self.data, q)
        wanted = -v[joints] / h - (q[joints] - self._lock[joints]) / h**2 - free[joints]
        most = self._holding[joints]
        coupling = minv[np.ix_(joints, joints)]
        brake = np.zeros(len(joints))
        slipping = np.zeros(len(joints), bool)
        for _ in range(len(joints)):  # the brakes at their limit slip; the others still hold
            hold = ~slipping
            rest = wanted[hold] - coupling[np.ix_(hold, slipping)] @ brake[slipping]
            brake[hold] = np.linalg.solve(coupling[np.ix_(hold, hold)], rest)
            beyond = hold & (np.abs(brake) > most)
            if not beyond.any():
                break
            slipping |= beyond
            brake[beyond] = np.clip(brake[beyond], -most[beyond], most[beyond])
        self._lock[joints[slipping]] = q[joints[slipping]]
        out = np.zeros(N_JOINTS)
        out[joints] = brake
        return out

    def measure(self) -> tuple[NDArray, NDArray]:
        """Measured (q, v), ``delay`` periods old (a copy: the bus's slot is overwritten)."""
        q, v = self._reads[self._oldest].copy()
        return q, v

    @property
    def state(self) -> NDArray:
        """(4, 7): q, v, the delivered motor torque and the current loop's torque, updated in
        place by :meth:`apply` (the rows are :attr:`q`, :attr:`v`, :attr:`tau`,
        :attr:`current`)."""
        return self._state

    @property
    def sequence(self) -> int:
        """The packet counter of the reading :meth:`measure` returns."""
        return self._sequence[self._oldest]
