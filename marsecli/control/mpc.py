"""The robust MPC of (3.76)–(3.82) on the feedback-linearised arm, solved per joint.

Prediction model (3.77), discretised exactly at Δt: for each joint the double integrator
z̄ = [q̄, q̄̇], ``z̄ₖ₊₁ = A_d z̄ₖ + B_d vₖ`` with ``vₖ = K ēₖ + Πₖ`` (3.82) and ``ēₖ = z̄ₖ − z_d,ₖ``.
Cost (3.78)–(3.80): ``Δt Σ_{k<N} (½ēₖᵀQēₖ + ½ΠₖᵀRΠₖ) + ½ē_NᵀPē_N``. Constraints (3.76): ``vₖ`` in
the (tightened) input box, ``z̄ₖ`` (k ≥ 1) in the (tightened) state box, and the terminal
ellipsoid ``Σⱼ ē_N,ⱼᵀPⱼē_N,ⱼ ≤ α``.

Structure. Q, R and K are diagonal per joint and P, from (3.85), is block-diagonal in the joints'
(q, q̇) pairs, so everything but the terminal ellipsoid separates. :class:`TubeMpc` condenses each
joint's problem to an N-variable QP (Hessian factorised once) and couples the joints by one
Lagrange multiplier μ ≥ 0 on the ellipsoid (dual decomposition; strong duality holds for this
convex problem with a strictly feasible point): each joint solves its QP with terminal weight
an extra 2μ·ē_NᵀPē_N, and μ is the root of the (decreasing) terminal level minus α, found by
Brent's method (SciPy); μ = 0 when the ellipsoid is inactive.

Each joint QP is solved by a warm start — the previous step's active set, accepted only when the
KKT conditions certify it (primal feasibility and non-negative multipliers to 1e-10) — and
otherwise by the Goldfarb–Idnani dual active-set method of the ``quadprog`` library. If a joint
QP or the multiplier search fails, :meth:`TubeMpc.solve` reports it and the controller falls back
to the terminal controller K ē, saturated to the input box (counted as a fallback event).

:func:`reference_solve` states the same problem uncondensed (states as variables, dynamics as
equalities) in CVXPY and solves it with Clarabel: the tests compare the two.
"""

from dataclasses import dataclass

import numpy as np
import quadprog
from numpy.typing import NDArray
from scipy.optimize import brentq

from marsecli.errors import InputError

__all__ = ["MpcProblem", "MpcSolution", "TubeMpc", "reference_solve"]

_KKT_TOL = 1e-10


@dataclass(frozen=True)
class MpcProblem:
    """The MPC's data, per joint j = 1…7.

    Attributes
    ----------
    horizon, dt
        N steps of Δt s.
    k
        Terminal/feedback gains (k_j1, k_j2), shape (7, 2).
    q, r
        Stage weights: diag Q per joint (7, 2) and R (7,).
    p
        Terminal penalty blocks (7, 2, 2).
    alpha
        Terminal level α.
    v_lo, v_hi
        Input box on v (7,), rad/s².
    z_lo, z_hi
        State box (7, 2): position (rad) and velocity (rad/s).
    """

    horizon: int
    dt: float
    k: NDArray
    q: NDArray
    r: NDArray
    p: NDArray
    alpha: float
    v_lo: NDArray
    v_hi: NDArray
    z_lo: NDArray
    z_hi: NDArray

    @classmethod
    def from_ingredients(
        cls, k_full, q_full, r_full, p_full, alpha, nu_max, z_lo, z_hi, horizon, dt
    ):
        """Per-joint blocks from the 14-state matrices of :mod:`marsecli.control.terminal`."""
        idx = np.arange(7)
        p = np.stack([p_full[np.ix_([j, j + 7], [j, j + 7])] for j in range(7)])
        off = np.abs(p_full).copy()
        for j in range(7):
            off[np.ix_([j, j + 7], [j, j + 7])] = 0.0
        if off.max() > 1e-9 * np.abs(p_full).max():
            raise InputError("P is not block-diagonal per joint; the MPC decomposition needs it")
        return cls(
            int(horizon),
            float(dt),
            np.column_stack([k_full[idx, idx], k_full[idx, idx + 7]]),
            np.column_stack([np.diag(q_full)[:7], np.diag(q_full)[7:]]),
            np.diag(r_full).copy(),
            p,
            float(alpha),
            -np.asarray(nu_max, float),
            np.asarray(nu_max, float),
            np.asarray(z_lo, float),
            np.asarray(z_hi, float),
        )


