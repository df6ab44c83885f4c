"""The stages of ``marse live mirror`` and ``marse replay --as-lsl``: inputs read and checked,
the loop run, its log written as a live artifact (``contracts.LIVE``) and the armbands' streams
recorded (:mod:`marsecli.live.record`)."""

from collections import Counter
from pathlib import Path

import numpy as np

from marsecli.errors import InputError
from marsecli.ingest.myo import read_session
from marsecli.io.artifacts import Artifact, write_artifact
from marsecli.io.contracts import LIVE
from marsecli.live.mirror_loop import LiveSettings, run_mirror
from marsecli.live.mirror_stream import delay_s
from marsecli.live.replay import myo_tracks, replay
from marsecli.robot.arm import Arm

__all__ = ["live_mirror", "replay_session"]


def live_mirror(
    arm: Arm,
    names: dict[str, str],
    *,
    emg: Path,
    controller: str = "fxt-sta-ppc",
    duration: float | None = None,
    out: Path | None = None,
    record: Path | None = None,
    order: str = "wxyz",
    emg_suffix: str = "-EMG",
    orientation_suffix: str = "-Orientation",
    timeout: float = 5.0,
    stall_s: float = 0.5,
) -> dict:
    """One live mirror session (:mod:`marsecli.live.mirror_loop`) from the armbands' streams
    ``names`` (upperarm/forearm → LSL name prefix), the wrist from the CNN of ``emg``; its log
    into ``out`` and its streams into ``record`` (Myo Data Capture layout) when given."""
    if duration is not None and not duration > 0:
        raise InputError(f"--duration must be positive, not {duration}")
    if not Path(emg).is_file():
        raise InputError(f"{emg}: no wrist classifier; train one with `marse train-emg`")
    job = {
        "names": names,
        "order": order,
        "emg_suffix": emg_suffix,
        "orientation_suffix": orientation_suffix,
        "timeout": timeout,
        "stall_s": stall_s,
        "emg": Path(emg),
        "record": None if record is None else Path(record),
    }
    log = run_mirror(arm, job, controller, LiveSettings(duration=duration))
    result = {
        "ticks": log.timing,
        "delay_s": round(delay_s() + LiveSettings().margin_s, 3),
        "reference_held_ticks": int(log.held.sum()),
        "projected_samples": log.projected,
        "protective_stop_s": log.stop_at,
        "stop_cause": log.cause,
        "events": dict(Counter(code for _, code, _, _ in log.events)),
    }
    if out is not None:
        n = len(log.q_ref)
        dt = 1e-3
        data = {
            "t": np.arange(n) * dt,
            "q_ref": log.q_ref,
            "dq_ref": log.dq_ref,
            "q": log.q,
            "q_meas": log.q_meas,
            "tau_cmd": log.tau,
            "held": log.held.astype(np.int8),
            "supervisor_mode": log.mode,
        }
        units = {
            "t": "s (from the recording's start)",
            "q_ref": "rad",
            "dq_ref": "rad/s",
            "q": "rad",
            "q_meas": "rad",
            "tau_cmd": "N m",
            "held": "1 where the reference held its last row (the streams late)",
            "supervisor_mode": "0 run, 1 protective stop, 2 hold",
        }
        attrs_out = {
            **result,
            "controller": controller,
            "streams": names,
            "event_log": [[float(t), code, int(j) + 1, float(v)] for t, code, j, v in log.events],
        }
        write_artifact(Path(out), Artifact(LIVE.schema, data, units, attrs=attrs_out))
        result["out"] = str(out)
    if record is not None:
        if log.record_error:
            raise InputError(log.record_error)
        result["recorded"] = log.recorded
        result["record"] = str(record)
    return result


def replay_session(
    path: Path,
    names: dict[str, str],
    *,
    session: str | None = None,
    duration: float | None = None,
    linger: float = 1.0,
    order: str = "wxyz",
    wait: float = 120.0,
) -> dict:
    """Publish the Myo recording at ``path`` (any layout ingest reads) as LSL streams
    (:mod:`marsecli.live.replay`)."""
    if duration is not None and not duration > 0:
        raise InputError(f"--duration must be positive, not {duration}")
    recording = read_session(Path(path), session=session)
    missing = [band for band in recording.bands if recording.bands[band].quat is None]
    if missing:
        raise InputError(f"{path}: no orientation stream for the {', '.join(missing)} armband")
    return replay(myo_tracks(recording, names, order), duration, linger, wait)
