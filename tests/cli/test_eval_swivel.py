"""eval-swivel: T3.6 leave-one-subject-out on synthetic subjects (marse synth kinect, one seed
and one synthetic person per subject), its table, its report section and its refusals."""

import json

import pytest

from marsecli.robot.arm import ets_marse
from marsecli.stages.kinect import ingest_kinect, synth_kinect
from marsecli.stages.swivel_loso import evaluate_loso
from tests.cli.test_cli import assert_one_line_error, marse

#: A short search: these tests check who is trained on what, not how well.
QUICK = {"initial": 3, "elite": 1, "iterations": 5}
QUICK_ARGS = ("--initial", "3", "--elite", "1", "--iterations", "5", "--discomfort-points", "40")


@pytest.fixture(scope="module")
def subjects(tmp_path_factory):
    root = tmp_path_factory.mktemp("loso")
    sets = []
    for k, person in enumerate(("subject-1", "subject-2", "subject-3")):
        raw = root / f"{person}.csv"
        synth_kinect(raw, subject=person, motion="reaching", seed=10 + k, duration=6)
        sets.append(root / f"s{k + 1}.h5")
        ingest_kinect([raw], sets[-1], ets_marse(), split=None)
    return sets


def _frames(path) -> int:
    from marsecli.io.swivel_set import SwivelSet

    return len(SwivelSet.read(path).psi)


def test_no_subject_is_in_both_its_training_and_its_test(subjects):
    result = evaluate_loso(subjects, ets_marse(), discomfort_points=40, **QUICK)
    frames = {path.stem: _frames(path) for path in subjects}
    assert list(result["subjects"]) == ["s1", "s2", "s3"]
    for name, row in result["subjects"].items():
        assert name not in row["trained_on"]
        assert sorted(row["trained_on"]) == sorted(set(frames) - {name})
        assert row["frames"] == frames[name]
        # every training and validation frame is another subject's
        assert row["train_frames"] + row["val_frames"] == sum(frames.values()) - frames[name]
        assert set(row["rms_rad"]) == {"jacobian", "discomfort", "gp"}
    assert result["synthetic_data"] and not result["real_data"]
    pooled = result["overall_rms_rad"]["gp"]
    per_subject = [row["rms_rad"]["gp"] for row in result["subjects"].values()]
    assert min(per_subject) <= pooled <= max(per_subject)


def test_the_table_and_the_report_section(subjects, tmp_path):
    out = tmp_path / "loso.json"
    result = marse("eval-swivel", *subjects, "--out", out, "--dataset", "three seeds", *QUICK_ARGS)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert "T3.6 leave-one-subject-out (synthetic: three seeds)" in lines[0]
    for name, others in (("s1", "s2, s3"), ("s2", "s1, s3"), ("s3", "s1, s2")):
        assert any(line.split()[:1] == [name] and others in line for line in lines)
    assert any(line.strip().startswith("overall (every held-out frame)") for line in lines)
    assert json.loads(out.read_text())["dataset"] == "three seeds"
    report = tmp_path / "report"
    made = marse("report", "--swivel-loso", out, "--out", report)
    assert made.returncode == 0, made.stderr
    text = (report / "report.md").read_text()
    assert (
        "swivel models on synthetic people, leave one subject out (synthetic: three seeds)" in text
    )
    assert "thesis T3.6 (mean of its motions)" in text
    assert "Every recording is synthetic" in text


def test_a_real_result_is_said_real_in_its_section_and_the_about(subjects, tmp_path):
    """The flags eval-swivel writes from the sets' own: here a result marked as real data."""
    result = evaluate_loso(
        subjects[:2], ets_marse(), dataset="KIMORE", discomfort_points=40, **QUICK
    ).as_json()
    result.update(synthetic_data=False, real_data=True)
    out = tmp_path / "real.json"
    out.write_text(json.dumps(result))
    report = tmp_path / "report"
    assert marse("report", "--swivel-loso", out, "--out", report).returncode == 0
    text = (report / "report.md").read_text()
    assert "swivel models on real people, leave one subject out (real: KIMORE)" in text
    assert "The results swivel_loso are from real recordings" in text
    assert "Every recording is synthetic" not in text


def test_refusals_are_one_line(subjects, tmp_path):
    one = marse("eval-swivel", subjects[0], *QUICK_ARGS)
    assert_one_line_error(one, "at least 2 subjects")
    twin = tmp_path / "s1.h5"
    twin.write_bytes(subjects[1].read_bytes())
    assert_one_line_error(marse("eval-swivel", subjects[0], twin, *QUICK_ARGS), "a second set")
    same = marse("eval-swivel", subjects[0], subjects[0], *QUICK_ARGS)
    assert same.returncode == 1 and "Traceback" not in same.stderr
    notes = tmp_path / "notes.h5"
    notes.write_text("not hdf5")
    assert_one_line_error(marse("eval-swivel", subjects[0], notes, *QUICK_ARGS), "notes.h5")
    out = tmp_path / "kept.json"
    out.write_text("{}")
    failed = marse("eval-swivel", subjects[0], "--out", out, *QUICK_ARGS)
    assert failed.returncode == 1 and out.read_text() == "{}"