@dataclass
class MpcSolution:
    """First input v₀ (7,), the whole Π (7, N), cost, μ, and whether it is certified optimal."""

    v0: NDArray
    pi: NDArray
    cost: float
    mu: float
    ok: bool
    warm_hits: int


class _JointQP:
    """One joint's condensed QP: ē_k = Γ_k Π + r_k with r affine in (z₀, reference)."""

    def __init__(self, problem: MpcProblem, j: int) -> None:
        n, dt = problem.horizon, problem.dt
        ad = np.array([[1.0, dt], [0.0, 1.0]])
        bd = np.array([0.5 * dt * dt, dt])
        kj = problem.k[j]
        acl = ad + np.outer(bd, kj)
        # z̄_k = Φ_k z₀ + Γ_k (Π − c), c_i = K z_d,i
        self.phi = np.zeros((n + 1, 2, 2))
        self.gam = np.zeros((n + 1, 2, n))
        self.phi[0] = np.eye(2)
        for k in range(n):
            self.phi[k + 1] = acl @ self.phi[k]
            self.gam[k + 1] = acl @ self.gam[k]
            self.gam[k + 1][:, k] += bd
        self.kj, self.n, self.dt = kj, n, dt
        qd, rj, pj = np.diag(problem.q[j]), problem.r[j], problem.p[j]
        self.qd, self.rj, self.pj = qd, rj, pj
        h = dt * (np.einsum("kai,ab,kbj->ij", self.gam[:n], qd, self.gam[:n]) + rj * np.eye(n))
        self.h_base = h + self.gam[n].T @ pj @ self.gam[n]
        self.h_term = self.gam[n].T @ pj @ self.gam[n]
        # Inequalities G Π ≤ b(r): v_k box (k < N) and z̄_k box (k = 1…N).
        rows_v = np.einsum("a,kai->ki", kj, self.gam[:n]) + np.eye(n)
        rows_z = self.gam[1:].reshape(2 * n, n)
        self.g = np.vstack([rows_v, -rows_v, rows_z, -rows_z])
        self.active: NDArray = np.zeros(0, dtype=int)

    def solve(self, h: NDArray, f: NDArray, b: NDArray) -> tuple[NDArray, bool, bool]:
        """min ½ΠᵀhΠ + fᵀΠ s.t. GΠ ≤ b: (Π, solved, warm start certified)."""
        act = self.active
        if len(act) <= self.n:
            x, lam = self._equality(h, f, b, act)
            if (
                x is not None
                and np.all(self.g @ x <= b + _KKT_TOL * (1 + np.abs(b)))
                and np.all(lam >= -_KKT_TOL)
            ):
                return x, True, True
        try:
            x, _, _, _, _, iact = quadprog.solve_qp(h, -f, -self.g.T, -b)
        except ValueError:
            return np.zeros(self.n), False, False
        self.active = np.sort(iact[iact > 0] - 1)
        return x, True, False

    def _equality(self, h, f, b, act):
        if len(act) == 0:
            return np.linalg.solve(h, -f), np.zeros(0)
        ga = self.g[act]
        kkt = np.block([[h, ga.T], [ga, np.zeros((len(act), len(act)))]])
        try:
            sol = np.linalg.solve(kkt, np.concatenate([-f, b[act]]))
        except np.linalg.LinAlgError:
            return None, None
        return sol[: self.n], sol[self.n :]


