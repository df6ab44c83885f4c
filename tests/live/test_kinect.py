"""The live Kinect loop over LSL on this machine only (marsecli/live/lsl_api.cfg): the streaming
swivel estimates and joint reference against the offline chain (``ingest kinect`` + ``ik
--swivel gp:``), ``marse replay`` of a synthetic LSL-Kinect recording into ``marse live
kinect`` (the same estimates and reference, the recording re-ingested, a stream that stops), a
stream of the wrong channel count. ``marse replay`` runs in a process of its own, the live loop
in this one (tests/live/conftest.py)."""

import json

import numpy as np
import pytest

from marsecli.ingest.kinect import process_frames
from marsecli.ingest.kinect_read import read_kinect
from marsecli.io.artifacts import read_artifact
from marsecli.robot.arm import N_JOINTS
from tests.cli.test_cli import assert_one_line_error, marse
from tests.live.conftest import (
    WAIT_FOR_REPLAY,
    assert_refused_at_the_streams,
    name,
    replay_process,
)

# The live loop holds a core at real-time priority while it runs: on the same worker as the
# reproduce chain (make -j2), never beside it, so that the replay's process is not starved
# (`--dist loadgroup` in the Makefile).
pytestmark = pytest.mark.xdist_group("cores")

#: What the live swivel angles and joints may differ from the offline chain's by, rad: both
#: compute the same frames with the same functions, so only the GP's batched products differ
#: (measured: 0, or a few 1e-16).
BOUND = 1e-12


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    from marsecli.robot.arm import ets_marse
    from marsecli.stages.kinect import ingest_kinect, synth_kinect
    from marsecli.stages.swivel import train_gp

    root = tmp_path_factory.mktemp("live-kinect")
    raw, data, gp = root / "train.csv", root / "train.h5", root / "gp.h5"
    synth_kinect(raw, subject="subject-1", motion="reaching", seed=1, duration=40)
    ingest_kinect([raw], data, ets_marse(), split=(0.4, 0.2), seed=0)
    train_gp(data, gp, iterations=100)
    session = root / "session.csv"
    synth_kinect(
        session, subject="subject-1", motion="reaching", seed=2, duration=12, layout="lsl-kinect"
    )
    return {"gp": gp, "session": session}


def _offline(arm, files) -> dict:
    """The offline chain on the recording: ingest's frames, the GP's swivel angle, HIK."""
    from marsecli.swivel.store import STD_MAX, estimate_swivel
    from marsecli.trajectories import TaskTrajectory, solve_task

    frames = read_kinect(files["session"])
    kept = process_frames(frames, arm)
    h = np.column_stack([kept.target, kept.o])
    estimate = estimate_swivel(f"gp:{files['gp']}", arm, h)
    # `ik --on-infeasible project` on the frames with a feasible swivel angle (`skip` finds
    # them), the others left out.
    uncertain = estimate.std > STD_MAX
    task = TaskTrajectory(kept.t, kept.target, kept.o, estimate.psi)
    reachable = ~solve_task(arm, task, None, "exercise", on_infeasible="skip").sets.empty
    part = TaskTrajectory(
        kept.t[reachable], kept.target[reachable], kept.o[reachable], estimate.psi[reachable]
    )
    projected = solve_task(
        arm, part, None, "exercise", on_infeasible="project", uncertain=uncertain[reachable]
    )
    q, psi = np.full((len(kept.t), N_JOINTS), np.nan), np.full(len(kept.t), np.nan)
    q[reachable], psi[reachable] = projected.q, projected.psi
    first = int(np.flatnonzero(reachable)[0])
    # Every frame read holds the last solved joints where it gives none.
    solved = np.isin(frames.lines, kept.line[reachable])
    at = np.searchsorted(kept.line, frames.lines)
    start = int(np.flatnonzero(solved)[0])
    held = np.maximum.accumulate(np.where(solved, np.arange(len(frames.t)), 0))
    path_q = q[np.minimum(at, len(kept.t) - 1)][held]
    return {
        "t": kept.t - kept.t[first],
        "psi_measured": kept.psi,
        "psi_gp": estimate.psi,
        "psi": psi,
        "q": q,
        "projected": int(np.count_nonzero(projected.shift)),
        "path_t": frames.t[start:] - kept.t[first],  # the frames the reference goes through
        "path_q": path_q[start:],
    }


