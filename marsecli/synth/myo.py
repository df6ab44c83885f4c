"""Synthetic two-armband Myo sessions in the Myo Data Capture layout (FORMATS.md §Myo).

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

The armbands are worn on the healthy left arm (as in §5.2), whose motion is the mirror image
across the sagittal plane of the scripted right-arm motion: the truth's ``q`` is what the
exoskeleton on the right arm should do (:mod:`marsecli.human.mirror`).

Orientation: each armband reports ``R_W ⋅ R_seg ⋅ R_mount`` as a unit quaternion (x, y, z, w)
at 50 Hz, where R_seg is the left segment's frame (x along the segment: the mirror of
:func:`~marsecli.human.motion.segment_frames`, whose forearm frame pronation does not turn), R_mount
the armband's mounting (a roll about the segment drawn per armband, plus a 3° tilt) and R_W the
armband's world frame: z up against gravity, heading drawn per session. Orientation noise is
0.3° per axis. Accelerometer (g) and gyroscope (deg/s) follow from the same orientations (gravity
only, no linear acceleration). EMG: :class:`~marsecli.synth.emg.EmgModel`, in packets of two
samples sharing one timestamp every 10 ms, timestamps in microseconds with 0.3 ms jitter.
"""

from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from marsecli.emg import MOVEMENTS
from marsecli.errors import InputError
from marsecli.human.anthropometry import Subject, human_arm
from marsecli.human.armbands import BODY_TO_WORLD
from marsecli.human.mirror import mirror_frame
from marsecli.human.motion import Step, scripted_motion, segment_frames
from marsecli.io.artifacts import Artifact, write_artifact
from marsecli.synth.emg import EMG_RATE, FOREARM_MUSCLES, UPPER_ARM_MUSCLES, EmgModel

__all__ = [
    "GENERATOR",
    "SCRIPTS",
    "TRUTH_SCHEMA",
    "script_steps",
    "write_myo_session",
]

GENERATOR = "marse.synth.myo"
TRUTH_SCHEMA = "marse.myo-truth/1"
SCRIPTS = ("emg-training", "mirror")
IMU_RATE = 50.0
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
            raise InputError("--repetitions must be at least 1")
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


def _sample_labels(starts: NDArray, labels: list[str], t: NDArray) -> NDArray[np.int64]:
    index = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(labels) - 1)
    return np.array([MOVEMENTS.index(name) for name in labels])[index]


