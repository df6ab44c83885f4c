"""Reference trajectories: polynomial segments (2.40)–(2.43) and the infinity exercise (2.44).

Polynomials are written in the local time τ = t − t_ini of each segment, as (2.41) and (2.43)
assume (their ε₁ = q_ini). They apply column-wise, so the same code makes joint-space and
task-space trajectories.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from marsecli.errors import InputError, UnreachableError
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.feasible import REASONS, SwivelIntervals, feasible_swivel, project_path
from marsecli.robot.hik import check_joint_limits, hik
from marsecli.robot.kinematics import euler_to_rotation

__all__ = [
    "INFINITY_AS_PUBLISHED",
    "INFINITY_DEFAULT",
    "ON_INFEASIBLE",
    "STATUS_FLAGS",
    "HikSolution",
    "InfinityExercise",
    "Polynomial",
    "TaskTrajectory",
    "cubic",
    "infinity_exercise",
    "piecewise",
    "quintic",
    "solve_task",
    "status_names",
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
    """Task-space targets sampled in time (the CSV columns of docs/commands.md, ik).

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
#: Our adaptation (docs/deviations.md): shifted 0.10 m to +y₀, ψ = −10°, the published orientation;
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


#: What to do with a target whose preferred swivel angle leaves the limits: move it to the
#: nearest feasible one, refuse the whole set (the HIK's behaviour before projection), or drop
#: the target. Unreachable targets are refused by ``project`` and ``refuse``, dropped by ``skip``.
ON_INFEASIBLE = ("project", "refuse", "skip")
#: Per-target status, as bit flags (0 = ok: the preferred ψ is used and feasible).
STATUS_FLAGS = {
    "projected": 1,  # ψ moved to the feasible set (by ``shift``)
    "gp-uncertain": 2,  # the GP's standard deviation is above the threshold
    "discontinuity": 4,  # ψ jumped to an arc not connected to the previous one (by ``jump``)
    "unreachable": 8,  # no ψ is feasible (``reason``)
    "skipped": 16,  # left out of the output (``skip``)
}


def status_names(flags: int) -> list[str]:
    """The names of a status value's flags (``["ok"]`` for 0)."""
    return [name for name, bit in STATUS_FLAGS.items() if flags & bit] or ["ok"]


@dataclass(frozen=True)
class HikSolution:
    """The HIK of a set of targets with projected swivel angles, and what happened to each.

    Attributes
    ----------
    q
        Joint angles, ``(N, 7)`` rad; NaN on targets left out (``kept`` False).
    psi
        Swivel angle used, ``(N,)`` rad; ``preferred`` the one the swivel source chose.
    shift, jump
        ``psi − preferred`` and the discontinuity arriving at each target, ``(N,)`` rad
        (:class:`~marsecli.robot.feasible.SwivelPath`).
    status
        Flags of :data:`STATUS_FLAGS`, ``(N,)``.
    kept
        Targets with a posture, ``(N,)``.
    sets
        The feasible swivel sets (None with ``refuse``, which does not compute them).
    """

    q: NDArray[np.float64]
    psi: NDArray[np.float64]
    preferred: NDArray[np.float64]
    shift: NDArray[np.float64]
    jump: NDArray[np.float64]
    status: NDArray[np.int64]
    kept: NDArray[np.bool_]
    sets: SwivelIntervals | None


def solve_task(
    arm: Arm,
    targets: TaskTrajectory,
    psi: ArrayLike | None = None,
    limits_name: str | None = None,
    *,
    on_infeasible: str = "project",
    rate_max: float | None = None,
    return_s: float | None = None,
    uncertain: ArrayLike | None = None,
    skip_unreachable: bool = False,
) -> HikSolution:
    """HIK (3.17)–(3.30) of every target with its swivel angle projected onto the feasible set.

    Parameters
    ----------
    targets
        Task-space targets; their ``psi`` is the preferred swivel angle unless ``psi`` is given.
    limits_name
        Joint limits to stay in (the arm's first set when ``None``).
    on_infeasible
        One of :data:`ON_INFEASIBLE`.
    rate_max
        Bound on the swivel rate of projected angles, rad/s (None: nearest feasible angle).
    return_s
        Without ``rate_max``: over how long, s, a projected angle comes back to its
        preference (None: at once, with a corner where a joint leaves its limit).
    uncertain
        ``(N,)`` booleans: targets whose swivel estimate is unsure (flagged ``gp-uncertain``).
    skip_unreachable
        With ``project``: a target without any feasible swivel angle is left out (``kept``
        False, NaN joints and angle) instead of refused.

    Raises
    ------
    UnreachableError
        A target without any feasible swivel angle (``project``), with the reason and index.
    JointLimitError
        A preferred swivel angle outside the feasible set (``refuse``).
    """
    if on_infeasible not in ON_INFEASIBLE:
        raise InputError(
            f"unknown infeasibility policy '{on_infeasible}'; use one of "
            f"{', '.join(ON_INFEASIBLE)}",
            remedy="on_infeasible",
        )
    preferred = (
        targets.psi if psi is None else np.broadcast_to(np.asarray(psi, float), targets.t.shape)
    )
    if preferred is None:
        raise InputError("no swivel angle: give one (radians) or a target file with a psi column")
    preferred = np.asarray(preferred, float)
    if not np.all(np.isfinite(preferred)):
        raise InputError("swivel angles contain NaN or infinite values")
    n = len(targets.t)
    limits = arm.limits(limits_name)
    status = np.zeros(n, np.int64)
    if uncertain is not None:
        status[np.asarray(uncertain, bool)] |= STATUS_FLAGS["gp-uncertain"]
    rotation = targets.rotation
    if on_infeasible == "refuse":
        q = hik(arm, targets.wrist, rotation, preferred, limits)
        zero = np.zeros(n)
        return HikSolution(q, preferred, preferred, zero, zero, status, np.ones(n, bool), None)
    sets = feasible_swivel(arm, targets.wrist, rotation, limits)
    if on_infeasible == "project" and not skip_unreachable and np.any(sets.empty):
        i = int(np.flatnonzero(sets.empty)[0])
        raise UnreachableError(
            f"{sets.why(i)} (unreachable, {REASONS[int(sets.reason[i])]}, within the "
            f"'{limits.name}' limits)",
            index=i,
            remedy="skip_unreachable",
        )
    closed = (
        np.allclose(targets.wrist[0], targets.wrist[-1], atol=1e-9)
        and np.allclose(rotation[0], rotation[-1], atol=1e-9)
        and abs(preferred[0] - preferred[-1]) <= 1e-9
    )
    path = project_path(
        sets, preferred, targets.t, rate_max, return_s=return_s, closed=bool(closed)
    )
    kept = ~sets.empty
    status[sets.empty] |= STATUS_FLAGS["unreachable"] | STATUS_FLAGS["skipped"]
    moved = kept & (path.shift != 0)
    if on_infeasible == "skip":
        kept &= ~moved
        status[moved] |= STATUS_FLAGS["skipped"]
        used = np.where(kept, preferred, np.nan)
        jump = np.zeros(n)
    else:
        status[moved] |= STATUS_FLAGS["projected"]
        status[path.jump != 0] |= STATUS_FLAGS["discontinuity"]
        used, jump = path.psi, path.jump
    q = np.full((n, N_JOINTS), np.nan)
    if np.any(kept):
        q[kept] = hik(arm, targets.wrist[kept], rotation[kept], used[kept])
        check_joint_limits(q[kept], limits)  # holds by construction (1e-9 rad)
    return HikSolution(q, used, preferred, path.shift, jump, status, kept, sets)
