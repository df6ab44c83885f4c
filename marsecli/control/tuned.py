"""The MPC problem of a tuned MPC (``marse tune-mpc``, :class:`~marsecli.io.mpc_record.TunedMpc`),
tightened by a tube (``marse build-tube``, :class:`~marsecli.io.mpc_record.Tube`): every user
of a tuned MPC builds its problem here, from the records a stage has read."""

import dataclasses

import numpy as np

from marsecli.control.base import state_box
from marsecli.control.mpc import MpcProblem
from marsecli.io.mpc_record import Tube, TunedMpc
from marsecli.robot.arm import Arm

__all__ = ["mpc_problem"]


def mpc_problem(
    tuned: TunedMpc, arm: Arm, limits: str = "exercise", tube: Tube | None = None
) -> MpcProblem:
    """The MPC of ``tuned``, with the state box of ``limits``, tightened by ``tube`` when
    given."""
    z_lo, z_hi = state_box(arm, limits)
    v_lo, v_hi = -tuned.nu_max, tuned.nu_max
    if tube is not None:
        z_lo, z_hi, v_lo, v_hi = tube.z_lo, tube.z_hi, tube.v_lo, tube.v_hi
    problem = MpcProblem.from_ingredients(
        tuned.K,
        tuned.Q,
        tuned.R,
        tuned.P,
        tuned.alpha,
        v_hi,
        z_lo,
        z_hi,
        tuned.horizon,
        tuned.dt,
    )
    return dataclasses.replace(problem, v_lo=np.asarray(v_lo, float))
