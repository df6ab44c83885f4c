"""Gaussian-process model of the swivel angle (3.47)–(3.54), trained as in T3.2.

Kernel (3.49): squared exponential with one length-scale per input (ARD) plus a noise term,
``k(a, b) = σ_f² exp(−½ Σ_d (a_d − b_d)²/l_d²) + σ_n² δ_ab``, over h = [w, o] (wrist position in
the base frame, m; orientation angles (α, β, γ), rad). Zero prior mean, as the thesis.

Training (:func:`train_swivel_gp`): 100 initial models — each its own random draw of p = 20
training points and random hyperparameters — are ranked by their log marginal likelihood (3.51);
the 4 best (the elite) are refined by 500 steps of gradient ascent (Adam on the log
hyperparameters, analytic gradients), all models of a stage computed together as stacked arrays;
the final model is the elite member with the smallest validation RMS
(:func:`~marsecli.learning.multistart.elite_search`).

Prediction: mean (3.53) ``k_d α`` with ``α = Υ⁻¹Ψ``, variance (3.54) ``k(h, h) − k_d Υ⁻¹ k_dᵀ``
(including the noise term, as (3.49) puts it in k). :meth:`SwivelGP.predict_one` is the
compiled single-query path used online; :meth:`SwivelGP.predict` the batched one, in blocks
through preallocated buffers (:mod:`marsecli.learning.gaussian_process`).
"""

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from marsecli.angles import wrapped_rms
from marsecli.errors import InputError
from marsecli.learning.gaussian_process import (
    adam_ascent,
    log_marginal_likelihood,
    pack_mean_one,
    se_kernel,
    se_mean_one,
    se_predict,
    unpack,
)
from marsecli.learning.multistart import elite_search

__all__ = ["SwivelGP", "TrainingReport", "train_swivel_gp"]

N_INPUTS = 6
_LOG_NOISE_MIN = np.log(1e-4)


