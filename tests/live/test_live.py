"""The live mirror loop over LSL on this machine only (marsecli/live/lsl_api.cfg): the streaming
reference against the offline one, ``marse replay`` into ``marse live mirror`` against
``simulate --trajectory mirror``, the recorded session re-ingested, a stream that stops, a
stream of the wrong layout. ``marse replay`` runs in a process of its own, and so does the
live loop where the replay into it is compared with the offline trial (tests/live/conftest.py);
the rest runs in this process."""

import os

import numpy as np
import pytest

from marsecli.ingest.myo import read_session, segment_windows
from marsecli.io.artifacts import read_artifact
from marsecli.robot.arm import N_JOINTS
from tests.cli.test_cli import assert_one_line_error, marse
from tests.cli.test_plot_cli import assert_figures
from tests.live.conftest import (
    WAIT_FOR_REPLAY,
    assert_refused_at_the_streams,
    marse_process,
    name,
    replay_process,
    wearer_toml,
)

# The live loop holds a core at real-time priority while it runs: on the same worker as the
# reproduce chain (make -j2), never beside it, so that the replay's process is not starved
# (`--dist loadgroup` in the Makefile).
pytestmark = pytest.mark.xdist_group("cores")

#: What the live reference may differ from the offline one by, rad: the zero-phase filter's
#: backward pass cut 1 s after each sample (marsecli/live/mirror_stream.py), below half the
#: 18-bit encoder's step (2.4e-5 rad).
BOUND = 1e-5


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    from marsecli.stages.emg import train
    from marsecli.stages.myo import ingest_myo, synth_myo

    root = tmp_path_factory.mktemp("live")
    out = {"train": root / "train", "mirror": root / "mirror", "emg": root / "emg.h5"}
    out["model"] = root / "emg_cnn.h5"
    subject = "subject-ch45"
    synth_myo(out["train"], subject=subject, script="emg-training", seed=0, repetitions=2)
    ingest_myo([out["train"]], out["emg"])
    train(out["emg"], out["model"], iterations=100)
    synth_myo(out["mirror"], subject=subject, script="mirror", seed=6)
    return out


def _names(tag: str) -> tuple[str, ...]:
    """Stream name options of this test run only."""
    return ("--myo-upper", name(f"{tag}-upper"), "--myo-fore", name(f"{tag}-fore"))


def _live(files, names, *args, run=marse):
    """``marse live mirror`` on the streams ``names`` (in this process unless ``run`` says)."""
    return run("live", "mirror", *names, "--emg", files["model"], "--json", *args)


def test_the_lsl_configuration_keeps_to_this_machine():
    from marsecli.live.lsl import CONFIG, SESSION_ID, StreamSpec, inlet, outlet, pylsl

    lsl = pylsl()
    assert os.environ["LSLAPICFG"] == str(CONFIG)
    spec = StreamSpec(name("config"), "Position", N_JOINTS, 1000.0)
    published = outlet(spec, "marse-test", [f"q{j}" for j in range(1, N_JOINTS + 1)], "rad")
    stream = inlet(spec, 5.0)
    info = stream.info(5.0)
    assert info.session_id() == SESSION_ID  # the packaged file is the one liblsl read
    assert [s.session_id() for s in lsl.resolve_streams(1.0)] == [SESSION_ID] * len(
        lsl.resolve_streams(1.0)
    )
    wrong = StreamSpec(spec.name, "EMG", 8, 200.0)
    from marsecli.errors import InputError

    with pytest.raises(InputError, match=f"has {N_JOINTS} channels; EMG streams have 8"):
        inlet(wrong, 5.0)
    del stream, published


def test_the_streaming_reference_is_the_offline_one(files, arm):
    """The samples pushed a few at a time, as a poll finds them: every row within BOUND of
    the offline reference."""
    from marsecli.live.mirror_stream import MirrorStream
    from marsecli.sim.references import mirror_reference
    from marsecli.stages.emg import load_wrist_classifier

    session = read_session(files["mirror"], need=("upperarm", "forearm"))
    wrist = load_wrist_classifier(files["model"])
    offline = mirror_reference(arm, session.armbands(), wrist, 1e-3, "exercise")
    stream = MirrorStream(arm, wrist.model, wrist.pair, wrist.window, wrist.step, "exercise")
    bands = session.bands
    first = min(min(b.emg_t[0], b.imu_clock.t[0]) for b in bands.values())
    sent = {(band, kind): 0 for band in bands for kind in ("emg", "imu")}
    rows = []
    for now in np.arange(first, first + 8.0, 0.005):
        for band, b in bands.items():
            for kind, t, values in (("emg", b.emg_t, b.emg), ("imu", b.imu_clock.t, b.quat)):
                due = int(np.searchsorted(t, now, side="right"))
                a, sent[(band, kind)] = sent[(band, kind)], due
                push = stream.push_emg if kind == "emg" else stream.push_orientation
                push(band, t[a:due], values[a:due])
        q, dq, _ = stream.update()
        rows.append((q, dq))
    q = np.vstack([r[0] for r in rows])
    dq = np.vstack([r[1] for r in rows])
    assert len(q) > 6000  # 8 s of samples, less the stream's delay
    assert np.abs(q - offline.q[: len(q)]).max() < BOUND
    assert np.abs(dq - offline.dq[: len(q)]).max() < 1e-3


