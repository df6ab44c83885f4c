"""Saving and loading the swivel models, and choosing a swivel source from its name."""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.io import project
from marsecli.io.artifacts import Artifact, require, write_artifact
from marsecli.io.contracts import DISCOMFORT, SWIVEL_GP
from marsecli.robot.arm import Arm
from marsecli.swivel.discomfort import DiscomfortIK, DiscomfortWeights
from marsecli.swivel.gp import SwivelGP
from marsecli.swivel.jacobian import JacobianIK
from marsecli.trajectories import TaskTrajectory

__all__ = [
    "STD_MAX",
    "SwivelEstimate",
    "estimate_swivel",
    "is_column",
    "load_discomfort",
    "load_gp",
    "save_discomfort",
    "save_gp",
    "swivel_for_targets",
]

_H_UNITS = "m, m, m, rad, rad, rad"


def save_gp(
    path: Path, model: SwivelGP, attrs: Mapping, inputs: Sequence[Mapping[str, str]]
) -> None:
    """Write hyperparameters, inducing inputs and outputs, weight vector α and Cholesky factor."""
    data = {
        "x": model.x,
        "y": model.y,
        "theta": model.theta,
        "alpha": model.alpha,
        "chol": model.chol,
    }
    units = {
        "x": _H_UNITS,
        "y": "rad",
        "theta": "log of (rad, l1..l6, rad)",
        "alpha": "1/rad",
        "chol": "rad",
    }
    write_artifact(
        path,
        Artifact(
            SWIVEL_GP.schema, data, units, attrs={**attrs, **model.hyperparameters}, inputs=inputs
        ),
    )


def load_gp(path: Path) -> tuple[SwivelGP, dict]:
    """A saved GP, refactorised from its data and checked against the stored factor."""
    artifact = SWIVEL_GP.read(path)
    model = SwivelGP.from_data(
        require(artifact, "x", (6,)), require(artifact, "y"), require(artifact, "theta")
    )
    if not np.allclose(model.chol, require(artifact, "chol"), rtol=1e-9, atol=1e-12):
        raise InputError(f"{path}: the stored Cholesky factor does not match its data; retrain")
    return model, dict(artifact.attrs)


def save_discomfort(
    path: Path, weights: DiscomfortWeights, attrs: Mapping, inputs: Sequence[Mapping[str, str]]
) -> None:
    """Write the ten tuned weights [E₁ (7), E₂, E₃, ψ_n]."""
    data = {"weights": weights.as_vector()}
    units = {"weights": "E1 (1/rad^2) x7, E2 (1/J), E3 (1/rad^2), psi_n (rad); f is unitless"}
    write_artifact(path, Artifact(DISCOMFORT.schema, data, units, attrs=attrs, inputs=inputs))


def load_discomfort(path: Path) -> tuple[DiscomfortWeights, dict]:
    artifact = DISCOMFORT.read(path)
    vector = require(artifact, "weights")
    if vector.shape != (10,):
        raise InputError(f"{path}: 'weights' must hold 10 values")
    return DiscomfortWeights.from_vector(vector), dict(artifact.attrs)


@dataclass(frozen=True)
class SwivelEstimate:
    """Swivel angles ``(N,)`` rad from one source, with the GP's standard deviation if any."""

    psi: NDArray[np.float64]
    std: NDArray[np.float64] | None
    source: str


def estimate_swivel(spec: str, arm: Arm, h: NDArray[np.float64]) -> SwivelEstimate:
    """Swivel angles for targets ``h`` ``(N, 6)`` in order, from ``gp:FILE``, ``discomfort:FILE``
    or ``jacobian`` (the sequential methods warm-start from the previous target)."""
    kind, _, path = spec.partition(":")
    if kind == "gp" and path:
        model, _ = load_gp(Path(path))
        psi, std = model.predict(h, return_std=True)
        return SwivelEstimate(psi, std, spec)
    if kind == "discomfort" and path:
        weights, _ = load_discomfort(Path(path))
        solver = DiscomfortIK(arm, weights)
        return SwivelEstimate(np.array([solver.swivel(row) for row in h]), None, spec)
    if kind == "jacobian" and not path:
        jac = JacobianIK(arm)
        return SwivelEstimate(np.array([jac.swivel(row) for row in h]), None, spec)
    raise InputError(
        f"unknown swivel source '{spec}'; use gp:MODEL.h5, discomfort:MODEL.h5, jacobian, "
        "a number of radians or a column name"
    )


#: GP standard deviation (rad) above which a target is flagged as outside the training data.
STD_MAX = 0.3


def is_column(spec: str | None) -> bool:
    """Whether a ``--swivel`` value names a column (not a number, a model or nothing)."""
    if spec is None or spec.split(":")[0] in ("gp", "discomfort", "jacobian"):
        return False
    try:
        float(spec)
    except ValueError:
        return True
    return False


def swivel_for_targets(
    arm: Arm,
    targets: TaskTrajectory,
    spec: str | None,
    path: Path,
    *,
    remedy: str,
) -> SwivelEstimate:
    """ψ for every target: a constant, a column, a swivel model, or by default the targets' psi
    column, else the project's learned GP (:data:`~marsecli.io.project.SWIVEL_GP`); without
    either, refused with ``remedy`` (what the caller can give instead)."""
    if is_column(spec):
        return SwivelEstimate(targets.psi, None, f"column {spec}")
    if spec is None:
        if targets.psi is not None:
            return SwivelEstimate(targets.psi, None, "psi column")
        try:
            spec = f"gp:{project.find_default(project.SWIVEL_GP)}"
        except InputError as exc:
            raise InputError(f"{path}: no psi column, and {exc}", remedy=remedy) from None
    try:
        value = float(spec)
    except ValueError:
        value = None
    if value is not None:
        if not np.isfinite(value):
            raise InputError(
                "the swivel angle must be a finite number of radians, a column or a model",
                remedy="swivel",
            )
        return SwivelEstimate(np.full(len(targets.t), value), None, f"constant {value:g} rad")
    h = np.column_stack([targets.wrist, targets.euler])
    return estimate_swivel(spec, arm, h)
