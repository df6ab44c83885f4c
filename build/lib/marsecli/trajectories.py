"""Reference trajectories: polynomial segments (2.40)–(2.43) and the infinity exercise (2.44).

Polynomials are written in the local time τ = t − t_ini of each segment, as (2.41) and (2.43)
assume (their ε₁ = q_ini). They apply column-wise, so the same code makes joint-space and
task-space trajectories.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from marsecli.errors import InputError
from marsecli.robot.arm import Arm
from marsecli.robot.hik import hik
from marsecli.robot.kinematics import euler_to_rotation

__all__ = [
    "INFINITY_AS_PUBLISHED",
    "INFINITY_DEFAULT",
    "InfinityExercise",
    "Polynomial",
    "TaskTrajectory",
    "cubic",
    "infinity_exercise",
    "piecewise",
    "quintic",
    "task_to_joint",
]


@dataclass(frozen=True)
class Polynomial:
    """One polynomial segment ``q(τ) = Σ ε_k τ^k`` on ``[t_ini, t_fin]``.

    Attributes
    ----------
    t_ini, t_fin
        Segment start and end, s.
    coeffs
        ε₁…ε_K, shape ``(K, D)`` (lowest power first) for D columns.
    """

    t_ini: float
    t_fin: float
    coeffs: NDArray[np.float64]

    def evaluate(self, t: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """Position, velocity and acceleration at times ``t`` (shape ``(T,)``): each ``(T, D)``."""
        tau = np.asarray(t, float)[:, None] - self.t_ini
        k = np.arange(self.coeffs.shape[0])
        powers = tau[..., None] ** k  # (T, 1, K)
        c = self.coeffs.T  # (D, K)
        pos = np.sum(powers * c, -1)
        dpow = np.where(k >= 1, k * tau[..., None] ** np.maximum(k - 1, 0), 0.0)
        vel = np.sum(dpow * c, -1)
        ddpow = np.where(k >= 2, k * (k - 1) * tau[..., None] ** np.maximum(k - 2, 0), 0.0)
        acc = np.sum(ddpow * c, -1)
        return pos, vel, acc


def _boundary(*values: ArrayLike) -> list[NDArray[np.float64]]:
    arrays = [np.atleast_1d(np.asarray(v, float)) for v in values]
    return list(np.broadcast_arrays(*arrays))


def _duration(t_ini: float, t_fin: float) -> float:
    if not t_fin > t_ini:
        raise InputError(f"a segment must end after it starts (t_ini={t_ini}, t_fin={t_fin})")
    return t_fin - t_ini


def cubic(
    q_ini: ArrayLike,
    q_fin: ArrayLike,
    t_ini: float,
    t_fin: float,
    dq_ini: ArrayLike = 0.0,
    dq_fin: ArrayLike = 0.0,
) -> Polynomial:
    """Third-order segment through the given positions and velocities (2.40)–(2.41)."""
    q0, q1, v0, v1 = _boundary(q_ini, q_fin, dq_ini, dq_fin)
    h = _duration(t_ini, t_fin)
    e3 = (-3 * (q0 - q1) - (2 * v0 + v1) * h) / h**2
    e4 = (2 * (q0 - q1) + (v0 + v1) * h) / h**3
    return Polynomial(t_ini, t_fin, np.stack([q0, v0, e3, e4]))


def quintic(
    q_ini: ArrayLike,
    q_fin: ArrayLike,
    t_ini: float,
    t_fin: float,
    dq_ini: ArrayLike = 0.0,
    dq_fin: ArrayLike = 0.0,
    ddq_ini: ArrayLike = 0.0,
    ddq_fin: ArrayLike = 0.0,
) -> Polynomial:
    """Fifth-order segment through positions, velocities and accelerations (2.42)–(2.43).

    The sign of the acceleration term of ε₆ is corrected: as printed, (2.43) misses the final
    acceleration whenever q̈_fin ≠ q̈_ini (the thesis's own example has both zero).
    """
    q0, q1, v0, v1, a0, a1 = _boundary(q_ini, q_fin, dq_ini, dq_fin, ddq_ini, ddq_fin)
    h = _duration(t_ini, t_fin)
    e4 = (20 * (q1 - q0) - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h**2) / (2 * h**3)
    e5 = (30 * (q0 - q1) + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h**2) / (2 * h**4)
    # (2.43) prints −(q̈_fin − q̈_ini)h² in ε₆; the boundary conditions need +(q̈_fin − q̈_ini)h².
    e6 = (12 * (q1 - q0) - 6 * (v1 + v0) * h + (a1 - a0) * h**2) / (2 * h**5)
    return Polynomial(t_ini, t_fin, np.stack([q0, v0, a0 / 2, e4, e5, e6]))


def piecewise(
    times: ArrayLike, waypoints: ArrayLike, t: ArrayLike, order: int = 5
) -> tuple[NDArray[np.float64], ...]:
    """Rest-to-rest polynomial through ``waypoints`` at ``times`` (as Fig. 2.8), sampled at ``t``.

    Velocities (and, for ``order=5``, accelerations) are zero at every waypoint. Returns
    position, velocity and acceleration, each ``(T, D)``; ``t`` outside the waypoint times is
    held at the first or last waypoint.
    """
    times = np.asarray(times, float)
    points = np.asarray(waypoints, float).reshape(len(times), -1)
    if order not in (3, 5):
        raise InputError(f"polynomial order must be 3 or 5, got {order}")
    if np.any(np.diff(times) <= 0):
        raise InputError("waypoint times must increase strictly")
    make = quintic if order == 5 else cubic
    t = np.clip(np.asarray(t, float), times[0], times[-1])
    seg = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    pos, vel, acc = (np.empty((len(t), points.shape[1])) for _ in range(3))
    for k in np.unique(seg):
        mask = seg == k
        p, v, a = make(points[k], points[k + 1], times[k], times[k + 1]).evaluate(t[mask])
        pos[mask], vel[mask], acc[mask] = p, v, a
    return pos, vel, acc


@dataclass(frozen=True)
class TaskTrajectory:
    """Task-space targets sampled in time (the CSV columns of SPEC §3).

    Attributes
    ----------
    t
        Times, shape ``(T,)``, s.
    wrist
        Wrist positions in the base frame, shape ``(T, 3)``, m.
    euler
        Orientation angles ``(α, β, γ)`` of (3.24), shape ``(T, 3)``, rad.
    psi
        Swivel angles (chapter-3 convention), shape ``(T,)``, rad, or ``None`` when absent.
    """

    t: NDArray[np.float64]
    wrist: NDArray[np.float64]
    euler: NDArray[np.float64]
    psi: NDArray[np.float64] | None = None

    @property
    def rotation(self) -> NDArray[np.float64]:
        """Orientation matrices O_d, shape ``(T, 3, 3)``."""
        return euler_to_rotation(*self.euler.T)


@dataclass(frozen=True)
class InfinityExercise:
    """Parameters of the infinity-shaped exercise (2.44).

    The wrist draws ``x = x₀ + (1/8)cos(π/5)(1 − cos 2πt/T)``, ``y = y₀ + (1/8)sin 4πt/T``,
    ``z = z₀ + (1/8)sin(π/5)(1 + cos 2πt/T)`` with a fixed orientation and swivel angle.

    Attributes
    ----------
    period
        T_sim, s (8 s in chapter 2, 16 s in chapter 4).
    offset
        (x₀, y₀, z₀), m; (2.44) has (0.267, 0, 0.25).
    euler
        Fixed (α, β, γ), rad.
    psi
        Fixed swivel angle, rad (chapter-3 convention).
    size
        Amplitude, m (1/8 in (2.44)).
    """

    period: float = 16.0
    offset: tuple[float, float, float] = (0.267, 0.10, 0.25)
    euler: tuple[float, float, float] = (np.pi, np.radians(5.0), np.radians(5.0))
    psi: float = np.radians(-10.0)
    size: float = 0.125


#: (2.44) as printed: ψ = 45° in the chapter-2 convention (2.23), i.e. −45° in ours. It leaves
#: the T4.1 workspace (q₃ < −85°, and q₁ < 0 for ψ near 0) for every constant swivel angle.
INFINITY_AS_PUBLISHED = InfinityExercise(
    period=8.0, offset=(0.267, 0.0, 0.25), psi=np.radians(-45.0)
)
#: Our adaptation (SPEC §9): shifted 0.10 m towards +y₀, ψ = −10°, the published orientation;
#: it stays inside T4.1 over the whole period (tested).
INFINITY_DEFAULT = InfinityExercise()


def infinity_exercise(
    t: ArrayLike, exercise: InfinityExercise = INFINITY_DEFAULT
) -> TaskTrajectory:
    """Sample the infinity exercise (2.44) at times ``t``, s."""
    t = np.asarray(t, float)
    if exercise.period <= 0:
        raise InputError("the exercise period must be positive")
    phase = 2 * np.pi * t / exercise.period
    x0, y0, z0 = exercise.offset
    s = exercise.size
    wrist = np.stack(
        [
            x0 + s * np.cos(np.pi / 5) * (1 - np.cos(phase)),
            y0 + s * np.sin(2 * phase),
            z0 + s * np.sin(np.pi / 5) * (1 + np.cos(phase)),
        ],
        -1,
    )
    euler = np.broadcast_to(np.asarray(exercise.euler, float), (len(t), 3)).copy()
    return TaskTrajectory(t=t, wrist=wrist, euler=euler, psi=np.full(len(t), exercise.psi))


def task_to_joint(
    arm: Arm, targets: TaskTrajectory, psi: ArrayLike | None = None, limits_name: str | None = None
) -> NDArray[np.float64]:
    """Joint trajectory ``(T, 7)`` rad for task-space ``targets`` through HIK (3.17)–(3.30).

    ``psi`` overrides the targets' own swivel angles; ``limits_name`` names the joint limits to
    enforce (the arm's first set when ``None``).
    """
    swivel = (
        targets.psi if psi is None else np.broadcast_to(np.asarray(psi, float), targets.t.shape)
    )
    if swivel is None:
        raise InputError("no swivel angle: give one (radians) or a target file with a psi column")
    return hik(arm, targets.wrist, targets.rotation, swivel, arm.limits(limits_name))
