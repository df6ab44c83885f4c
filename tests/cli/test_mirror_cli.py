"""The mirror-therapy loop from the command line: a synthetic left-arm Myo session, a small
wrist classifier, and ``simulate --trajectory mirror`` with fxt-sta-ppc on the 160 % plant
started 90° off on joints 2 and 4 (the arm hanging, the elbow bent): the T5.4 checks; and the
refusals."""

import json

import numpy as np
import pytest

from marsecli.io.artifacts import read_artifact
from tests.cli.test_cli import assert_one_line_error, marse


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("mirror")
    out = {"train": root / "train", "mirror": root / "mirror", "emg": root / "emg.h5"}
    out["model"] = root / "emg_cnn.h5"
    steps = [
        ("synth", "myo", "--script", "emg-training", "--repetitions", "2", "--out", out["train"]),
        ("ingest", "myo", out["train"], "--out", out["emg"]),
        ("train-emg", out["emg"], "--iterations", "100", "--out", out["model"]),
        ("synth", "myo", "--script", "mirror", "--seed", "6", "--out", out["mirror"]),
    ]
    for args in steps:
        result = marse(*args)
        assert result.returncode == 0, result.stderr
    return out


def _mirror(recording, model, *args):
    """``marse simulate`` of fxt-sta-ppc on the mirror trajectory of ``recording``."""
    mirror = ("--trajectory", "mirror", "--recording", recording, "--emg", model)
    return marse("simulate", "--controller", "fxt-sta-ppc", *mirror, *args)


def test_the_mirror_trial_runs_from_the_recording(files, tmp_path):
    trial = tmp_path / "t54.h5"
    offset = ("--scale", "1.6", "--offset", "0,-90,0,90,0,0,0")
    result = _mirror(files["mirror"], files["model"], *offset, "--out", trial)
    assert result.returncode == 0, result.stderr
    artifact = read_artifact(trial, "marse.trial/1")
    assert artifact.attrs["trajectory"] == "mirror" and artifact.attrs["funnel_exits"] == 0
    q_ref = artifact.data["q_ref"]
    assert abs(np.degrees(q_ref[0, 1]) - 90) < 3  # starts in the calibration pose
    assert len(q_ref) > 20_000  # 20 s and the 50 ms latency at 1 kHz
    assert any(p["path"] == str(files["model"]) for p in artifact.inputs)
    t54 = json.loads(marse("evaluate", trial, "--json").stdout)["tables"]["T5.4"]
    assert t54["outside_steps"] == 0 and t54["inside_after_settling"]
    assert t54["offset_joints"] == [2, 4] and t54["settles_within_bound"]


def test_refusals(files, tmp_path):
    out = tmp_path / "x.h5"
    base = ("simulate", "--controller", "fxt-sta-ppc", "--trajectory", "mirror", "--out", out)
    assert_one_line_error(marse(*base), "--recording")
    assert_one_line_error(marse(*base, "--recording", tmp_path / "none"), "none")
    no_model = ("--emg", tmp_path / "none.h5")
    result = marse(*base, "--recording", files["mirror"], *no_model)
    assert_one_line_error(result, "train-emg")
    assert_one_line_error(marse(*base[:-2], "--offset", "1,2", "--out", out), "--offset")
    assert not out.exists()


def _copy(session, root):
    import shutil

    target = root / "copy"
    shutil.copytree(session, target)
    return target


def test_bad_recordings(files, tmp_path):
    out = tmp_path / "x.h5"
    missing = _copy(files["mirror"], tmp_path / "a")
    for f in (missing / "forearm").glob("orientation-*.csv"):
        f.unlink()
    assert_one_line_error(_mirror(missing, files["model"], "--out", out), "no orientation file")
    gap = _copy(files["mirror"], tmp_path / "b")
    path = next((gap / "upperarm").glob("orientation-*.csv"))
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:300] + lines[330:]) + "\n")  # 0.6 s without orientation
    assert_one_line_error(_mirror(gap, files["model"], "--out", out), "stops for")
    railed = _copy(files["mirror"], tmp_path / "c")
    path = next((railed / "forearm").glob("emg-*.csv"))
    lines = path.read_text().splitlines()
    for i in range(1000, 1200):  # 1 s of channel 1 at -128
        cells = lines[i].split(",")
        lines[i] = ",".join([cells[0], "-128", *cells[2:]])
    path.write_text("\n".join(lines) + "\n")
    result = _mirror(railed, files["model"], "--out", out)
    assert result.returncode == 0, result.stderr
    assert "warning:" in result.stderr and "rails" in result.stderr
    assert read_artifact(out, "marse.trial/1").attrs["emg_saturated_s"]["forearm"] >= 0.9


def test_a_mirrored_pose_out_of_reach_is_refused(files, tmp_path):
    """After the calibration the whole arm swings 100° about the vertical: the mirrored
    shoulder leaves joint 1's range, and the trial is refused before it runs."""
    from scipy.spatial.transform import Rotation

    session = _copy(files["mirror"], tmp_path / "d")
    turn = Rotation.from_euler("z", 100, degrees=True)
    for band in ("upperarm", "forearm"):
        path = next((session / band).glob("orientation-*.csv"))
        lines = path.read_text().splitlines()
        start = next(i for i, line in enumerate(lines) if line[:1].isdigit())
        first = int(lines[start].split(",")[0])
        for i in range(start, len(lines)):
            cells = lines[i].split(",")
            if int(cells[0]) - first > 3_000_000:  # after 3 s
                q = (turn * Rotation.from_quat([float(c) for c in cells[1:5]])).as_quat()
                lines[i] = ",".join([cells[0], *(f"{v:.7f}" for v in q)])
        path.write_text("\n".join(lines) + "\n")
    out = tmp_path / "x.h5"
    result = _mirror(session, files["model"], "--out", out)
    assert_one_line_error(result, "leaves the joint limits")
    assert not out.exists()
