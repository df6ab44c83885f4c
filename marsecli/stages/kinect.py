"""Stages of ``marse synth kinect`` and ``marse ingest kinect``: read, compute, write."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from marsecli.errors import InputError
from marsecli.human.anthropometry import subject_by_name
from marsecli.human.motion import generate_motion
from marsecli.ingest.kinect import process_frames
from marsecli.ingest.kinect_read import ReadOptions, read_kinect
from marsecli.ingest.split import split_indices
from marsecli.io.artifacts import file_sha256, input_records
from marsecli.io.contracts import KINECT_TRUTH
from marsecli.io.distinct import distinct_inputs
from marsecli.io.inputs import read_toml
from marsecli.io.outputs import atomic_files, claim_outputs
from marsecli.io.swivel_set import FRAME_FIELDS, SwivelSet
from marsecli.io.synthetic import RECORDING_SHA256, check_own_recording, truth_path
from marsecli.robot.arm import Arm
from marsecli.settings import build_settings, check_sections, number
from marsecli.stages.results.kinect import IngestKinectResult, SynthKinectResult
from marsecli.synth import EPOCH, GENERATOR_VERSION
from marsecli.synth.kinect import GENERATOR as KINECT_GENERATOR
from marsecli.synth.kinect import record_kinect, write_truth
from marsecli.synth.kinect_layouts import write_kinect

__all__ = ["ingest_kinect", "read_calibration", "synth_kinect"]


def synth_kinect(
    out: Path,
    *,
    subject: str,
    motion: str,
    seed: int,
    duration: float,
    layout: str = "kinect-wide",
    noise: float = 1.0,
) -> SynthKinectResult:
    """Write a synthetic Kinect recording and its ground truth ``<out stem>.truth.h5``, which
    records the recording's hash; files there that marse did not write are refused first."""
    truth = truth_path(out)
    claim_outputs([out, truth])
    check_own_recording(out, truth, KINECT_TRUTH.schema)
    number(duration, "the duration (s)", above=0.0, max=36_000.0, remedy="duration")
    rng = np.random.default_rng(seed)
    person = subject_by_name(subject, seed)
    arm_motion = generate_motion(person, motion, rng, duration=duration)
    noise_name = "the noise (1 is the documented Kinect v2 noise)"
    number(noise, noise_name, min=0.0, max=100.0, remedy="noise")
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
    # The recording and its truth are one unit: both come from this run, or neither is written.
    with atomic_files({"recording": out, "truth": truth}) as tmp:
        lines = write_kinect(tmp["recording"], recording, meta, layout)
        attrs = {**meta, "layout": layout, RECORDING_SHA256: file_sha256(tmp["recording"])}
        write_truth(tmp["truth"], recording, person, attrs, _config(meta), lines)
    # The frames the file holds: a layout may leave some out (lsl-kinect keeps 15 Hz of 30).
    return SynthKinectResult(frames=int((lines >= 0).sum()), out=str(out), truth=str(truth))


def _config(meta: dict) -> str:
    """The TOML text of a synthetic recording's settings."""
    return "[synth]\n" + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in meta.items())


@dataclass(frozen=True)
class _CameraTable:
    """``[camera]`` of a calibration file: the camera-to-base rotation, row by row."""

    rotation: tuple[tuple[float, float, float], ...]


def read_calibration(path: Path) -> np.ndarray:
    """The camera-to-base rotation of a calibration TOML (``[camera] rotation = [[…], …]``)."""
    data, _ = read_toml(Path(path), "calibration file")
    check_sections(data, ("camera",), str(path))
    if "camera" not in data:
        raise InputError(f"{path}: needs [camera] rotation = 3x3 matrix")
    camera = build_settings(_CameraTable, data["camera"], f"{path}: [camera]")
    rotation = np.asarray(camera.rotation, dtype=float)
    if (
        rotation.shape != (3, 3)
        or not np.all(np.isfinite(rotation))
        or not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6)
        or (np.linalg.det(rotation) < 0)
    ):
        raise InputError(f"{path}: [camera] rotation must be a proper 3x3 rotation matrix")
    return rotation


def ingest_kinect(
    files: list[Path],
    out: Path,
    robot: Arm,
    *,
    read: ReadOptions | None = None,
    accept_inferred: bool = False,
    split: tuple[float, float] | None = (333, 300),
    seed: int = 0,
    limits: str = "exercise",
    camera_rotation: np.ndarray | None = None,
) -> IngestKinectResult:
    """Ingest Kinect recordings (any layout) into one swivel set
    (:class:`~marsecli.io.swivel_set.SwivelSet`) with a seeded split; every frame not kept is
    counted by cause, per recording and in total."""
    if not files:
        raise InputError("give at least one Kinect recording")
    distinct_inputs(files, "recording")
    read = read or ReadOptions()
    sets, records = [], []
    for path in files:
        frames = read_kinect(path, read)
        try:
            kept = process_frames(
                frames,
                robot,
                arm=read.arm,
                accept_inferred=accept_inferred,
                camera_rotation=camera_rotation,
                limits=limits,
            )
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None
        sets.append(kept)
        records.append(
            {
                "file": str(path),
                "layout": frames.layout,
                "recognised_by": frames.evidence,
                **({"recovered": frames.recovered} if frames.recovered else {}),
                "state_encoding": frames.encoding,
                "clock": frames.clock.as_dict(),
                "counts": {**frames.counts, **kept.counts},
                "meta": frames.meta,
            }
        )
    counts: dict[str, int] = {}
    for record in records:
        for key, value in record["counts"].items():
            if isinstance(value, int):
                counts[key] = counts.get(key, 0) + value
    if counts["kept"] == 0:
        causes = ", ".join(f"{k}: {v}" for k, v in counts.items() if k != "kept")
        raise InputError(
            f"no frame of {len(files)} recording(s) can be kept ({causes}); nothing written"
        )
    merged = {name: np.concatenate([getattr(s, name) for s in sets]) for name in FRAME_FIELDS}
    source = np.concatenate([np.full(len(s.t), k) for k, s in enumerate(sets)])
    parts = split_indices(len(merged["t"]), split, np.random.default_rng(seed))
    synthetic = all(r["meta"].get("synthetic") == "true" for r in records)
    SwivelSet(
        **merged,
        h=np.column_stack([merged["target"], merged["o"]]),
        source=source,
        **parts,
        counts=counts,
        arm=read.arm,
        limits=limits,
        split_seed=seed,
        synthetic=synthetic,
        recordings=records,
        inputs=input_records(files),
    ).write(out)
    recovered = [f"{r['file']}: {r['recovered']}" for r in records if "recovered" in r]
    sizes = {name: len(idx) for name, idx in parts.items()}
    return IngestKinectResult(out=str(out), counts={**counts, **sizes}, recovered=recovered or None)
