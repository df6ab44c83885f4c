"""The robust MPC of (3.76)–(3.82) on the feedback-linearised arm, solved per joint.

Prediction model (3.77), discretised exactly at Δt: for each joint the double integrator
z̄ = [q̄, q̄̇], ``z̄ₖ₊₁ = A_d z̄ₖ + B_d vₖ`` with ``vₖ = K ēₖ + Πₖ`` (3.82) and ``ēₖ = z̄ₖ − z_d,ₖ``.
Cost (3.78)–(3.80): ``Δt Σ_{k<N} (½ēₖᵀQēₖ + ½ΠₖᵀRΠₖ) + ½ē_NᵀPē_N``. Constraints (3.76): ``vₖ`` in
the (tightened) input box — (3.76) writes the box on Π, but bounding the applied v = Kē + Π is
what keeps the torque within its limits — ``z̄ₖ`` (k ≥ 1) in the (tightened) state box, and the
terminal ellipsoid ``Σⱼ ē_N,ⱼᵀPⱼē_N,ⱼ ≤ α``.

Structure. Q, R and K are diagonal per joint and P, from (3.85), is block-diagonal in the joints'
(q, q̇) pairs, so everything but the terminal ellipsoid separates, and the joints are coupled by
one Lagrange multiplier μ ≥ 0 on the ellipsoid (strong duality holds: the problem is convex with a
strictly feasible point).

The online solve (:meth:`TubeMpc.solve`) works on the inputs v themselves (Π = W(v − Kr) is a
bijection), where the input box becomes simple bounds. Block principal pivoting on those bounds
runs for all seven joints at once, warm-started from the previous step's active set; for each
candidate set the plan is an affine map of the measured state and the reference, cached with the
eigen-factors that turn the terminal condition into a scalar secular equation for μ (solved by
safeguarded Newton). The result is accepted only when it is certified: KKT conditions to 1e-10,
terminal level ≤ α, state bounds met. A state outside the feasible region is recognised exactly,
before any pivoting — the least terminal level any input plan can reach is the distance from the
origin to a polygon (a zonotope) per joint — and then, in dual mode, the problem is solved
without the terminal constraint. When state bounds are active (or the pivoting does not settle),
every bound is handled by the compiled dual active-set method of
:mod:`marsecli.control.mpc.state_bounded`, warm-started from the previous such solve (or, with none,
from the pivoting's last input set), μ by the secular equation of its active sets, certified by
the same KKT check; a run of such states goes to it directly. The whole route is one compiled
call (:mod:`marsecli.control.mpc.route`); Python only factors a pivoting set met for the first
time. If anything fails, the saturated terminal controller K ē is returned, flagged
``"fallback"``.

:mod:`marsecli.bench.mpc_reference` solves the same problem independently (CVXPY + Clarabel,
polished): the bench and the tests compare the two.
"""

from collections.abc import Callable
from functools import partial

import numpy as np
from numpy.typing import NDArray

from marsecli.control.mpc import route as mpc_route
from marsecli.control.mpc.constraints import inverse_factor
from marsecli.control.mpc.feasibility import min_level, zonotope
from marsecli.control.mpc.ism_step import IsmLaw, IsmStep
from marsecli.control.mpc.packing import pack
from marsecli.control.mpc.pivoting import PivotingData, SetFactors, set_factors
from marsecli.control.mpc.problem import CondensedQp, JointQp, MpcProblem, MpcSolution
from marsecli.control.mpc.set_store import SetStore
from marsecli.control.mpc.start import new_cache
from marsecli.control.mpc.state_bounded import BoundedData, WarmSets, problem_data, state_bounded
from marsecli.control.mpc.tolerances import KKT_TOL as _KKT_TOL
from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS

__all__ = ["TubeMpc"]


#: The status word of a route outcome that found a plan.
_WORDS = {mpc_route.OPTIMAL: "optimal", mpc_route.RELAXED: "relaxed"}


