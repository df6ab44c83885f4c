"""Gaussian-process algebra shared by the swivel model (3.47)–(3.54) and the disturbance model
(4.27)–(4.33): the squared-exponential ARD kernel, the log marginal likelihood of a stack of
models with its analytic gradient, and Adam ascent on it.

Kernel (3.49)/(4.29): ``k(a, b) = σ_f² exp(−½ Σ_d (a_d − b_d)²/l_d²) + σ_n² δ_ab``, hyperparameters
as logs ``θ = [log σ_f, log l₁…l_D, log σ_n]`` (any input dimension D).

Prediction of one model from inputs centred on ``c`` and scaled by 1/l (x̃ = (x − c)/l): the
batched mean and standard deviation (:func:`se_predict`, blocks of queries through preallocated
buffers, the log kernel of a block in one compiled pass whose loops run over the queries, then
NumPy's ``exp``) and the compiled single-query mean (:func:`se_mean_one`) on the one compiled
single-query kernel (:func:`se_term`), which the disturbance model uses too.
"""

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray
from scipy.linalg.blas import dtrsm

__all__ = [
    "adam_ascent",
    "log_marginal_likelihood",
    "pack_mean_one",
    "se_kernel",
    "se_mean_one",
    "se_predict",
    "se_term",
    "unpack",
]

#: Queries per block of :func:`se_predict` (its buffers stay in the cache).
BLOCK = 2048
#: The least log kernel value of :func:`se_predict`: below, exp gives subnormal numbers, which
#: slow every later operation a hundredfold; the mean moves by less than 1e-250.
LOG_FLOOR = -600.0


