"""train-gp, tune-discomfort, eval-hik, ik --swivel sources and bench from the command line."""

import json

import numpy as np
import pytest

from marsecli.io.tables import read_table
from marsecli.stages.kinect import ingest_kinect, synth_kinect
from tests.cli.test_cli import TARGET_HEADER, assert_one_line_error, marse


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    from marsecli.robot.arm import ets_marse

    root = tmp_path_factory.mktemp("swivel")
    raw = root / "k.csv"
    synth_kinect(raw, subject="subject-1", motion="reaching", seed=1, duration=40)
    data = root / "swivel.h5"
    ingest_kinect([raw], data, ets_marse(), split=(0.4, 0.2), seed=0)
    gp, dis = root / "gp.h5", root / "dis.h5"
    assert marse("train-gp", data, "--out", gp, "--iterations", 100).returncode == 0
    result = marse("tune-discomfort", data, "--out", dis, "--iterations", 50, "--json")
    assert json.loads(result.stdout)["points"] == 300
    motion_raw, motion = root / "m.csv", root / "pick-and-place.h5"
    synth_kinect(motion_raw, subject="subject-1", motion="pick-and-place", seed=3, duration=1)
    ingest_kinect([motion_raw], motion, ets_marse(), split=None)
    return {"root": root, "data": data, "gp": gp, "dis": dis, "motion": motion}


def test_eval_hik_prints_ours_beside_the_thesis(trained, tmp_path):
    out = tmp_path / "hik.json"
    result = marse(
        "eval-hik",
        trained["motion"],
        "--gp",
        trained["gp"],
        "--discomfort",
        trained["dis"],
        "--out",
        out,
    )
    assert result.returncode == 0, result.stderr
    assert "pick-and-place" in result.stdout and "| 0.2154" in result.stdout
    assert "synthetic" in result.stdout
    saved = json.loads(out.read_text())
    assert saved["T3.6_rms_rad"]["pick-and-place"]["thesis"]["jacobian"] == 0.5082