class TubeMpc:
    """Per-joint condensed QPs coupled by the terminal ellipsoid (module docstring).

    ``learned=True`` is the learning-based MPC (4.34): the cost is taken along the learned
    prediction z̃ₖ = z̄ₖ + Dₖ, where D (the effect of the learned disturbance, given for each
    solve) shifts the predicted states, while the constraints and the terminal condition stay on
    the nominal z̄. D enters the data affinely, like the reference, so the solver is unchanged.
    """

    def __init__(self, problem: MpcProblem, *, learned: bool = False) -> None:
        n = problem.horizon
        if not 1 <= n <= 31:
            raise InputError(f"MPC horizon {n}: 1 to 31 steps are supported")
        self.problem = problem
        self.joints = [JointQp(problem, j) for j in range(N_JOINTS)]
        js = self.joints
        self._phi = np.stack([jq.phi for jq in js])
        self._gam = np.stack([jq.gam for jq in js])
        self._gn = self._gam[:, n]
        self._k = problem.k
        self._qd = np.stack([jq.qd for jq in js])
        self._p = problem.p
        self._h = np.stack([jq.h_base for jq in js])
        self._g = np.stack([jq.g for jq in js])
        self._z_hi = np.tile(problem.z_hi, (1, n))
        self._z_lo = np.tile(problem.z_lo, (1, n))
        # The plan in the inputs themselves: v = VΠ + Kr with V the (unit lower-triangular) input
        # rows of G, so Π = W(v − Kr), W = V⁻¹, and the input bounds become simple bounds on v.
        self._w = np.linalg.inv(self._g[:, :n])
        self._hv = np.einsum("jki,jkl,jlm->jim", self._w, self._h, self._w)
        self._t = np.einsum("jai,jik->jak", self._gn, self._w)  # ē_N = T v + c
        self._gz = np.einsum("jmi,jik->jmk", self._g[:, 2 * n :], self._w)
        self._chol = np.linalg.cholesky(self._p)  # P = C Cᵀ per joint
        self._v_lo = np.repeat(problem.v_lo[:, None], n, 1)
        self._v_hi = np.repeat(problem.v_hi[:, None], n, 1)
        self._bounds = np.stack(
            [
                self._v_lo,
                self._v_hi,
                self._v_lo - _KKT_TOL * (1 + np.abs(self._v_lo)),
                self._v_hi + _KKT_TOL * (1 + np.abs(self._v_hi)),
            ]
        )
        # the inputs' and the states' rows of the state-bounded problem (:mod:`.state_bounded`)
        self._rows = np.concatenate(
            [np.broadcast_to(np.eye(n), (N_JOINTS, n, n)), self._gz[:, : 2 * n]], 1
        )
        self._scale = np.linalg.norm(self._rows, axis=2)
        self._j0 = np.stack([inverse_factor(h) for h in self._hv])
        self._tpt = np.einsum("jai,jab,jbk->jik", self._t, self._p, self._t)
        self._no_margin = np.zeros((N_JOINTS, 4 * n))
        self._route: mpc_route.RouteData | None = None  # the route's arrays (_route_data)
        self.learned = learned
        self.cap: int | None = None  # pivots allowed per solve (a solver-cap fault); None: all
        self._width = 2 * (n + 2) + (2 * n if learned else 0)  # u = [z₀, z_d, (D₁…D_N)]
        # the offsets D of a solve given none: zeros, or no rows for a nominal MPC
        self._no_offset = np.zeros((n if learned else 0, N_JOINTS, 2))
        self._maps()
        self._zonotope = zonotope(self._chol, self._t, self._v_lo, self._v_hi, self._c_map)
        self._bounded_data = BoundedData(
            self._hv,
            self._j0,
            self._tpt,
            self._t,
            self._p,
            self._chol,
            self._rows,
            self._scale,
            # u-major, as problem_data reads them
            *(np.ascontiguousarray(np.swapaxes(m, 1, 2)) for m in (self._f_map, self._c_map)),
            self._bz_lin,
            self._v_lo,
            self._v_hi,
        )
        self._cache = new_cache(self._j0, self._rows, self._scale)
        # the pivoting's factored sets
        factors = (self._hv, self._t, self._chol, self._f_map, self._c_map, self._v_lo, self._v_hi)
        self._sets = SetStore(partial(set_factors, *factors), N_JOINTS, n)
        self._warm = np.zeros((2, N_JOINTS, self.problem.horizon), bool)  # inputs at lower, upper
        self._active = self._warm.copy()  # the set being pivoted
        sets = np.zeros((N_JOINTS, 6 * self.problem.horizon), np.int64)  # state_bounded's start
        # [μ of the last plan, a state bound was active in it (start with state_bounded), a
        # plan was made since the last reset]
        self._state = np.zeros(3)
        self._warm_sets = WarmSets(sets, np.zeros(N_JOINTS, np.int64), self._cache, self._state)

    def _maps(self) -> None:
        """Everything the v-form needs is linear in u = [z₀, z_d,0…N] per joint (24 numbers):
        the maps are read off :meth:`data` at unit vectors (it is affine in u), then composed."""
        n = self.problem.horizon
        width = self._width
        rows_r, rows_rc, rows_f, rows_b = [], [], [], []
        for i in range(width + 1):
            u = np.zeros(width)
            if i < width:
                u[i] = 1.0
            zd = np.tile(u[2 : 2 * n + 4].reshape(n + 1, 1, 2), (1, N_JOINTS, 1))
            dd = np.tile(u[2 * n + 4 :].reshape(-1, 1, 2), (1, N_JOINTS, 1))
            r, f, b, _ = self.data(np.tile(u[:2], (N_JOINTS, 1)), zd, dd if self.learned else None)
            rc = r.copy()  # the errors the cost sees
            if self.learned:
                rc[:, 1:] += np.swapaxes(dd, 0, 1)
            rows_r.append(r)
            rows_rc.append(rc)
            rows_f.append(f)
            rows_b.append(b)
        b0 = rows_b.pop()
        rows_r.pop(), rows_rc.pop(), rows_f.pop()
        rm = np.stack(rows_r, -1)  # (7, N+1, 2, 24): r_k = Rm_k u
        rcm = np.stack(rows_rc, -1)
        fm = np.stack(rows_f, -1)  # (7, N, 24)
        bm = np.stack(rows_b, -1) - b0[..., None]
        krm = np.einsum("jkau,ja->jku", rm[:, :n], self._k)
        self._f_map = np.einsum("jki,jku->jiu", self._w, fm) - self._hv @ krm
        self._c_map = rm[:, n] - self._t @ krm
        self._bz_map = bm[:, 2 * n :] + self._gz @ krm
        self._bz0 = b0[:, 2 * n :]
        # the state box's bounds depend on u through z₀ alone (z̄ follows from z₀ and v): their
        # coefficients of (z₀, 1), and the predicted states' rows, for the pivoting's check
        self._bz_lin = np.concatenate([self._bz_map[..., :2], self._bz0[..., None]], 2)
        self._gz_rows = np.ascontiguousarray(np.swapaxes(self._gz[:, : 2 * n], 1, 2))  # x-major
        self._bz_tol = _KKT_TOL * (1 + np.abs(self._bz0))
        self._kr_map = krm
        dt = self.problem.dt
        c0 = dt * np.einsum("jkau,jab,jkbv->juv", rcm[:, :n], self._qd, rcm[:, :n])
        c0 += np.einsum("jau,jab,jbv->juv", rcm[:, n], self._p, rcm[:, n])
        cross = np.einsum("jiu,jik,jkv->juv", fm, self._w, krm)
        self._const_map = (
            c0 + np.swapaxes(krm, 1, 2) @ self._hv @ krm - cross - np.swapaxes(cross, 1, 2)
        )

    def reset(self) -> None:
        """Forget the warm start (the active bounds of the previous plan), in place: the
        compiled route's arguments (:meth:`_route_data`) stay valid."""
        self._warm[:] = False
        self._active[:] = False
        self._warm_sets[0][:] = 0
        self._warm_sets[1][:] = 0
        self._state[:] = 0.0

    def data(self, z0: NDArray, zd: NDArray, dd: NDArray | None = None) -> tuple[NDArray, ...]:
        """Condensed data of every joint: offsets r (7, N+1, 2) with ē_k = Γ_k Π + r_k, linear
        term f (7, N), inequality right-hand sides b (7, m) of GΠ ≤ b, constants (7,); the cost
        on ē_k + D_k for the learned offsets ``dd`` = D₁…D_N (N, 7, 2) if given."""
        n, dt = self.problem.horizon, self.problem.dt
        zj = np.swapaxes(zd, 0, 1)
        c = np.einsum("jka,ja->jk", zj[:, :-1], self._k)
        r = np.einsum("jkab,jb->jka", self._phi, z0) - np.einsum("jkai,ji->jka", self._gam, c) - zj
        rc = r.copy()
        if dd is not None:
            rc[:, 1:] += np.swapaxes(dd, 0, 1)
        f = dt * np.einsum("jkai,jab,jkb->ji", self._gam[:, :n], self._qd, rc[:, :n])
        f += np.einsum("jai,jab,jb->ji", self._gn, self._p, rc[:, n])
        const = 0.5 * dt * np.einsum("jka,jab,jkb->j", rc[:, :n], self._qd, rc[:, :n])
        const += 0.5 * np.einsum("ja,jab,jb->j", rc[:, n], self._p, rc[:, n])
        kr = np.einsum("jka,ja->jk", r[:, :n], self._k)
        zabs = (r[:, 1:] + zj[:, 1:]).reshape(N_JOINTS, -1)
        vhi, vlo = self.problem.v_hi[:, None], self.problem.v_lo[:, None]
        b = np.concatenate([vhi - kr, kr - vlo, self._z_hi - zabs, zabs - self._z_lo], 1)
        return r, f, b, const

    def solve(
        self,
        z0: NDArray,
        zd: NDArray,
        dd: NDArray | None = None,
        *,
        relax: bool = False,
        tighten: NDArray | None = None,
    ) -> MpcSolution:
        """Optimal Π for measured state z₀ (7, 2) and reference z_d over the horizon (N+1, 7, 2)
        (and, for a learned MPC, the offsets D₁…D_N (N, 7, 2) of the learned prediction; zero
        if not given). ``tighten`` (N, 7, 2) ≥ 0 moves the state bounds of z̄₁…z̄_N inwards by
        that much (the cautious MPC's margin).

        When no plan reaches Ω_α (certified by :meth:`_min_level`) the state is outside the
        feasible region: with ``relax`` the problem without the terminal constraint (terminal
        cost kept) is solved, the dual-mode step (status ``"relaxed"``); otherwise, and if a
        solve fails, the saturated terminal controller is returned (status ``"fallback"``).
        """
        if dd is None or not self.learned:
            dd = self._no_offset
        z0, zd = np.ascontiguousarray(z0, float), np.ascontiguousarray(zd, float)
        dd = np.ascontiguousarray(dd, float)
        margin = self._no_margin
        if tighten is not None:
            margin = np.swapaxes(tighten, 0, 1).reshape(N_JOINTS, -1)
            margin = np.concatenate([margin, margin], 1)  # upper and lower bounds alike
        outcome, v, mu = self._solve_routed(mpc_route.solve, z0, zd, dd, margin, relax)
        if outcome == mpc_route.FALLBACK:
            return self._failed(z0, zd)

        def detail(v=v) -> tuple[NDArray, float]:
            u = pack(z0, zd, dd)[:, :-1, None]
            f_v = (self._f_map @ u)[..., 0]
            pi = (self._w @ (v[..., None] - self._kr_map @ u))[..., 0]
            cost = 0.5 * np.sum(v * (self._hv @ v[..., None])[..., 0]) + np.sum(f_v * v)
            return pi, float(cost + 0.5 * np.sum(u * (self._const_map @ u)))

        return MpcSolution(v[:, 0].copy(), mu, _WORDS[outcome], detail, v)

    def solve_ism(
        self, z0: NDArray, zd: NDArray, step: IsmStep, law: IsmLaw
    ) -> tuple[str, NDArray]:
        """The nominal MPC's step in dual mode (:meth:`solve` with ``relax``, z₀ (7, 2) and z_d
        (N+1, 7, 2) contiguous) and the ISM's command on its first input in one compiled call
        (:func:`~marsecli.control.mpc.route.solve_ism` of the ISM's ``step`` and ``law``):
        (status, τ); after a failed solve (status ``"fallback"``) the saturated terminal
        controller's v₀ instead of τ, the ISM not applied."""
        outcome, out = self._solve_routed(
            mpc_route.solve_ism, z0, zd, self._no_offset, self._no_margin, True, step, law
        )
        if outcome == mpc_route.FALLBACK:
            return "fallback", self._failed(z0, zd).v0
        return _WORDS[outcome], out

    def _solve_routed(
        self,
        route: Callable[..., tuple],
        z0: NDArray,
        zd: NDArray,
        dd: NDArray,
        margin: NDArray,
        relax: bool,
        *extra,
    ) -> tuple:
        """``route`` (:func:`~marsecli.control.mpc.route.solve` or ``solve_ism``) on these
        arguments, the solver cap and the route's data, again after factoring the active sets
        it found missing, until none is: its result."""
        cap = -1 if self.cap is None else self.cap
        while True:
            result = route(z0, zd, dd, margin, relax, cap, *extra, self._route_data())
            if result[0] != mpc_route.MISSING:
                return result
            self._sets.factor(self._active[0], self._active[1])
            self._route = None  # the stores may have grown or started again

    def _route_data(self) -> mpc_route.RouteData:
        """The compiled route's arrays as one argument, packed again after a new factor (which
        may replace the stores; everything else is written in place)."""
        if self._route is None:
            self._route = mpc_route.route_data(
                self.problem.alpha,
                SetFactors(*self._sets.store),
                PivotingData(
                    self._sets.keys,
                    self._sets.count,
                    self._p,
                    self._warm,
                    self._active,
                    self._bounds,
                    self._gz_rows,
                    self._bz_lin,
                    self._bz_tol,
                ),
                self._zonotope,
                self._bounded_data,
                self._warm_sets,
            )
        return self._route

    def _state_bounded(
        self, u: NDArray, margin: NDArray | None, status: str, relax: bool
    ) -> tuple[str, tuple[NDArray, float] | None]:
        """The problem with every bound, by the active-set method alone
        (:func:`~marsecli.control.mpc.state_bounded.state_bounded`) warm-started from the
        previous such solve: (status, plan or None). With the terminal constraint unless ``status``
        is already ``"relaxed"``; if no plan reaches Ω_α, without it in dual mode (``relax``)."""
        margin = self._no_margin if margin is None else margin
        found, terminal, v, mu = state_bounded(
            problem_data(u, margin, self._bounded_data),
            status == "optimal",
            relax,
            self._min_level(u),
            self.problem.alpha,
            self._bounded_data,
            self._warm_sets,
        )
        if not found:
            return status, None
        return ("optimal" if terminal else "relaxed"), (v, mu)

    def condensed(self, z0: NDArray, zd: NDArray, dd: NDArray | None = None) -> CondensedQp:
        """The problem :meth:`solve` solves for these arguments (no cautious margin), condensed
        in v (:class:`CondensedQp`): what a peer solver is given in ``marse bench``."""
        n = self.problem.horizon
        if dd is None or not self.learned:
            dd = self._no_offset
        u = pack(z0, zd, dd)[:, :-1, None]
        bz = (self._bz_map @ u)[..., 0] + self._bz0
        const = 0.5 * float(np.sum(u * (self._const_map @ u)))
        return CondensedQp(
            self._hv,
            (self._f_map @ u)[..., 0],
            const,
            self._v_lo,
            self._v_hi,
            self._gz[:, : 2 * n],
            -bz[:, 2 * n :],
            bz[:, : 2 * n],
            self._t,
            (self._c_map @ u)[..., 0],
            self._p,
            self.problem.alpha,
        )

    def _min_level(self, u: NDArray) -> float:
        """min Σⱼ ē_N,ⱼᵀPⱼē_N,ⱼ over plans in the input box (state bounds ignored: a lower bound).

        Per joint the reachable ē_N form a zonotope c + T·box in the plane; in w = Cᵀē_N
        coordinates the level is |w|², so the minimum is the squared distance from the origin
        to a convex polygon (:func:`~marsecli.control.mpc.feasibility.zonotope`), found exactly on
        its edges.
        """
        return min_level(self._zonotope, u[:, :-1])

    def _failed(self, z0: NDArray, zd: NDArray) -> MpcSolution:
        """The saturated terminal controller K ē₀, flagged as not solved."""
        e0 = z0 - zd[0]
        v = np.clip(np.einsum("ja,ja->j", self.problem.k, e0), self.problem.v_lo, self.problem.v_hi)
        plan = np.zeros((N_JOINTS, self.problem.horizon))
        return MpcSolution(v, np.nan, "fallback", lambda: (plan, np.nan))
