"""Synthetic two-armband Myo sessions in the Myo Data Capture layout (docs/formats.md, Myo).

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
only, no linear acceleration). EMG: :class:`~marsecli.synth.emg.EmgModel`.

Stamps are host receipt times (µs), never before the sample (causal):

* ``regular`` — each EMG packet of two samples stamped 1 ms (+|N(0, 0.3 ms)|) after its second
  sample, every 10 ms; IMU samples 0.5 ms (+|N(0, 0.3 ms)|) after theirs;
* ``real`` — as the Myo SDK delivers them (layouts.md §2): packets collected by connection
  events 8–40 ms apart, stamped ~0.98 ms apart within an event, 3 % of them in the same µs as
  the previous packet (stamps holding four rows); :data:`LOST_PACKETS` packets lost at 40 % of
  the stream (a real gap), one duplicate IMU stamp and :data:`LOST_IMU` IMU samples lost.

The truth records every generated sample and, per armband, which were written (``…/written``).

Layouts (``layout``): ``myo-data-capture`` (``emg-<s>.csv``, ``orientation-``,
``orientationEuler-``, ``accelerometer-``, ``gyro-``; ``labels.csv``), ``myo-raw``
(``<iso>_emg.csv`` with empty ``moving``, ``<iso>_imu.csv`` in raw int16, w first; time in
float seconds) and ``myo-python`` (one file per gesture, ``<subject>-<movement>-<nn>-emg.csv``
with ``index,timestamp,0…7``, ``…-orientation.csv``, ``…-meta.yaml``; one armband). Two armbands
(``upperarm/``, ``forearm/``) or one (the forearm's files in the folder itself); one session or
several in one folder. Every CSV starts with a ``# key : value`` comment naming the generator
and seed (real files have none).
"""

from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from marsecli.errors import InputError
from marsecli.human.anthropometry import Subject, human_arm
from marsecli.human.armbands import BODY_TO_WORLD
from marsecli.human.mirror import mirror_frame
from marsecli.human.motion import Step, scripted_motion, segment_frames
from marsecli.io.artifacts import Artifact, write_artifact
from marsecli.io.contracts import MYO_TRUTH
from marsecli.synth.emg import EMG_RATE, FOREARM_MUSCLES, UPPER_ARM_MUSCLES, EmgModel
from marsecli.wrist.emg import MOVEMENTS

__all__ = [
    "GENERATOR",
    "LAYOUTS",
    "SCRIPTS",
    "STAMPS",
    "script_steps",
    "write_myo_session",
]

GENERATOR = "marse.synth.myo"
SCRIPTS = ("emg-training", "mirror")
LAYOUTS = ("myo-data-capture", "myo-python", "myo-raw")
STAMPS = ("regular", "real")
#: The lost stretch of ``--stamps real``: 23 EMG packets (0.23 s) and 5 IMU samples (0.1 s).
LOST_PACKETS, LOST_IMU = 23, 5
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


def _sample_labels(starts: NDArray, labels: list[str], t: NDArray) -> NDArray[np.int64]:
    index = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(labels) - 1)
    return np.array([MOVEMENTS.index(name) for name in labels])[index]


