"""T5.2 on real recordings: windows inside one segment and one class, within-subject folds on
one subject's series, and leave-one-subject-out folds that never train on the subject tested."""

import json

import numpy as np
import pytest

from marsecli.errors import InputError
from marsecli.ingest.real_series import read_real
from marsecli.wrist.realeval import CLASSIFIERS, Series, evaluate, series_windows
from tests.wrist.real_layouts import write_cote_allard, write_uci


def test_windows_never_cross_a_segment_or_a_class_change():
    label = np.r_[np.zeros(30, int), np.ones(30, int), -np.ones(10, int)]
    segment = np.r_[np.zeros(20, int), np.ones(50, int)]
    emg = np.random.default_rng(0).normal(0, 5, (70, 8))
    w = series_windows(Series("a", "1", emg, label, segment), 10, 5)
    # segment 0: starts 0, 5, 10 (class 0); segment 1 (samples 20-69): starts 20, 25, 30 (30-39
    # class 1), 35, 40, 45, 50 (class 1 up to 59), 55 crosses into -1, 60 is unlabelled.
    assert w["label"].tolist() == [0, 0, 0, 0, 1, 1, 1, 1, 1]
    assert w["pair"].shape == (9, 16) and w["td"].shape == (9, 32)


@pytest.fixture(scope="module")
def uci(tmp_path_factory):
    return read_real(write_uci(tmp_path_factory.mktemp("uci")))


def test_loso_never_trains_on_the_subject_it_tests_and_within_stays_in_one(uci):
    result = evaluate(uci["series"], uci["classes"], 20, 5, iterations=30)
    cross, within = result["folds"]["cross"], result["folds"]["within"]
    assert sorted(f["subject"] for f in cross) == ["01", "02", "03"]
    total = result["windows"]
    for fold in cross:
        subject = fold["subject"]
        assert fold["train"] and all(not n.startswith(f"{subject}/") for n in fold["train"])
        assert fold["test"] and all(n.startswith(f"{subject}/") for n in fold["test"])
        assert fold["train_windows"] + fold["test_windows"] == total
    for fold in within:
        names = fold["train"] + fold["test"]
        assert all(n.startswith(f"{fold['subject']}/") for n in names)
        assert not set(fold["train"]) & set(fold["test"]) and len(fold["train"]) == 1
    assert set(result["results"]["cross"]) == set(CLASSIFIERS)
    capped = evaluate(uci["series"][:4], uci["classes"], 20, 5, iterations=10, max_train=100)
    assert all(95 <= f["trained_on"] <= 105 for f in capped["folds"]["cross"])


def test_the_uci_layout_keeps_t52s_classes_and_all_adds_the_fist(tmp_path, uci):
    assert uci["kind"] == "myo-text" and 70 < uci["rate"] < 200
    seen = {int(c) for s in uci["series"] for c in s.label if c >= 0}
    assert [uci["classes"][c] for c in sorted(seen)] == [
        "rest",
        "wrist_flexion",
        "wrist_extension",
        "radial_deviation",
        "ulnar_deviation",
    ]
    every = read_real(write_uci(tmp_path / "u", subjects=1, series=1), "all")
    seen = {every["classes"][int(c)] for s in every["series"] for c in s.label if c >= 0}
    assert "fist" in seen


def test_cote_allard_files_are_read_in_their_gesture_order(tmp_path):
    data = read_real(write_cote_allard(tmp_path, subjects=1, n=50), "all")
    assert data["kind"] == "cote-allard" and data["rate"] == 200.0
    first = data["series"][0]
    assert first.name == "training0"  # the series named train… first
    # file i holds gesture i mod 7, a segment of its own, 50 samples each
    assert first.segment.max() == 27 and len(first.emg) == 28 * 50
    order = [data["classes"][first.label[50 * i]] for i in range(7)]
    # The data set's README: 0 neutral, 1 radial, 2 flexion, 3 ulnar, 4 extension, 5 close, 6 open.
    readme = "rest radial_deviation wrist_flexion ulnar_deviation wrist_extension hand_close"
    assert order == [*readme.split(), "hand_open"]
    t52 = read_real(tmp_path, "t52")
    assert (t52["series"][0].label[5 * 50 : 7 * 50] == -1).all()  # hands are no T5.2 class


def test_a_subject_of_one_series_trains_on_half_its_repetitions_and_tests_on_the_rest(tmp_path):
    data = read_real(write_cote_allard(tmp_path, subjects=2, series=("training0",), n=60))
    result = evaluate(data["series"], data["classes"], 40, 10, iterations=10)
    within = result["folds"]["within"]
    assert [f["subject"] for f in within] == ["Male0", "Male1"]
    for fold in within:
        name = f"{fold['subject']}/training0"
        assert fold["train"] == [f"{name} repetitions 0, 1"]
        assert fold["test"] == [f"{name} repetitions 2, 3"]
        assert fold["train_windows"] == fold["test_windows"]  # two cycles each


def test_ingested_subjects_give_the_same_series_as_their_recordings(tmp_path):
    """A folder of `marse ingest myo` outputs, one per subject: the raw EMG and segments are the
    recordings', and each sample labelled by an ingested window keeps its class."""
    from tests.cli.test_cli import marse

    root = write_uci(tmp_path / "uci", subjects=2)
    (tmp_path / "ingested").mkdir()
    for subject in ("01", "02"):
        out = tmp_path / "ingested" / f"{subject}.h5"
        assert marse("ingest", "myo", root / subject, "--out", out).returncode == 0
    direct, ingested = read_real(root), read_real(tmp_path / "ingested")
    assert ingested["kind"] == "ingested" and ingested["classes"] == direct["classes"]
    assert ingested["rate"] == pytest.approx(direct["rate"])
    for a, b in zip(direct["series"], ingested["series"], strict=True):
        assert (a.subject, a.name) == (b.subject, b.name)
        np.testing.assert_array_equal(a.emg, b.emg)
        np.testing.assert_array_equal(a.segment, b.segment)
        labelled = b.label >= 0
        assert labelled.mean() > 0.5 * (a.label >= 0).mean()
        np.testing.assert_array_equal(b.label[labelled], a.label[labelled])


@pytest.mark.parametrize("classes", [None, []])
def test_an_ingested_set_without_its_class_names_is_refused_in_one_line(tmp_path, classes):
    """A set whose attributes name no classes (or fewer than its labels index) failed with a
    KeyError or IndexError."""
    import h5py

    from tests.cli.test_cli import marse

    root = write_uci(tmp_path / "uci", subjects=1)
    (tmp_path / "ingested").mkdir()
    out = tmp_path / "ingested" / "01.h5"
    assert marse("ingest", "myo", root / "01", "--out", out).returncode == 0
    with h5py.File(out, "r+") as h5:
        attrs = json.loads(h5.attrs["attrs"])
        attrs.pop("classes") if classes is None else attrs.update(classes=classes)
        h5.attrs["attrs"] = json.dumps(attrs)
    with pytest.raises(InputError, match=r"01\.h5: its windows' labels name no class"):
        read_real(tmp_path / "ingested")
