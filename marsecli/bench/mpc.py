"""``marse bench``'s MPC rows: the solve against DAQP and Clarabel called directly, per state class.

Every peer is given the problem :meth:`~marsecli.control.mpc.TubeMpc.solve` solves, condensed in
the inputs v (:meth:`~marsecli.control.mpc.TubeMpc.condensed`): its matrices are set up once and
only the vectors change from one solve to the next.

* DAQP (dual active set): the QP without the terminal ellipsoid, input bounds as simple bounds,
  the predicted states as two-sided rows; tolerances 1e-10 as marse's KKT certificate. It is the
  same problem where the ellipsoid is inactive at marse's optimum (μ = 0, or dual mode), and it is
  compared only there. Cold: every solve from the empty active set; warm: each solve from the
  previous solve's active set (DAQP's own warm start).
* Clarabel (interior point): the SOCP, the ellipsoid as a second-order cone on Cᵀē_N (P = CCᵀ),
  or the QP in dual mode; tolerances 1e-10. An interior point method has no warm start, so its
  cold and warm figures are the same solves.

States come from closed-loop sequences (the nominal prediction model driven by marse's first
input, the reference moving on) started as the bench draws them — near the terminal set, far
outside it, or on a reference speeding past the velocity limit — and from single states on the
edge of the feasible region (the ellipsoid active in a band so thin that one step leaves it:
each such state starts afresh); a state's class is marse's optimum's: D a state bound active, else
C dual mode (outside the feasible region), else B the ellipsoid active (μ > 0), else A. Cold
solves forget the warm start before each state; warm solves run each sequence in order; each
solver runs in a loop of its own over the states (interleaved, each would run in the cache the
other has just filled: that alone costs a small solve 100 µs here); each state's time is the best
of a few passes. The first input and the cost of every peer solve are
checked against marse's in the same run (first input ≤ 1e-6 abs, cost ≤ 1e-8 rel); where a peer's
differs (an interior point stops at its tolerance, leaving the first input loose where the cost is
flat), a referee decides (:func:`_reference_agrees`). A row passes when its median and p99 ratios
meet the target and marse's optimum agrees with the peer's or, where not, the referee's.
"""

import time
import warnings
from dataclasses import dataclass
from functools import partial

import numpy as np
from numpy.typing import NDArray

from marsecli.bench.rows import BenchRow, row
from marsecli.control.base import joint_step
from marsecli.control.mpc import CondensedQp, MpcProblem, TubeMpc
from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS

__all__ = [
    "CLASSES",
    "TARGETS",
    "ClarabelPeer",
    "DaqpPeer",
    "measure",
    "mpc_peer_rows",
    "state_sequences",
]

#: The state classes, by what is active at marse's optimum.
CLASSES = {
    "A": "ellipsoid and state bounds inactive",
    "B": "ellipsoid active",
    "C": "dual mode (outside the feasible region)",
    "D": "state bounds active",
}
_TOL = 1e-10
_V0_TOL, _COST_TOL = 1e-6, 1e-8


def _bounds_active(qp: CondensedQp, v: NDArray) -> bool:
    z = np.einsum("jmk,jk->jm", qp.g, v)
    slack = np.minimum(qp.z_hi - z, z - qp.z_lo)
    return bool(np.any(slack <= 1e-8 * (1 + np.abs(qp.z_hi))))


def _cost(qp: CondensedQp, v: NDArray) -> float:
    return float(0.5 * np.einsum("jk,jkl,jl->", v, qp.h, v) + np.sum(qp.f * v) + qp.const)


class DaqpPeer:
    """DAQP on the QP without the terminal ellipsoid, set up once (module docstring)."""

    def __init__(self, qp: CondensedQp) -> None:
        import daqp
        from scipy.linalg import block_diag

        self.joints, self.n = qp.f.shape
        self.model = daqp.Model()
        self._a = block_diag(*qp.g)
        self._simple = qp.v_lo.size
        self.model.setup(
            block_diag(*qp.h), *self._vectors(qp), np.zeros(self._simple + len(self._a), np.int32)
        )
        self.model.settings = {"primal_tol": _TOL, "dual_tol": _TOL, "iter_limit": 10_000}
        self._sense = np.zeros(self._simple + len(self._a), np.int32)

    def _vectors(self, qp: CondensedQp):
        upper = np.concatenate([qp.v_hi.ravel(), qp.z_hi.ravel()])
        lower = np.concatenate([qp.v_lo.ravel(), qp.z_lo.ravel()])
        return qp.f.ravel(), self._a, upper, lower

    def solve(self, qp: CondensedQp, warm: bool) -> NDArray | None:
        """The optimal v (7, N), or None if DAQP does not report an optimum."""
        f, _, upper, lower = self._vectors(qp)
        if warm:
            self.model.update(f=f, bupper=upper, blower=lower)
        else:
            self.model.update(f=f, bupper=upper, blower=lower, sense=self._sense)
        x, _, flag, _ = self.model.solve()
        return np.reshape(x, (self.joints, self.n)) if flag > 0 else None


