"""The tuned MPC of ``marse tune-mpc`` (``contracts.MPC``) and the tube of ``marse build-tube``
(``contracts.TUBE``) as records: their datasets with their units, read and written here alone
(docs/artifacts.md). A read refuses, in one line naming the file, datasets of the wrong shape,
values that are not finite, and ingredients no tuning gives."""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import SchemaError
from marsecli.io.artifacts import require, require_shaped
from marsecli.io.contracts import MPC, TUBE
from marsecli.io.records import dataset_units, units, write_record
from marsecli.io.series import N_JOINTS

__all__ = ["Tube", "TunedMpc"]

#: The arm's states (angle and speed of each joint).
_STATES = 2 * N_JOINTS


@dataclass(frozen=True)
class TunedMpc:
    """Terminal ingredients of a tuned MPC (§3.5), the feasible region found on a grid of one
    joint's (e, de/dt) plane, and how they were tuned. ``horizon`` and ``dt`` are stored as
    0-d datasets; the optional datasets are None in a file that lacks them."""

    K: NDArray = field(metadata=units("1/s^2, 1/s"))
    Q: NDArray = field(metadata=units("-"))
    R: NDArray = field(metadata=units("-"))
    P: NDArray = field(metadata=units("- (terminal cost and, at level alpha, the terminal set)"))
    nu_max: NDArray = field(metadata=units("rad/s^2"))
    input_reserve: NDArray | None = field(
        metadata=units("rad/s^2 (reference acceleration and friction the box carries)")
    )
    horizon: int = field(metadata=units("steps"))
    dt: float = field(metadata=units("s"))
    feasible_e: NDArray | None = field(
        metadata=units(
            "rad (the joint's error about the centre of its exercise range)", "feasible/e"
        )
    )
    feasible_de: NDArray | None = field(metadata=units("rad/s", "feasible/de"))
    feasible_ok: NDArray | None = field(
        metadata=units(
            "1: a plan reaches the terminal set from (e[column], de[row])", "feasible/ok"
        )
    )
    P_chen_allgower: NDArray | None = field(
        metadata=units("- (Chen-Allgower's set: level alpha_chen_allgower, inside P's)"),
        default=None,
    )
    alpha: float = float("nan")
    eta: float | None = None
    terminal_set: str = ""
    alpha_chen_allgower: float | None = None
    checks: Mapping[str, Any] = field(default_factory=dict)
    published_P: Mapping[str, Any] = field(default_factory=dict)
    feasible_joint: int = 0
    feasible_limits: str = ""
    config: str = ""
    inputs: Sequence[Mapping[str, str]] = ()

    def write(self, path: Path) -> None:
        """Write the tuned MPC to ``path`` (atomically)."""
        attrs = {
            "eta": self.eta,
            "alpha": self.alpha,
            "terminal_set": self.terminal_set,
            "alpha_chen_allgower": self.alpha_chen_allgower,
            "checks": dict(self.checks),
            "published_P": dict(self.published_P),
            "feasible_joint": self.feasible_joint,
            "feasible_limits": self.feasible_limits,
        }
        write_record(path, self, MPC.schema, attrs, config=self.config)

    @classmethod
    def read(cls, path: Path) -> "TunedMpc":
        """The tuned MPC at ``path``, refused in one line unless its ingredients are those of a
        tuning: the shapes of a 7-joint arm, finite, a positive horizon, step and level alpha,
        weights R > 0 and Q >= 0, input bounds nu_max > 0 and a feasible grid of one row per
        ``de`` and one column per ``e``."""
        artifact = MPC.read(path)
        shapes = {
            "K": (N_JOINTS, _STATES),
            "Q": (_STATES, _STATES),
            "R": (N_JOINTS, N_JOINTS),
            "P": (_STATES, _STATES),
            "nu_max": (N_JOINTS,),
            "horizon": (),
            "dt": (),
        }
        tuned = require_shaped(artifact, path, shapes)
        attrs = artifact.attrs
        alpha = float(attrs.get("alpha", np.nan))
        if tuned["horizon"] < 1 or tuned["horizon"] != int(tuned["horizon"]) or tuned["dt"] <= 0:
            raise SchemaError(f"{path}: its horizon or time step is not positive; not a tuned MPC")
        if not (
            0 < alpha < np.inf
            and np.all(np.diag(tuned["R"]) > 0)
            and np.all(np.diag(tuned["Q"]) >= 0)
            and np.all(tuned["nu_max"] > 0)
        ):
            raise SchemaError(
                f"{path}: its terminal level alpha, weights R > 0 and Q >= 0 or input bounds "
                "nu_max > 0 are not those of a tuned MPC"
            )

        def optional(name: str) -> NDArray | None:
            return require(artifact, name) if name in artifact.data else None

        grid = {name: optional(f"feasible/{name}") for name in ("e", "de", "ok")}
        if all(values is not None for values in grid.values()):
            _check_grid(path, **grid)
        return cls(
            K=tuned["K"],
            Q=tuned["Q"],
            R=tuned["R"],
            P=tuned["P"],
            nu_max=tuned["nu_max"],
            input_reserve=optional("input_reserve"),
            horizon=int(tuned["horizon"]),
            dt=float(tuned["dt"]),
            feasible_e=grid["e"],
            feasible_de=grid["de"],
            feasible_ok=grid["ok"],
            P_chen_allgower=optional("P_chen_allgower"),
            alpha=alpha,
            eta=attrs.get("eta"),
            terminal_set=str(attrs.get("terminal_set", "")),
            alpha_chen_allgower=attrs.get("alpha_chen_allgower"),
            checks=attrs.get("checks", {}),
            published_P=attrs.get("published_P", {}),
            feasible_joint=int(attrs.get("feasible_joint", 0)),
            feasible_limits=str(attrs.get("feasible_limits", "")),
            config=artifact.config,
            inputs=tuple(artifact.inputs),
        )


