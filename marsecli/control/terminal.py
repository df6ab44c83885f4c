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

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg import solve_continuous_lyapunov

from marsecli.control.base import double_integrator
from marsecli.errors import InputError
from marsecli.robot.arm import Arm
from marsecli.robot.model import mass_matrix

__all__ = ["TerminalIngredients", "terminal_ingredients", "terminal_shape", "virtual_input_box"]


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
        dq = rng.uniform(-1, 1, 7) * np.asarray(arm.velocity_max)
        masses.append(np.abs(mass_matrix(model, data, q)))
        biases.append(pin.nonLinearEffects(model, data, q, dq))
    masses, biases = np.array(masses), np.array(biases)
    room = np.minimum(hi - biases, biases - lo)  # torque left on both sides at each sample
    if np.any(room <= 0):
        raise InputError("gravity and Coriolis torques alone exceed the torque limits somewhere")
    if shape is None:
        shape = np.minimum(-lo, hi) / masses[:, np.arange(7), np.arange(7)].max(0)
    shape = np.asarray(shape, float)
    reserve = np.zeros(7) if reserve is None else np.asarray(reserve, float)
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
    if k1.shape != (7,) or k2.shape != (7,) or q_diag.shape != (14,) or r_diag.shape != (7,):
        raise InputError("K_mpc needs 7 + 7 gains, Q 14 and R 7 diagonal entries")
    if np.any(q_diag <= 0) or np.any(r_diag <= 0):
        raise InputError("Q and R must be positive diagonal matrices")
    unstable = [i + 1 for i in range(7) if not (k1[i] < 0 and k2[i] < 0)]
    if unstable:
        raise InputError(
            f"K_mpc does not stabilise joint(s) {unstable}: (3.84) needs k_i1 < 0 and k_i2 < 0"
        )
    checks: dict = {}
    disc = k2**2 + 4 * k1
    checks["real_eigenvalues_3_84"] = {
        "holds": bool(np.all(disc > 0)),
        "failing_joints": [i + 1 for i in range(7) if disc[i] <= 0],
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
            f"{slow}: k = {-k1[slow - 1]:g}, {-k2[slow - 1]:g}); choose a smaller eta or "
            "pass --repair"
        )
    a, b = double_integrator()
    k = np.hstack([np.diag(k1), np.diag(k2)])
    q, r = np.diag(q_diag), np.diag(r_diag)
    a_eta = a + b @ k + eta_used * np.eye(14)
    p = solve_continuous_lyapunov(a_eta.T, -(q + k.T @ r @ k))
    p = 0.5 * (p + p.T)
    if np.linalg.eigvalsh(p).min() <= 0:
        raise InputError("the terminal penalty P from (3.85) is not positive definite")
    p_inv = np.linalg.inv(p)
    demand = terminal_shape(k, p)
    nu_max = np.asarray(nu_max(demand) if callable(nu_max) else nu_max, float)
    reserve = np.zeros(7) if reserve is None else np.asarray(reserve, float)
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