class ClarabelPeer:
    """Clarabel on the SOCP (``terminal``) or the dual-mode QP, set up once (module docstring)."""

    def __init__(self, qp: CondensedQp, terminal: bool) -> None:
        import clarabel
        from scipy import sparse
        from scipy.linalg import block_diag

        self.joints, self.n = qp.f.shape
        self.terminal = terminal
        size = qp.f.size
        eye = np.eye(size)
        g = block_diag(*qp.g)
        rows = [eye, -eye, g, -g]
        cones = [clarabel.NonnegativeConeT(2 * size + 2 * len(g))]
        if terminal:
            ct = np.swapaxes(np.linalg.cholesky(qp.p), 1, 2)
            self._ct = ct
            cone = block_diag(*(ct @ qp.t))
            rows += [np.zeros((1, size)), -cone]
            cones.append(clarabel.SecondOrderConeT(1 + len(cone)))
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = _TOL
        self.solver = clarabel.DefaultSolver(
            sparse.csc_matrix(block_diag(*qp.h)),
            qp.f.ravel(),
            sparse.csc_matrix(np.vstack(rows)),
            self._b(qp),
            cones,
            settings,
        )

    def _b(self, qp: CondensedQp) -> NDArray:
        parts = [qp.v_hi.ravel(), -qp.v_lo.ravel(), qp.z_hi.ravel(), -qp.z_lo.ravel()]
        if self.terminal:
            parts += [[np.sqrt(qp.alpha)], np.einsum("jab,jb->ja", self._ct, qp.c).ravel()]
        return np.concatenate(parts)

    def solve(self, qp: CondensedQp) -> NDArray | None:
        """The optimal v (7, N), or None unless Clarabel reports ``Solved`` or ``AlmostSolved``."""
        self.solver.update(q=qp.f.ravel(), b=self._b(qp))
        result = self.solver.solve()
        if str(result.status) not in ("Solved", "AlmostSolved"):
            return None
        return np.reshape(result.x, (self.joints, self.n))


@dataclass
class _State:
    z0: NDArray
    zd: NDArray
    start: bool  # the first state of its sequence
    kind: str = ""


def _reference(problem: MpcProblem, rng, steps: int, at_limit: bool) -> NDArray:
    """A reference (steps, 7, 2) of constant acceleration from a point inside the box; with
    ``at_limit`` it speeds past the velocity limit, so the state bounds bind."""
    time_ = np.arange(steps) * problem.dt
    base = rng.uniform(problem.z_lo[:, 0] + 0.1, problem.z_hi[:, 0] - 0.1)
    if at_limit:
        vel, acc = problem.z_hi[:, 1] - rng.uniform(1e-3, 1e-2, N_JOINTS), np.full(N_JOINTS, 2.0)
    else:
        vel, acc = rng.uniform(-0.5, 0.5, N_JOINTS), rng.uniform(-1.0, 1.0, N_JOINTS) * problem.v_hi
    zd = np.zeros((steps, N_JOINTS, 2))
    zd[:, :, 0] = base + vel * time_[:, None] + 0.5 * acc * time_[:, None] ** 2
    zd[:, :, 1] = vel + acc * time_[:, None]
    return zd


def _at_boundary(mpc: TubeMpc, zd: NDArray, rng) -> NDArray:
    """A state on the edge of the feasible region along a random error direction (scale by
    bisection, 0.999 of the largest that marse solves without dual mode): the ellipsoid is
    active there only in a thin band, which one closed-loop step leaves."""
    e = rng.normal(size=(N_JOINTS, 2))
    lo, hi = 0.0, 1.0
    while mpc.solve(zd[0] + hi * e, zd).ok:
        lo, hi = hi, 2.0 * hi
        mpc.reset()
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        mpc.reset()
        lo, hi = (mid, hi) if mpc.solve(zd[0] + mid * e, zd).ok else (lo, mid)
    mpc.reset()
    return zd[0] + 0.999 * lo * e


