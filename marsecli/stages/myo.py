"""Stages of ``marse synth myo``, ``marse ingest myo`` and ``marse ingest ninapro``."""

from pathlib import Path

import numpy as np

from marsecli.errors import InputError
from marsecli.human.anthropometry import subject_by_name
from marsecli.ingest.layout import load_layout
from marsecli.ingest.myo import EMG_RATE, MyoSession, read_recordings, segment_windows
from marsecli.ingest.myo_windows import check_windows
from marsecli.ingest.ninapro import ninapro_windows, read_ninapro
from marsecli.ingest.split import stratified_split
from marsecli.io.artifacts import atomic_dir, input_records
from marsecli.io.distinct import distinct_inputs
from marsecli.io.emg_set import EmgSet
from marsecli.io.outputs import claim_outputs
from marsecli.settings import number
from marsecli.stages.results.myo import EmgSetResult, IngestMyoResult, SynthMyoResult
from marsecli.synth import EPOCH, GENERATOR_VERSION
from marsecli.synth.myo import GENERATOR as MYO_GENERATOR
from marsecli.synth.myo import write_myo_session
from marsecli.wrist.emg import FEATURE_PAIRS, MOVEMENTS, saturated_seconds

__all__ = ["ingest_myo", "ingest_ninapro", "synth_myo"]


def synth_myo(
    out: Path,
    *,
    subject: str,
    script: str,
    seed: int,
    repetitions: int = 9,
    layout: str = "myo-data-capture",
    armbands: int | None = None,
    sessions: int = 1,
    stamps: str = "regular",
    extra_imu: bool = True,
    extras: bool = False,
) -> SynthMyoResult:
    """Write synthetic Myo recordings in ``layout`` (:mod:`marsecli.synth.myo`) with their
    ground truth; the generator, its version and the seed are in every file. A folder at
    ``out`` that is not marse's own as it is now is refused first."""
    number(repetitions, "the repetitions", integer=True, min=1, max=100, remedy="repetitions")
    number(sessions, "the sessions", integer=True, min=1, max=100, remedy="sessions")
    claim_outputs(folders=[out])
    rng = np.random.default_rng(seed)
    person = subject_by_name(subject, seed)
    meta = {
        "subject": person.name,
        "script": script,
        "seed": seed,
        "repetitions": repetitions,
        "generator": f"{MYO_GENERATOR} {GENERATOR_VERSION}",
        "synthetic": "true",
    }
    start_us = int((EPOCH + 3600.0 * seed) * 1e6)
    options = {"layout": layout, "armbands": armbands, "sessions": sessions, "stamps": stamps}
    with atomic_dir(Path(out)) as tmp:
        summary = write_myo_session(
            tmp,
            person,
            script,
            rng,
            meta,
            start_us,
            repetitions,
            extra_imu=extra_imu,
            extras=extras,
            **options,
        )
    return SynthMyoResult(**{**summary, "folder": str(out)})


def _emg_artifact(
    out: Path,
    windows: list[dict],
    splits: list[dict],
    streams: dict,
    said: dict,
    inputs: list[Path],
    classes: tuple[str, ...] = MOVEMENTS,
) -> EmgSetResult:
    """Write windows of one or more recordings (concatenated, indices shifted) as an
    :class:`~marsecli.io.emg_set.EmgSet` with the ingest's account ``said`` (its fields)."""
    offsets = np.cumsum([0] + [len(w["t"]) for w in windows])
    joined = {key: np.concatenate([w[key] for w in windows]) for key in windows[0]}
    if "source" not in joined:  # else the caller's index into its recordings
        joined["source"] = np.concatenate([np.full(len(w["t"]), k) for k, w in enumerate(windows)])
    split = {
        name: np.concatenate([s[name] + o for s, o in zip(splits, offsets, strict=False)])
        for name in ("train", "val", "test")
    }
    pairs = {pair: joined[pair] for pair in FEATURE_PAIRS}
    emg_set = EmgSet(
        **{key: joined[key] for key in ("t", "mav", "wl", "label")},
        **pairs,
        start=joined.get("start"),
        recording=joined["source"],
        **split,
        streams=streams,
        **said,
        classes=tuple(classes),
        inputs=input_records(inputs),
    )
    emg_set.write(out)
    label = emg_set.label
    return EmgSetResult(
        out=str(out),
        windows=len(label),
        labelled=int((label >= 0).sum()),
        per_class={classes[k]: int((label == k).sum()) for k in range(len(classes))},
        **{name: len(split[name]) for name in ("train", "val", "test")},
    )


