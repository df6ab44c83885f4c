"""NinaPro DB5 ingest on tiny DB5-shaped .mat files written with scipy."""

import numpy as np
import pytest
import scipy.io

from marsecli.errors import InputError
from marsecli.ingest.ninapro import read_ninapro
from marsecli.stages.myo import ingest_ninapro
from marsecli.wrist.emg import MOVEMENTS


def _db5(path, offset=0, columns=16, seed=0):
    """Six repetitions of the eight wrist movements of exercise 2 with rest between them."""
    rng = np.random.default_rng(seed)
    n = 200 * 60
    stim, rep = np.zeros(n, int), np.zeros(n, int)
    for r in range(6):
        for j, label in enumerate(range(9, 17)):
            start = (r * 8 + j) * 250 + 50
            stim[start : start + 150] = label + offset
            rep[start : start + 150] = r + 1
    emg = rng.normal(0, 5, (n, columns))
    emg[stim > 0] *= 4
    scipy.io.savemat(
        path,
        {
            "emg": emg,
            "restimulus": stim[:, None],
            "rerepetition": rep[:, None],
            "subject": 1,
            "exercise": 2,
        },
    )
    return stim, rep


@pytest.mark.parametrize(("offset", "numbering"), [(0, "exercise"), (12, "global")])
def test_label_numbering_is_read_from_the_data(tmp_path, offset, numbering):
    path = tmp_path / "S1_E2_A1.mat"
    stim, _ = _db5(path, offset)
    data = read_ninapro(path)
    assert str(data["numbering"]) == numbering
    assert data["emg"].shape[1] == 8
    assert data["class"][stim == 13 + offset][0] == MOVEMENTS.index("wrist_flexion")
    assert data["class"][stim == 10 + offset][0] == MOVEMENTS.index("pronation")
    assert data["class"][stim == 11 + offset][0] == MOVEMENTS.index("supination")
    assert set(np.unique(data["class"])) == set(range(7))


def test_second_armband_and_repetition_split(tmp_path):
    path = tmp_path / "S1_E2_A1.mat"
    _db5(path)
    np.testing.assert_array_equal(
        read_ninapro(path, armband=2)["emg"], scipy.io.loadmat(path)["emg"][:, 8:16]
    )
    out = tmp_path / "nina.h5"
    summary = ingest_ninapro([path], out, seed=0)
    assert summary["per_class"]["radial_deviation"] > 0
    from marsecli.io.artifacts import read_artifact

    emg = read_artifact(out, "marse.emg/1")
    label = emg.data["windows/label"]
    t = emg.data["windows/t"]
    _, rep = _db5(tmp_path / "again.mat")
    window_rep = rep[np.rint(t * 200).astype(int)]
    for name, reps in (("train", (1, 3, 4)), ("val", (6,)), ("test", (2, 5))):
        idx = emg.data[f"split/{name}"]
        moving = idx[label[idx] > 0]
        assert set(np.unique(window_rep[moving])) <= set(reps)


def test_bad_mat_files(tmp_path):
    junk = tmp_path / "junk.mat"
    junk.write_bytes(b"MATLAB 5.0 MAT-file, corrupted" + b"\x00" * 50)
    with pytest.raises(InputError, match="not a readable MATLAB file"):
        read_ninapro(junk)
    other = tmp_path / "other.mat"
    scipy.io.savemat(other, {"x": np.zeros(3)})
    with pytest.raises(InputError, match="no variable 'emg'"):
        read_ninapro(other)
    no_wrist = tmp_path / "nowrist.mat"
    scipy.io.savemat(
        no_wrist,
        {
            "emg": np.zeros((100, 16)),
            "restimulus": np.ones((100, 1)),
            "rerepetition": np.ones((100, 1)),
        },
    )
    with pytest.raises(InputError, match="no wrist movements"):
        read_ninapro(no_wrist)
    with pytest.raises(InputError, match="no such file"):
        read_ninapro(tmp_path / "absent.mat")
