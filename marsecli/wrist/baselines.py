"""The classifiers T5.2 and Khushaba et al. (2016) compare the CNN with, by scikit-learn, on the
same feature pairs and splits: a GP classifier with a model of 50 points (Rasmussen & Nickisch
2010, as §5.5.1; Laplace approximation, one-vs-rest, a squared-exponential kernel whose scale and
length are fitted by the marginal likelihood), linear discriminant analysis and an RBF
support-vector machine, each on the standardised features."""

import numpy as np
from numpy.typing import NDArray
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.gaussian_process import GaussianProcessClassifier
from sklearn.gaussian_process.kernels import RBF, ConstantKernel
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

__all__ = ["BASELINES", "GP_POINTS", "fit_baseline", "stratified"]

BASELINES = ("gp", "lda", "svm")
GP_POINTS = 50


def fit_baseline(name: str, x: NDArray, y: NDArray, rng: np.random.Generator):
    """A fitted scikit-learn classifier ``name`` (:data:`BASELINES`); the GP classifier sees
    :data:`GP_POINTS` training windows drawn per class in proportion, at least one of each."""
    if name == "gp":
        keep = stratified(y, GP_POINTS, rng)
        kernel = ConstantKernel(1.0) * RBF(1.0)
        model = GaussianProcessClassifier(kernel, random_state=int(rng.integers(2**31)))
        return make_pipeline(StandardScaler(), model).fit(x[keep], y[keep])
    if name == "lda":
        return make_pipeline(StandardScaler(), LinearDiscriminantAnalysis()).fit(x, y)
    if name == "svm":
        return make_pipeline(StandardScaler(), SVC(kernel="rbf", C=10.0)).fit(x, y)
    raise ValueError(f"unknown baseline '{name}'")


def stratified(y: NDArray, total: int, rng: np.random.Generator) -> NDArray[np.int64]:
    """About ``total`` indices of ``y`` drawn per class in proportion, at least one of each."""
    classes, counts = np.unique(y, return_counts=True)
    share = np.maximum(1, np.round(total * counts / counts.sum()).astype(int))
    picks = [
        rng.choice(np.flatnonzero(y == c), min(k, n), replace=False)
        for c, k, n in zip(classes, share, counts, strict=True)
    ]
    return np.sort(np.concatenate(picks))