def _check_grid(path: Path, e: NDArray, de: NDArray, ok: NDArray) -> None:
    """The feasible region's grid: ``ok`` one row per ``de``, one column per ``e``."""
    if e.ndim != 1 or de.ndim != 1 or ok.shape != (len(de), len(e)):
        raise SchemaError(
            f"{path}: 'feasible/ok' has shape {ok.shape}, not the grid's (de, e) "
            f"{(de.size, e.size)}"
        )


_TUBE_UNITS = "rad, rad/s"


@dataclass(frozen=True)
class Tube:
    """The tube sets of a one-step mismatch, per joint (§2.4, (3.76)): convex hull (vertices,
    and faces ``n·x <= offset``, NaN-padded to the longest) and minimum-volume ellipse
    ``|a x + b| <= 1``; the mismatch itself; the state and input boxes it tightens."""

    vertices: NDArray = field(metadata=units(_TUBE_UNITS))
    equations: NDArray = field(metadata=units("n (rad, rad/s), offset; NaN pads"))
    ellipse_a: NDArray = field(metadata=units(_TUBE_UNITS))
    ellipse_b: NDArray = field(metadata=units(_TUBE_UNITS))
    mismatch: NDArray = field(metadata=units(_TUBE_UNITS))
    z_lo: NDArray = field(metadata=units(_TUBE_UNITS))
    z_hi: NDArray = field(metadata=units(_TUBE_UNITS))
    v_lo: NDArray = field(metadata=units("rad/s^2"))
    v_hi: NDArray = field(metadata=units("rad/s^2"))
    limits: str = "exercise"
    inputs: Sequence[Mapping[str, str]] = ()

    def write(self, path: Path) -> None:
        """Write the tube to ``path`` (atomically)."""
        write_record(path, self, TUBE.schema, {"limits": self.limits})

    @classmethod
    def read(cls, path: Path) -> "Tube":
        """The tube at ``path``; its tightened boxes of a 7-joint arm, finite, or refused in
        one line."""
        artifact = TUBE.read(path)
        boxes = require_shaped(
            artifact,
            path,
            {
                "z_lo": (N_JOINTS, 2),
                "z_hi": (N_JOINTS, 2),
                "v_lo": (N_JOINTS,),
                "v_hi": (N_JOINTS,),
            },
        )
        sets = {name: require(artifact, name) for name in dataset_units(cls) if name not in boxes}
        limits = str(artifact.attrs.get("limits", "exercise"))
        return cls(**sets, **boxes, limits=limits, inputs=tuple(artifact.inputs))
