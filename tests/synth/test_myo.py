"""Synth → ingest round trips of every Myo layout against the generator's raw EMG, and the
features of the ingested windows against a direct computation on the file's raw samples."""

from pathlib import Path

import numpy as np
import pytest

from marsecli.ingest.myo import describe_myo, read_session
from marsecli.io.artifacts import read_artifact
from marsecli.stages.myo import ingest_myo, synth_myo
from marsecli.wrist.emg import window_features

CASES = {
    "data-capture": {},
    "data-capture-real-one-band": {"stamps": "real", "armbands": 1},
    "data-capture-sessions": {"sessions": 2, "armbands": 1, "stamps": "real"},
    "myo-raw": {"layout": "myo-raw"},
    "myo-raw-real": {"layout": "myo-raw", "stamps": "real", "armbands": 1},
    "myo-python": {"layout": "myo-python", "armbands": 1},
}
WINDOW, STEP = 40, 10


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    root = tmp_path_factory.mktemp("myo-synth")
    for name, options in CASES.items():
        synth_myo(
            root / name,
            subject="subject-ch45",
            script="emg-training",
            seed=4,
            repetitions=1,
            **options,
        )
    return root


def _truths(folder: Path):
    truths = [read_artifact(p, "marse.myo-truth/1") for p in sorted(folder.glob("truth*.h5"))]
    return {t.attrs["session"]: t for t in truths}


@pytest.mark.parametrize("case", sorted(CASES))
def test_round_trip_windows_equal_the_generators_samples(recordings, tmp_path, case):
    """Every stored sample is the generator's (those it wrote, in order), and every window's
    MAV and WL are those of the generator's samples at the window's place, exactly."""
    folder = recordings / case
    truths = _truths(folder)
    sessions = sorted(truths) if len(truths) > 1 else [None]
    for session in sessions:
        out = tmp_path / f"{case}-{session}.h5"
        ingest_myo([folder], out, session=session, window=WINDOW, step=STEP)
        emg = read_artifact(out, "marse.emg/1")
        truth = truths[session] if session else next(iter(truths.values()))
        written = truth.data["forearm/emg"][truth.data["forearm/written"]]
        if CASES[case].get("layout") == "myo-python":
            bounds = truth.data["steps"]
            keep = truth.data["forearm/written"]
            by_file = {
                key: truth.data["forearm/emg"][a:z][keep[a:z]]
                for key, (a, z) in zip(truth.attrs["files"], bounds, strict=True)
            }
            expected = [by_file[r["session"]] for r in emg.attrs["recordings"]]
        else:
            expected = [written]
        expected = [e.astype(float) for e in expected]  # int8: abs(-128) overflows
        records = emg.attrs["recordings"]
        assert len(records) == len(expected)
        for k, samples in enumerate(expected):
            stored = emg.data[f"recordings/{k}/forearm/emg"]
            np.testing.assert_array_equal(stored, samples)
            mine = emg.data["windows/source"] == k
            starts = emg.data["windows/start"][mine]
            mav, wl = window_features(samples, WINDOW, STEP)
            step_of = {int(s): j for j, s in enumerate(range(0, len(samples) - WINDOW + 1, STEP))}
            direct = np.array([[np.abs(samples[s : s + WINDOW]).mean(0)] for s in starts])[:, 0]
            np.testing.assert_array_equal(emg.data["windows/mav"][mine], direct)
            # No window spans a gap: each one's samples are consecutive in one segment.
            segment = emg.data[f"recordings/{k}/forearm/emg_segment"]
            assert np.all(segment[starts] == segment[starts + WINDOW - 1])
            if all(int(s) in step_of for s in starts):
                rows = [step_of[int(s)] for s in starts]
                np.testing.assert_array_equal(emg.data["windows/wl"][mine], wl[rows])
                np.testing.assert_array_equal(emg.data["windows/mav"][mine], mav[rows])
        assert emg.attrs["synthetic"] is True and records[0]["seed"] == "4"


