"""Terminal ingredients of the robust MPC (3.83)–(3.87), with every condition checked.

For the double integrators (3.60) and a terminal controller ū = K_mpc ē (3.83) with
K_mpc = [diag(k_i1), diag(k_i2)] (3.84):

* stability: k_i1 < 0 and k_i2 < 0 make each joint's A + BK Hurwitz; (3.84)'s extra condition
  k_i2² + 4k_i1 > 0 (real eigenvalues) is reported, not assumed — several published gains fail it;
* η: (3.85) needs A_η = A + BK + ηI Hurwitz, i.e. η < −max Re λ(A + BK). A given η is checked;
  a failing one is refused, or, when asked, repaired to 90 % of the bound (recorded);
* P: the Lyapunov equation A_ηᵀP + PA_η + Q + KᵀRK = 0, the equality case of (3.85), solved by
  SciPy; any P with a negative semi-definite left-hand side of (3.85) would do;
* α: the largest level with K Ω_α ⊆ U ⊖ A for Ω_α = {ē : ēᵀPē ≤ α} (Chen & Allgöwer 1998),
  where A = {|a| ≤ a_max} is the input reserve: the reference acceleration the input must also
  carry while it tracks, and the friction it must overcome (the thesis's condition
  K Ω_α ⊆ U holds for a resting, frictionless arm only):
  max_{ē∈Ω_α} K_i ē = √(α K_i P⁻¹ K_iᵀ), so α_U = min_i (ν_max,i − a_max,i)² / (K_i P⁻¹ K_iᵀ);
  and, the state
  version, the largest α with Ω_α inside an error box |ē_j| ≤ m_j: α_Z = min_j m_j² / (P⁻¹)_jj.
  The level used is min(requested, α_U, α_Z), and a requested level above it is reported.

The input box on ν (Assumption 1) comes from the torque limits with the nominal model, made
conservative over the exercise workspace: see :func:`virtual_input_box`.
"""

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg import eigh, solve_continuous_lyapunov

from marsecli.control.base import double_integrator
from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.model import mass_matrix

__all__ = [
    "TerminalIngredients",
    "TerminalSet",
    "certify_terminal_set",
    "contains",
    "enlarged_terminal_set",
    "terminal_ingredients",
    "terminal_shape",
    "virtual_input_box",
]


@dataclass(frozen=True)
class TerminalIngredients:
    """K (7, 14), Q (14, 14), R (7, 7), η, P (14, 14), level α, input box ν_max (7,), and the
    record of every check and repair."""

    k: NDArray
    q: NDArray
    r: NDArray
    eta: float
    p: NDArray
    alpha: float
    nu_max: NDArray
    checks: dict = field(default_factory=dict)


def virtual_input_box(
    arm: Arm,
    model: pin.Model,
    limits: str = "exercise",
    samples: int = 2000,
    seed: int = 0,
    shape: NDArray | None = None,
    reserve: NDArray | None = None,
) -> NDArray:
    """Symmetric box |ν_j| ≤ ν_max,j such that Γ = M₀ν + h₀ stays within the torque limits for
    every sampled posture of the ``limits`` box and velocity within the velocity limits.

    The box is a + s·c with a ``reserve`` a (the reference's own acceleration and the friction
    the input must overcome, carried before any feedback) and the largest multiple s of a
    ``shape`` c: its worst corner at a sample is Σ_j |M₀,ij| (a_j + s c_j), which must fit the
    torque left on the tighter side, min(Γ_max,i − h₀,i, h₀,i − Γ_min,i) (the asymmetric limits
    leave room for gravity). The default shape is each joint's own capacity, Γ̄_j / max_q M₀,jj;
    :func:`terminal_shape` gives the shape that maximises the terminal level α. The box is
    Pareto-optimal: the binding row couples every joint (M₀ has no zero entries), so no
    ν_max,j can grow alone.
    """
    rng = np.random.default_rng(seed)
    box = arm.limits(limits)
    data = model.createData()
    lo, hi = np.asarray(arm.torque_min), np.asarray(arm.torque_max)
    masses, biases = [], []
    for _ in range(samples):
        q = rng.uniform(box.lower, box.upper)
        dq = rng.uniform(-1, 1, N_JOINTS) * np.asarray(arm.velocity_max)
        masses.append(np.abs(mass_matrix(model, data, q)))
        biases.append(pin.nonLinearEffects(model, data, q, dq))
    masses, biases = np.array(masses), np.array(biases)
    room = np.minimum(hi - biases, biases - lo)  # torque left on both sides at each sample
    if np.any(room <= 0):
        raise InputError("gravity and Coriolis torques alone exceed the torque limits somewhere")
    if shape is None:
        shape = np.minimum(-lo, hi) / masses[:, np.arange(N_JOINTS), np.arange(N_JOINTS)].max(0)
    shape = np.asarray(shape, float)
    reserve = np.zeros(N_JOINTS) if reserve is None else np.asarray(reserve, float)
    left = room - masses @ reserve
    if np.any(left <= 0):
        raise InputError("the torque limits cannot carry the reserved reference acceleration")
    return reserve + float(np.min(left / (masses @ shape))) * shape


