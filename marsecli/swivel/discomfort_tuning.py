"""Offline tuning of the discomfort-index weights (T3.2, left column), in torch.

See :mod:`marsecli.swivel.discomfort` for the index and the procedure.
"""

import numpy as np
import torch
from numpy.typing import ArrayLike, NDArray

from marsecli.errors import InputError
from marsecli.learning.multistart import elite_search
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.swivel.discomfort import GRID, DiscomfortWeights, discomfort, discomfort_terms

__all__ = ["tune_discomfort"]


def _wrap(x):
    return torch.atan2(torch.sin(x), torch.cos(x))


def tune_discomfort(
    arm: Arm,
    h_train: ArrayLike,
    psi_train: ArrayLike,
    h_val: ArrayLike,
    psi_val: ArrayLike,
    rng: np.random.Generator,
    *,
    initial: int = 100,
    elite: int = 4,
    iterations: int = 500,
    learning_rate: float = 0.05,
    step: float = 0.1,
) -> tuple[DiscomfortWeights, dict[str, float]]:
    """Fit the ten weights to measured swivel angles (module docstring)."""
    h_train, psi_train = np.asarray(h_train, float), np.asarray(psi_train, float)
    h_val, psi_val = np.asarray(h_val, float), np.asarray(psi_val, float)
    if len(h_train) < 2 or len(h_val) < 1:
        raise InputError("tuning the discomfort index needs training and validation targets")
    if not (np.all(np.isfinite(h_train)) and np.all(np.isfinite(psi_train))):
        raise InputError("the training set contains NaN or infinite values")

    def tables(h):
        grid = np.broadcast_to(GRID, (len(h), len(GRID)))
        hh = np.broadcast_to(h[:, None, :], (len(h), len(GRID), 6))
        joint, energy = discomfort_terms(arm, hh, grid)
        return torch.from_numpy(joint), torch.from_numpy(energy)

    joint, energy = tables(h_train)
    grid = torch.from_numpy(GRID)
    target = torch.from_numpy(psi_train)

    def rms(params, joint, energy, target, hard=False):
        """RMS swivel error of weight sets ``params`` (B, 10)."""
        e1, (e2, e3, psi_n) = params[:, :N_JOINTS], params[:, N_JOINTS : N_JOINTS + 3].T
        f = (
            torch.einsum("ngj,bj->bng", joint, e1)
            + e2[:, None, None] * energy[None]
            + e3[:, None, None] * _wrap(psi_n[:, None, None] - grid) ** 2
        )
        if hard:
            estimate = grid[f.argmin(-1)]
        else:
            spread = (f.amax(-1, keepdim=True) - f.amin(-1, keepdim=True)).detach() + 1e-12
            weight = torch.softmax(-(f - f.amin(-1, keepdim=True)) / (0.02 * spread), -1)
            angle = torch.atan2(
                (weight * torch.sin(grid)).sum(-1), (weight * torch.cos(grid)).sum(-1)
            )
            estimate = angle
        return torch.sqrt(torch.mean(_wrap(estimate - target) ** 2, -1))

    sign = rng.choice([-1.0, 1.0], (initial, N_JOINTS))
    start = np.column_stack(
        [
            sign * 10 ** rng.uniform(-1, 2, (initial, N_JOINTS)),
            10 ** rng.uniform(-2, 1, initial),
            10 ** rng.uniform(-1, 2, initial),
            rng.uniform(-np.pi, np.pi / 2, initial),
        ]
    )
    with torch.no_grad():
        first = rms(torch.from_numpy(start), joint, energy, target, hard=True)

    def refine(best: NDArray) -> torch.Tensor:
        params = torch.tensor(start[best], requires_grad=True)
        optimiser = torch.optim.Adam([params], lr=learning_rate)
        for _ in range(iterations):
            optimiser.zero_grad()
            loss = rms(params, joint, energy, target).sum()
            loss.backward()
            optimiser.step()
        return params

    def validate(params: torch.Tensor) -> NDArray:
        vjoint, venergy = tables(h_val)
        with torch.no_grad():
            return rms(params, vjoint, venergy, torch.from_numpy(psi_val), hard=True).numpy()

    params, val, chosen = elite_search(
        first, elite, refine, validate, rank=lambda s: torch.argsort(s).numpy()
    )
    with torch.no_grad():
        train = rms(params, joint, energy, target, hard=True).numpy()
    weights = DiscomfortWeights.from_vector(params[chosen].detach().numpy())
    weights = _normalise(arm, weights, h_train, step)
    return weights, {
        "validation_rms": float(val[chosen]),
        "training_rms": float(train[chosen]),
        "elite_validation_rms": val.tolist(),
    }


def _normalise(arm: Arm, weights: DiscomfortWeights, h: NDArray, step: float) -> DiscomfortWeights:
    """Scale the weights so that the median f'' at the grid minimum is 1/step (see the module)."""
    values = discomfort(arm, weights, np.broadcast_to(h[:, None], (len(h), len(GRID), 6)), GRID)
    k = np.nanargmin(values, 1)
    curvature = (np.roll(values, -1, 1) - 2 * values + np.roll(values, 1, 1))[np.arange(len(h)), k]
    curvature = curvature / (GRID[1] - GRID[0]) ** 2
    typical = float(np.nanmedian(curvature))
    if not typical > 0:
        return weights
    scale = 1.0 / (step * typical)
    v = weights.as_vector()
    v[:9] *= scale
    return DiscomfortWeights.from_vector(v)