@dataclass(frozen=True)
class SwivelGP:
    """A trained swivel GP: inputs ``x`` (p, 6), outputs ``y`` (p,), log hyperparameters
    ``theta`` (8,), and the derived ``alpha`` (p,) and Cholesky factor ``chol`` (p, p) of Υ."""

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]
    alpha: NDArray[np.float64] = field(repr=False)
    chol: NDArray[np.float64] = field(repr=False)

    @classmethod
    def from_data(cls, x: ArrayLike, y: ArrayLike, theta: ArrayLike) -> "SwivelGP":
        """Factorise Υ for inputs/outputs and hyperparameters (3.47)–(3.50)."""
        x, y, theta = np.asarray(x, float), np.asarray(y, float), np.asarray(theta, float)
        if x.ndim != 2 or x.shape[1] != N_INPUTS or y.shape != (x.shape[0],):
            raise InputError(f"GP inputs must be (p, {N_INPUTS}) with p outputs")
        if theta.shape != (N_INPUTS + 2,) or not np.all(np.isfinite(theta)):
            raise InputError("GP hyperparameters must be 8 finite log values")
        sf, ls, sn = unpack(theta)
        k = se_kernel(x, x, sf, ls) + sn**2 * np.eye(len(x))
        try:
            chol = np.linalg.cholesky(k)
        except np.linalg.LinAlgError:
            raise InputError("the GP covariance is not positive definite; increase σ_n") from None
        alpha = np.linalg.solve(chol.T, np.linalg.solve(chol, y))
        model = cls(x, y, theta, alpha, chol)
        model._prepare()
        return model

    def _prepare(self) -> None:
        """Constants of prediction (kept on the frozen instance): the inputs centred on their
        mean and scaled by 1/l (:func:`~marsecli.learning.gaussian_process.se_predict`), and
        the single query's packed array with σ_f² α (:func:`~marsecli.learning.gaussian_process.
        se_mean_one`)."""
        sf, ls, _ = unpack(self.theta)
        centre = self.x.mean(0)
        inv_l = 1.0 / ls
        scaled = (self.x - centre) * inv_l
        for name, value in (
            ("_centre", centre),
            ("_inv_l", inv_l),
            ("_scaled", scaled),
            ("_packed", pack_mean_one(centre, inv_l, scaled, self.alpha * sf**2)),
        ):
            object.__setattr__(self, name, value)

    @property
    def hyperparameters(self) -> dict[str, object]:
        """σ_f (rad), length-scales l (m, m, m, rad, rad, rad) and σ_n (rad)."""
        sf, ls, sn = unpack(self.theta)
        return {"sigma_f": float(sf), "length_scales": ls.tolist(), "sigma_n": float(sn)}

    def predict(
        self, h: ArrayLike, return_std: bool = False
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Mean (3.53) and optionally standard deviation (√(3.54)) for inputs ``(N, 6)``, rad."""
        h = np.atleast_2d(np.asarray(h, float))
        if h.shape[1:] != (N_INPUTS,):
            raise InputError(
                f"swivel GP inputs need {N_INPUTS} columns [wx, wy, wz, alpha, beta, gamma]"
            )
        sf, _, sn = unpack(self.theta)
        mean, std = se_predict(
            h,
            self._centre,
            self._inv_l,
            self._scaled,
            2.0 * float(self.theta[0]),
            self.alpha,
            self.chol if return_std else None,
            float(sf**2 + sn**2),
        )
        return (mean, std) if return_std else mean

    def predict_one(self, h: NDArray[np.float64]) -> float:
        """Mean (3.53) for one input ``(6,)``: the online path, one compiled call
        (:func:`marsecli.learning.gaussian_process.se_mean_one`)."""
        return se_mean_one(h, self._packed)


@dataclass(frozen=True)
class TrainingReport:
    """What :func:`train_swivel_gp` did: validation RMS of each elite member, the chosen one's
    validation and test RMS (rad), its LML, and the iterations run."""

    validation_rms: list[float]
    chosen: int
    validation_rms_chosen: float
    test_rms: float | None
    lml: float
    iterations: int


def train_swivel_gp(
    h_train: ArrayLike,
    psi_train: ArrayLike,
    h_val: ArrayLike,
    psi_val: ArrayLike,
    rng: np.random.Generator,
    *,
    points: int = 20,
    initial: int = 100,
    elite: int = 4,
    iterations: int = 500,
    learning_rate: float = 0.05,
    h_test: ArrayLike | None = None,
    psi_test: ArrayLike | None = None,
) -> tuple[SwivelGP, TrainingReport]:
    """Multi-start, elite, gradient-ascent training of T3.2 (module docstring)."""
    h_train, psi_train = np.asarray(h_train, float), np.asarray(psi_train, float)
    h_val, psi_val = np.asarray(h_val, float), np.asarray(psi_val, float)
    if len(h_train) < points:
        raise InputError(
            f"the training set has {len(h_train)} samples, fewer than the {points} GP points; "
            "record more data or use fewer points",
            remedy="points",
        )
    if len(h_val) == 0:
        raise InputError("the validation set is empty; ingest with a validation split")
    for name, arr in (("training", h_train), ("training", psi_train), ("validation", h_val)):
        if not np.all(np.isfinite(arr)):
            raise InputError(f"the {name} set contains NaN or infinite values")
    if not (1 <= elite <= initial and iterations >= 0):
        raise InputError("need 1 <= elite <= initial models and iterations >= 0")
    subsets = np.stack([rng.choice(len(h_train), points, replace=False) for _ in range(initial)])
    x, y = h_train[subsets], psi_train[subsets]
    # Inputs that never vary (α = π in (3.35)) cannot inform their length-scale: start it long.
    spread = np.where(h_train.std(0) > 1e-9, h_train.std(0), 1e3)
    theta = np.column_stack(
        [
            np.log(rng.uniform(0.3, 3.0, initial)),
            np.log(spread) + rng.uniform(np.log(0.3), np.log(10.0), (initial, N_INPUTS)),
            np.log(rng.uniform(0.01, 0.3, initial)),
        ]
    )
    lml, _ = log_marginal_likelihood(theta, x, y)

    def refine(best: NDArray) -> tuple[NDArray, NDArray, NDArray, list[SwivelGP]]:
        xb, yb = x[best], y[best]
        fitted = adam_ascent(theta[best], xb, yb, iterations, learning_rate, _LOG_NOISE_MIN)
        return fitted, xb, yb, [SwivelGP.from_data(xb[k], yb[k], fitted[k]) for k in range(elite)]

    def validate(refined: tuple) -> list[float]:
        return [wrapped_rms(model.predict(h_val), psi_val) for model in refined[3]]

    (theta, x, y, models), val, chosen = elite_search(-lml, elite, refine, validate)
    model = models[chosen]
    test = None
    if h_test is not None and psi_test is not None and len(h_test):
        test = wrapped_rms(model.predict(h_test), np.asarray(psi_test, float))
    final_lml = float(
        log_marginal_likelihood(
            theta[chosen : chosen + 1], x[chosen : chosen + 1], y[chosen : chosen + 1]
        )[0][0]
    )
    report = TrainingReport(val, chosen, val[chosen], test, final_lml, iterations)
    return model, report