def _rows(offline: dict, n: int) -> np.ndarray:
    """The offline joints at 1 kHz from the first frame, as the live loop interpolates them."""
    grid, t, q = np.arange(n) * 1e-3, offline["path_t"], offline["path_q"]
    return np.column_stack([np.interp(grid, t, q[:, j]) for j in range(N_JOINTS)])


def _guarded(arm, offline: dict, n: int) -> np.ndarray:
    """The offline rows (:func:`_rows`) with the live stream's q̇ (a segment's slope; 0 on the
    first row, final before the second frame comes; a row on a frame's stamp the slope of the
    segment it ends) through the supervisor's reference guard, as the planner passes them."""
    from marsecli.control.base import Reference
    from marsecli.safety.supervisor import SafetySettings, safe_reference

    q, t, knots = _rows(offline, n), np.arange(n) * 1e-3, offline["path_t"]
    slope = np.diff(offline["path_q"], axis=0) / np.diff(knots)[:, None]
    segment = np.clip(np.searchsorted(knots, t - 1e-9, side="right") - 1, 0, len(knots) - 2)
    dq = slope[segment]
    dq[0] = 0.0
    guarded, _ = safe_reference(arm, Reference(q, dq, np.zeros_like(q), 1e-3), "exercise",
                                SafetySettings())  # fmt: skip
    return guarded.q


def test_frames_pushed_one_at_a_time_give_the_offline_chain(files, arm):
    from marsecli.live.kinect_stream import KinectStream, arm_channels, skeleton_frames
    from marsecli.live.replay import kinect_track
    from marsecli.swivel.store import load_gp

    offline = _offline(arm, files)
    track = kinect_track(read_kinect(files["session"]), "right")
    model, _ = load_gp(files["gp"])
    stream = KinectStream(arm, model, "right", "exercise")
    channels = arm_channels(list(track.labels), "right")
    rows = [stream.push(skeleton_frames(track.t[:1], track.values[:1], channels))]
    rows += [
        stream.push(skeleton_frames(track.t[k : k + 3], track.values[k : k + 3], channels))
        for k in range(1, len(track.t), 3)
    ]
    frames = stream.frames()
    for key in ("t", "psi_measured", "psi_gp", "psi", "q"):
        assert _differ(frames[key], offline[key]) <= BOUND, key
    assert frames["solved"].sum() < len(frames["t"])  # frames were skipped: their hold checked
    assert stream.counts["skipped_unreachable"] == len(frames["t"]) - frames["solved"].sum()
    # The GP's angle is projected onto the feasible set, not the frame skipped for it.
    assert stream.projected == offline["projected"] > 0
    # Every frame read from the first solved one is on the path; those not solved hold.
    held = len(offline["path_t"]) - frames["solved"].sum()
    assert held > 0 and stream.counts["held_last_solved"] == held
    q = np.vstack([r[0] for r in rows])
    assert len(q) == int(offline["path_t"][-1] * 1000 + 1e-6) + 1
    assert np.abs(q - _rows(offline, len(q))).max() <= BOUND
    box = arm.limits("exercise")  # never commanded outside the exercise's limits
    assert np.all(q >= box.lower) and np.all(q <= box.upper)
    dq = np.vstack([r[1] for r in rows])
    # q̇ is each segment's slope: a row's difference to the next within its segment.
    grid = np.arange(len(q)) * 1e-3
    segment = np.searchsorted(offline["path_t"], grid, side="right")
    inside = segment[:-1] == segment[1:]
    # A row on a frame's stamp takes the slope of the segment it ends (the next frame is not
    # yet known), and the first row, final before the second frame comes, a q̇ of 0.
    knot = np.abs(grid[:, None] - offline["path_t"][None]).min(1) < 1e-6
    inside &= ~knot[:-1]
    assert not dq[0].any()
    slope = np.diff(q, axis=0) / 1e-3
    assert inside.mean() > 0.9
    assert np.abs(slope[inside] - dq[:-1][inside]).max() < 1e-6


def _differ(a: np.ndarray, b: np.ndarray) -> float:
    """The largest difference of two arrays equal in where they are NaN (skipped frames)."""
    assert np.array_equal(np.isnan(a), np.isnan(b))
    return float(np.nanmax(np.abs(a - b))) if np.isfinite(a).any() else 0.0


def test_a_wrong_label_is_refused():
    from marsecli.errors import InputError
    from marsecli.live.kinect_stream import arm_channels, skeleton_labels

    assert arm_channels(None, "left").shape == (4, 4)
    labels = [label for label in skeleton_labels() if label != "WristRight_Conf"]
    with pytest.raises(InputError, match="no channel WristRight_Conf"):
        arm_channels(labels, "right")


