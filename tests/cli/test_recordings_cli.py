"""synth and ingest from the command line: outputs, one-line errors, untouched earlier outputs."""

import json

import numpy as np

from tests.cli.test_cli import assert_one_line_error, marse


def test_synth_and_ingest_kinect_end_to_end(tmp_path):
    raw, out = tmp_path / "raw" / "k.csv", tmp_path / "k.h5"
    result = marse("synth", "kinect", "--out", raw, "--duration", 30, "--seed", 3, "--json")
    assert json.loads(result.stdout)["frames"] > 800
    assert raw.read_text().startswith("subject : subject-1")
    summary = json.loads(
        marse("ingest", "kinect", raw, "--out", out, "--split", "0.6,0.2", "--json").stdout
    )
    assert summary["kept"] > 300
    before = out.read_bytes()
    broken = tmp_path / "broken.csv"
    broken.write_text(raw.read_text().replace("ElbowRight_X", "Elbow_X"))
    assert_one_line_error(
        marse("ingest", "kinect", broken, "--out", out), "broken.csv:3: no column ElbowRight_X"
    )
    assert out.read_bytes() == before


def test_synth_and_ingest_myo_end_to_end(tmp_path):
    session, out = tmp_path / "session", tmp_path / "emg.h5"
    assert marse("synth", "myo", "--out", session, "--repetitions", 1, "--seed", 1).returncode == 0
    assert (session / "labels.csv").exists() and (session / "forearm").is_dir()
    assert not list(tmp_path.glob(".*part"))
    summary = json.loads(marse("ingest", "myo", session, "--out", out, "--json").stdout)
    assert summary["labelled"] > 0
    (recording,) = summary["recordings"]  # --json: the whole result, its recordings too
    assert recording["windows"]["labelled"] == summary["labelled"]
    labels = session / "labels.csv"
    rows = labels.read_text().splitlines()
    labels.write_text("\n".join(rows[:4]) + "\n")
    before = out.read_bytes()
    assert_one_line_error(
        marse("ingest", "myo", session, "--out", out), "labels.csv:4: labels cover"
    )
    assert out.read_bytes() == before


def test_bad_recording_arguments(tmp_path):
    assert_one_line_error(
        marse("synth", "kinect", "--out", tmp_path / "k.csv", "--subject", "bob"), "unknown subject"
    )
    assert_one_line_error(
        marse("synth", "kinect", "--out", tmp_path / "k.csv", "--motion", "x"), "unknown motion"
    )
    assert_one_line_error(
        marse("synth", "kinect", "--out", tmp_path / "k.csv", "--layout", "x"),
        "unknown Kinect layout",
    )
    assert_one_line_error(
        marse("synth", "myo", "--out", tmp_path / "s", "--script", "x"), "unknown Myo script"
    )
    assert_one_line_error(
        marse("ingest", "kinect", tmp_path / "none.csv", "--out", tmp_path / "o.h5"), "no such file"
    )
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    assert_one_line_error(
        marse("ingest", "kinect", empty, "--out", tmp_path / "o.h5"), "empty.csv:1: empty file"
    )
    assert_one_line_error(
        marse("ingest", "ninapro", empty, "--out", tmp_path / "o.h5"), "empty.csv"
    )
    assert_one_line_error(
        marse("ingest", "kinect", empty, "--out", tmp_path / "o.h5", "--split", "x"), "--split"
    )
    assert not (tmp_path / "o.h5").exists() and not (tmp_path / "k.csv").exists()
    assert not (tmp_path / "s").exists()
    assert np.all([not p.name.endswith(".part") for p in tmp_path.iterdir()])


def test_bad_recordings_through_the_command_line(tmp_path, arm):
    """Each bad input gives `error: <file>:<line>: …`, exit 1, and no output file."""
    from tests.ingest.test_kinect import POSTURES, _arm_points, _wide_text
    from tests.ingest.test_myo import _data_capture

    out = tmp_path / "out.h5"
    _data_capture(tmp_path / "session", quat_norm=0.5)
    assert_one_line_error(
        marse("ingest", "myo", tmp_path / "session", "--out", out),
        "orientation-1700000000.csv:9: quaternion norm 0.5000 is not 1",
    )
    text = _wide_text(_arm_points(arm, POSTURES))
    cases = {
        "nan.csv": (
            text.replace("1700000000.033333", "nan"),
            "nan.csv:5: column Timestamp: nan is not a finite number",
        ),
        "cut.csv": (text[:-60], "cut.csv:7: "),
        "layout.csv": ("a;b;c\n1;2;3\n", "layout.csv:1: unknown layout"),
    }
    for name, (body, fragment) in cases.items():
        (tmp_path / name).write_text(body, newline="")
        assert_one_line_error(marse("ingest", "kinect", tmp_path / name, "--out", out), fragment)
    assert not out.exists()
