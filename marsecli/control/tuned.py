"""The MPC of a ``marse tune-mpc`` artifact (and a ``marse build-tube`` tube): every reader of
a tuned MPC builds it here, from datasets of their shapes and values a tuning gives."""

import dataclasses
from pathlib import Path

import numpy as np

from marsecli.control.base import state_box
from marsecli.control.mpc import MpcProblem
from marsecli.errors import SchemaError
from marsecli.io.artifacts import require_shaped
from marsecli.io.contracts import MPC, TUBE
from marsecli.robot.arm import N_JOINTS, Arm

__all__ = ["mpc_problem"]

_STATES = 2 * N_JOINTS
#: The datasets of a tuned MPC (``marse tune-mpc``) and of a tube (``marse build-tube``) that
#: the MPC is built from, and their shapes.
_MPC_SHAPES = {
    "K": (N_JOINTS, _STATES),
    "Q": (_STATES, _STATES),
    "R": (N_JOINTS, N_JOINTS),
    "P": (_STATES, _STATES),
    "nu_max": (N_JOINTS,),
    "horizon": (),
    "dt": (),
}
_TUBE_SHAPES = {
    "z_lo": (N_JOINTS, 2),
    "z_hi": (N_JOINTS, 2),
    "v_lo": (N_JOINTS,),
    "v_hi": (N_JOINTS,),
}


def mpc_problem(
    path: Path, arm: Arm, limits: str = "exercise", tube: Path | None = None
) -> MpcProblem:
    """The MPC of a ``marse tune-mpc`` artifact, with the state box of ``limits``, tightened by
    the tube of ``marse build-tube`` when given."""
    artifact = MPC.read(path)
    tuned = require_shaped(artifact, path, _MPC_SHAPES)
    alpha = float(artifact.attrs.get("alpha", np.nan))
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
    z_lo, z_hi = state_box(arm, limits)
    v_lo, v_hi = -tuned["nu_max"], tuned["nu_max"]
    if tube is not None:
        tightened = require_shaped(TUBE.read(tube), tube, _TUBE_SHAPES)
        z_lo, z_hi = tightened["z_lo"], tightened["z_hi"]
        v_lo, v_hi = tightened["v_lo"], tightened["v_hi"]
    problem = MpcProblem.from_ingredients(
        tuned["K"],
        tuned["Q"],
        tuned["R"],
        tuned["P"],
        alpha,
        v_hi,
        z_lo,
        z_hi,
        int(tuned["horizon"]),
        float(tuned["dt"]),
    )
    return dataclasses.replace(problem, v_lo=np.asarray(v_lo, float))