def _write_csv(path: Path, header: str, rows: NDArray, fmt, comment: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as out:
        out.write(f"# {comment}\n{header}\n")
        np.savetxt(out, rows, delimiter=",", fmt=fmt)


def write_myo_session(
    folder: Path,
    subject: Subject,
    script: str,
    rng: np.random.Generator,
    meta: dict[str, object],
    start_us: int,
    repetitions: int = 9,
) -> dict[str, object]:
    """Write a synthetic session into ``folder`` (which must be new or empty; the stage writes it
    into a temporary folder that it renames) with its ground truth ``truth.h5``."""
    steps = script_steps(script, rng, repetitions)
    motion, starts, labels = scripted_motion(subject, steps, rate=EMG_RATE)
    folder = Path(folder)
    heading = rng.uniform(-np.pi, np.pi)
    world = Rotation.from_euler("z", heading).as_matrix() @ BODY_TO_WORLD
    upper, fore = (mirror_frame(f) for f in segment_frames(human_arm(subject), motion.q))
    comment = ", ".join(f"{k} : {v}" for k, v in meta.items())
    n_emg = len(motion.t)
    packet_jitter = np.rint(rng.normal(0, 300, (n_emg + 1) // 2)).astype(np.int64)
    emg_t = start_us + 10_000 * (np.arange(n_emg) // 2) + packet_jitter[np.arange(n_emg) // 2]
    emg_t = np.maximum.accumulate(emg_t)
    sample_labels = _sample_labels(starts, labels, motion.t)
    imu_t = np.arange(0.0, motion.t[-1], 1.0 / IMU_RATE)
    imu_us = start_us + np.rint(imu_t * 1e6 + rng.normal(0, 300, len(imu_t))).astype(np.int64)
    imu_us = np.maximum.accumulate(imu_us + np.arange(len(imu_us)))
    truth: dict[str, NDArray] = {
        "imu_t": imu_t,
        "emg_t": motion.t,
        "labels": sample_labels,
        "q": motion.q,
    }
    stamp = start_us // 1_000_000
    for name, segment, muscles in (
        ("upperarm", upper, UPPER_ARM_MUSCLES),
        ("forearm", fore, FOREARM_MUSCLES),
    ):
        roll = rng.uniform(-np.pi, np.pi)
        mount = Rotation.from_euler(
            "xy", [roll, np.radians(3.0) * rng.standard_normal()]
        ).as_matrix()
        index = np.clip(np.rint(imu_t * EMG_RATE).astype(int), 0, n_emg - 1)
        sensor = world @ segment[index] @ mount
        noisy = Rotation.from_rotvec(
            rng.normal(0, np.radians(0.3), (len(imu_t), 3))
        ) * Rotation.from_matrix(sensor)
        quat = noisy.as_quat()  # x, y, z, w
        sub = folder / name
        _write_csv(
            sub / f"orientation-{stamp}.csv",
            "timestamp,x,y,z,w",
            np.column_stack([imu_us, quat]),
            ["%d"] + ["%.7f"] * 4,
            comment,
        )
        gravity = np.einsum("nji,j->ni", sensor, [0.0, 0.0, 1.0])
        _write_csv(
            sub / f"accelerometer-{stamp}.csv",
            "timestamp,x,y,z",
            np.column_stack([imu_us, gravity]),
            ["%d"] + ["%.5f"] * 3,
            comment,
        )
        rotvec = (
            Rotation.from_matrix(sensor[:-1]).inv() * Rotation.from_matrix(sensor[1:])
        ).as_rotvec()
        gyro = np.vstack([rotvec * IMU_RATE, rotvec[-1:] * IMU_RATE])
        _write_csv(
            sub / f"gyro-{stamp}.csv",
            "timestamp,x,y,z",
            np.column_stack([imu_us, np.degrees(gyro)]),
            ["%d"] + ["%.4f"] * 3,
            comment,
        )
        emg = EmgModel(muscles, float(rng.uniform(-10.0, 10.0))).raw(sample_labels, rng)
        _write_csv(
            sub / f"emg-{stamp}.csv",
            "timestamp," + ",".join(f"emg{i}" for i in range(1, 9)),
            np.column_stack([emg_t, emg]),
            "%d",
            comment,
        )
        truth[f"{name}/segment"] = segment[index]
        truth[f"{name}/mount"] = mount
        truth[f"{name}/emg"] = emg
    truth["world"] = world
    ends = np.r_[starts[1:], motion.t[-1] + 1.0 / EMG_RATE]
    label_rows = np.column_stack(
        [start_us + np.rint(starts * 1e6), start_us + np.rint(ends * 1e6)]
    ).astype(np.int64)
    with open(folder / "labels.csv", "w", newline="") as out:
        out.write(f"# {comment}\nstart_us,end_us,movement\n")
        for (a, b), name in zip(label_rows, labels, strict=True):
            out.write(f"{a},{b},{name}\n")
    units = {k: "rad" if k == "q" else ("s" if k.endswith("_t") else "-") for k in truth}
    units.update({f"{n}/emg": "counts (int8)" for n in ("upperarm", "forearm")})
    write_artifact(
        folder / "truth.h5",
        Artifact(
            TRUTH_SCHEMA,
            truth,
            units,
            attrs={**meta, "subject": subject.__dict__, "arm": "left", "synthetic": True},
        ),
    )
    return {
        "folder": str(folder),
        "seconds": float(motion.t[-1]),
        "emg_samples": n_emg,
        "imu_samples": len(imu_t),
        "steps": len(steps),
    }
