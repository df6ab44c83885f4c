"""One closed-loop trial at 1 kHz: controller ↔ plant, logged step by step (SPEC §4 trial)."""

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.sim.plant import Plant

__all__ = ["TrialLog", "run_trial"]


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
    controller.reset()
    n = steps
    out = {name: np.zeros((n, 7)) for name in ("q", "dq", "q_meas", "dq_meas", "tau", "tau_cmd")}
    step_time = np.zeros(n)
    signals: dict[str, NDArray] = {}
    diverged = False
    done = n
    for k in range(n):
        q_meas, dq_meas = plant.measure()
        start = time.perf_counter()
        tau_cmd, logged = controller.step(k, q_meas, dq_meas)
        step_time[k] = time.perf_counter() - start
        out["q"][k], out["dq"][k] = plant.q, plant.v
        out["q_meas"][k], out["dq_meas"][k] = q_meas, dq_meas
        out["tau_cmd"][k], out["tau"][k] = tau_cmd, plant.tau
        for name, value in logged.items():
            if name not in signals:
                signals[name] = np.zeros((n, 7))
            signals[name][k] = value
        try:
            plant.apply(tau_cmd)
        except FloatingPointError:
            diverged, done = True, k + 1
            break
    index = np.minimum(np.arange(done), len(reference.q) - 1)  # held after its end, as `at`
    t = np.arange(done) * plant.dt
    ref = [reference.q[index], reference.dq[index], reference.ddq[index]]
    return TrialLog(
        t,
        out["q"][:done],
        out["dq"][:done],
        out["q_meas"][:done],
        out["dq_meas"][:done],
        ref[0],
        ref[1],
        ref[2],
        out["tau"][:done],
        out["tau_cmd"][:done],
        step_time[:done],
        {k: v[:done] for k, v in signals.items()},
        diverged,
    )