def _streams(k: int, session: MyoSession) -> dict:
    """Every armband's raw streams of recording ``k``, each on its own sample clock."""
    out = {}
    for name, band in session.bands.items():
        root = f"recordings/{k}/{name}"
        out[f"{root}/emg"] = band.emg.astype(np.int8)
        out[f"{root}/emg_t"] = band.emg_t
        out[f"{root}/emg_segment"] = band.emg_clock.segment
        if band.quat is not None:
            out[f"{root}/imu_t"] = band.imu_clock.t
            out[f"{root}/quat"] = band.quat
        for kind, stream in (("accel", band.accel), ("gyro", band.gyro)):
            if stream is not None:
                out[f"{root}/{kind}_t"], out[f"{root}/{kind}"] = stream[0].t, stream[1]
    return out


def _record(session: MyoSession, counts: dict, saturated: dict) -> dict:
    """What the artifact says of one recording: layout, clocks, windows by cause."""
    return {
        **session.meta,
        "path": str(session.folder),
        "session": session.key,
        "layout": session.layout,
        "labels": session.label_source,
        "armbands": {
            name: {
                "files": [str(f) for f in band.files],
                "emg_clock": band.emg_clock.summary(),
                "imu_clock": band.imu_clock.summary() if band.imu_clock is not None else None,
                "notes": list(band.notes),
            }
            for name, band in session.bands.items()
        },
        "ignored": [{"path": p, "reason": r} for p, r in session.ignored],
        "notes": list(session.notes),
        "windows": counts,
        "emg_saturated_s": saturated,
    }