def terminal_shape(k: NDArray, p: NDArray) -> NDArray:
    """c_i = max_{ēᵀPē ≤ 1} K_i ē = √(K_i P⁻¹ K_iᵀ): with the input box s·c the terminal level
    α_U of (3.87) is s², the largest any box under the same torque budget allows."""
    return np.sqrt(np.einsum("ij,jk,ik->i", k, np.linalg.inv(p), k))


def _eigen_bound(k1: NDArray, k2: NDArray) -> NDArray:
    """max Re λ(A + BK) per joint for ë = k1 e + k2 ė."""
    disc = k2**2 + 4 * k1
    root = np.sqrt(np.maximum(disc, 0.0))
    return np.where(disc >= 0, (k2 + root) / 2, k2 / 2)


def terminal_ingredients(
    k1: NDArray,
    k2: NDArray,
    q_diag: NDArray,
    r_diag: NDArray,
    nu_max: NDArray | Callable[[NDArray], NDArray],
    *,
    eta: float | None = None,
    repair: bool = False,
    level: float | None = None,
    error_box: NDArray | None = None,
    reserve: NDArray | None = None,
) -> TerminalIngredients:
    """Check and compute the terminal ingredients (module docstring). ``nu_max`` is the input
    box, or a function that makes one from the :func:`terminal_shape` of the computed P."""
    k1, k2 = np.asarray(k1, float), np.asarray(k2, float)
    q_diag, r_diag = np.asarray(q_diag, float), np.asarray(r_diag, float)
    if (
        k1.shape != (N_JOINTS,)
        or k2.shape != (N_JOINTS,)
        or q_diag.shape != (2 * N_JOINTS,)
        or r_diag.shape != (N_JOINTS,)
    ):
        raise InputError(
            f"K_mpc needs {N_JOINTS} + {N_JOINTS} gains, Q {2 * N_JOINTS} and R {N_JOINTS} "
            "diagonal entries"
        )
    if np.any(q_diag <= 0) or np.any(r_diag <= 0):
        raise InputError("Q and R must be positive diagonal matrices")
    unstable = [i + 1 for i in range(N_JOINTS) if not (k1[i] < 0 and k2[i] < 0)]
    if unstable:
        raise InputError(
            f"K_mpc does not stabilise joint(s) {unstable}: (3.84) needs k_i1 < 0 and k_i2 < 0"
        )
    checks: dict = {}
    disc = k2**2 + 4 * k1
    checks["real_eigenvalues_3_84"] = {
        "holds": bool(np.all(disc > 0)),
        "failing_joints": [i + 1 for i in range(N_JOINTS) if disc[i] <= 0],
    }
    bound = float(-_eigen_bound(k1, k2).max())
    checks["eta_bound"] = bound
    if eta is None:
        eta_used, checks["eta"] = 0.9 * bound, "chosen as 90 % of the bound"
    elif eta < bound and eta > 0:
        eta_used, checks["eta"] = float(eta), "given, satisfies the bound"
    elif repair:
        eta_used = 0.9 * bound
        checks["eta"] = f"given {eta:g} violates eta < {bound:.4g}; repaired to {eta_used:.4g}"
        checks["repaired"] = {"eta": {"given": float(eta), "used": eta_used}}
    else:
        slow = int(np.argmax(_eigen_bound(k1, k2))) + 1
        raise InputError(
            f"eta = {eta:g} violates eta < -lambda_max(A + B K_mpc) = {bound:.4g} (slowest joint "
            f"{slow}: k = {-k1[slow - 1]:g}, {-k2[slow - 1]:g}); choose a smaller eta",
            remedy="repair",
        )
    a, b = double_integrator()
    k = np.hstack([np.diag(k1), np.diag(k2)])
    q, r = np.diag(q_diag), np.diag(r_diag)
    a_eta = a + b @ k + eta_used * np.eye(2 * N_JOINTS)
    p = solve_continuous_lyapunov(a_eta.T, -(q + k.T @ r @ k))
    p = 0.5 * (p + p.T)
    if np.linalg.eigvalsh(p).min() <= 0:
        raise InputError("the terminal penalty P from (3.85) is not positive definite")
    p_inv = np.linalg.inv(p)
    demand = terminal_shape(k, p)
    nu_max = np.asarray(nu_max(demand) if callable(nu_max) else nu_max, float)
    reserve = np.zeros(N_JOINTS) if reserve is None else np.asarray(reserve, float)
    if np.any(nu_max <= reserve):
        raise InputError("the input box does not exceed the reserved reference acceleration")
    alpha_u = float(np.min((nu_max - reserve) / demand) ** 2)
    alpha_z = np.inf
    if error_box is not None:
        alpha_z = float(np.min(np.asarray(error_box, float) ** 2 / np.diag(p_inv)))
    alpha = min(alpha_u, alpha_z) if level is None else min(float(level), alpha_u, alpha_z)
    checks["alpha"] = {
        "input_bound": alpha_u,
        "state_bound": alpha_z,
        "requested": level,
        "used": alpha,
    }
    if level is not None and level > min(alpha_u, alpha_z):
        checks["alpha"]["note"] = f"requested {level:g} exceeds the largest admissible level"
    return TerminalIngredients(k, q, r, eta_used, p, alpha, nu_max, checks)


