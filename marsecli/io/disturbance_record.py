"""The GP disturbance model of ``marse train-disturbance`` (``contracts.DISTURBANCE``) as a
record: the sparse GP's arrays, its learning residual and scores with their units, and what it
was trained on, read and written here alone (docs/artifacts.md)."""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.io.artifacts import require
from marsecli.io.contracts import DISTURBANCE
from marsecli.io.records import units, write_record
from marsecli.io.series import N_JOINTS

__all__ = ["GP_ARRAYS", "DisturbanceRecord"]

_STANDARDISED = "standardised (see x_mean, x_scale, y_scale)"
#: The fields that make the GP itself (``disturbance.model.DisturbanceGP``'s).
GP_ARRAYS = ("points", "theta", "beta", "chol_mm", "chol_a", "x_mean", "x_scale", "y_scale")
#: The training's facts its attributes keep beside ``arm``, ``dt`` and ``trials`` (as written).
_FACTS = ("m", "seed", "controllers", "samples", "held_out", "filter", "simulated")


@dataclass(frozen=True)
class DisturbanceRecord:
    """A trained disturbance model: the GP's arrays (:data:`GP_ARRAYS`), the one-period residual
    of its learning (``mismatch``, (n, 7, 2): what the learned controller's tube is built
    from), its held-out scores; the arm's fingerprint (``arm``), control period ``dt`` (s) and
    ``trials`` it was trained for, and how: inducing points ``m``, ``seed``, the trials'
    ``controllers``, the ``samples`` learned from and ``held_out``, the derivative
    ``filter``'s windows."""

    points: NDArray = field(metadata=units(_STANDARDISED))
    theta: NDArray = field(metadata=units("log hyperparameters [log sf, log l_1..21, log sn]"))
    beta: NDArray = field(metadata=units(_STANDARDISED))
    chol_mm: NDArray = field(metadata=units(_STANDARDISED))
    chol_a: NDArray = field(metadata=units(_STANDARDISED))
    x_mean: NDArray = field(metadata=units("rad, rad/s, rad/s^2"))
    x_scale: NDArray = field(metadata=units("rad, rad/s, rad/s^2"))
    y_scale: NDArray = field(metadata=units("rad/s, rad/s^2"))
    mismatch: NDArray = field(
        metadata=units("rad, rad/s (one-period residual after the learned model)")
    )
    r2_greedy: NDArray = field(metadata=units("- (held-out R^2 per output)"))
    r2_random: NDArray = field(metadata=units("- (held-out R^2, random points)"))
    lml: NDArray = field(metadata=units("nats"))
    arm: str | None = None
    dt: float = float("nan")
    m: int = 0
    seed: int = 0
    trials: tuple[str, ...] = ()
    controllers: Sequence[str] = ()
    samples: int = 0
    held_out: int = 0
    filter: Mapping[str, int] = field(default_factory=dict)
    simulated: bool = True
    inputs: Sequence[Mapping[str, str]] = ()

    @property
    def gp_arrays(self) -> dict[str, NDArray]:
        """The GP's arrays by name (what ``DisturbanceGP`` is made of)."""
        return {name: getattr(self, name) for name in GP_ARRAYS}

    def write(self, path: Path) -> None:
        """Write the model to ``path`` (atomically)."""
        attrs = {
            "arm": self.arm,
            "dt": self.dt,
            "m": self.m,
            "seed": self.seed,
            "trials": list(self.trials),
            "controllers": list(self.controllers),
            "samples": self.samples,
            "held_out": self.held_out,
            "filter": dict(self.filter),
            "simulated": self.simulated,
        }
        write_record(path, self, DISTURBANCE.schema, attrs)

    @classmethod
    def read(cls, path: Path) -> "DisturbanceRecord":
        """The model at ``path``, refused in one line if it is not one (its mismatch is one
        (position, velocity) pair per joint and sample)."""
        artifact = DISTURBANCE.read(path)
        arrays = {name: require(artifact, name) for name in GP_ARRAYS}
        scores = {name: require(artifact, name) for name in ("r2_greedy", "r2_random", "lml")}
        attrs = artifact.attrs
        return cls(
            **arrays,
            mismatch=require(artifact, "mismatch", (N_JOINTS, 2)),
            **scores,
            arm=attrs.get("arm"),
            dt=float(attrs.get("dt", np.nan)),
            trials=tuple(attrs.get("trials", ())),
            **{name: attrs[name] for name in _FACTS if name in attrs},
            inputs=tuple(artifact.inputs),
        )