class TubeMpc:
    """Per-joint condensed QPs coupled by the terminal ellipsoid (module docstring)."""

    def __init__(self, problem: MpcProblem) -> None:
        self.problem = problem
        self.joints = [_JointQP(problem, j) for j in range(7)]
        n = problem.horizon
        js = self.joints
        self._phi = np.stack([jq.phi for jq in js])
        self._gam = np.stack([jq.gam for jq in js])
        self._gn = self._gam[:, n]
        self._k = problem.k
        self._qd = np.stack([jq.qd for jq in js])
        self._p = problem.p
        self._h = np.stack([jq.h_base for jq in js])
        self._h_inv = np.linalg.inv(self._h)
        self._s = np.einsum("jai,jik,jbk->jab", self._gn, self._h_inv, self._gn)  # Γ_N H⁻¹ Γ_Nᵀ
        self._sp = np.einsum("jab,jbc->jac", self._s, self._p)
        self._g = np.stack([jq.g for jq in js])
        self._z_hi = np.tile(problem.z_hi, (1, n))
        self._z_lo = np.tile(problem.z_lo, (1, n))

    def data(self, z0: NDArray, zd: NDArray) -> tuple[NDArray, ...]:
        """Condensed data of every joint: offsets r (7, N+1, 2) with ē_k = Γ_k Π + r_k, linear
        term f (7, N), inequality right-hand sides b (7, m) of GΠ ≤ b, constants (7,)."""
        n, dt = self.problem.horizon, self.problem.dt
        zj = np.swapaxes(zd, 0, 1)
        c = np.einsum("jka,ja->jk", zj[:, :-1], self._k)
        r = np.einsum("jkab,jb->jka", self._phi, z0) - np.einsum("jkai,ji->jka", self._gam, c) - zj
        f = dt * np.einsum("jkai,jab,jkb->ji", self._gam[:, :n], self._qd, r[:, :n])
        f += np.einsum("jai,jab,jb->ji", self._gn, self._p, r[:, n])
        const = 0.5 * dt * np.einsum("jka,jab,jkb->j", r[:, :n], self._qd, r[:, :n])
        const += 0.5 * np.einsum("ja,jab,jb->j", r[:, n], self._p, r[:, n])
        kr = np.einsum("jka,ja->jk", r[:, :n], self._k)
        zabs = (r[:, 1:] + zj[:, 1:]).reshape(7, -1)
        vhi, vlo = self.problem.v_hi[:, None], self.problem.v_lo[:, None]
        b = np.concatenate([vhi - kr, kr - vlo, self._z_hi - zabs, zabs - self._z_lo], 1)
        return r, f, b, const

    def _fast(self, r: NDArray, f: NDArray, b: NDArray) -> tuple[NDArray, float] | str:
        """The optimum when no input or state bound is active; else ``"bounds"`` (a bound is
        active: solve the general problem) or ``"infeasible"`` (even without the bounds no plan
        reaches the terminal set, so none with them does).

        Without inequalities, the terminal error under multiplier μ is y(μ) = (I + 2μ S P)⁻¹ y₀
        with S = Γ_N H⁻¹ Γ_Nᵀ and y₀ the unconstrained terminal error (2×2 per joint), so μ is
        a scalar root of a cheap function; the plan is certified if it meets every bound.
        """
        n, alpha = self.problem.horizon, self.problem.alpha
        x0 = -np.einsum("jik,jk->ji", self._h_inv, f)
        y0 = np.einsum("jai,ji->ja", self._gn, x0) + r[:, n]

        def terminal(mu: float) -> NDArray:
            return np.linalg.solve(np.eye(2) + 2 * mu * self._sp, y0[..., None])[..., 0]

        def level(y: NDArray) -> float:
            return float(np.einsum("ja,jab,jb->", y, self._p, y))

        mu = 0.0
        if level(y0) > alpha:
            hi = 1.0
            while level(terminal(hi)) > alpha:
                hi *= 10.0
                if hi > 1e12:
                    return "infeasible"
            mu = brentq(
                lambda m: level(terminal(m)) - alpha, 0.0, hi, xtol=1e-15, rtol=1e-15, maxiter=200
            )
            y = terminal(mu)
            x = -np.einsum(
                "jik,jk->ji",
                self._h_inv,
                f + 2 * mu * np.einsum("jai,jab,jb->ji", self._gn, self._p, y),
            )
        else:
            x = x0
        if np.any(np.einsum("jmi,ji->jm", self._g, x) > b + _KKT_TOL * (1 + np.abs(b))):
            return "bounds"
        return x, mu

    def solve(self, z0: NDArray, zd: NDArray) -> MpcSolution:
        """Optimal Π for measured state z₀ (7, 2) and reference z_d over the horizon (N+1, 7, 2)."""
        r, f, b, const = self.data(z0, zd)
        fast = self._fast(r, f, b)
        if fast == "infeasible":
            return self._failed(z0, zd)
        if fast != "bounds":
            x, mu = fast
            cost = float(
                0.5 * np.einsum("ji,jik,jk->", x, self._h, x) + np.sum(f * x) + const.sum()
            )
            v0 = np.einsum("ja,ja->j", self._k, z0 - zd[0]) + x[:, 0]
            return MpcSolution(v0, x, cost, mu, True, 7)
        datas = [(r[j], f[j], b[j], const[j]) for j in range(7)]
        warm = 0

        def at(mu: float):
            nonlocal warm
            out, level, ok = [], 0.0, True
            for jq, (r, f, b, _) in zip(self.joints, datas, strict=True):
                h = jq.h_base + 2 * mu * jq.h_term
                fm = f + 2 * mu * jq.gam[jq.n].T @ jq.pj @ r[jq.n]
                x, solved, hit = jq.solve(h, fm, b)
                warm += hit
                ok &= solved
                e_n = jq.gam[jq.n] @ x + r[jq.n]
                level += e_n @ jq.pj @ e_n
                out.append(x)
            return np.array(out), level, ok

        alpha = self.problem.alpha
        pi, level, ok = at(0.0)
        mu = 0.0
        if ok and level > alpha:
            hi = 1.0
            _, level_hi, ok = at(hi)
            while ok and level_hi > alpha and hi < 1e12:
                hi *= 10.0
                _, level_hi, ok = at(hi)
            if not ok or level_hi > alpha:
                return self._failed(z0, zd)
            try:
                mu = brentq(
                    lambda m: at(m)[1] - alpha, 0.0, hi, xtol=1e-15, rtol=1e-15, maxiter=200
                )
            except (ValueError, RuntimeError):
                return self._failed(z0, zd)
            pi, level, ok = at(mu)
            if level > alpha * (1 + 1e-9):
                return self._failed(z0, zd)
        if not ok:
            return self._failed(z0, zd)
        cost = self._cost(pi, f, const)
        v0 = np.array([jq.kj @ (z0[j] - zd[0, j]) + pi[j, 0] for j, jq in enumerate(self.joints)])
        return MpcSolution(v0, pi, cost, mu, True, warm)

    def cost(self, pi: NDArray, z0: NDArray, zd: NDArray) -> float:
        """Objective (3.78) of a plan Π (7, N)."""
        _, f, _, const = self.data(z0, zd)
        return self._cost(pi, f, const)

    def _cost(self, pi: NDArray, f: NDArray, const: NDArray) -> float:
        return float(0.5 * np.einsum("ji,jik,jk->", pi, self._h, pi) + np.sum(f * pi) + const.sum())

    def _failed(self, z0: NDArray, zd: NDArray) -> MpcSolution:
        """The saturated terminal controller K ē₀, flagged as not solved."""
        e0 = z0 - zd[0]
        v = np.clip(np.einsum("ja,ja->j", self.problem.k, e0), self.problem.v_lo, self.problem.v_hi)
        return MpcSolution(v, np.zeros((7, self.problem.horizon)), np.nan, np.nan, False, 0)


