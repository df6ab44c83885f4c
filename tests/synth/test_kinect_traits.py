"""Synth → ingest round trips of the Kinect layouts other labs' loggers write (issue 30): each
synthetic file is recognised as its built-in layout without options (or with the one the layout
must have: ``--rate`` where the file has no time), and ingests to the true swivel angle."""

import json
import shlex

import numpy as np
import pytest
from typer.testing import CliRunner

from marsecli.cli import app
from marsecli.ingest.kinect_read import ReadOptions
from marsecli.ingest.kinect_sdk import NOT_TRACKED
from marsecli.io.artifacts import read_artifact
from marsecli.io.synthetic import truth_path
from marsecli.stages.kinect import ingest_kinect, synth_kinect
from marsecli.synth.kinect_traits import TRAITS
from marsecli.synth.myo import LAYOUTS as MYO_LAYOUTS

#: Per trait: the built-in layout that reads it, the options it needs, how close its stamps
#: give the true times (None: no time in the file), and whether it holds tracking states.
NEEDS = {
    "kinect-two-row-header": ("kinect-two-row-header", ReadOptions(rate=30), None, False),
    "kinect-whitespace-pose": ("kinect-whitespace-pose", ReadOptions(rate=30), None, False),
    "kinect-joint-groups": ("kinect-joint-groups", ReadOptions(), 1e-6, True),
    "kinect-time-joint-xyz": ("kinect-time-joint-xyz", ReadOptions(), 6e-5, False),
    "kinect-decimal-comma": ("kinect-joint-groups", ReadOptions(), 1e-6, True),
    "kinect-tab": ("kinect-wide", ReadOptions(), 2e-6, True),
    "kinect-skeletontools": ("kinect-skeletontools", ReadOptions(rate=30), None, False),
}


#: The traits whose files have no header (nor a comment, as the real ones).
HEADERLESS = ("kinect-whitespace-pose",)


def test_every_trait_has_a_round_trip():
    assert set(NEEDS) == set(TRAITS)


def _recording(tmp_path, layout, **options):
    path = tmp_path / "k.csv"
    synth_kinect(
        path, subject="subject-2", motion="reaching", seed=4, duration=20, layout=layout,
        **({"noise": 0.0} | options),
    )  # fmt: skip
    return path


def ingest_against_truth(recording, out, arm, read: ReadOptions):
    """Ingest a synthetic recording: the summary, the artifact, the truth beside the recording
    and, per ingested frame, its frame in the truth (found by the file line)."""
    summary = ingest_kinect([recording], out, arm, read=read, split=None)
    ingested = read_artifact(out, "marse.kinect/1")
    truth = read_artifact(truth_path(recording), "marse.kinect-truth/1")
    frame_of_line = {int(line): k for k, line in enumerate(truth.data["line"]) if line >= 0}
    idx = np.array([frame_of_line[int(line)] for line in ingested.data["line"]])
    return summary, ingested, truth, idx


@pytest.mark.parametrize("layout", sorted(TRAITS))
def test_round_trip_against_ground_truth(tmp_path, arm, layout):
    """Every trait ingests to the true swivel angle (< 0.01 rad RMS without sensor noise) on
    the frames whose arm joints the sensor tracked or inferred (a layout without states cannot
    say which it did not), with the built-in layout's name and the true times."""
    builtin, read, stamps_to, has_states = NEEDS[layout]
    summary, ingested, truth, idx = ingest_against_truth(
        _recording(tmp_path, layout), tmp_path / "k.h5", arm, read
    )
    seen = np.all(truth.data["arm_state"][idx] != NOT_TRACKED, axis=1)
    assert has_states or seen.mean() > 0.8
    if has_states:
        assert seen.all()  # frames with a NotTracked arm joint are dropped, as they say
    err = np.angle(np.exp(1j * (ingested.data["psi"] - truth.data["psi"][idx])))[seen]
    assert np.sqrt(np.mean(err**2)) < 0.01
    assert summary["kept"] > 300
    record = ingested.attrs["recordings"][0]
    assert record["layout"] == builtin
    t = ingested.data["t"]
    assert np.all(np.diff(t) > 0)
    if stamps_to is None:
        assert record["clock"]["source"] == "rate"
        return
    assert record["clock"]["source"] == "stamps"
    true_t = truth.data["timestamp"][idx]
    offset = true_t[0] - t[0] if record["clock"]["origin"] == "relative" else 0.0
    assert np.abs(t + offset - true_t).max() < stamps_to