def state_sequences(
    mpc: TubeMpc, count: int, length: int, seed: int = 0
) -> tuple[list[_State], list[CondensedQp]]:
    """``count`` closed-loop sequences of ``length`` states (module docstring), each state with
    its class and its condensed problem; marse solves along the way (dual mode on)."""
    problem, n = mpc.problem, mpc.problem.horizon
    ad, bd = joint_step(problem.dt)
    rng = np.random.default_rng(seed)
    states: list[_State] = []
    for index in range(count):
        draw = index % 4  # near the terminal set, on its boundary, far outside, at the limit
        if draw == 1:
            for _ in range(length):
                zd = _reference(problem, rng, n + 1, False)
                states.append(_State(_at_boundary(mpc, zd, rng), zd, True))
            continue
        zd_all = _reference(problem, rng, length + n + 1, draw == 3)
        e = rng.normal(size=(N_JOINTS, 2))
        e *= np.sqrt(
            problem.alpha
            * {0: 0.5, 2: 60.0, 3: 0.5}[draw]
            / sum(e[j] @ problem.p[j] @ e[j] for j in range(N_JOINTS))
        )
        z = zd_all[0] + e
        mpc.reset()
        for step in range(length):
            zd = zd_all[step : step + n + 1]
            solution = mpc.solve(z, zd, relax=True)
            if solution.status == "fallback":
                break
            states.append(_State(z.copy(), zd.copy(), step == 0))
            z = z @ ad.T + solution.v0[:, None] * bd
    mpc.reset()
    qps = []
    for state in states:
        if state.start:
            mpc.reset()
        solution = mpc.solve(state.z0, state.zd, relax=True)
        qp = mpc.condensed(state.z0, state.zd)
        if _bounds_active(qp, solution.inputs):
            state.kind = "D"
        elif solution.status == "relaxed":
            state.kind = "C"
        else:
            state.kind = "B" if solution.mu > 0 else "A"
        qps.append(qp)
    return states, qps


def _time(fn) -> tuple[float, object]:
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def agreement(qp: CondensedQp, ours: NDArray, theirs: NDArray | None) -> tuple[bool, bool, float]:
    """(first inputs within 1e-6, costs within 1e-8 relative, largest first-input difference)
    of marse's plan and a peer's (None: the peer failed)."""
    if theirs is None:
        return False, False, np.inf
    cost, peer = _cost(qp, ours), _cost(qp, theirs)
    gap = float(np.max(np.abs(ours[:, 0] - theirs[:, 0])))
    return gap <= _V0_TOL, abs(cost - peer) <= _COST_TOL * max(abs(cost), 1.0), gap


def _reference_agrees(mpc: TubeMpc, made: dict, state: _State, ours, qp: CondensedQp) -> bool:
    """Whether marse's first input and cost agree (1e-6 abs, 1e-8 rel) with the referee's: with
    μ > 0 the exact Lagrangian solve (:func:`~marsecli.bench.mpc_reference.lagrangian_solve`;
    an interior point on the cone stops 1e-5 short in v₀), else the polished CVXPY + Clarabel
    reference (compiled into ``made`` once with, once without the terminal constraint)."""
    from marsecli.bench.mpc_reference import ReferenceMpc, lagrangian_solve

    terminal = ours.status == "optimal"
    try:
        if terminal and ours.mu > 0:
            return all(agreement(qp, ours.inputs, lagrangian_solve(qp))[:2])
        if terminal not in made:
            made[terminal] = ReferenceMpc(mpc.problem, terminal=terminal)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pi, cost = made[terminal].solve(state.z0, state.zd)
    except InputError:
        return False
    v0 = np.einsum("ja,ja->j", mpc.problem.k, state.z0 - state.zd[0]) + pi[:, 0]
    gap = np.max(np.abs(ours.v0 - v0))
    return bool(gap <= _V0_TOL and abs(ours.cost - cost) <= _COST_TOL * max(abs(cost), 1.0))


def _settle(tally: list, first: bool, cost: bool, gap: float, referee) -> None:
    """Count one peer solve in ``tally`` = [solves, first inputs that agree, costs that agree,
    largest first-input difference, first inputs decided by the referee, of which marse's
    agrees, peer failures]; what the peer does not match is decided by ``referee()``."""
    tally[0] += 1
    tally[6] += gap == np.inf
    tally[1] += first
    tally[2] += cost
    tally[3] = max(tally[3], gap)
    if not (first and cost):
        tally[4] += 1
        tally[5] += bool(referee())