def reference_solve(problem: MpcProblem, z0: NDArray, zd: NDArray) -> tuple[NDArray, float]:
    """The same problem uncondensed in CVXPY, solved by Clarabel: (Π (7, N), optimal cost)."""
    import cvxpy as cp

    n, dt = problem.horizon, problem.dt
    ad = np.array([[1.0, dt], [0.0, 1.0]])
    bd = np.array([0.5 * dt * dt, dt])
    pi = cp.Variable((7, n))
    cost, cons, terminal = 0, [], 0
    for j in range(7):
        z = cp.Variable((n + 1, 2))
        cons.append(z[0] == z0[j])
        kj = problem.k[j]
        for k in range(n):
            e = z[k] - zd[k, j]
            v = kj @ e + pi[j, k]
            cons += [z[k + 1] == ad @ z[k] + bd * v, v <= problem.v_hi[j], v >= problem.v_lo[j]]
            cons += [z[k + 1] <= problem.z_hi[j], z[k + 1] >= problem.z_lo[j]]
            cost += dt * (
                0.5 * cp.sum(cp.multiply(problem.q[j], cp.square(e)))
                + 0.5 * problem.r[j] * cp.square(pi[j, k])
            )
        e_n = z[n] - zd[n, j]
        cost += 0.5 * cp.quad_form(e_n, problem.p[j])
        terminal += cp.quad_form(e_n, problem.p[j])
    cons.append(terminal <= problem.alpha)
    prob = cp.Problem(cp.Minimize(cost / dt), cons)  # scaled by 1/Δt for the solver's tolerances
    try:
        prob.solve(
            solver=cp.CLARABEL,
            tol_gap_abs=1e-14,
            tol_gap_rel=1e-14,
            tol_feas=1e-14,
            tol_ktratio=1e-12,
            max_iter=500,
            static_regularization_constant=1e-12,
        )
    except cp.SolverError as exc:
        raise InputError(f"the reference solver failed: {exc}") from None
    if prob.status not in ("optimal", "optimal_inaccurate"):
        raise InputError(f"the reference solver reports {prob.status}")
    return np.asarray(pi.value), float(prob.value) * dt