@dataclass(frozen=True)
class TerminalSet:
    """An enlarged terminal set Ω = {ē : ēᵀPē ≤ α} (P (14, 14), block-diagonal per joint), the
    Chen–Allgöwer set it contains (P_ca, α_ca), and its certificate
    (:func:`certify_terminal_set`)."""

    p: NDArray
    alpha: float
    p_ca: NDArray
    alpha_ca: float
    checks: dict = field(default_factory=dict)


#: The margin the SDP keeps on its two decrease conditions, so that the exact certificate holds
#: despite the solver's tolerances, and the relative tolerance of the bounds' certificate (where
#: the enlarged set and Chen–Allgöwer's touch the same bound).
_MARGIN = 1e-6
_TOL = 1e-7


def enlarged_terminal_set(
    terminal: TerminalIngredients,
    dt: float,
    room: NDArray,
    error_box: NDArray,
    level: float | None = None,
) -> TerminalSet:
    """The largest ellipsoid (by volume, per joint) that is a certified terminal set for the
    terminal controller ū = K ē at level α, and contains Chen–Allgöwer's Ω_α of ``terminal``.

    Per joint j (the dynamics and the constraints decouple), with W_j = α P_j⁻¹ the shape of
    Ω_j = {ē_j : ē_jᵀP_jē_j ≤ α} = {ē_j : ē_jᵀW_j⁻¹ē_j ≤ 1}, a small SDP (CVXPY + Clarabel):

    maximise log det W_j subject to

    * (3.85) for P_j = αW_j⁻¹ (a terminal cost, as an inequality): multiplied by W_j on both
      sides, A_ηW + WA_ηᵀ + W Q̃ W / α ⪯ 0, Q̃ = Q_j + K_jᵀR_jK_j = LᵀL, which is by Schur's
      complement [[A_ηW + WA_ηᵀ, WLᵀ], [LW, −αI]] ⪯ 0;
    * invariance of the MPC's own (exactly discretised) prediction under K, A_cl = A_d + B_dK:
      A_clᵀPA_cl ⪯ P ⇔ [[W, A_clW], [WA_clᵀ, W]] ⪰ 0 (the continuous (3.85) alone does not
      imply it for a zero-order hold);
    * the input bound K Ω_j ⊆ {|v| ≤ room_j}: K_jW_jK_jᵀ ≤ room_j²;
    * the state box: (W_j)_11 ≤ m_e², (W_j)_22 ≤ m_v² (``error_box``, rad and rad/s);
    * Chen–Allgöwer's set inside: W_j ⪰ α_ca P_ca,j⁻¹.

    Since every joint's set is normalised to its own bounds, the 14-D Σ_j ē_jᵀP_jē_j ≤ α (the
    MPC's one terminal constraint) is invariant and inside every bound too; the level α is a
    scale (``level``, or 1), the set is what the constraints allow. P is also the terminal cost
    and satisfies (3.85), so P ⪰ P_ca's Lyapunov solution (the least such P). A level at or
    below α_ca leaves Chen–Allgöwer's set as it is.
    """
    import cvxpy as cp

    from marsecli.control.base import joint_step

    room, error_box = np.asarray(room, float), np.asarray(error_box, float)
    if room.shape != (N_JOINTS,) or np.any(room <= 0):
        raise InputError(
            f"the terminal set needs a positive input room for each of the {N_JOINTS} joints"
        )
    if error_box.shape != (2 * N_JOINTS,) or np.any(error_box <= 0):
        raise InputError(
            f"the terminal set needs a positive error box of {2 * N_JOINTS} values (rad, rad/s)"
        )
    p_ca, alpha_ca = terminal.p, terminal.alpha
    alpha = 1.0 if level is None else float(level)
    if alpha <= alpha_ca:
        checks = certify_terminal_set(
            terminal.k, p_ca, alpha_ca, terminal.eta, terminal.q, terminal.r, dt, room, error_box
        )
        checks["method"] = "chen-allgower (the level requested does not exceed its level)"
        return TerminalSet(p_ca, alpha_ca, p_ca, alpha_ca, checks)
    ad, bd = joint_step(dt)
    p = np.zeros((2 * N_JOINTS, 2 * N_JOINTS))
    status = []
    for j in range(N_JOINTS):
        ix = [j, j + N_JOINTS]
        kj = terminal.k[j, ix]
        q_tilde = terminal.q[np.ix_(ix, ix)] + terminal.r[j, j] * np.outer(kj, kj)
        ell = np.linalg.cholesky(q_tilde).T
        a_eta = np.array([[0.0, 1.0], [kj[0], kj[1]]]) + terminal.eta * np.eye(2)
        a_cl = ad + np.outer(bd, kj)
        w_ca = alpha_ca * np.linalg.inv(p_ca[np.ix_(ix, ix)])
        w = cp.Variable((2, 2), symmetric=True)
        shrink = 1 - _MARGIN
        constraints = [
            cp.bmat([[a_eta @ w + w @ a_eta.T, w @ ell.T], [ell @ w, -alpha * np.eye(2)]]) << 0,
            cp.bmat([[shrink * w, a_cl @ w], [w @ a_cl.T, w]]) >> 0,
            kj @ w @ kj <= room[j] ** 2,
            w[0, 0] <= error_box[j] ** 2,
            w[1, 1] <= error_box[j + N_JOINTS] ** 2,
            w >> w_ca,
        ]
        problem = cp.Problem(cp.Maximize(cp.log_det(w)), constraints)
        with warnings.catch_warnings():  # "may be inaccurate": the certificate below decides
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=cp.CLARABEL)
        status.append(problem.status)
        if problem.status not in ("optimal", "optimal_inaccurate") or w.value is None:
            raise InputError(
                f"the terminal-set SDP of joint {j + 1} is {problem.status}; Chen–Allgöwer's "
                "set must fit the same input room and error box"
            )
        w_j = 0.5 * (w.value + w.value.T)
        # The bounds within the solver's tolerance: scale the shape onto them (a few 1e-9).
        excess = max(kj @ w_j @ kj / room[j] ** 2, *(np.diag(w_j) / error_box[ix] ** 2))
        p_j = alpha * np.linalg.inv(w_j / max(1.0, excess))
        # (3.85) within the solver's tolerance: the least c ≥ 1 with c(A_ηᵀP + PA_η) + Q̃ ⪯ 0,
        # the generalised eigenvalue of (Q̃, −(A_ηᵀP + PA_η)), makes it exact (c − 1 ~ 1e-8).
        decay = -(a_eta.T @ p_j + p_j @ a_eta)
        c = max(1.0, float(eigh(q_tilde, 0.5 * (decay + decay.T), eigvals_only=True).max()))
        p[np.ix_(ix, ix)] = c * (1 + 1e-12) * p_j
    # The SDP keeps margins; the certificate is exact and the set is used only if it passes.
    checks = certify_terminal_set(
        terminal.k, p, alpha, terminal.eta, terminal.q, terminal.r, dt, room, error_box
    )
    checks["contains_chen_allgower"] = contains(p, alpha, p_ca, alpha_ca)
    checks["method"] = "lmi: max-volume invariant ellipsoid per joint (CVXPY + Clarabel)"
    checks["solver_status"] = status
    checks["volume_ratio"] = [
        float(
            np.sqrt(
                np.linalg.det(p_ca[np.ix_(i, i)] / alpha_ca)
                / np.linalg.det(p[np.ix_(i, i)] / alpha)
            )
        )
        for i in ([j, j + N_JOINTS] for j in range(N_JOINTS))
    ]
    if not (checks["holds"] and checks["contains_chen_allgower"]):
        raise InputError(f"the enlarged terminal set failed its certificate: {checks}")
    return TerminalSet(p, alpha, p_ca, alpha_ca, checks)