def _live(files, stream: str, *args):
    return marse("live", "kinect", "--stream", stream, "--gp", files["gp"], "--json", *args)


def test_replay_into_live_kinect_gives_the_offline_chain_then_stops(files, arm, tmp_path):
    """One replay, cut after 6 s of its 12: the swivel estimates and joint reference of the
    offline chain on the frames that came, a logged protective stop and a clean exit once the
    stream goes away, the recording re-ingested to the frames replayed."""
    stream = name("kinect-run")
    log, record = tmp_path / "live.h5", tmp_path / "recorded.csv"
    replay = (files["session"], "--stream", stream, "--duration", "6", "--linger", "0")
    with replay_process(*replay) as finish:
        result = _live(
            files, stream, "--duration", "20", "--out", log, "--record", record,
            "--timeout", WAIT_FOR_REPLAY,
        )  # fmt: skip
        replayed = finish()
    assert replayed.returncode == 0, replayed.stderr
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    warning = [line for line in result.stderr.splitlines() if line.startswith("warning: ")]
    assert len(warning) == 1 and "protective stop" in warning[0], result.stderr
    assert "went away" in warning[0] or "stalled" in warning[0] or "ran dry" in warning[0]
    live = read_artifact(log, "marse.live/1")
    assert live.data["supervisor_mode"][-1] == 2  # resting on the brakes
    assert live.attrs["events"].get("stop-complete") == 1
    assert len(live.data["q_ref"]) < 12_000  # ended after the stop, not at --duration
    evaluated = marse("evaluate", log, "--json")
    assert evaluated.returncode == 0, evaluated.stderr
    row = json.loads(evaluated.stdout)["trials"][str(log)]
    assert row["live"] and row["trajectory"] == "live kinect"
    assert row["frame_counts"] == live.attrs["frame_counts"]
    assert row["supervisor"]["protective_stop_s"] == live.attrs["protective_stop_s"]
    offline = _offline(arm, files)
    frames = {key: live.data[f"frames/{key}"] for key in ("t", "psi_measured", "psi_gp", "psi")}
    n = len(frames["t"])
    assert n > 40  # 6 s published at 15 Hz, less the frames ingest drops (a third here)
    for key, value in frames.items():
        assert _differ(value, offline[key][:n]) <= BOUND, key
    assert _differ(live.data["frames/q"], offline["q"][:n]) <= BOUND
    # The reference the loop ran, before the stop and inside the frames that came, is the
    # offline chain's rows through the supervisor's reference guard (it limits a start from
    # rest, a jump from a held posture to the next solved one, a joint on its exercise limit).
    stop = live.attrs["protective_stop_s"]
    ran = live.data["t"] < min(stop, frames["t"][-1] - 0.1)
    q_ref = live.data["q_ref"][ran]
    assert len(q_ref) > 1000
    assert np.abs(q_ref - _guarded(arm, offline, len(q_ref))).max() <= BOUND  # measured 2e-14
    assert not live.data["held"][ran].any()
    # The recording re-ingests to the frames replayed.
    again, source = read_kinect(record), read_kinect(files["session"])
    m = len(again.t)
    assert m >= n and again.layout == "lsl-kinect"
    assert np.array_equal(again.positions, source.positions[:m])
    assert np.array_equal(again.state, source.state[:m])
    assert np.abs(again.t - source.t[:m]).max() < 1e-6


def test_a_stream_of_the_wrong_channel_count_is_refused_before_the_loop(files, tmp_path):
    from marsecli.live.lsl import pylsl

    lsl = pylsl()
    stream = name("kinect-bad")
    bad = lsl.StreamOutlet(lsl.StreamInfo(stream, "MoCap", 76, 15.0, "double64", "bad"))
    log = tmp_path / "live.h5"
    result = _live(files, stream, "--duration", "2", "--timeout", "10", "--out", log)
    assert_refused_at_the_streams(result, "has 76 channels; MoCap streams have 101")
    assert not log.exists()
    del bad


def test_refusals(files, tmp_path):
    stream = name("kinect-none")
    assert_one_line_error(_live(files, stream, "--controller", "mpc"), "not run live")
    assert_one_line_error(_live(files, stream, "--arm", "middle"), "right or left")
    missing = tmp_path / "gp.h5"
    assert_one_line_error(marse("live", "kinect", "--gp", missing), "train-gp")


