"""The reference path of the MPC: the problem of :mod:`marsecli.control.mpc` stated
independently, uncondensed (states and Π as variables, the dynamics as equalities), solved by
CVXPY + Clarabel and polished on its active set. Offline only (tests, ``marse bench``).
"""

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from marsecli.control.base import joint_step
from marsecli.control.mpc import CondensedQp, MpcProblem
from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS

__all__ = ["ReferenceMpc", "lagrangian_solve", "polish", "reference_solve"]

_SETTINGS = (
    {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    {"static_regularization_constant": 1e-7},
    {"presolve_enable": False},
)


class ReferenceMpc:
    """The problem uncondensed in CVXPY with the measured state and the reference as parameters
    (compiled once, re-solved by Clarabel for every state); ``terminal=False`` drops the
    terminal constraint (the dual-mode problem); ``learned=True`` takes the cost along the
    learned prediction z̄ₖ + Dₖ (4.34), the offsets D a parameter too."""

    def __init__(self, problem: MpcProblem, *, terminal: bool = True, learned: bool = False):
        import cvxpy as cp

        self.problem, self.terminal, self.learned = problem, terminal, learned
        n, dt = problem.horizon, problem.dt
        ad, bd = joint_step(dt)
        self.z0 = cp.Parameter((N_JOINTS, 2))
        self.zd = [cp.Parameter((n + 1, 2)) for _ in range(N_JOINTS)]
        # D₀ = 0: the learned and nominal predictions start at the measured state.
        self.dd = [cp.Parameter((n + 1, 2)) for _ in range(N_JOINTS)] if learned else None
        self.pi = cp.Variable((N_JOINTS, n))
        cost, cons, level = 0, [], 0
        for j in range(N_JOINTS):
            # The errors are variables of their own, so that the parameters enter affinely (DPP).
            z, e = cp.Variable((n + 1, 2)), cp.Variable((n + 1, 2))
            cons += [z[0] == self.z0[j], e == z - self.zd[j]]
            ec = e if self.dd is None else e + self.dd[j]  # the errors the cost sees
            kj = problem.k[j]
            for k in range(n):
                v = kj @ e[k] + self.pi[j, k]
                cons += [z[k + 1] == ad @ z[k] + bd * v]
                cons += [v <= problem.v_hi[j], v >= problem.v_lo[j]]
                cons += [z[k + 1] <= problem.z_hi[j], z[k + 1] >= problem.z_lo[j]]
                cost += dt * (
                    0.5 * cp.sum(cp.multiply(problem.q[j], cp.square(ec[k])))
                    + 0.5 * problem.r[j] * cp.square(self.pi[j, k])
                )
            cost += 0.5 * cp.quad_form(ec[n], problem.p[j])
            level += cp.quad_form(e[n], problem.p[j])
        if terminal:
            cons.append(level <= problem.alpha)
        # Scaled by 1/Δt for the solver's tolerances.
        self._problem = cp.Problem(cp.Minimize(cost / dt), cons)

    def solve(self, z0: NDArray, zd: NDArray, dd: NDArray | None = None) -> tuple[NDArray, float]:
        """(Π (7, N), optimal cost) for state z₀ (7, 2), reference z_d (N+1, 7, 2) and, when
        learned, offsets D₁…D_N (N, 7, 2), polished on the active set when that certifies
        (:func:`polish`)."""
        import cvxpy as cp

        self.z0.value = np.asarray(z0, float)
        for j, parameter in enumerate(self.zd):
            parameter.value = np.asarray(zd[:, j], float)
        offsets = np.zeros_like(zd)
        if self.dd is not None and dd is not None:
            offsets[1:] = dd
        for j, parameter in enumerate(self.dd or ()):
            parameter.value = offsets[:, j]
        for settings in _SETTINGS:  # tight first, then what gets Clarabel past a stall
            try:
                self._problem.solve(solver=cp.CLARABEL, max_iter=500, **settings)
                break
            except cp.SolverError as exc:
                failure = exc
        else:
            raise InputError(f"the reference solver failed: {failure}") from None
        if self._problem.status not in ("optimal", "optimal_inaccurate"):
            raise InputError(f"the reference solver reports {self._problem.status}")
        pi_value = np.asarray(self.pi.value)
        cost_value = float(self._problem.value) * self.problem.dt
        for tol in (1e-8, 1e-7, 1e-6, 1e-5, 1e-4):  # the first active set that certifies
            polished = polish(self.problem, z0, zd, pi_value, self.terminal, tol, offsets[1:])
            if polished is not None:
                return polished
        if self._problem.status != "optimal":
            raise InputError(f"the reference solver reports {self._problem.status}, unpolished")
        return pi_value, cost_value


def reference_solve(
    problem: MpcProblem, z0: NDArray, zd: NDArray, dd: NDArray | None = None, *, terminal=True
) -> tuple[NDArray, float]:
    """One solve of :class:`ReferenceMpc` (compiles the problem each call; learned if ``dd``)."""
    return ReferenceMpc(problem, terminal=terminal, learned=dd is not None).solve(z0, zd, dd)


def _joint_program(problem: MpcProblem, z0: NDArray, zd: NDArray, zc: NDArray, j: int):
    """Joint j's QP uncondensed over w = [Π (N), z₀…z_N]: Hessian and gradient of the stage and
    terminal costs (whose reference is ``zc``: z_d − D for a learned MPC), equalities E w = f
    (measured state, dynamics), inequalities G w ≤ h (input and state bounds), and the
    terminal-error block of w."""
    n, dt = problem.horizon, problem.dt
    ad, bd = joint_step(dt)
    m = n + 2 * (n + 1)
    kj = problem.k[j]

    def zi(k: int) -> slice:
        return slice(n + 2 * k, n + 2 * k + 2)

    e_rows, f = [], []
    for a in range(2):
        row = np.zeros(m)
        row[zi(0)][a] = 1.0
        e_rows.append(row), f.append(z0[j, a])
    for k in range(n):  # z_{k+1} = A z_k + B (K(z_k − z_d,k) + Π_k)
        for a in range(2):
            row = np.zeros(m)
            row[zi(k + 1)][a] = 1.0
            row[zi(k)] -= ad[a] + bd[a] * kj
            row[k] -= bd[a]
            e_rows.append(row), f.append(-bd[a] * kj @ zd[k, j])
    g_rows, h = [], []
    for k in range(n):  # v_k = K(z_k − z_d,k) + Π_k within its box
        row = np.zeros(m)
        row[k], row[zi(k)] = 1.0, kj
        offset = kj @ zd[k, j]
        g_rows += [row, -row]
        h += [problem.v_hi[j] + offset, -(problem.v_lo[j] + offset)]
    for k in range(1, n + 1):
        for a in range(2):
            row = np.zeros(m)
            row[zi(k)][a] = 1.0
            g_rows += [row, -row]
            h += [problem.z_hi[j, a], -problem.z_lo[j, a]]
    hess, grad = np.zeros((m, m)), np.zeros(m)
    hess[:n, :n] = dt * problem.r[j] * np.eye(n)
    for k in range(n):
        hess[zi(k), zi(k)] += dt * np.diag(problem.q[j])
        grad[zi(k)] -= dt * problem.q[j] * zc[k, j]
    return hess, grad, np.array(e_rows), np.array(f), np.array(g_rows), np.array(h), zi(n)


def polish(
    problem: MpcProblem,
    z0: NDArray,
    zd: NDArray,
    pi: NDArray,
    terminal: bool = True,
    tol: float = 1e-7,
    dd: NDArray | None = None,
) -> tuple[NDArray, float] | None:
    """Refine an interior-point plan into the exact optimum, as OSQP's polishing does, with a
    primal–dual active-set iteration: the bounds the plan touches (to ``tol``, relative) start as
    equalities, the uncondensed KKT system is solved exactly (the terminal multiplier μ by
    Brent's method when the ellipsoid binds), then violated bounds are added and bounds with a
    negative multiplier dropped until neither is left. Returns None if that does not settle
    or an active set's KKT system has no exact solution (dependent rows), i.e. unless the
    refined plan is certified optimal. ``dd``: the learned offsets D₁…D_N.
    """
    n = problem.horizon
    ad, bd = joint_step(problem.dt)
    zc = np.array(zd, float)
    if dd is not None:
        zc[1:] -= dd
    programs = [_joint_program(problem, z0, zd, zc, j) for j in range(N_JOINTS)]
    active = []
    for j, (_, _, _, _, g_rows, h, _) in enumerate(programs):
        w = np.zeros(g_rows.shape[1])
        w[:n] = pi[j]
        z = [z0[j]]
        for k in range(n):  # the plan's states, as the dynamics give them
            v = problem.k[j] @ (z[k] - zd[k, j]) + pi[j, k]
            z.append(ad @ z[k] + bd * v)
        w[n:] = np.concatenate(z)
        active.append(np.abs(g_rows @ w - h) <= tol * (1 + np.abs(h)))

    def solve(mu: float):
        plans, duals, level, consistent = [], [], 0.0, True
        for j, (hess, grad, e_rows, f, g_rows, h, tb) in enumerate(programs):
            hm, gm = hess.copy(), grad.copy()
            hm[tb, tb] += (1 + 2 * mu) * problem.p[j]
            gm[tb] -= problem.p[j] @ zc[n, j] + 2 * mu * problem.p[j] @ zd[n, j]
            a = np.vstack([e_rows, g_rows[active[j]]])
            b = np.concatenate([f, h[active[j]]])
            kkt = np.block([[hm, a.T], [a, np.zeros((len(b), len(b)))]])
            rhs = np.concatenate([-gm, b])
            sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
            # A degenerate active set (dependent rows) has no exact solution: not certifiable.
            consistent &= bool(np.abs(kkt @ sol - rhs).max() <= 1e-8 * (1 + np.abs(rhs).max()))
            w = sol[: len(gm)]
            plans.append(w)
            duals.append(sol[len(gm) + len(f) :])
            e_n = w[tb] - zd[n, j]
            level += e_n @ problem.p[j] @ e_n
        return plans, duals, level, consistent

    alpha = problem.alpha
    for _ in range(30):
        mu = 0.0
        plans, duals, level, consistent = solve(0.0)
        if terminal and level > alpha:
            try:
                mu = brentq(lambda x: solve(x)[2] - alpha, 0.0, 1e9, xtol=1e-15, rtol=1e-15)
            except ValueError:
                return None
            plans, duals, level, consistent = solve(mu)
        if not consistent:
            return None
        changed = False
        for j, (_, _, _, _, g_rows, h, _) in enumerate(programs):
            slack = h - g_rows @ plans[j]
            violated = ~active[j] & (slack < -1e-9 * (1 + np.abs(h)))
            negative = np.zeros_like(active[j])
            if duals[j].size:
                scale = 1 + np.abs(duals[j]).max()
                negative[np.flatnonzero(active[j])] = duals[j] < -1e-9 * scale
            if violated.any() or negative.any():
                active[j] = (active[j] | violated) & ~negative
                changed = True
        if not changed:
            break
    else:
        return None
    refined = np.array([w[:n] for w in plans])
    cost = 0.0
    for j, w in enumerate(plans):
        e = w[n:].reshape(n + 1, 2) - zc[:, j]
        cost += (
            0.5
            * problem.dt
            * (np.sum(problem.q[j] * e[:n] ** 2) + problem.r[j] * refined[j] @ refined[j])
        )
        cost += 0.5 * e[n] @ problem.p[j] @ e[n]
    return refined, float(cost)


def lagrangian_solve(qp: CondensedQp, tol: float = 1e-12) -> NDArray:
    """The optimal v (7, N) of the condensed problem (:class:`~marsecli.control.mpc.CondensedQp`)
    by duality, independent of marse's solver: for a multiplier μ ≥ 0 DAQP (dual active set, to
    ``tol``) minimises the Lagrangian cost + μ(Σⱼ ē_N,ⱼᵀPⱼē_N,ⱼ − α) over the input and state
    boxes, exactly; the terminal level of that minimiser falls with μ, and Brent's method finds
    the μ where it meets α (μ = 0 if the ellipsoid is inactive). Such a minimiser is the optimum
    (a saddle point of the Lagrangian), to the active-set solver's precision, where an interior
    point on the second-order cone stops short of it (first inputs 1e-5 apart)."""
    import daqp
    from scipy.linalg import block_diag

    joints, n = qp.f.shape
    a = block_diag(*qp.g)
    upper = np.concatenate([qp.v_hi.ravel(), qp.z_hi.ravel()])
    lower = np.concatenate([qp.v_lo.ravel(), qp.z_lo.ravel()])
    sense = np.zeros(len(upper), np.int32)
    pt, pc = qp.p @ qp.t, np.einsum("jab,jb->ja", qp.p, qp.c)

    def minimiser(mu: float) -> NDArray:
        hess = block_diag(*(qp.h + 2 * mu * np.swapaxes(qp.t, 1, 2) @ pt))
        grad = (qp.f + 2 * mu * np.einsum("jak,ja->jk", qp.t, pc)).ravel()
        x, _, flag, _ = daqp.solve(
            hess, grad, a, upper, lower, sense, primal_tol=tol, dual_tol=tol, iter_limit=100_000
        )
        if flag <= 0:
            raise InputError(f"DAQP reports flag {flag} on the Lagrangian")
        return np.reshape(x, (joints, n))

    def excess(mu: float) -> float:
        e = np.einsum("jak,jk->ja", qp.t, minimiser(mu)) + qp.c
        return float(np.einsum("ja,jab,jb->", e, qp.p, e)) - qp.alpha

    if excess(0.0) <= 0:
        return minimiser(0.0)
    hi = 1.0
    while excess(hi) > 0:
        if hi > 1e12:
            raise InputError("no multiplier reaches the terminal set: infeasible")
        hi *= 4.0
    return minimiser(brentq(excess, 0.0, hi, xtol=1e-15, rtol=1e-15))
