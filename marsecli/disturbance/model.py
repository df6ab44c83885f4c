"""The GP disturbance model ω_μ of (4.27)–(4.33), one GP per state dimension, and its training.

Each of the 2n = 14 outputs has its own squared-exponential ARD kernel (4.29) over the 21
regressors ζ = [z, v_mpc] and its own m inducing points ζ₁…ζ_m taken from the collected data.
The mean is (4.32), ``k_d(ζ) Υ⁻¹ w``, with w the values at the inducing points that all the
collected samples imply — the subset-of-regressors / DTC posterior (Quiñonero-Candela &
Rasmussen 2005), ``k_d(ζ) β`` with ``β = (σ_n²Υ + K_mn K_nm)⁻¹ K_mn y`` — rather than the raw
targets at those m samples alone: the same online cost, and every collected sample (of one
trial or several) informs the model. The variance is DTC's form of (4.33),
``k(ζ, ζ) − k_d Υ⁻¹ k_dᵀ + σ_n² k_d (σ_n²Υ + K_mn K_nm)⁻¹ k_dᵀ`` (with the noise term that
(4.29) puts in k). Inputs are standardised and outputs scaled by their spread; the model stores
both.

Training (:func:`train_disturbance`):

1. hyperparameters by the log marginal likelihood — Adam ascent on all 14 GPs at once
   (:func:`marsecli.learning.gaussian_process.adam_ascent`) over a random subset of
   ``fit_points`` samples;
2. the m points by greedy variance reduction (pivoted Cholesky of each GP's kernel over the
   data: each next point is the sample the chosen ones explain worst), which spreads them
   along the visited states; the training report compares it with uniform random draws on
   held-out samples (R² per output);
3. β and the factors of Υ and σ_n²Υ + K_mn K_nm.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from marsecli.disturbance.data import DisturbanceData
from marsecli.errors import InputError
from marsecli.learning.gaussian_process import (
    adam_ascent,
    log_marginal_likelihood,
    se_kernel,
    se_term,
    unpack,
)
from marsecli.robot.arm import N_JOINTS

__all__ = ["DisturbanceGP", "r_squared", "select_points", "train_disturbance"]

_LOG_NOISE_MIN = np.log(1e-3)
_JITTER = 1e-8
#: Jitters tried, 10⁰ … 10⁶ times ``_JITTER``, before Υ is taken as singular.
_JITTER_TRIES = 7


@dataclass(frozen=True)
class DisturbanceGP:
    """Fourteen GPs: inducing points (14, m, 21) in standardised inputs, log hyperparameters
    (14, 23), β (14, m), Cholesky factors of Υ (14, m, m) and of σ_n²Υ + K_mn K_nm (14, m, m),
    and the standardisation (x_mean, x_scale (21,), y_scale (14,))."""

    points: NDArray
    theta: NDArray
    beta: NDArray
    chol_mm: NDArray
    chol_a: NDArray
    x_mean: NDArray
    x_scale: NDArray
    y_scale: NDArray

    @classmethod
    def fit(cls, points, x, y, theta, x_mean, x_scale, y_scale) -> "DisturbanceGP":
        """The DTC posterior of each GP for inducing points (14, m, 21) given all standardised
        samples x (N, 21) and scaled targets y (N, 14).

        Computed in Υ's whitened coordinates, as GPflow's SGPR does (Titsias 2009): with
        Υ = L Lᵀ and B = L⁻¹K_mn, σ_n²Υ + K_mn K_nm = L (σ_n² I + B Bᵀ) Lᵀ, whose middle factor
        has every eigenvalue ≥ σ_n²; so chol_a = L · chol(σ_n² I + B Bᵀ), and β = L⁻ᵀ(σ_n² I +
        B Bᵀ)⁻¹ B y. Forming σ_n²Υ + K_mn K_nm directly squares Υ's conditioning and fails
        (a negative pivot) when the targets are ≈ 0 and σ_n is small against N."""
        sf, ls, sn = unpack(theta)
        kmm = se_kernel(points, points, sf, ls)
        chol_mm = _jittered_cholesky(kmm, sf**2)
        kmn = se_kernel(points, x[None], sf, ls)  # (14, m, N)
        b = np.linalg.solve(chol_mm, kmn)  # L⁻¹ K_mn, (14, m, N)
        m = points.shape[1]
        inner = (sn**2)[:, None, None] * np.eye(m) + b @ np.swapaxes(b, 1, 2)
        chol_inner = np.linalg.cholesky(inner)  # eigenvalues ≥ σ_n² > 0
        rhs = np.einsum("kmn,nk->km", b, y)[..., None]
        beta = np.linalg.solve(np.swapaxes(chol_mm, -1, -2), _cho_solve(chol_inner, rhs))[..., 0]
        return cls(points, theta, beta, chol_mm, chol_mm @ chol_inner, x_mean, x_scale, y_scale)

    def __post_init__(self) -> None:
        sf, ls, _ = unpack(self.theta)
        inv_l = 1.0 / ls
        # Constants of the compiled mean: points in length-scale units, σ_f² β in output units.
        object.__setattr__(self, "_scaled", self.points * inv_l[:, None, :])
        object.__setattr__(self, "_inv_l", inv_l / self.x_scale)  # raw ζ → scaled, per output
        object.__setattr__(self, "_weight", sf[:, None] ** 2 * self.beta * self.y_scale[:, None])

    def predict(self, zeta: NDArray, return_var: bool = False):
        """ω_μ (…, 14) at regressors ζ (…, 21) by (4.32), and the variance (4.33) if asked."""
        zeta = np.asarray(zeta, float)
        if zeta.shape[-1:] != (3 * N_JOINTS,):
            raise InputError("the disturbance model needs regressors [q, dq, v_mpc] (…, 21)")
        flat = np.ascontiguousarray(zeta.reshape(-1, 3 * N_JOINTS))
        mean = _mean(flat, self.x_mean, self._inv_l, self._scaled, self._weight)
        mean = mean.reshape(*zeta.shape[:-1], 2 * N_JOINTS)
        if not return_var:
            return mean
        sf, _, sn = unpack(self.theta)
        var = _variance(
            flat, self.x_mean, self._inv_l, self._scaled, sf**2, sn**2, self.chol_mm, self.chol_a
        )
        return mean, (var * self.y_scale**2).reshape(*zeta.shape[:-1], 2 * N_JOINTS)


def _jittered_cholesky(kmm: NDArray, variance: NDArray) -> NDArray:
    """Lower Cholesky factors of the stacked Υ (14, m, m) with the smallest jitter
    ``_JITTER``·σ_f²·10ʲ (j = 0…6) on the diagonal that makes each positive definite (GPy's
    ``jitchol``; coincident inducing points make Υ singular)."""
    eye = np.eye(kmm.shape[-1])
    out = np.empty_like(kmm)
    for k in range(kmm.shape[0]):
        for j in range(_JITTER_TRIES):
            try:
                out[k] = np.linalg.cholesky(kmm[k] + _JITTER * 10.0**j * variance[k] * eye)
                break
            except np.linalg.LinAlgError:
                continue
        else:
            raise InputError(
                f"the kernel matrix of output {k}'s inducing points is not positive definite "
                "even with a jitter of 1e-2 of its variance; the points repeat: give more "
                "distinct samples (a longer trial) or fewer points"
            )
    return out


def _cho_solve(chol: NDArray, rhs: NDArray) -> NDArray:
    """(L Lᵀ)⁻¹ rhs for stacked lower factors L."""
    return np.linalg.solve(np.swapaxes(chol, -1, -2), np.linalg.solve(chol, rhs))


@njit(cache=True)
def _kernel_row(x, x_mean, inv_l, scaled, k, xt, row):
    """exp(−½‖x̃ − p̃ᵢ‖²) of output k's points p̃ᵢ into ``row``, x̃ = (x − x̄) ∘ inv_lₖ (into xt),
    by the GP kernel of :func:`~marsecli.learning.gaussian_process.se_term`."""
    for d in range(x.size):
        xt[d] = (x[d] - x_mean[d]) * inv_l[k, d]
    for i in range(row.size):
        row[i] = se_term(xt, scaled[k, i])


@njit(cache=True)
def _mean(x, x_mean, inv_l, scaled, weight):
    """Σᵢ cₖᵢ exp(−½‖x̃ₖ − p̃ₖᵢ‖²) per query and output k (:func:`_kernel_row`)."""
    queries, dims = x.shape
    outputs, m = weight.shape
    out = np.empty((queries, outputs))
    xt, row = np.empty(dims), np.empty(m)
    for n in range(queries):
        for k in range(outputs):
            _kernel_row(x[n], x_mean, inv_l, scaled, k, xt, row)
            acc = 0.0
            for i in range(m):
                acc += weight[k, i] * row[i]
            out[n, k] = acc
    return out


@njit(cache=True)
def _forward_norm(chol, b):
    """‖L⁻¹b‖² for a lower-triangular L, by forward substitution."""
    n = b.size
    w = np.empty(n)
    total = 0.0
    for i in range(n):
        acc = b[i]
        for j in range(i):
            acc -= chol[i, j] * w[j]
        w[i] = acc / chol[i, i]
        total += w[i] * w[i]
    return total


@njit(cache=True)
def _variance(x, x_mean, inv_l, scaled, sf2, sn2, chol_mm, chol_a):
    """DTC variance (module docstring) per query and output, in scaled output units."""
    queries, dims = x.shape
    outputs, m = scaled.shape[0], scaled.shape[1]
    out = np.empty((queries, outputs))
    xt, kd = np.empty(dims), np.empty(m)
    for n in range(queries):
        for k in range(outputs):
            _kernel_row(x[n], x_mean, inv_l, scaled, k, xt, kd)
            kd *= sf2[k]
            explained = _forward_norm(chol_mm[k], kd)
            left = _forward_norm(chol_a[k], kd)
            out[n, k] = max(sf2[k] + sn2[k] - explained + sn2[k] * left, 0.0)
    return out


def select_points(x: NDArray, theta: NDArray, m: int) -> NDArray:
    """Indices (14, m) of the greedy variance-reduction points of each GP among the rows of
    x (N, 21): pivoted Cholesky of its kernel, each pivot the largest remaining diagonal."""
    sf, ls, _ = unpack(theta)
    outputs, n = len(theta), len(x)
    chosen = np.zeros((outputs, m), np.int64)
    factor = np.zeros((outputs, m, n))
    residual = np.repeat((sf**2)[:, None], n, 1)
    rows = np.arange(outputs)
    for i in range(m):
        pick = np.argmax(residual, 1)
        chosen[:, i] = pick
        column = se_kernel(x[None], x[pick][:, None, :], sf, ls)[..., 0]  # (14, N)
        column -= np.einsum("ki,kin->kn", factor[rows, :i, pick], factor[:, :i])
        pivot = np.sqrt(np.maximum(residual[rows, pick], 1e-300))
        factor[:, i] = column / pivot[:, None]
        residual = np.maximum(residual - factor[:, i] ** 2, 0.0)
        residual[rows, pick] = -np.inf  # never again
    return chosen


def r_squared(predicted: NDArray, actual: NDArray) -> NDArray:
    """Coefficient of determination per output column, 1 − SS_res/SS_tot."""
    ss_res = np.sum((actual - predicted) ** 2, 0)
    ss_tot = np.sum((actual - actual.mean(0)) ** 2, 0)
    return 1.0 - ss_res / np.maximum(ss_tot, 1e-300)


@dataclass(frozen=True)
class TrainingReport:
    """Held-out R² per output of the chosen points and of uniform random draws (their mean over
    ``draws``), the final LML per output, samples used."""

    r2_greedy: NDArray
    r2_random: NDArray
    lml: NDArray
    samples: int
    held_out: int


def train_disturbance(
    data: DisturbanceData,
    rng: np.random.Generator,
    *,
    m: int = 30,
    fit_points: int = 150,
    iterations: int = 60,
    learning_rate: float = 0.05,
    stride: int = 5,
    draws: int = 5,
) -> tuple[DisturbanceGP, TrainingReport]:
    """Train the fourteen GPs on ``data`` (module docstring).

    Every ``stride``-th sample is a candidate point (the 1 kHz samples are strongly correlated);
    one in five of those, in contiguous blocks of 0.5 s, is held out for the report."""
    if not (np.all(np.isfinite(data.zeta)) and np.all(np.isfinite(data.xi))):
        raise InputError("the disturbance data contain NaN or infinite values")
    zeta, xi = data.zeta[::stride], data.xi[::stride]
    block = max(1, 500 // stride)
    held = (np.arange(len(zeta)) // block) % 5 == 4
    train_x, train_y = zeta[~held], xi[~held]
    if len(train_x) < max(2 * m, fit_points // 2):
        raise InputError(
            f"{len(train_x)} training samples (every {stride}th step) are too few for "
            f"m = {m} points; give a longer trial or fewer points",
            remedy="points",
        )
    x_mean = train_x.mean(0)
    x_scale = np.where(train_x.std(0) > 1e-9, train_x.std(0), 1.0)
    y_scale = np.where(train_y.std(0) > 1e-12, train_y.std(0), 1.0)
    x = (train_x - x_mean) / x_scale
    y = train_y / y_scale
    outputs = 2 * N_JOINTS  # one GP per entry of ξ
    fit = np.stack(
        [rng.choice(len(x), min(fit_points, len(x)), replace=False) for _ in range(outputs)]
    )
    theta0 = np.concatenate(
        [
            np.zeros((outputs, 1)),
            np.full((outputs, 3 * N_JOINTS), np.log(3.0)),
            np.full((outputs, 1), np.log(0.3)),
        ],
        1,
    )
    rows = np.arange(outputs)[:, None]
    theta = adam_ascent(theta0, x[fit], y.T[rows, fit], iterations, learning_rate, _LOG_NOISE_MIN)

    def model(index: NDArray) -> DisturbanceGP:
        return DisturbanceGP.fit(x[index], x, y, theta, x_mean, x_scale, y_scale)

    chosen = model(select_points(x, theta, m))
    report_r2 = np.full(outputs, np.nan), np.full(outputs, np.nan)
    if held.any():
        test_x, test_y = zeta[held], xi[held]
        greedy = r_squared(chosen.predict(test_x), test_y)
        shared = (np.stack([rng.choice(len(x), m, replace=False)] * outputs) for _ in range(draws))
        random = np.mean([r_squared(model(k).predict(test_x), test_y) for k in shared], 0)
        report_r2 = greedy, random
    lml, _ = log_marginal_likelihood(theta, x[fit], y.T[rows, fit])
    return chosen, TrainingReport(report_r2[0], report_r2[1], lml, len(train_x), int(held.sum()))
