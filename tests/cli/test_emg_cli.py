"""train-emg from the command line on the NinaPro DB5 path: a tiny DB5-shaped file whose wrist
movements each raise their own pair of channels, ingested, trained, reported; and refusals."""

import json

import numpy as np
import pytest
import scipy.io

from marsecli.io.artifacts import read_artifact
from marsecli.wrist.emg import MOVEMENTS
from tests.cli.test_cli import assert_one_line_error, marse


def _db5(path, labels=range(9, 17), seed=0):
    """Six repetitions of exercise 2's movements (9–16), each with its own channel pattern."""
    rng = np.random.default_rng(seed)
    labels = list(labels)
    n = int(200 * (6 * len(labels) * 1.25 + 2))
    stim, rep = np.zeros(n, int), np.zeros(n, int)
    emg = rng.normal(0, 3, (n, 16))
    for r in range(6):
        for j, label in enumerate(labels):
            start = (r * len(labels) + j) * 250 + 50
            stim[start : start + 200] = label
            rep[start : start + 200] = r + 1
            channel = (label - 9) % 8
            emg[start : start + 200, [channel, (channel + 3) % 8]] *= 8
    scipy.io.savemat(path, {"emg": emg, "restimulus": stim[:, None], "rerepetition": rep[:, None]})


@pytest.fixture(scope="module")
def windows(tmp_path_factory):
    root = tmp_path_factory.mktemp("ninapro")
    _db5(root / "S1_E2_A1.mat")
    out = root / "nina.h5"
    result = marse("ingest", "ninapro", root / "S1_E2_A1.mat", "--out", out)
    assert result.returncode == 0, result.stderr
    return out


def test_train_emg_on_the_ninapro_path(windows, tmp_path):
    out = tmp_path / "emg_cnn.h5"
    result = marse("train-emg", windows, "--out", out, "--iterations", "300", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    model = read_artifact(out, "marse.emg_model/1")
    assert model.attrs["parameters"] == 313 and model.attrs["chosen"] == report["chosen"]
    assert model.data["confusion/cnn/wl_wl"].shape == (len(MOVEMENTS),) * 2
    for pair in ("wl_wl", "mav_mav", "wl_mav"):
        assert report["accuracy"]["cnn"][pair]["all"] > 80  # chance is 1/7
    text = marse("train-emg", windows, "--out", out, "--iterations", "300").stdout
    assert "T5.2" in text and "synthetic" not in text  # DB5 is real EMG
    assert any(line.split()[:2] == ["cnn", "wl_wl"] for line in text.splitlines())


def test_refusals(windows, tmp_path):
    out = tmp_path / "x.h5"
    assert_one_line_error(marse("train-emg", tmp_path / "none.h5", "--out", out), "none.h5")
    assert_one_line_error(
        marse("train-emg", windows, "--out", out, "--iterations", "3"), "iterations"
    )
    partial = tmp_path / "S2_E2_A1.mat"
    _db5(partial, labels=range(9, 15))  # no radial or ulnar deviation
    nina = tmp_path / "partial.h5"
    assert marse("ingest", "ninapro", partial, "--out", nina).returncode == 0
    assert_one_line_error(marse("train-emg", nina, "--out", out), "radial_deviation")
    assert not out.exists()


def test_t5_2_ranking_on_the_synthetic_set(tmp_path):
    """T5.2's claim, CNN ≥ GP classifier on every feature and movement pair, on a synthetic
    session (two repetitions of each movement)."""
    session, windows, out = tmp_path / "s", tmp_path / "emg.h5", tmp_path / "m.h5"
    for args in (
        ("synth", "myo", "--script", "emg-training", "--repetitions", "2", "--out", session),
        ("ingest", "myo", session, "--out", windows),
    ):
        assert marse(*args).returncode == 0
    result = marse("train-emg", windows, "--out", out, "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["synthetic"]
    for pair, cnn in report["accuracy"]["cnn"].items():
        gp = report["accuracy"]["gp"][pair]
        for movement in ("flexion_extension", "ulnar_radial", "pronation_supination"):
            assert cnn[movement] >= gp[movement], (pair, movement)


@pytest.mark.parametrize(
    ("name", "change", "message"),
    [
        ("windows/mav_mav", lambda a: np.full(a.shape, np.nan), "holds NaN or infinite"),
        ("windows/mav_mav", lambda a: a[:10], "has shape (10, 16)"),
        ("windows/label", lambda a: a + 0.5, "labels that are not whole numbers"),
        ("split/train", lambda a: a + 10**9, "'split/train' holds indices that are not rows"),
        ("split/train", lambda a: np.full(a.shape, np.nan), "'split/train' holds indices"),
    ],
)
def test_malformed_emg_sets(windows, tmp_path, name, change, message):
    """An EMG set's windows and splits are checked before any classifier is trained."""
    import h5py

    data = tmp_path / "emg.h5"
    data.write_bytes(windows.read_bytes())
    with h5py.File(data, "a") as h5:
        values = change(h5[name][()])
        del h5[name]
        h5[name] = values
    out = tmp_path / "m.h5"
    assert_one_line_error(marse("train-emg", data, "--out", out, "--iterations", "10"), message)
    assert not out.exists()
