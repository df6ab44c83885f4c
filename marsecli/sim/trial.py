"""One closed-loop trial at 1 kHz: controller ↔ plant, logged per step (docs/artifacts.md)."""

import time
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.control.protocol import ControlLoop
from marsecli.robot.arm import N_JOINTS
from marsecli.safety.supervisor import Event
from marsecli.sim.build import Trial
from marsecli.sim.plant import Plant

__all__ = ["TrialLog", "record", "run", "run_trial"]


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


def run(trial: Trial) -> tuple[TrialLog, list[Event]]:
    """A built trial (:func:`~marsecli.sim.build.build_trial`) over its whole reference, from q0
    at the reference's velocity (a periodic exercise is joined in motion); its log and, with a
    supervisor, every event (the reference's edits and the supervisor's) in time order."""
    reference = trial.reference
    log = run_trial(trial.loop, trial.plant, reference, trial.q0, len(reference.q), reference.dq[0])
    if trial.supervisor is None:
        return log, trial.events
    return log, sorted(trial.events + trial.supervisor.events)


def run_trial(
    controller: ControlLoop, plant: Plant, reference: Reference, q0: NDArray, steps: int, v0=None
) -> TrialLog:
    """Run ``steps`` periods from ``q0`` at velocity ``v0`` (rest by default); a diverging plant
    ends the trial early, logged."""
    plant.reset(q0, v0)
    n = steps
    controller.reset(n)
    brakes = controller.brakes
    rows = np.zeros((n, 6, N_JOINTS))  # q, dq, q_meas, dq_meas, tau_cmd, tau per step
    step_time = np.zeros(n)
    diverged = False
    done = n
    clock, step = time.perf_counter, controller.step
    measure, apply, state = plant.measure, plant.apply, plant.state
    for k in range(n):
        q_meas, dq_meas = measure()
        start = clock()
        tau_cmd = step(k, q_meas, dq_meas)
        step_time[k] = clock() - start
        record(rows[k], state, q_meas, dq_meas, tau_cmd)
        try:
            apply(tau_cmd, brakes)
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
def record(row, state, q_meas, dq_meas, tau_cmd):
    """One step into ``row`` (6, n): the true q, q̇ and delivered torque from the plant's
    ``state`` (:attr:`~marsecli.sim.plant.Plant.state`), the reading and the command."""
    for i in range(tau_cmd.size):
        row[0, i], row[1, i], row[2, i] = state[0, i], state[1, i], q_meas[i]
        row[3, i], row[4, i], row[5, i] = dq_meas[i], tau_cmd[i], state[2, i]
