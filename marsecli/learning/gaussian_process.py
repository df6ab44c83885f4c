"""Gaussian-process algebra shared by the swivel model (3.47)–(3.54) and the disturbance model
(4.27)–(4.33): the squared-exponential ARD kernel, the log marginal likelihood of a stack of
models with its analytic gradient, and Adam ascent on it.

Kernel (3.49)/(4.29): ``k(a, b) = σ_f² exp(−½ Σ_d (a_d − b_d)²/l_d²) + σ_n² δ_ab``, hyperparameters
as logs ``θ = [log σ_f, log l₁…l_D, log σ_n]`` (any input dimension D).
"""

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["adam_ascent", "log_marginal_likelihood", "se_kernel", "unpack"]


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