def measure(mpc: TubeMpc, states: list[_State], qps: list[CondensedQp], passes: int) -> dict:
    """Solve times (s), each state's the best of ``passes`` passes, each solver in a loop of its
    own over the states (so that no solver runs in the cache another has just filled):
    ``times[kind, start, peer]`` the peer's and ``times[kind, start, "marse", peer]`` marse's on
    the same states, start ``"cold"`` or ``"warm"``; ``agree[peer, kind]`` (:func:`_settle`)."""
    daqp_peer = DaqpPeer(qps[0])
    cone, plain = ClarabelPeer(qps[0], True), ClarabelPeer(qps[0], False)
    made: dict = {}  # the references, compiled when first needed
    best: dict[tuple[str, str, int], float] = {}
    agree: dict[tuple[str, str], list] = {}
    for start in ("cold", "warm"):
        for round_ in range(passes):
            solutions = []
            for i, state in enumerate(states):
                if start == "cold" or state.start:
                    mpc.reset()
                took, solution = _time(lambda s=state: mpc.solve(s.z0, s.zd, relax=True))
                best[start, "marse", i] = min(best.get((start, "marse", i), np.inf), took)
                solutions.append(solution)
            peers = {"daqp": [], "clarabel": []}
            for i, (solution, qp) in enumerate(zip(solutions, qps, strict=True)):
                if solution.mu == 0:  # DAQP's problem is marse's
                    peers["daqp"].append((i, lambda q=qp, w=start == "warm": daqp_peer.solve(q, w)))
                if start == "cold":  # an interior point method has no warm start
                    peer = plain if solution.status == "relaxed" else cone
                    peers["clarabel"].append((i, lambda q=qp, p=peer: p.solve(q)))
            for name, solves in peers.items():
                for i, solve in solves:
                    took, v = _time(solve)
                    best[start, name, i] = min(best.get((start, name, i), np.inf), took)
                    if round_ > 0:
                        continue
                    ours, state = solutions[i], states[i]
                    referee = partial(_reference_agrees, mpc, made, state, ours, qps[i])
                    tally = agree.setdefault((name, state.kind), [0, 0, 0, 0.0, 0, 0, 0])
                    _settle(tally, *agreement(qps[i], ours.inputs, v), referee)
    times: dict[tuple, list[float]] = {}
    for i, state in enumerate(states):
        for start in ("cold", "warm"):
            for peer in ("daqp", "clarabel"):
                theirs = best.get((start, peer, i), best.get(("cold", peer, i)))
                if theirs is None or (peer == "daqp" and (start, peer, i) not in best):
                    continue
                times.setdefault((state.kind, start, peer), []).append(theirs)
                times.setdefault((state.kind, start, "marse", peer), []).append(
                    best[start, "marse", i]
                )
    return {"times": times, "agree": agree}


#: Speed targets: marse's median and p99 at least this many times faster than the peer's.
TARGETS = {"daqp": 2.0, "clarabel": 50.0}
_PEERS = {"daqp": ("A", "C", "D"), "clarabel": ("A", "B", "C", "D")}
_HOW = {
    "daqp": "DAQP QP without the ellipsoid, set up once, tol 1e-10",
    "clarabel": "Clarabel SOCP (QP in dual mode), set up once, tol 1e-10, no warm start",
}


def mpc_peer_rows(problem: MpcProblem, quick: bool) -> dict[str, BenchRow]:
    """The rows ``mpc_vs_<peer>_<class>_<cold|warm>`` (module docstring): marse's median and
    p99 against the peer's on the same states, the agreement of every peer solve."""

    mpc = TubeMpc(problem)  # compiled and warmed up by the sequences' solves, not timed
    states, qps = state_sequences(mpc, 12 if quick else 48, 5 if quick else 10)
    result = measure(mpc, states, qps, 1 if quick else 3)
    times, agree = result["times"], result["agree"]
    rows = {}
    for peer, classes in _PEERS.items():
        for kind in classes:
            for start in ("cold", "warm"):
                theirs = np.asarray(times.get((kind, start, peer), []))
                if theirs.size == 0:
                    continue
                total, first, cost, gap, decided, right, failed = agree[peer, kind]
                ours = np.asarray(times[kind, start, "marse", peer])
                median = (np.median(ours), np.median(theirs))
                p99 = (np.percentile(ours, 99), np.percentile(theirs, 99))
                target = TARGETS[peer]
                # where the peer's first input or cost differs (an interior point stops at its
                # tolerance, which leaves the first input loose where the cost is flat), the
                # polished reference decides: the row agrees only if marse's optimum is right
                agrees = right == decided
                passed = median[1] >= target * median[0] and p99[1] >= target * p99[0] and agrees
                rows[f"mpc_vs_{peer}_{kind}_{start}"] = row(
                    median[0],
                    median[1],
                    f"median and p99 >= {target:g}x faster, optimum agrees",
                    passed,
                    f"class {kind} ({CLASSES[kind]}), {start}, {theirs.size} states: "
                    f"median {median[0] * 1e6:.1f} vs {median[1] * 1e6:.1f} us "
                    f"({median[1] / median[0]:.1f}x), p99 {p99[0] * 1e6:.1f} vs "
                    f"{p99[1] * 1e6:.1f} us ({p99[1] / p99[0]:.1f}x); {peer} agrees: cost "
                    f"{cost}/{total}, first input {first}/{total} (max diff {gap:.1e}), "
                    f"{failed} failed; where not, the referee (mu > 0: DAQP on the Lagrangian, "
                    f"mu by Brent; else polished CVXPY + Clarabel) agrees with marse "
                    f"{right}/{decided}; "
                    f"{_HOW[peer]}",
                )
    return rows