def unpack(theta: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """(σ_f, l (…, D), σ_n) from log hyperparameters ``θ (…, D + 2)``."""
    return np.exp(theta[..., 0]), np.exp(theta[..., 1:-1]), np.exp(theta[..., -1])


def se_kernel(a: NDArray, b: NDArray, sf, ls: NDArray) -> NDArray:
    """Squared-exponential part of (3.49) between the rows of ``a (…, N, D)`` and ``b (…, M, D)``
    (σ_f (…,) and l (…, D) broadcast over leading axes): (…, N, M)."""
    ls = np.asarray(ls)[..., None, :]
    a, b = a / ls, b / ls
    d2 = np.sum(a * a, -1)[..., :, None] + np.sum(b * b, -1)[..., None, :]
    d2 = d2 - 2.0 * a @ np.swapaxes(b, -1, -2)
    return np.asarray(sf)[..., None, None] ** 2 * np.exp(-0.5 * np.maximum(d2, 0.0))


def se_predict(
    h: NDArray,
    centre: NDArray,
    inv_l: NDArray,
    scaled: NDArray,
    log_sf2: float,
    alpha: NDArray,
    chol: NDArray | None = None,
    prior_var: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Mean ``k_d α`` and, with ``chol``, the standard deviation ``√(prior_var − ‖L⁻¹k_dᵀ‖²)``
    for queries ``h (N, D)``; training inputs ``scaled (p, D)`` as x̃, kernel amplitude
    ``log σ_f²``, ``alpha`` (p,) and the Cholesky factor ``chol`` (p, p) of the covariance.

    Per block of :data:`BLOCK` queries the log kernel values ``log σ_f² − ½‖h̃ − x̃ᵢ‖²``, floored
    at :data:`LOG_FLOOR`, come from one compiled pass (:func:`_log_kernel`), then one ``exp`` in
    place and one matrix–vector product."""
    n, (p, d) = len(h), scaled.shape
    mean = np.empty(n)
    std = None if chol is None else np.empty(n)
    size = max(min(BLOCK, n), 1)
    ht, var_b, flat = np.empty((d, size)), np.empty(size), np.empty(size * p)
    floor = min(LOG_FLOOR, log_sf2)
    for first in range(0, n, size):
        last = min(first + size, n)
        b = last - first
        kt = flat[: b * p].reshape(p, b)  # k_dᵀ; its transpose (b, p) is in Fortran order
        _log_kernel(h[first:last], centre, inv_l, scaled, log_sf2, floor, ht, kt)
        np.exp(kt, out=kt)
        kb = kt.T
        np.matmul(kb, alpha, out=mean[first:last])
        if std is not None:  # the rows of k_d L⁻ᵀ, in place (LAPACK's trsm takes Fortran order)
            v = dtrsm(1.0, chol, kb, side=1, lower=1, trans_a=1, overwrite_b=1)
            var = np.einsum("ij,ij->i", v, v, out=var_b[:b])
            np.subtract(prior_var, var, out=var)
            np.sqrt(np.maximum(var, 0.0, out=var), out=std[first:last])
    return mean, std


@njit(cache=True)
def _log_kernel(h, centre, inv_l, scaled, log_sf2, floor, ht, out):
    """``out[i, q] = max(log σ_f² − ½‖h̃_q − x̃ᵢ‖², floor)`` for the queries ``h (b, D)``, with
    h̃ = (h − c)/l kept in ``ht (D, ≥ b)``; the squared distance summed over d in order, as
    :func:`se_mean_one` does, and the loops over queries innermost, so that they vectorise."""
    b, d = h.shape
    for k in range(d):
        for q in range(b):
            ht[k, q] = (h[q, k] - centre[k]) * inv_l[k]
    for i in range(scaled.shape[0]):
        row = out[i]
        row[:] = 0.0
        for k in range(d):
            x = scaled[i, k]
            for q in range(b):
                t = ht[k, q] - x
                row[q] += t * t
        for q in range(b):
            row[q] = max(log_sf2 - 0.5 * row[q], floor)


@njit(cache=True)
def se_term(xt, point):
    """``exp(−½‖x̃ − p̃‖²)`` of a scaled query x̃ (D,) and a scaled point p̃ (its first D entries):
    the kernel (3.49) without σ_f², the squared distance summed over d in order. The one compiled
    form of the kernel for a single query, which :func:`se_mean_one` and the disturbance model
    (:mod:`marsecli.disturbance.model`) both use."""
    s = 0.0
    for d in range(xt.size):
        t = xt[d] - point[d]
        s += t * t
    return math.exp(-0.5 * s)


@njit(cache=True)
def se_mean_one(h, packed):
    """Mean ``Σᵢ wᵢ exp(−½‖h̃ − x̃ᵢ‖²)`` for one query ``h (D,)``, ``h̃ = (h − c)/l``, in one
    compiled pass (:func:`se_term`). ``packed`` (p + 2, D + 1) holds everything the mean needs in
    one array, so that a call unboxes two arrays (:func:`pack_mean_one`)."""
    d = h.size
    xt = np.empty(d)
    for j in range(d):
        xt[j] = (h[j] - packed[0, j]) * packed[1, j]
    total = 0.0
    for i in range(2, packed.shape[0]):
        total += packed[i, d] * se_term(xt, packed[i])
    return total


def pack_mean_one(
    centre: NDArray[np.float64],
    inv_l: NDArray[np.float64],
    scaled: NDArray[np.float64],
    weights: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The array of :func:`se_mean_one`: the centre c and 1/l (rows 0 and 1), then the scaled
    inputs x̃ᵢ with their weights ``σ_f² αᵢ`` in the last column."""
    p, d = scaled.shape
    packed = np.zeros((p + 2, d + 1))
    packed[0, :d], packed[1, :d] = centre, inv_l
    packed[2:, :d], packed[2:, d] = scaled, weights
    return packed


def log_marginal_likelihood(
    theta: ArrayLike, x: ArrayLike, y: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """LML (3.51) and its gradient with respect to the log hyperparameters, for a stack of models.

    Parameters
    ----------
    theta
        Log hyperparameters, shape ``(B, D + 2)``.
    x
        Training inputs of every model, shape ``(B, p, D)``.
    y
        Training outputs, shape ``(B, p)``.

    Returns
    -------
    lml : ndarray, shape ``(B,)``
    grad : ndarray, shape ``(B, D + 2)``
        ``∂LML/∂θ_j = ½ tr((ααᵀ − K⁻¹) ∂K/∂θ_j)`` (Rasmussen & Williams 2006, eq. 5.9).
    """
    theta, x, y = np.asarray(theta, float), np.asarray(x, float), np.asarray(y, float)
    sf, ls, sn = unpack(theta)
    p = x.shape[1]
    diff2 = (x[:, :, None, :] - x[:, None, :, :]) ** 2  # (B, p, p, D)
    scaled = diff2 / ls[:, None, None, :] ** 2
    kf = sf[:, None, None] ** 2 * np.exp(-0.5 * scaled.sum(-1))
    k = kf + sn[:, None, None] ** 2 * np.eye(p)
    chol = np.linalg.cholesky(k)
    k_inv = np.linalg.inv(k)
    alpha = np.einsum("bij,bj->bi", k_inv, y)
    lml = (
        -0.5 * np.einsum("bi,bi->b", y, alpha)
        - np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(-1)
        - 0.5 * p * np.log(2 * np.pi)
    )
    w = alpha[:, :, None] * alpha[:, None, :] - k_inv
    grad = np.empty_like(theta)
    grad[:, 0] = np.einsum("bij,bij->b", w, kf)  # ½ tr(W · 2K_f)
    grad[:, 1:-1] = 0.5 * np.einsum("bij,bij,bijd->bd", w, kf, scaled)
    grad[:, -1] = np.einsum("bii->b", w) * sn**2  # ½ tr(W · 2σ_n² I)
    return lml, grad


def adam_ascent(
    theta: NDArray,
    x: NDArray,
    y: NDArray,
    iterations: int,
    learning_rate: float,
    log_noise_min: float,
) -> NDArray:
    """``iterations`` steps of Adam ascent on the LML of every model of the stack at once, the
    log noise kept at or above ``log_noise_min``; the final log hyperparameters."""
    theta = np.array(theta, float)
    m, v = np.zeros_like(theta), np.zeros_like(theta)
    beta1, beta2 = 0.9, 0.999
    for step in range(1, iterations + 1):
        _, grad = log_marginal_likelihood(theta, x, y)
        m = beta1 * m + (1 - beta1) * grad
        v = beta2 * v + (1 - beta2) * grad**2
        theta = theta + learning_rate * (m / (1 - beta1**step)) / (
            np.sqrt(v / (1 - beta2**step)) + 1e-8
        )
        theta[:, -1] = np.maximum(theta[:, -1], log_noise_min)
    return theta