def _compare(files, tmp_path, seconds: float) -> dict:
    """Replay the mirror session into the live loop for ``seconds``, both commands in processes
    of their own (the end-to-end proof); the live reference against the supervised offline
    trial's, and the recording against the session."""
    from marsecli.robot.arm import ets_marse
    from marsecli.stages.trial_request import TrialRequest
    from marsecli.stages.trials import simulate

    names = _names(f"run{int(seconds)}")
    log, record = tmp_path / "live.h5", tmp_path / "recorded"
    with replay_process(files["mirror"], *names) as finish:
        result = _live(
            files, names, "--duration", seconds, "--out", log, "--record", record,
            run=marse_process,
        )  # fmt: skip
        finish()
    assert result.returncode == 0, result.stderr
    assert "protective stop" not in result.stderr and "Traceback" not in result.stderr
    trial = tmp_path / "offline.h5"
    request = TrialRequest(
        controller="fxt-sta-ppc", trajectory="mirror", supervised=True,
        recording=files["mirror"], emg=files["model"],
    )  # fmt: skip
    simulate(ets_marse(), trial, request)
    live = read_artifact(log, "marse.live/1")
    q_ref = live.data["q_ref"]
    assert len(q_ref) == round(seconds * 1000) + 1
    reference = read_artifact(trial, "marse.trial/1").data["q_ref"][: len(q_ref)]
    error = np.abs(q_ref - reference).max()
    assert error < BOUND, error
    assert not live.data["held"].any() and live.attrs["protective_stop_s"] is None
    assert_figures(log, tmp_path)  # marse plot draws the live log as it draws a trial
    _evaluated(log, trial, live)
    shown = marse("view", log, "--out", tmp_path / "live.html")
    assert shown.returncode == 0, shown.stderr
    assert "(a live session)" in (tmp_path / "live.html").read_text()
    # The recording re-ingests to the windows of the session it was replayed from.
    again = read_session(record, need=("upperarm", "forearm"))
    source = read_session(files["mirror"], need=("upperarm", "forearm"))
    for band in ("upperarm", "forearm"):
        ours, _ = segment_windows(again.bands[band], None, 40, 10)
        theirs, _ = segment_windows(source.bands[band], None, 40, 10)
        n = len(ours["t"])
        assert n > 20 * seconds  # 20 windows a second
        assert np.array_equal(ours["start"], theirs["start"][:n])
        assert np.array_equal(ours["mav"], theirs["mav"][:n])
        assert np.array_equal(ours["wl"], theirs["wl"][:n])
        assert np.abs(ours["t"] - theirs["t"][:n]).max() < 2e-6
    return {"error": error, **live.attrs["ticks"]}


def _evaluated(log, trial, live) -> None:
    """``marse evaluate`` measures the live log beside a trial: its tracking against the
    reference the loop followed and its drive, from the log's own series; its supervisor's
    events from the log's; the tables from the trial alone."""
    import json

    from marsecli.robot.arm import ets_marse
    from marsecli.sim.metrics import torque_metrics

    result = marse("evaluate", log, trial, "--json")
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout)["trials"]
    row, simulated = rows[str(log)], rows[str(trial)]
    assert row["live"] is True and simulated["live"] is False
    assert row["controller"] == "fxt-sta-ppc" and row["trajectory"] == "live mirror"
    rms = np.sqrt(np.mean((live.data["q"] - live.data["q_ref"]) ** 2, 0))
    assert np.allclose(row["rms_rad"], rms, rtol=1e-12, atol=0)
    arm = ets_marse()
    drive = torque_metrics(live.data["tau_cmd"], 1e-3, arm.torque_min, arm.torque_max)
    assert row["drive"]["hf_share_total"] == pytest.approx(drive["hf_share_total"], rel=1e-12)
    assert row["drive"]["slew_p99_total_nm_per_ms"] == pytest.approx(
        drive["slew_p99_total_nm_per_ms"], rel=1e-12
    )
    events = [e[1] for e in live.attrs["event_log"]]
    assert row["supervisor"]["events"] == {e: events.count(e) for e in set(events)}
    assert row["ticks"]["ticks"] == len(live.data["t"])
    said = marse("evaluate", log)
    assert said.returncode == 0, said.stderr
    assert f"{log}: fxt-sta-ppc on mirror (a live session, " in said.stdout