def _write_csv(path: Path, header: str, rows: NDArray, fmt, comment: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as out:
        out.write(f"# {comment}\n{header}\n")
        np.savetxt(out, rows, delimiter=",", fmt=fmt)


def _emg_stamps(n: int, start_us: int, rng: np.random.Generator, real: bool):
    """Receipt stamps (µs) of ``n`` EMG samples and the mask of those written (module
    docstring)."""
    packets = (n + 1) // 2
    ready = start_us + (2 * np.arange(packets) + 1) * 5000  # the packet's second sample
    keep = np.ones(packets, bool)
    if not real:
        stamp = ready + 1000 + np.rint(np.abs(rng.normal(0, 300, packets))).astype(np.int64)
    else:
        spacing = np.where(
            rng.random(packets) < 0.4,
            rng.uniform(8e3, 14e3, packets),
            np.where(
                rng.random(packets) < 0.75,
                rng.uniform(18e3, 24e3, packets),
                rng.uniform(28e3, 40e3, packets),
            ),
        )
        events = start_us + np.cumsum(spacing)
        event = np.searchsorted(events, ready + 500)
        first = np.r_[True, event[1:] != event[:-1]]
        rank = np.arange(packets) - np.maximum.accumulate(np.where(first, np.arange(packets), 0))
        stamp = np.rint(events[np.minimum(event, len(events) - 1)] + 980 * rank).astype(np.int64)
        same = (rng.random(packets) < 0.03) & ~first
        stamp = np.where(same, np.r_[stamp[:1], stamp[:-1]], stamp)
        lost = int(0.4 * packets)
        keep[lost : lost + LOST_PACKETS] = False
    stamp = np.maximum.accumulate(stamp)
    return np.repeat(stamp, 2)[:n], np.repeat(keep, 2)[:n]


def _imu_stamps(t: NDArray, start_us: int, rng: np.random.Generator, real: bool):
    n = len(t)
    stamp = start_us + np.rint(t * 1e6 + 500 + np.abs(rng.normal(0, 300, n))).astype(np.int64)
    keep = np.ones(n, bool)
    if real:
        stamp = start_us + np.rint(t * 1e6 + rng.uniform(500, 3000, n)).astype(np.int64)
        stamp[n // 3] = stamp[n // 3 - 1]  # a duplicate stamp, different values
        keep[int(0.6 * n) : int(0.6 * n) + LOST_IMU] = False
    return np.maximum.accumulate(stamp), keep


def _band(subject, segment, muscles, sample_labels, imu_t, world, rng):
    """One armband's true streams: orientation, gravity, turn rate at ``imu_t``, raw EMG."""
    roll = rng.uniform(-np.pi, np.pi)
    mount = Rotation.from_euler("xy", [roll, np.radians(3.0) * rng.standard_normal()]).as_matrix()
    index = np.clip(np.rint(imu_t * EMG_RATE).astype(int), 0, len(segment) - 1)
    sensor = world @ segment[index] @ mount
    noisy = Rotation.from_rotvec(
        rng.normal(0, np.radians(0.3), (len(imu_t), 3))
    ) * Rotation.from_matrix(sensor)
    gravity = np.einsum("nji,j->ni", sensor, [0.0, 0.0, 1.0])
    rotvec = (
        Rotation.from_matrix(sensor[:-1]).inv() * Rotation.from_matrix(sensor[1:])
    ).as_rotvec()
    gyro = np.degrees(np.vstack([rotvec * IMU_RATE, rotvec[-1:] * IMU_RATE]))
    emg = EmgModel(muscles, float(rng.uniform(-10.0, 10.0))).raw(sample_labels, rng)
    return {
        "quat": noisy.as_quat(),  # x, y, z, w
        "euler": noisy.as_euler("ZYX")[:, ::-1],  # roll, pitch, yaw (rad), as the Myo SDK
        "accel": gravity,
        "gyro": gyro,
        "emg": emg,
        "segment": segment[index],
        "mount": mount,
    }


def _write_data_capture(sub: Path, stamp: int, b: dict, emg_us, imu_us, extra, comment):
    imu = [("orientation", "timestamp,x,y,z,w", b["quat"], "%.7f")]
    if extra:
        imu += [
            ("orientationEuler", "timestamp,roll,pitch,yaw", b["euler"], "%.6g"),
            ("accelerometer", "timestamp,x,y,z", b["accel"], "%.5f"),
            ("gyro", "timestamp,x,y,z", b["gyro"], "%.4f"),
        ]
    for kind, header, values, fmt in imu:
        _write_csv(
            sub / f"{kind}-{stamp}.csv",
            header,
            np.column_stack([imu_us, values]),
            ["%d"] + [fmt] * values.shape[1],
            comment,
        )
    _write_csv(
        sub / f"emg-{stamp}.csv",
        "timestamp," + ",".join(f"emg{i}" for i in range(1, 9)),
        np.column_stack([emg_us, b["emg"]]),
        "%d",
        comment,
    )


def _write_myo_raw(sub: Path, start_us: int, b: dict, emg_us, imu_us, comment):
    from datetime import UTC, datetime

    name = datetime.fromtimestamp(start_us // 1_000_000, UTC).strftime("%Y-%m-%dT%H-%M-%S")
    sub.mkdir(parents=True, exist_ok=True)
    with open(sub / f"{name}_emg.csv", "w", newline="") as out:
        out.write(f"# {comment}\n")
        out.write("timestamp," + ",".join(f"emg{i}" for i in range(1, 9)))
        out.write(",moving,characteristic_num\n")
        for k, (t, v) in enumerate(zip(emg_us, b["emg"], strict=True)):
            out.write(f"{int(t) / 1e6!r}," + ",".join(map(str, v)) + f",,{(k // 2) % 4}\n")
    raw = np.column_stack(
        [
            np.rint(b["quat"][:, [3, 0, 1, 2]] * 16384),
            np.rint(b["accel"] * 2048),
            np.rint(b["gyro"] * 16),
        ]
    ).astype(np.int64)
    with open(sub / f"{name}_imu.csv", "w", newline="") as out:
        out.write(f"# {comment}\n")
        out.write(
            "timestamp,ori_w,ori_x,ori_y,ori_z,accel_1,accel_2,accel_3,gyro_1,gyro_2,gyro_3\n"
        )
        for t, v in zip(imu_us, raw, strict=True):
            out.write(f"{int(t) / 1e6!r}," + ",".join(map(str, v)) + "\n")


def _write_myo_python(
    folder, subject, b, emg_us, imu_us, emg_keep, imu_keep, bounds, labels, imu_t, comment, meta
) -> list[str]:
    """One file per step of the script (its movement in the name and the meta.yaml)."""
    keys, count = [], {}
    for (a, z), movement in zip(bounds, labels, strict=True):
        count[movement] = count.get(movement, 0) + 1
        key = f"{subject}-{movement}-{count[movement]:02d}"
        keys.append(key)
        pick = np.flatnonzero(emg_keep[a:z]) + a
        _write_csv(
            folder / f"{key}-emg.csv",
            "index,timestamp," + ",".join(map(str, range(8))),
            np.column_stack([pick - a, emg_us[pick], b["emg"][pick]]),
            "%d",
            comment,
        )
        lo, hi = np.searchsorted(imu_t * EMG_RATE, [a, z])
        rows = np.flatnonzero(imu_keep[lo:hi]) + lo
        _write_csv(
            folder / f"{key}-orientation.csv",
            "index,timestamp,orientation_x,orientation_y,orientation_z,orientation_w,"
            "gyroscope_x,gyroscope_y,gyroscope_z,acceleration_x,acceleration_y,acceleration_z",
            np.column_stack(
                [rows - lo, imu_us[rows], b["quat"][rows], b["gyro"][rows], b["accel"][rows]]
            ),
            ["%d", "%d"] + ["%.7f"] * 4 + ["%.4f"] * 3 + ["%.5f"] * 3,
            comment,
        )
        lines = [f"gesture: {movement}", "arm: left", "mirror_left_arm: false"]
        lines += [f"{k}: {v}" for k, v in meta.items()]
        (folder / f"{key}-meta.yaml").write_text("\n".join(lines) + "\n")
    return keys


def write_myo_session(
    folder: Path,
    subject: Subject,
    script: str,
    rng: np.random.Generator,
    meta: dict[str, object],
    start_us: int,
    repetitions: int = 9,
    *,
    layout: str = "myo-data-capture",
    armbands: int = 2,
    sessions: int = 1,
    stamps: str = "regular",
    extra_imu: bool = True,
) -> dict[str, object]:
    """Write synthetic recordings into ``folder`` (new or empty; the stage writes it into a
    temporary folder that it renames) with their ground truth (``truth.h5``, or
    ``truth-<stamp>.h5`` per session when there are several), as the module docstring says."""
    if layout not in LAYOUTS:
        raise InputError(f"unknown Myo layout '{layout}'; choose one of {', '.join(LAYOUTS)}")
    if stamps not in STAMPS:
        raise InputError(f"unknown stamps '{stamps}'; choose one of {', '.join(STAMPS)}")
    if armbands not in (1, 2) or (layout == "myo-python" and armbands != 1):
        raise InputError(
            "a session has 1 or 2 armbands (myo-python recordings have one)", remedy="armbands"
        )
    if sessions < 1 or (layout == "myo-python" and sessions != 1):
        raise InputError(
            "the sessions must be at least 1 (myo-python: one gesture per file)",
            remedy="sessions",
        )
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    comment = ", ".join(f"{k} : {v}" for k, v in meta.items())
    bands = ("upperarm", "forearm") if armbands == 2 else ("forearm",)
    label_rows, summary = [], {"sessions": [], "emg_samples": 0, "imu_samples": 0}
    for k in range(sessions):
        steps = script_steps(script, rng, repetitions)
        motion, starts, labels = scripted_motion(subject, steps, rate=EMG_RATE)
        heading = rng.uniform(-np.pi, np.pi)
        world = Rotation.from_euler("z", heading).as_matrix() @ BODY_TO_WORLD
        upper, fore = (mirror_frame(f) for f in segment_frames(human_arm(subject), motion.q))
        t0_us = start_us + k * int((motion.t[-1] + 60.0) * 1e6)
        stamp = t0_us // 1_000_000
        n_emg = len(motion.t)
        sample_labels = _sample_labels(starts, labels, motion.t)
        imu_t = np.arange(0.0, motion.t[-1], 1.0 / IMU_RATE)
        truth: dict[str, NDArray] = {
            "imu_t": imu_t,
            "emg_t": motion.t,
            "labels": sample_labels,
            "q": motion.q,
            "world": world,
        }
        frames = {"upperarm": (upper, UPPER_ARM_MUSCLES), "forearm": (fore, FOREARM_MUSCLES)}
        keys = []
        # One host clock for both armbands' stamps, drawn before the bands (the draws of
        # earlier versions, so their regular sessions are unchanged but for causal stamps).
        emg_us, emg_keep = _emg_stamps(n_emg, t0_us, rng, stamps == "real")
        imu_us, imu_keep = _imu_stamps(imu_t, t0_us, rng, stamps == "real")
        for name in bands:
            b = _band(subject, frames[name][0], frames[name][1], sample_labels, imu_t, world, rng)
            sub = folder / name if armbands == 2 else folder
            if layout == "myo-python":
                bounds = np.column_stack(
                    [np.rint(starts * EMG_RATE), np.r_[np.rint(starts[1:] * EMG_RATE), n_emg]]
                ).astype(int)
                keys = _write_myo_python(
                    sub,
                    subject.name,
                    b,
                    emg_us,
                    imu_us,
                    emg_keep,
                    imu_keep,
                    bounds,
                    labels,
                    imu_t,
                    comment,
                    meta,
                )
                truth["steps"] = bounds
            else:
                cut = {
                    key: v[imu_keep]
                    for key, v in b.items()
                    if key in ("quat", "euler", "accel", "gyro")
                }
                written = {**b, **cut, "emg": b["emg"][emg_keep]}
                if layout == "myo-data-capture":
                    _write_data_capture(
                        sub, stamp, written, emg_us[emg_keep], imu_us[imu_keep], extra_imu, comment
                    )
                else:
                    _write_myo_raw(sub, t0_us, written, emg_us[emg_keep], imu_us[imu_keep], comment)
            truth.update(
                {
                    f"{name}/segment": b["segment"],
                    f"{name}/mount": b["mount"],
                    f"{name}/emg": b["emg"],
                    f"{name}/written": emg_keep,
                    f"{name}/imu_written": imu_keep,
                }
            )
        ends = np.r_[starts[1:], motion.t[-1] + 1.0 / EMG_RATE]
        label_rows += [
            (t0_us + round(a * 1e6), t0_us + round(z * 1e6), lab)
            for a, z, lab in zip(starts, ends, labels, strict=True)
        ]
        units = {
            key: "rad" if key == "q" else ("s" if key.endswith("_t") else "-") for key in truth
        }
        units.update({f"{n}/emg": "counts (int8)" for n in bands})
        write_artifact(
            folder / ("truth.h5" if sessions == 1 else f"truth-{stamp}.h5"),
            Artifact(
                MYO_TRUTH.schema,
                truth,
                units,
                attrs={
                    **meta,
                    "subject": subject.__dict__,
                    "arm": "left",
                    "synthetic": True,
                    "session": str(stamp),
                    "start_us": t0_us,
                    "layout": layout,
                    "stamps": stamps,
                    "files": keys,
                },
            ),
        )
        summary["sessions"].append(str(stamp))
        summary["emg_samples"] += n_emg
        summary["imu_samples"] += len(imu_t)
        summary["seconds"] = float(motion.t[-1])
        summary["steps"] = len(steps)
    if layout != "myo-python":
        with open(folder / "labels.csv", "w", newline="") as out:
            out.write(f"# {comment}\nstart_us,end_us,movement\n")
            for a, z, name in label_rows:
                out.write(f"{a},{z},{name}\n")
    return {"folder": str(folder), "layout": layout, **summary}
