"""The scripted movements of a synthetic Myo session (:mod:`marsecli.synth.myo`).

Two scripts:

* ``emg-training`` — the classifier's data (§5.5.1): the arm held still (shoulder flexed 60°,
  elbow at 90°) while the wearer performs each of the six wrist movements in random order, held
  3 s with 2 s of rest before each, repeated (9 times by default: over 500 windows of 200 ms at
  50 ms increments per movement, the thesis's 3500-window set);
* ``mirror`` — the 20 s sequence of chapter 5: rest with the arm extended to the front (the
  calibration pose of Fig. 5.3), forearm pronation and supination, a reach for a pen on the
  table, carrying it to a container on the right, and back.

The wrist joints follow the movements in the robot's joint coordinates: flexion +45° and
extension −45° on q₇, radial +15° and ulnar −25° deviation on q₆, pronation +60° and supination
−60° on q₅.
"""

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.human.motion import Step
from marsecli.wrist.emg import MOVEMENTS

__all__ = ["SCRIPTS", "labels_at", "script_steps"]

SCRIPTS = ("emg-training", "mirror")
_WRIST = {
    "rest": (0, 0, 0),
    "wrist_flexion": (0, 0, 45),
    "wrist_extension": (0, 0, -45),
    "radial_deviation": (0, 15, 0),
    "ulnar_deviation": (0, -25, 0),
    "pronation": (60, 0, 0),
    "supination": (-60, 0, 0),
}
_HOLD_ARM = (30.0, 60.0, -20.0, 90.0)
_FRONT = (0.0, 90.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def _with_wrist(arm: tuple[float, ...], movement: str) -> tuple[float, ...]:
    return (*arm[:4], *_WRIST[movement])


def script_steps(script: str, rng: np.random.Generator, repetitions: int = 9) -> list[Step]:
    """The steps of ``script`` (module docstring)."""
    if script == "emg-training":
        if repetitions < 1:
            raise InputError("the repetitions must be at least 1", remedy="repetitions")
        steps = [Step(2.0, _with_wrist(_HOLD_ARM, "rest"), "rest")]
        for _ in range(repetitions):
            for k in rng.permutation(np.arange(1, len(MOVEMENTS))):
                steps.append(Step(2.0, _with_wrist(_HOLD_ARM, "rest"), "rest"))
                steps.append(Step(3.0, _with_wrist(_HOLD_ARM, MOVEMENTS[k]), MOVEMENTS[k]))
        steps.append(Step(2.0, _with_wrist(_HOLD_ARM, "rest"), "rest"))
        return steps
    if script == "mirror":
        pen = (20.0, 60.0, -10.0, 60.0, 0.0, 0.0, 10.0)
        container = (60.0, 55.0, -30.0, 50.0, 20.0, 0.0, 0.0)
        return [
            Step(2.0, _FRONT, "rest"),
            Step(1.5, (0, 90, 0, 0, 60, 0, 0), "pronation", move=0.8),
            Step(2.0, (0, 90, 0, 0, -60, 0, 0), "supination", move=1.2),
            Step(1.5, _FRONT, "rest", move=0.8),
            Step(4.0, pen, "rest", move=3.0),
            Step(4.0, container, "rest", move=3.0),
            Step(2.0, _with_wrist(container[:4], "wrist_extension"), "wrist_extension", move=0.6),
            Step(3.0, _FRONT, "rest", move=2.5),
        ]
    raise InputError(f"unknown Myo script '{script}'; choose one of {', '.join(SCRIPTS)}")


def labels_at(starts: NDArray, labels: list[str], t: NDArray) -> NDArray[np.int64]:
    """The movement (index into ``MOVEMENTS``) of the step each time of ``t`` falls in."""
    index = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(labels) - 1)
    return np.array([MOVEMENTS.index(name) for name in labels])[index]