def test_real_stamps_give_the_real_traits_and_the_gap(recordings):
    """Bursty stamps as the SDK writes them: pairs, some fours, one gap of 46 lost samples, found
    where it is, with the clock monotone and never after a stamp."""
    folder = recordings / "data-capture-real-one-band"
    session = read_session(folder)
    clock = session.bands["forearm"].emg_clock
    runs = clock.rows_per_stamp
    assert set(runs) <= {2, 4} and 0 < runs.get(4, 0) < 0.06 * runs[2]
    assert [g["samples"] for g in clock.gaps] == [46] and clock.lost_samples == 46
    assert np.all(np.diff(clock.t) > 0)
    table = np.loadtxt(next(folder.glob("emg-*.csv")), delimiter=",", comments="#", skiprows=2)
    assert np.all(clock.t <= table[:, 0] * 1e-6 + 1e-6)
    truth = next(iter(_truths(folder).values()))
    lost_at = int(np.flatnonzero(~truth.data["forearm/written"])[0])
    assert clock.starts.tolist() == [0, lost_at]
    # Sample times within 5 ms of the truth (the anchor is the floor of the receipt latency).
    t_true = truth.attrs["start_us"] * 1e-6 + truth.data["emg_t"][truth.data["forearm/written"]]
    assert np.abs(clock.t - t_true).max() < 0.005
    assert abs(clock.drift_ppm) < 200


def test_mav_and_wl_equal_a_direct_computation_on_the_files_samples(recordings, tmp_path):
    """The ingested windows' MAV and WL equal (1e-12) a direct computation on the raw samples
    of the file (bursty stamps, duplicates, a real gap), read here with NumPy alone."""
    folder = recordings / "data-capture-real-one-band"
    out = tmp_path / "emg.h5"
    ingest_myo([folder], out, window=WINDOW, step=STEP)
    emg = read_artifact(out, "marse.emg/1")
    rows = np.loadtxt(next(folder.glob("emg-*.csv")), delimiter=",", comments="#", skiprows=2)
    raw = rows[:, 1:]
    for start, mav, wl in zip(
        emg.data["windows/start"], emg.data["windows/mav"], emg.data["windows/wl"], strict=True
    ):
        x = raw[start : start + WINDOW]
        np.testing.assert_allclose(mav, np.abs(x).mean(0), rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            wl, np.abs(np.diff(x, axis=0)).sum(0) / WINDOW, rtol=0, atol=1e-12
        )
    counts = emg.attrs["recordings"][0]["windows"]
    assert counts["crosses_gap"] > 0 and counts["primes_pair"] == 2
    assert counts["kept"] == len(emg.data["windows/t"])


@pytest.mark.parametrize("case", sorted(CASES))
def test_describe_names_the_layout_and_its_command_runs(recordings, tmp_path, case):
    from typer.testing import CliRunner

    from marsecli.cli import app

    folder = recordings / case
    description = describe_myo(folder)
    expected = CASES[case].get("layout", "myo-data-capture")
    assert description.family == "myo" and description.layout == expected
    assert "header" in description.evidence
    args = description.command.split()
    assert args[:3] == ["marse", "ingest", "myo"]
    if CASES[case].get("sessions", 1) > 1:
        assert "--session" in args
    result = CliRunner().invoke(app, [*args[1:-1], str(tmp_path / "out.h5")])
    assert result.exit_code == 0, result.output
    assert read_artifact(tmp_path / "out.h5", "marse.emg/1").data["windows/t"].size > 0
    one_file = next(folder.rglob("*emg*.csv"))
    assert describe_myo(one_file).layout == expected


def test_describe_refuses_what_is_not_myo(tmp_path):
    kinect = tmp_path / "k.csv"
    kinect.write_text("Timestamp,SpineBase_X,SpineBase_Y\n0,1,2\n")
    assert describe_myo(kinect) is None and describe_myo(tmp_path) is None
    assert describe_myo(tmp_path / "missing") is None


def test_the_mirror_loop_runs_on_real_stamps(tmp_path, arm):
    """A two-armband session with bursty stamps, a lost EMG stretch and a lost IMU stretch still
    mirrors onto the truth (the EMG streamed segment by segment, orientations slerped)."""
    from marsecli.sim.mirror import mirror_joints
    from marsecli.wrist.cnn import WristCnn

    folder = tmp_path / "mirror"
    synth_myo(folder, subject="subject-ch45", script="mirror", seed=6, stamps="real")
    data = read_session(folder, need=("upperarm", "forearm"))
    assert data.bands["forearm"].emg_clock.lost_samples == 46
    motion = mirror_joints(arm, data.armbands(), WristCnn(), "wl_wl", 40, 10)
    truth = read_artifact(folder / "truth.h5", "marse.myo-truth/1")
    clock = data.imu_t[0] - truth.attrs["start_us"] * 1e-6
    index = np.clip(np.searchsorted(truth.data["emg_t"], motion.t + clock), 0, None)
    error = np.degrees(np.abs(motion.q - truth.data["q"][index]))
    assert np.all(np.median(error[:, :4], 0) < 1.0) and np.all(error[:, :4].max(0) < 4.0)
