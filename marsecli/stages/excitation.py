"""The stage of ``marse trajectory excitation``: a periodic excitation for identifying the
wearer (:mod:`marsecli.robot.excitation`), written as the task-space targets every ``marse
trajectory`` command writes (t, wrist position, orientation, ψ), checked to come back through
the human-like inverse kinematics a trial runs them through."""

from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from marsecli.errors import InputError
from marsecli.human.anthropometry import Subject
from marsecli.robot.arm import Arm
from marsecli.robot.excitation import design_excitation
from marsecli.robot.model import build_model
from marsecli.settings import MAX_SEED, number
from marsecli.sim.wearer import add_wearer
from marsecli.stages.kinematics import task_targets
from marsecli.stages.results.kinematics import ExcitationResult
from marsecli.targets import write_targets
from marsecli.trajectories import solve_task

__all__ = ["HEAVY_WEARER", "write_excitation"]

#: The wearer whose arm the excitation's torques must carry within the limits: the heaviest
#: adult ``random`` draws (2 m, body-mass index 35).
HEAVY_WEARER = Subject("heavy", "male", 2.0, 140.0, 40)
#: How close the HIK must bring the written targets back to the designed joints, rad.
_ROUND_TRIP = 1e-6
#: The most targets written.
_MAX_ROWS = 1_000_000


def write_excitation(
    arm: Arm,
    out: Path,
    *,
    period: float = 10.0,
    periods: int = 2,
    harmonics: int = 5,
    rate: float = 100.0,
    limits: str = "exercise",
    seed: int = 0,
) -> ExcitationResult:
    """Design the excitation (``harmonics`` per joint, ``period`` s) inside ``limits`` and
    write ``periods`` periods of it, sampled at ``rate`` Hz, as a task-space CSV at ``out``.
    Returns what was written and the condition number of the excitation's base regressor."""
    number(period, "the period (s)", min=2.0, max=120.0, remedy="period")
    number(periods, "the number of periods", integer=True, min=1, max=100, remedy="periods")
    number(harmonics, "the number of harmonics", integer=True, min=1, max=20, remedy="harmonics")
    number(rate, "the sample rate (Hz)", min=10.0, max=1000.0, remedy="sample_rate")
    number(seed, "the seed", integer=True, min=0, max=MAX_SEED, remedy="seed")
    if periods * period * rate > _MAX_ROWS:
        raise InputError(
            f"periods x period x rate = {periods * period * rate:.0f} targets; at most {_MAX_ROWS}",
            remedy="period",
        )
    box = arm.limits(limits)
    robot = build_model(arm)
    with threadpool_limits(1):  # many small SVDs: threads only contend
        excitation = design_excitation(
            robot,
            add_wearer(robot, arm, HEAVY_WEARER),
            (np.asarray(box.lower), np.asarray(box.upper)),
            np.asarray(arm.velocity_max),
            (np.asarray(arm.torque_min), np.asarray(arm.torque_max)),
            period=period,
            harmonics=harmonics,
            seed=seed,
        )
    t = np.arange(round(periods * period * rate) + 1) / rate
    q = excitation.evaluate(t)[0]
    targets = task_targets(arm, t, q)
    back = solve_task(arm, targets, None, limits, on_infeasible="refuse").q
    error = float(np.abs(back - q).max())
    if error > _ROUND_TRIP:
        raise InputError(
            f"the excitation does not come back through the inverse kinematics ({error:.2g} rad "
            "off): try another --seed"
        )
    write_targets(out, targets)
    return ExcitationResult(
        out=str(out),
        rows=len(t),
        periods=periods,
        period_s=period,
        harmonics=harmonics,
        condition=float(excitation.condition),
    )