def test_decimal_comma_recovery_is_said_in_the_artifact(tmp_path, arm):
    """The numbers of a comma-separated file with decimal commas are recovered and the
    artifact says so."""
    recording = _recording(tmp_path, "kinect-decimal-comma")
    out = tmp_path / "k.h5"
    ingest_kinect([recording], out, arm, split=None)
    record = read_artifact(out, "marse.kinect/1").attrs["recordings"][0]
    assert "decimal comma" in json.dumps(record).lower()


@pytest.mark.parametrize("layout", sorted(TRAITS))
def test_inspect_names_the_layout_and_its_command_works(tmp_path, layout):
    """``marse inspect`` recognises each trait as its built-in layout; the ingest command it
    prints (with the option it names, if any) succeeds and keeps what it said."""
    recording = _recording(tmp_path, layout, noise=1.0)
    shown = CliRunner().invoke(app, ["inspect", str(recording), "--json"])
    assert shown.exit_code == 0, shown.output
    (described,) = json.loads(shown.output)
    assert described["layout"] == NEEDS[layout][0]
    command = shlex.split(described["command"])
    assert command[:3] == ["marse", "ingest", "kinect"]
    assert ("--rate" in command) == (NEEDS[layout][1].rate is not None)
    command[command.index("--out") + 1] = str(tmp_path / "swivel.h5")
    ran = CliRunner().invoke(app, command[1:])
    assert ran.exit_code == 0, ran.output
    kept = read_artifact(tmp_path / "swivel.h5", "marse.kinect/1").attrs["counts"]["kept"]
    assert kept == described["ingest"]["kept"]


@pytest.mark.parametrize("layout", sorted(TRAITS))
def test_every_file_says_it_is_synthetic(tmp_path, layout):
    """A file with a header starts with a comment naming the generator and the seed; a
    header-less one holds only its rows, as the real ones, and its truth says it."""
    recording = _recording(tmp_path, layout)
    first = recording.read_text(encoding="utf-8").splitlines()[0]
    truth = read_artifact(truth_path(recording), "marse.kinect-truth/1")
    assert truth.attrs["synthetic"] is True and truth.attrs["seed"] == 4
    assert truth.attrs["generator"].startswith("marse.synth.kinect ")
    if layout in HEADERLESS:
        assert len(first.split()) == 175 and not first.startswith("#")
        return
    assert first.startswith("# ") and "generator : marse.synth.kinect" in first
    assert "seed : 4" in first and "synthetic : true" in first


@pytest.mark.parametrize(
    ("device", "out", "layouts"), [("kinect", "k.csv", TRAITS), ("myo", "s", MYO_LAYOUTS)]
)
def test_synth_names_its_layouts_when_given_another(tmp_path, device, out, layouts):
    """An unknown --layout is refused in one line that lists every layout, the traits too."""
    result = CliRunner().invoke(
        app, ["synth", device, "--out", str(tmp_path / out), "--layout", "no-such-layout"]
    )
    assert result.exit_code == 1 and result.output.count("\n") == 1
    assert all(name in result.output for name in layouts)
    assert not (tmp_path / out).exists()


def test_synth_kinect_counts_the_frames_written_at_the_layouts_rate(tmp_path):
    from marsecli.ingest.kinect_read import read_kinect

    for layout in ("lsl-kinect", "kinect-wide"):  # 15 Hz and 30 Hz
        path = tmp_path / f"{layout}.csv"
        said = synth_kinect(
            path, subject="subject-1", motion="reaching", seed=1, duration=10, layout=layout
        )
        assert said["frames"] == len(read_kinect(path).t)
