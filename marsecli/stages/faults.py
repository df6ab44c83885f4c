"""Stage of ``marse faults``: a fault campaign over scenarios × controllers × exercises, each cell
run with the safety supervisor and without it, every trial kept as an artifact.

A scenario is a fault schedule (:func:`~marsecli.sim.faults.parse_faults`); the campaign adds
the fault-free scenario as each cell's baseline. Per cell the report gives the limit violations
(position, velocity, torque steps), the protective stop's time, the supervisor's events, whether
every injected fault was met by an event, and the tracking degradation (mean RMS over the
baseline's). A fault counts as met when the supervisor logged an event while it acted or
within half a second after.
"""

from pathlib import Path

from marsecli.errors import InputError
from marsecli.robot.arm import Arm
from marsecli.sim.faults import Fault, parse_faults
from marsecli.stages.trials import evaluate, simulate

__all__ = ["campaign"]

#: How long after a fault ends an event still counts as its answer, s.
ANSWER_S = 0.5


def _met(times: list[float], fault: Fault) -> bool:
    """Whether an event (its ``times``, s) came while ``fault`` acted or within
    :data:`ANSWER_S` after it."""
    return any(fault.start - 1e-9 <= t <= fault.start + fault.duration + ANSWER_S for t in times)


def campaign(
    arm: Arm,
    out: Path,
    *,
    scenarios: list[str],
    controllers: list[str],
    trajectories: list[str],
    config: Path | None = None,
    mpc: Path | None = None,
    seed: int = 0,
) -> dict:
    """Run every cell into the folder ``out`` (one trial artifact each) and report them."""
    if not scenarios or not controllers or not trajectories:
        raise InputError("a campaign needs at least one scenario, controller and trajectory")
    schedules = [parse_faults(text) for text in scenarios]  # refuse bad text before running
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cells = []
    for controller in controllers:
        for trajectory in trajectories:
            for k, faults in enumerate([(), *schedules]):
                for supervised in (True, False):
                    name = (
                        f"{controller}_{Path(trajectory).stem}_{k}_{'on' if supervised else 'off'}"
                    )
                    path = out / f"{name}.h5"
                    simulate(
                        arm,
                        path,
                        controller=controller,
                        trajectory=trajectory,
                        config=config,
                        seed=seed,
                        mpc=mpc,
                        supervised=supervised,
                        faults=faults,
                    )
                    cells.append((controller, trajectory, k, supervised, path))
    rows = evaluate(arm, [c[-1] for c in cells])["trials"]
    baseline = {(c, t, s): rows[str(p)]["mean_rms_rad"] for c, t, k, s, p in cells if k == 0}
    report = []
    for controller, trajectory, k, supervised, path in cells:
        row = rows[str(path)]
        supervisor = row.get(
            "supervisor", {"events": {}, "event_times_s": [], "protective_stop_s": None}
        )
        faults = [] if k == 0 else schedules[k - 1]
        report.append(
            {
                "controller": controller,
                "trajectory": trajectory,
                "scenario": "none" if k == 0 else scenarios[k - 1],
                "supervisor": supervised,
                "trial": str(path),
                "violations": row["violations"],
                "violation_steps": sum(row["violations"].values()),
                "protective_stop_s": supervisor["protective_stop_s"],
                "events": supervisor["events"],
                "faults_met": None
                if not (supervised and faults)
                else all(_met(supervisor["event_times_s"], f) for f in faults),
                "rms_ratio": row["mean_rms_rad"]
                / max(baseline[(controller, trajectory, supervised)], 1e-12),
            }
        )
    supervised_rows = [r for r in report if r["supervisor"]]
    return {
        "out": str(out),
        "cells": report,
        "supervised_violation_steps": sum(r["violation_steps"] for r in supervised_rows),
        "unsupervised_violation_steps": sum(
            r["violation_steps"] for r in report if not r["supervisor"]
        ),
        "simulated": True,
    }
