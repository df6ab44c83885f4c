"""Stages of ``marse synth kinect`` and ``marse ingest kinect``: read, compute, write."""

import tomllib
from pathlib import Path

import numpy as np

from marsecli.errors import InputError
from marsecli.human.anthropometry import subject_by_name
from marsecli.human.motion import generate_motion
from marsecli.ingest.kinect import process_frames, read_kinect
from marsecli.ingest.split import split_indices
from marsecli.io.artifacts import Artifact, input_records, write_artifact
from marsecli.robot.arm import Arm
from marsecli.synth import EPOCH, GENERATOR_VERSION
from marsecli.synth.kinect import GENERATOR as KINECT_GENERATOR
from marsecli.synth.kinect import record_kinect, write_kinect, write_truth

__all__ = ["KINECT_SCHEMA", "ingest_kinect", "read_calibration", "synth_kinect", "truth_path"]

KINECT_SCHEMA = "marse.kinect/1"


def synth_kinect(
    out: Path,
    *,
    subject: str,
    motion: str,
    seed: int,
    duration: float,
    layout: str = "wide",
    noise: float = 1.0,
) -> dict:
    """Write a synthetic Kinect recording and its ground truth ``<out stem>.truth.h5``."""
    if duration <= 0:
        raise InputError("--duration must be positive")
    rng = np.random.default_rng(seed)
    person = subject_by_name(subject, seed)
    arm_motion = generate_motion(person, motion, rng, duration=duration)
    if noise < 0:
        raise InputError("--noise must be >= 0 (1 is the documented Kinect v2 noise)")
    recording = record_kinect(person, arm_motion, rng, EPOCH + 3600.0 * seed, noise)
    meta = {
        "subject": person.name,
        "arm": "right",
        "motion": motion,
        "seed": seed,
        "noise": noise,
        "generator": f"{KINECT_GENERATOR} {GENERATOR_VERSION}",
        "synthetic": "true",
    }
    truth = truth_path(out)
    write_kinect(out, recording, meta, layout)
    write_truth(truth, recording, person, meta, _config(meta))
    return {"frames": len(recording.timestamp), "out": str(out), "truth": str(truth)}


def _config(meta: dict) -> str:
    """The TOML text of a synthetic recording's settings."""
    return "[synth]\n" + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in meta.items())


def read_calibration(path: Path) -> np.ndarray:
    """The camera-to-base rotation of a calibration TOML (``[camera] rotation = [[…], …]``)."""
    try:
        data = tomllib.loads(Path(path).read_text())
        rotation = np.asarray(data["camera"]["rotation"], dtype=float)
    except FileNotFoundError:
        raise InputError(f"{path}: no such calibration file") from None
    except (tomllib.TOMLDecodeError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: needs [camera] rotation = 3x3 matrix ({exc})") from None
    if (
        rotation.shape != (3, 3)
        or not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6)
        or (np.linalg.det(rotation) < 0)
    ):
        raise InputError(f"{path}: [camera] rotation must be a proper 3x3 rotation matrix")
    return rotation


def truth_path(recording: Path) -> Path:
    """Where the ground truth of a synthetic recording lies."""
    recording = Path(recording)
    return recording.with_name(recording.stem + ".truth.h5")


def ingest_kinect(
    files: list[Path],
    out: Path,
    robot: Arm,
    *,
    arm: str = "right",
    accept_inferred: bool = False,
    split: tuple[float, float] = (333, 300),
    seed: int = 0,
    limits: str = "exercise",
    camera_rotation: np.ndarray | None = None,
) -> dict:
    """Ingest Kinect recordings into one ``marse.kinect/1`` artifact with a seeded split."""
    if not files:
        raise InputError("give at least one Kinect recording")
    sets, metas = [], []
    for path in files:
        frames = read_kinect(path, arm)
        try:
            sets.append(
                process_frames(
                    frames,
                    robot,
                    arm=arm,
                    accept_inferred=accept_inferred,
                    camera_rotation=camera_rotation,
                    limits=limits,
                )
            )
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None
        metas.append(frames.meta)
    merged = {name: np.concatenate([getattr(s, name) for s in sets]) for name in _FIELDS}
    source = np.concatenate([np.full(len(s.t), k) for k, s in enumerate(sets)])
    counts = {key: int(sum(s.counts[key] for s in sets)) for key in sets[0].counts}
    parts = split_indices(len(merged["t"]), split, np.random.default_rng(seed))
    data = {**merged, "h": np.column_stack([merged["target"], merged["o"]]), "source": source}
    data.update({f"split/{name}": idx for name, idx in parts.items()})
    units = dict(_UNITS, h="m, m, m, rad, rad, rad", source="index into inputs")
    units.update({f"split/{name}": "frame index" for name in parts})
    synthetic = all(m.get("synthetic") == "true" for m in metas)
    attrs = {
        "counts": counts,
        "arm": arm,
        "limits": limits,
        "split_seed": seed,
        "synthetic": synthetic,
        "recordings": metas,
    }
    write_artifact(
        out,
        Artifact(KINECT_SCHEMA, data, units, attrs=attrs, inputs=input_records(files)),
    )
    return {"out": str(out), **counts, **{name: len(idx) for name, idx in parts.items()}}


_FIELDS = ("t", "shoulder", "elbow", "wrist", "hand", "psi", "flexion", "target", "o", "q")
_UNITS = {
    "t": "s (Unix)",
    "shoulder": "m (base frame)",
    "elbow": "m (base frame)",
    "wrist": "m (base frame)",
    "hand": "m (base frame)",
    "psi": "rad",
    "flexion": "rad",
    "target": "m (base frame, robot wrist target)",
    "o": "rad (3.35)",
    "q": "rad (robot HIK)",
}