def contains(p: NDArray, alpha: float, p_in: NDArray, alpha_in: float) -> bool:
    """{ēᵀP_inē ≤ α_in} ⊆ {ēᵀPē ≤ α} ⇔ P/α ⪯ P_in/α_in, up to the solver's 1e-7 (relative:
    the boundaries may touch where both sets reach the same bound)."""
    gap = np.linalg.eigvalsh(p_in / alpha_in - p / alpha)
    return bool(gap.min() >= -_TOL * np.abs(p_in / alpha_in).max())


def certify_terminal_set(
    k: NDArray,
    p: NDArray,
    alpha: float,
    eta: float,
    q: NDArray,
    r: NDArray,
    dt: float,
    room: NDArray,
    error_box: NDArray,
) -> dict:
    """The conditions a terminal set {ēᵀPē ≤ α} of ū = K ē must meet, checked exactly (but for
    the bounds' relative 1e-7) per joint: (3.85) as an inequality (largest eigenvalue of its
    left-hand side), the discrete decrease A_clᵀPA_cl − P ⪯ 0 (invariance of the MPC's
    prediction under K), the input bound max_Ω |K_jē| = √(α K_jP⁻¹K_jᵀ) ≤ room_j and the state
    box √(α(P⁻¹)_ii) ≤ m_i."""
    from marsecli.control.base import joint_step

    a, b = double_integrator()
    ad, bd = joint_step(dt)
    p_inv = np.linalg.inv(p)
    lhs = (
        (a + b @ k + eta * np.eye(2 * N_JOINTS)).T @ p
        + p @ (a + b @ k + eta * np.eye(2 * N_JOINTS))
        + q
        + k.T @ r @ k
    )
    decrease = []
    for j in range(N_JOINTS):
        ix = [j, j + N_JOINTS]
        a_cl = ad + np.outer(bd, k[j, ix])
        pj = p[np.ix_(ix, ix)]
        decrease.append(float(np.linalg.eigvalsh(a_cl.T @ pj @ a_cl - pj).max()))
    reach = np.sqrt(alpha * np.einsum("ij,jk,ik->i", k, p_inv, k))
    extent = np.sqrt(alpha * np.diag(p_inv))
    checks = {
        "lyapunov_3_85_max_eig": float(np.linalg.eigvalsh(0.5 * (lhs + lhs.T)).max()),
        "discrete_decrease_max_eig": decrease,
        "input_reach": reach.tolist(),
        "input_room": np.asarray(room, float).tolist(),
        "state_extent": extent.tolist(),
    }
    checks["holds"] = bool(
        checks["lyapunov_3_85_max_eig"] <= 0
        and max(decrease) <= 0
        and np.all(reach <= room * (1 + _TOL))
        and np.all(extent <= error_box * (1 + _TOL))
    )
    return checks
