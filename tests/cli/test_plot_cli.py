"""``marse plot``: each figure of a trial drawn as a PNG that decodes, is not blank and differs
from the others; a figure the trial cannot give, and a file that is not a trial, refused in one
line with nothing written. (A live log's figures: tests/live/test_live.py.)"""

import numpy as np
import pytest
from matplotlib.image import imread

from marsecli.report.trial_plots import PLOTS
from tests.cli.test_cli import assert_one_line_error, assert_usage_error, marse


@pytest.fixture(scope="module")
def trials(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plot")
    common = ("--trajectory", "elbow-flexion", "--subject", "subject-1", "--duration", "1.5")
    supervised, alone = folder / "supervised.h5", folder / "alone.h5"
    for out, extra in (
        (supervised, ("--supervisor", "--faults", "spasm:4:0.5:0.3:12")),
        (alone, ()),
    ):
        result = marse("simulate", "--controller", "smc-erl", *common, *extra, "--out", out)
        assert result.returncode == 0, result.stderr
    return supervised, alone


def assert_figures(trial, folder, kinds=tuple(PLOTS)) -> None:
    """Every figure of ``kinds`` drawn from ``trial``: decodes, has ink, and no two alike."""
    drawn = {}
    for what in kinds:
        out = folder / f"{what}.png"
        result = marse("plot", trial, "--what", what, "--out", out)
        assert result.returncode == 0, result.stderr
        assert f"\nwhat:   {what}\n" in result.stdout  # the block of marsecli/cli/show.py
        image = imread(out)[..., :3]
        assert image.shape[0] > 300 and image.shape[1] > 600
        ink = (image < 0.9).any(-1).mean()  # the share of pixels that are not near white
        assert 0.01 < ink < 0.6, (what, ink)
        drawn[what] = image
    shapes = {k: v.shape for k, v in drawn.items()}
    for a in drawn:
        for b in drawn:
            if a < b and shapes[a] == shapes[b]:
                assert not np.array_equal(drawn[a], drawn[b]), (a, b)


def test_every_figure_of_a_supervised_trial(trials, tmp_path):
    assert_figures(trials[0], tmp_path)


def test_a_trial_without_the_supervisor_has_no_supervisor_figure(trials, tmp_path):
    out = tmp_path / "s.png"
    result = marse("plot", trials[1], "--what", "supervisor", "--out", out)
    assert_one_line_error(result, "ran without the safety supervisor")
    assert not out.exists()
    assert_figures(trials[1], tmp_path, ("joints", "torque", "spectrum", "swivel"))


def test_a_file_that_is_not_a_trial_is_refused(trials, tmp_path):
    text = tmp_path / "notes.h5"
    text.write_text("not an HDF5 file")
    out = tmp_path / "x.png"
    assert_one_line_error(marse("plot", text, "--out", out), "notes.h5")
    assert not out.exists()
    assert_usage_error(
        marse("plot", trials[0], "--what", "all", "--out", out), "marse plot", "'all'"
    )
    assert not out.exists()
