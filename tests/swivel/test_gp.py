"""The swivel GP against scikit-learn, its LML gradient, training determinism and save/load."""

import numpy as np
import pytest
from scipy.optimize import approx_fprime

from marsecli.bench import sklearn_twin
from marsecli.errors import InputError, SchemaError
from marsecli.io.artifacts import Artifact, write_artifact
from marsecli.learning.gaussian_process import BLOCK, log_marginal_likelihood, se_kernel, unpack
from marsecli.swivel.gp import SwivelGP, train_swivel_gp
from marsecli.swivel.store import load_gp, save_gp


def _data(n=200, seed=0):
    rng = np.random.default_rng(seed)
    h = np.column_stack(
        [rng.uniform(0.1, 0.5, (n, 3)), np.full(n, np.pi), rng.uniform(-1, 1, (n, 2))]
    )
    psi = -0.6 + 0.8 * np.sin(3 * h[:, 0]) * h[:, 2] + 0.3 * h[:, 5] + rng.normal(0, 0.03, n)
    return h, psi


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_same_mean_and_variance_as_scikit_learn(seed):
    h, psi = _data(seed=seed)
    rng = np.random.default_rng(seed)
    theta = np.r_[
        np.log(rng.uniform(0.5, 2)), np.log(rng.uniform(0.2, 2, 6)), np.log(rng.uniform(0.02, 0.2))
    ]
    model = SwivelGP.from_data(h[:20], psi[:20], theta)
    twin = sklearn_twin(model)
    mean, std = model.predict(h[20:], return_std=True)
    ref_mean, ref_std = twin.predict(h[20:], return_std=True)
    np.testing.assert_allclose(mean, ref_mean, atol=1e-10, rtol=0)
    np.testing.assert_allclose(std**2, ref_std**2, atol=1e-10, rtol=0)
    assert log_marginal_likelihood(theta[None], h[None, :20], psi[None, :20])[0][
        0
    ] == pytest.approx(twin.log_marginal_likelihood_value_, abs=1e-9)
    single = np.array([model.predict_one(row) for row in h[20:]])
    np.testing.assert_allclose(single, mean, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_blocked_prediction_equals_the_kernel_algebra(seed):
    """Mean and variance in blocks (several, the last one partial), one query and none, against
    (3.53)–(3.54) from the kernel matrix and a dense solve, to 1e-12; the single query too."""
    h, psi = _data(n=2 * BLOCK + 321, seed=seed)
    h[-300:, :3] += 3.0  # far from the data: the kernel underflows, the mean is the prior's
    rng = np.random.default_rng(seed)
    theta = np.r_[
        np.log(rng.uniform(0.5, 2)), np.log(rng.uniform(0.2, 2, 6)), np.log(rng.uniform(0.02, 0.2))
    ]
    model = SwivelGP.from_data(h[:20], psi[:20], theta)
    sf, ls, sn = unpack(theta)
    kd = se_kernel(h, model.x, sf, ls)
    v = np.linalg.solve(model.chol, kd.T)
    mean, std = model.predict(h, return_std=True)
    np.testing.assert_allclose(mean, kd @ model.alpha, atol=1e-12, rtol=0)
    np.testing.assert_allclose(std**2, sf**2 + sn**2 - np.sum(v * v, 0), atol=1e-12, rtol=0)
    np.testing.assert_allclose(model.predict(h[7]), mean[7:8], atol=1e-12, rtol=0)
    assert model.predict(np.empty((0, 6))).shape == (0,)
    single = np.array([model.predict_one(row) for row in h[::37]])
    np.testing.assert_allclose(single, mean[::37], atol=1e-12, rtol=0)


def test_gp_reproduces_its_training_points_without_noise():
    h, psi = _data()
    theta = np.r_[0.0, np.log(np.full(6, 0.5)), np.log(1e-4)]
    model = SwivelGP.from_data(h[:15], psi[:15], theta)
    np.testing.assert_allclose(model.predict(h[:15]), psi[:15], atol=1e-5)


def test_lml_gradient_matches_finite_differences():
    h, psi = _data()
    rng = np.random.default_rng(4)
    theta = np.stack(
        [np.r_[rng.normal(0, 0.3), rng.normal(-0.5, 0.5, 6), np.log(0.1)] for _ in range(5)]
    )
    x, y = (
        np.stack([h[k * 20 : k * 20 + 20] for k in range(5)]),
        np.stack([psi[k * 20 : k * 20 + 20] for k in range(5)]),
    )
    _, grad = log_marginal_likelihood(theta, x, y)
    for b in range(5):
        numeric = approx_fprime(
            theta[b],
            lambda t, b=b: log_marginal_likelihood(t[None], x[b : b + 1], y[b : b + 1])[0][0],
            1e-7,
        )
        np.testing.assert_allclose(grad[b], numeric, rtol=1e-4, atol=1e-4)


def test_training_is_deterministic_and_improves_the_likelihood():
    h, psi = _data(400)
    a, ra = train_swivel_gp(
        h[:300], psi[:300], h[300:], psi[300:], np.random.default_rng(7), iterations=100
    )
    b, rb = train_swivel_gp(
        h[:300], psi[:300], h[300:], psi[300:], np.random.default_rng(7), iterations=100
    )
    np.testing.assert_array_equal(a.theta, b.theta)
    assert ra == rb
    assert ra.validation_rms_chosen < 0.3 * np.std(psi)
    _, r0 = train_swivel_gp(
        h[:300], psi[:300], h[300:], psi[300:], np.random.default_rng(7), iterations=0
    )
    assert ra.lml > r0.lml


def test_save_and_load_give_identical_predictions(tmp_path):
    h, psi = _data()
    model, _ = train_swivel_gp(
        h[:150], psi[:150], h[150:], psi[150:], np.random.default_rng(0), iterations=50
    )
    path = tmp_path / "gp.h5"
    save_gp(path, model, {"seed": 0}, [])
    loaded, attrs = load_gp(path)
    np.testing.assert_array_equal(loaded.predict(h), model.predict(h))
    assert attrs["seed"] == 0 and attrs["sigma_n"] == model.hyperparameters["sigma_n"]
    other = tmp_path / "other.h5"
    write_artifact(
        other, Artifact("marse.discomfort/1", {"weights": np.zeros(10)}, {"weights": "-"})
    )
    with pytest.raises(SchemaError, match=r"'marse\.swivel-gp/1' is needed"):
        load_gp(other)


def test_bad_training_sets():
    h, psi = _data(30)
    with pytest.raises(InputError, match="fewer than the 20 GP points"):
        train_swivel_gp(h[:10], psi[:10], h[10:], psi[10:], np.random.default_rng(0))
    bad = h.copy()
    bad[3, 1] = np.nan
    with pytest.raises(InputError, match="NaN"):
        train_swivel_gp(bad[:25], psi[:25], h[25:], psi[25:], np.random.default_rng(0))
    with pytest.raises(InputError, match="6 columns"):
        SwivelGP.from_data(h[:20], psi[:20], np.zeros(8)).predict(h[:, :5])