def test_replay_into_live_mirror_reproduces_the_offline_reference(files, tmp_path):
    _compare(files, tmp_path, 3.0)


@pytest.mark.slow
def test_twenty_seconds_of_replay_into_live_mirror(files, tmp_path):
    """The 20 s session: 16 s of ticks (the reference trails the streams by 1.3 s or more)."""
    measured = _compare(files, tmp_path, 16.0)
    print(measured)


def test_a_stream_that_stops_ends_in_a_protective_stop(files, arm, tmp_path):
    """... the operator told how it goes (stderr), the identified wearer in the controller's
    nominal model recorded in the log."""
    from marsecli.io.manifest import file_sha256

    names = _names("stop")
    log, wearer = tmp_path / "live.h5", wearer_toml(arm, tmp_path / "wearer.toml")
    with replay_process(files["mirror"], *names, "--duration", "8", "--linger", "0") as finish:
        result = _live(
            files, names, "--duration", "15", "--out", log, "--timeout", WAIT_FOR_REPLAY,
            "--wearer-model", wearer,
        )  # fmt: skip
        finish()
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    warning = [line for line in result.stderr.splitlines() if line.startswith("warning: ")]
    assert len(warning) == 1 and "protective stop" in warning[0]
    assert "went away" in warning[0] or "stalled" in warning[0] or "ran dry" in warning[0]
    live = read_artifact(log, "marse.live/1")
    assert live.data["supervisor_mode"][-1] == 2  # resting on the brakes
    assert live.attrs["events"].get("stop-complete") == 1
    assert len(live.data["q_ref"]) < 15_000  # ended after the stop, not at --duration
    assert live.attrs["wearer_model"] == str(wearer)
    assert live.attrs["wearer_model_sha256"] == file_sha256(wearer)
    assert live.inputs == [{"path": str(wearer), "sha256": file_sha256(wearer)}]
    # The operator: the countdown to the pose, "calibrated", then the session's status lines.
    lines = result.stderr.splitlines()
    pose = "hold the calibration pose (the arm still, extended to the front) in 3…"
    assert lines[0].startswith(pose), result.stderr
    assert "calibrated: the loop starts" in lines
    status = [line for line in lines if line.startswith("live: ")]
    assert status and lines.index(status[0]) > lines.index("calibrated: the loop starts")
    assert f"{len(live.data['q_ref'])} ticks" in status[-1]
    assert " · supervisor on the brakes · " in status[-1] and "deadline misses " in status[-1]
    assert status[-1].endswith("of 15 s")
    assert result.stdout.lstrip().startswith("{")  # --json's stdout is the result alone


def test_a_stream_of_the_wrong_layout_is_refused_before_the_loop(files, tmp_path):
    from marsecli.live.lsl import pylsl

    lsl = pylsl()
    names = _names("bad")
    bad = lsl.StreamOutlet(lsl.StreamInfo(f"{names[1]}-EMG", "EMG", 6, 200.0, "float32", "bad"))
    log = tmp_path / "live.h5"
    result = _live(files, names, "--duration", "2", "--timeout", "10", "--out", log)
    assert_refused_at_the_streams(result, "has 6 channels; EMG streams have 8")
    assert not log.exists()
    del bad


def test_refusals(files, tmp_path):
    assert_one_line_error(marse("replay", files["mirror"]), "--as-lsl")
    names = _names("none")
    result = _live(files, names, "--controller", "mpc", "--duration", "1")
    assert_one_line_error(result, "not run live")
    assert_one_line_error(_live(files, names, "--quaternion-order", "zyx"), "wxyz")
    # A bad wearer model: refused in one line before any stream opens (no countdown).
    bad = tmp_path / "bad.toml"
    bad.write_text("[upper_arm]\nmass = 2.0\n")
    result = _live(files, names, "--wearer-model", bad, "--duration", "1", "--timeout", "600")
    assert_one_line_error(result, "com")
    missing = tmp_path / "none.toml"
    result = _live(files, names, "--wearer-model", missing, "--duration", "1")
    assert_one_line_error(result, "none.toml")
