"""One closed-loop trial at 1 kHz: controller ↔ plant, logged step by step (SPEC §4 trial)."""

import time
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.sim.plant import Plant

__all__ = ["TRIAL_SCHEMA", "TrialLog", "record", "run_trial"]

#: Schema of the artifact a trial is written as (by `marse simulate`).
TRIAL_SCHEMA = "marse.trial/1"


@dataclass(frozen=True)
class TrialLog:
    """Arrays per step: time, true q/dq, measured q/dq, reference, delivered and commanded torque,
    controller time per step (s), and the controller's logged signals (ν, ς, …)."""

    t: NDArray
    q: NDArray
    dq: NDArray
    q_meas: NDArray
    dq_meas: NDArray
    q_ref: NDArray
    dq_ref: NDArray
    ddq_ref: NDArray
    tau: NDArray
    tau_cmd: NDArray
    step_time: NDArray
    signals: dict[str, NDArray]
    diverged: bool


def run_trial(
    controller, plant: Plant, reference: Reference, q0: NDArray, steps: int, v0=None
) -> TrialLog:
    """Run ``steps`` periods from ``q0`` at velocity ``v0`` (rest by default); a diverging plant
    ends the trial early, logged."""
    plant.reset(q0, v0)
    n = steps
    controller.reset(n)
    brakes = getattr(controller, "brakes", None)  # a supervisor's brake commands
    rows = np.zeros((n, 6, 7))  # q, dq, q_meas, dq_meas, tau_cmd, tau per step
    step_time = np.zeros(n)
    diverged = False
    done = n
    clock = time.perf_counter
    for k in range(n):
        q_meas, dq_meas = plant.measure()
        start = clock()
        tau_cmd = controller.step(k, q_meas, dq_meas)
        step_time[k] = clock() - start
        record(rows[k], plant.q, plant.v, q_meas, dq_meas, tau_cmd, plant.tau)
        try:
            plant.apply(tau_cmd, brakes)
        except FloatingPointError:
            diverged, done = True, k + 1
            break
    index = np.minimum(np.arange(done), len(reference.q) - 1)  # held after its end, as `at`
    t = np.arange(done) * plant.dt
    ref = [reference.q[index], reference.dq[index], reference.ddq[index]]
    q, dq, q_meas, dq_meas, tau_cmd, tau = np.moveaxis(rows[:done], 1, 0).copy()
    return TrialLog(
        t,
        q,
        dq,
        q_meas,
        dq_meas,
        ref[0],
        ref[1],
        ref[2],
        tau,
        tau_cmd,
        step_time[:done],
        controller.signals(done),
        diverged,
    )


@njit(cache=True)
def record(row, q, dq, q_meas, dq_meas, tau_cmd, tau):
    """One step's states and torques into ``row`` (6, n)."""
    for i in range(q.size):
        row[0, i], row[1, i], row[2, i] = q[i], dq[i], q_meas[i]
        row[3, i], row[4, i], row[5, i] = dq_meas[i], tau_cmd[i], tau[i]