def ingest_myo(
    folders: list[Path],
    out: Path,
    *,
    window: int = 40,
    step: int = 10,
    seed: int = 0,
    split: tuple[float, float] = (0.7, 0.15),
    session: str | None = None,
    max_gap: float = 1.0,
    gestures: dict[str, str] | None = None,
    classes: tuple[str, ...] = MOVEMENTS,
    layout: Path | None = None,
) -> IngestMyoResult:
    """Ingest Myo recordings (:func:`~marsecli.ingest.myo.read_recordings`; ``layout``: the
    user's layout description, :func:`~marsecli.ingest.layout.load_layout`): the forearm's EMG
    windows within clock segments with MAV/WL and the T5.2 pairs, labels, a seeded stratified
    split, every armband's raw streams, and per recording its layout, clocks and the windows
    kept and dropped by cause; the recordings whose gesture ``gestures`` does not map are left
    out (``left_out``). An ingest that would keep no window is refused, never written."""
    if not folders:
        raise InputError("give at least one Myo recording (a folder or a file)")
    check_windows(window, step)
    number(max_gap, "the longest gap (s)", above=0.0, max=3600.0, remedy="max_gap_value")
    distinct_inputs(folders, "recording")
    rng = np.random.default_rng(seed)
    windows, splits, streams, files, records, saturated = [], [], {}, [], [], []
    options = {
        "session": session,
        "max_gap": max_gap,
        "gestures": gestures,
        "classes": classes,
        "layout": None if layout is None else load_layout(layout, "myo"),
    }
    found = [rec for folder in folders for rec in read_recordings(folder, **options)]
    recordings = [rec for rec in found if not rec.left_out]
    left_out = [f"{rec.name}: {'; '.join(rec.notes)}" for rec in found if rec.left_out]
    if not recordings:
        raise InputError(
            f"{folders[0]}: --gestures maps the gesture of no recording of {len(found)} "
            f"({left_out[0]}); nothing written"
        )
    for rec in recordings:
        if "forearm" not in rec.bands:
            raise InputError(
                f"{rec.name}: the wrist classifier needs the forearm's armband; this recording "
                "has only upperarm/"
            )
        w, counts = segment_windows(rec.bands["forearm"], rec.labels, window, step)
        sat = {b: saturated_seconds(x, EMG_RATE) for b, x in rec.emg.items()}
        records.append(_record(rec, counts, sat))
        saturated.append(sat)
        files += list(rec.files)
        if w is None:
            continue
        windows.append({**w, "source": np.full(len(w["t"]), len(records) - 1)})
        splits.append(stratified_split(w["label"], split, rng))
        streams.update(_streams(len(records) - 1, rec))
    totals = {
        cause: sum(r["windows"][cause] for r in records)
        for cause in ("kept", "labelled", "unlabelled", "crosses_gap", "primes_pair")
    }
    if not windows:
        longest = max(
            int(
                np.diff(
                    np.r_[r.bands["forearm"].emg_clock.starts, len(r.bands["forearm"].emg)]
                ).max()
            )
            for r in recordings
        )
        raise InputError(
            f"{folders[0]}: no window of {window} samples to keep (the longest stretch without "
            f"a gap has {longest} samples; {totals['primes_pair']} windows only prime a T5.2 "
            "pair); nothing written; use a shorter --window or a longer recording"
        )
    said = {
        "window": window,
        "step": step,
        "split_seed": seed,
        "source": "myo",
        "synthetic": all(r.get("synthetic") == "true" for r in records),
        "recordings": records,
        "emg_saturated_s": saturated,
        "windows_by_cause": totals,
    }
    summary = _emg_artifact(out, windows, splits, streams, said, files, classes)
    return IngestMyoResult(
        **summary,
        dropped={k: v for k, v in totals.items() if k in ("crosses_gap", "primes_pair")},
        left_out=left_out or None,
        recordings=[_brief(r) for r in records],
        emg_saturated_s=saturated,
    )


def _brief(record: dict) -> dict:
    """One recording's clock and windows for the terminal."""
    clocks = {b: a["emg_clock"] for b, a in record["armbands"].items()}
    return {
        "recording": record["path"]
        + (f" (session {record['session']})" if record["session"] else ""),
        "layout": record["layout"],
        "gaps": {b: len(c["gaps"]) for b, c in clocks.items()},
        "lost_samples": {b: c["lost_samples"] for b, c in clocks.items()},
        "drift_ppm": {b: c["drift_ppm"] for b, c in clocks.items()},
        "windows": record["windows"],
        "ignored": record["ignored"],
        "notes": [n for a in record["armbands"].values() for n in a["notes"]] + record["notes"],
    }


def ingest_ninapro(
    files: list[Path],
    out: Path,
    *,
    armband: int = 1,
    window: int = 40,
    step: int = 10,
    seed: int = 0,
) -> EmgSetResult:
    """Ingest NinaPro DB5 exercise-2 files with the repetition-based split."""
    if not files:
        raise InputError("give at least one NinaPro .mat file")
    check_windows(window, step)
    distinct_inputs(files, "NinaPro file")
    rng = np.random.default_rng(seed)
    windows, splits, numbering = [], [], []
    for path in files:
        data = read_ninapro(path, armband)
        try:
            w, sp = ninapro_windows(data, window, step, rng)
        except ValueError as exc:
            raise InputError(f"{path}: {exc}") from None
        windows.append(w)
        splits.append(sp)
        numbering.append(str(data["numbering"]))
    said = {
        "window": window,
        "step": step,
        "split_seed": seed,
        "source": "ninapro-db5",
        "armband": armband,
        "label_numbering": numbering,
        "synthetic": False,
    }
    return _emg_artifact(out, windows, splits, {}, said, list(files))