@pytest.mark.parametrize("source", ["gp", "discomfort", "jacobian"])
def test_ik_with_each_swivel_source(trained, tmp_path, source):
    targets = tmp_path / "t.csv"
    targets.write_text(
        TARGET_HEADER + "\n0,0.32,0.18,0.36,3.1416,0.05,0.05\n0.1,0.33,0.18,0.36,3.1416,0.05,0.05\n"
    )
    spec = {
        "gp": f"gp:{trained['gp']}",
        "discomfort": f"discomfort:{trained['dis']}",
        "jacobian": "jacobian",
    }[source]
    out = tmp_path / "q.csv"
    result = marse("ik", targets, "--out", out, "--swivel", spec, "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["swivel_source"].startswith(source)
    table = read_table(out, ["t", "q1", "psi"])
    assert ("psi_std" in table) == (source == "gp")


def test_gp_std_flags_targets_outside_the_data(tmp_path):
    """A GP whose data lie around the first target is sure there and unsure 0.15 m away."""
    from marsecli.swivel.gp import SwivelGP
    from marsecli.swivel.store import save_gp

    rng = np.random.default_rng(0)
    x = np.array([0.32, 0.18, 0.36, 3.1416, 0.05, 0.05]) + rng.normal(0, 0.01, (20, 6))
    theta = np.r_[np.log(0.5), np.log([0.03, 0.03, 0.03, 1.0, 1.0, 1.0]), np.log(0.05)]
    gp = tmp_path / "gp.h5"
    save_gp(gp, SwivelGP.from_data(x, np.full(20, -0.3), theta), {}, [])
    targets = tmp_path / "t.csv"
    near = "0,0.32,0.18,0.36,3.1416,0.05,0.05"
    far = "1,0.32,0.18,0.21,3.1416,0.05,0.05"
    targets.write_text(f"{TARGET_HEADER}\n{near}\n{far}\n")
    result = marse(
        "ik", targets, "--out", tmp_path / "q.csv", "--swivel", f"gp:{gp}", "--std-max", 0.3
    )
    assert result.returncode == 0, result.stderr
    table = read_table(tmp_path / "q.csv", ["psi_std"])
    assert table["psi_std"][0] < 0.3 < table["psi_std"][1]
    assert "warning: 1 targets have a GP swivel std above 0.3 rad" in result.stderr
    assert "first lines: 3" in result.stderr


def test_bad_swivel_inputs(trained, tmp_path):
    small = tmp_path / "small.h5"
    raw = tmp_path / "k.csv"
    synth_kinect(raw, subject="subject-1", motion="elbow-flexion", seed=0, duration=1)
    from marsecli.robot.arm import ets_marse

    ingest_kinect([raw], small, ets_marse(), split=(10, 10), seed=0)
    assert_one_line_error(
        marse("train-gp", small, "--out", tmp_path / "gp.h5"), "fewer than the 20 GP points"
    )
    assert_one_line_error(
        marse("train-gp", trained["gp"], "--out", tmp_path / "gp.h5"), "'marse.kinect/1' is needed"
    )
    targets = tmp_path / "t.csv"
    targets.write_text(TARGET_HEADER + "\n0,0.32,0.18,0.36,3.1416,0.05,0.05\n")
    assert_one_line_error(
        marse("ik", targets, "--out", tmp_path / "q.csv", "--swivel", f"gp:{trained['dis']}"),
        "'marse.swivel-gp/1' is needed",
    )
    assert_one_line_error(
        marse("ik", targets, "--out", tmp_path / "q.csv", "--swivel", "gp:"),
        "unknown swivel source",
    )
    far = tmp_path / "far.csv"
    far.write_text(TARGET_HEADER + "\n0,0.9,0.1,0.3,3.1416,0,0\n")
    assert_one_line_error(
        marse("ik", far, "--out", tmp_path / "q.csv", "--swivel", f"gp:{trained['gp']}"),
        "far.csv:2: the wrist target",
    )
    nan = tmp_path / "nan.csv"
    nan.write_text(TARGET_HEADER + "\n0,nan,0.1,0.3,3.1416,0,0\n")
    assert_one_line_error(
        marse("ik", nan, "--out", tmp_path / "q.csv", "--swivel", f"gp:{trained['gp']}"), "NaN"
    )
    assert not (tmp_path / "q.csv").exists() and not (tmp_path / "gp.h5").exists()


def test_bench_reports_ratios():
    result = marse("bench", "--quick", "--json")
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout)
    names = ("gp_single_query", "gp_batch_throughput", "gp_training", "online_ik_vs_gp")
    control = ("control_step_mpc-ism", "control_step_lbmpc-ism", "mpc_solve_vs_cvxpy")
    for name in (*names, *control, "real_time_factor_mpc_ism"):
        assert rows[name]["ratio"] > 0 and rows[name]["reference_s"] > 0


def test_the_gp_is_the_default_swivel_source(trained, tmp_path):
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "swivel_gp.h5").write_bytes(trained["gp"].read_bytes())
    (tmp_path / "t.csv").write_text(TARGET_HEADER + "\n0,0.32,0.18,0.36,3.1416,0.05,0.05\n")
    result = marse("ik", "t.csv", "--out", "q.csv", "--json", cwd=tmp_path)
    assert json.loads(result.stdout)["swivel_source"] == "gp:models/swivel_gp.h5"
    (tmp_path / "models" / "swivel_gp.h5").unlink()
    assert_one_line_error(marse("ik", "t.csv", "--out", "q2.csv", cwd=tmp_path), "no swivel angle")


def test_infinity_exercise_with_the_gp_swivel(trained, tmp_path):
    out = tmp_path / "inf.csv"
    result = marse(
        "trajectory", "infinity", "--rate", 20, "--swivel", f"gp:{trained['gp']}", "--out", out
    )
    assert result.returncode == 0, result.stderr
    psi = read_table(out, ["psi"])["psi"]
    assert np.ptp(psi) > 0  # the model chose, not the fixed -10 deg
