"""eval-emg from the command line on small recordings in the real data sets' layouts (UCI text
with held rows, Côté-Allard int16 files), the report's real section, and the refusals."""

import json

import pytest

from tests.cli.test_cli import assert_one_line_error, marse
from tests.wrist.real_layouts import write_cote_allard, write_uci


@pytest.fixture(scope="module")
def sets(tmp_path_factory):
    root = tmp_path_factory.mktemp("real")
    return write_uci(root / "uci", subjects=2), write_cote_allard(root / "ca", subjects=2, n=60)


def test_both_layouts_scored_in_one_result_and_reported_as_real(sets, tmp_path):
    out = tmp_path / "real.json"
    args = ["--iterations", "20", "--name", "uci,ca", "--result", out]
    result = marse("eval-emg", *sets, *args)
    assert result.returncode == 0, result.stderr
    assert "uci (real, 2 subjects, 5 classes)" in result.stdout and "TD + SVM" in result.stdout
    value = json.loads(out.read_text())
    assert value["real"] is True and [d["dataset"] for d in value["datasets"]] == ["uci", "ca"]
    uci, ca = value["datasets"]
    assert uci["layout"] == "myo-text" and 70 < uci["rate_hz"] < 200
    assert uci["window_samples"] == round(0.2 * uci["rate_hz"])
    assert ca["layout"] == "cote-allard" and ca["window_samples"] == 40
    for d in value["datasets"]:
        for split in ("within", "cross"):
            for name in ("cnn", "td_lda", "td_svm"):
                scores = d["results"][split][name]
                assert 0 <= scores["accuracy"] <= 100 and 0 <= scores["balanced_accuracy"] <= 100
    # Within a subject the classes are easy to tell apart: the baselines get them.
    assert ca["results"]["within"]["td_lda"]["accuracy"] > 90
    report = marse("report", "--emg-real", out, "--out", tmp_path / "rep")
    assert report.returncode == 0, report.stderr
    text = (tmp_path / "rep" / "report.md").read_text()
    assert "T5.2 on real recordings (real)" in text and "ca (real, 2 subjects, 5 classes)" in text


def _broken_dat(root, size):
    folder = root / "Male0" / "training0"
    folder.mkdir(parents=True)
    (folder / "classe_0.dat").write_bytes(bytes(size))
    return root


@pytest.mark.parametrize(
    ("make", "args", "fragment"),
    [
        (lambda p: p, [], "holds no subject folder"),
        (lambda p: p / "none", [], "no such folder of recordings"),
        (lambda p: write_uci(p, subjects=1, series=1), [], "no fold to score"),
        (lambda p: write_uci(p, subjects=2, series=1), ["--classes", "some"], "class set 'some'"),
        (lambda p: write_uci(p, subjects=2, series=1), ["--window-ms", "10"], "at least 3"),
        (lambda p: write_uci(p, subjects=2, series=1), ["--name", "a,b"], "2 names for 1"),
        (lambda p: _broken_dat(p, 3), [], "3 bytes is not a file of int16 values"),
        (lambda p: _broken_dat(p, 20), [], "10 int16 values, not rows of 8 channels"),
    ],
)
def test_bad_input_is_one_line(tmp_path, make, args, fragment):
    folder = make(tmp_path / "r") if fragment != "holds no subject folder" else tmp_path
    result = marse("eval-emg", folder, "--iterations", "10", *args)
    assert_one_line_error(result, fragment)