def test_a_live_session_stopped_before_its_commit_leaves_the_old_recording(files, tmp_path):
    """The planner process records the stream into the command's unit: killed just before the
    unit's renames, the command leaves the old recording and log (the planner had replaced the
    recording itself, before the command's end)."""
    import signal

    from tests.test_signals import stopped_at

    stream = name("kinect-stop")
    log, record = tmp_path / "live.h5", tmp_path / "recorded.csv"
    log.write_bytes(b"old log")
    record.write_bytes(b"old recording")
    replay = (files["session"], "--stream", stream, "--duration", "4", "--linger", "0")
    live = ("live", "kinect", "--stream", stream, "--gp", files["gp"], "--duration", "2")
    with replay_process(*replay) as finish:
        args = (*live, "--timeout", WAIT_FOR_REPLAY, "--out", log, "--record", record)
        stopped_at("commit", args, signal.SIGKILL).wait(timeout=120)
        finish()
    assert record.read_bytes() == b"old recording"
    assert log.read_bytes() == b"old log"


@pytest.fixture(scope="module")
def default_seed(tmp_path_factory):
    """The README's demo recording: `marse synth kinect --layout lsl-kinect --duration 12`, the
    default seed (0). Its first frames are outside the limits, the first kept one comes at 2.2
    s, the first with a feasible swivel angle in the exercise limits at 3 s, and of those few
    the GP's angle is outside the feasible set (skipping them, rather than projecting their
    angle, left the session with none)."""
    session = tmp_path_factory.mktemp("seed0") / "session.csv"
    made = marse("synth", "kinect", "--layout", "lsl-kinect", "--duration", "12", "--out", session)
    assert made.returncode == 0, made.stderr
    return session


def _stalled(files, session, seconds: str, tmp_path) -> tuple:
    """``session``'s first ``seconds`` replayed, then 2 s of silence, into ``marse live kinect
    --out --record``: the one warning line of its protective stop (exit status 0), the log and
    the recording."""
    stream = name(f"kinect-{seconds.replace('.', '-')}s")
    log, record = tmp_path / "live.h5", tmp_path / "recorded.csv"
    replay = (session, "--stream", stream, "--duration", seconds, "--linger", "2")
    with replay_process(*replay) as finish:
        result = _live(
            files, stream, "--out", log, "--record", record, "--timeout", WAIT_FOR_REPLAY
        )
        finish()
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    warning = [line for line in result.stderr.splitlines() if line.startswith("warning: ")]
    assert len(warning) == 1 and warning[0].startswith("warning: protective stop at t = ")
    assert "stalled" in warning[0]
    return warning[0], read_artifact(log, "marse.live/1"), read_kinect(record)


def test_the_readmes_demo_with_the_default_seed_ends_in_a_logged_protective_stop(
    files, default_seed, tmp_path
):
    """The README's demo (replayed for 6 s, then silent): a session on the GP's angles
    projected onto the feasible set, then the stall ends it in a protective stop, logged, exit
    0 (it ended "stalled", exit 1 and no log)."""
    _, live, recorded = _stalled(files, default_seed, "6", tmp_path)
    assert len(live.data["q_ref"]) > 1000 and live.data["supervisor_mode"][-1] == 2
    assert live.attrs["events"].get("stop-complete") == 1
    assert live.data["frames/solved"].sum() > 0 and live.attrs["projected_samples"] > 0
    assert len(recorded.t) >= len(live.data["frames/t"])


def test_a_stream_that_stalls_before_any_reference_row_ends_before_the_first_tick(
    files, default_seed, tmp_path
):
    """The demo's first 2.8 s (kept frames, none reachable), then silence: a protective stop at
    0 s before the first tick, exit 0, one warning line that says why no row came, the log and
    the recording of the frames that came; what shows one run refuses that log in one line."""
    warning, live, recorded = _stalled(files, default_seed, "2.8", tmp_path)
    assert warning.startswith("warning: protective stop at t = 0.000 s: ")
    assert "before the reference's first row" in warning
    assert "feasible swivel angle" in warning
    assert len(live.data["q_ref"]) == 0 and live.attrs["ticks"]["ticks"] == 0
    assert live.attrs["protective_stop_s"] == 0.0
    solved = live.data["frames/solved"]
    assert len(solved) > 0 and not solved.any()
    assert live.attrs["frame_counts"]["skipped_unreachable"] == len(solved)
    assert len(recorded.t) >= len(solved)
    plotted = marse("plot", tmp_path / "live.h5", "--out", tmp_path / "p.png")
    assert_one_line_error(plotted, "before its first tick")
