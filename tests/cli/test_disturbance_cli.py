"""train-disturbance and the lbmpc-ism controller from the command line: a short learning chain,
the learned tube, and the refusals."""

import json
from pathlib import Path

import h5py
import pytest

from marsecli.io.artifacts import read_artifact
from tests.cli.test_cli import assert_one_line_error, marse

CONFIG = "pipelines/chapter4.toml"


@pytest.fixture(scope="module")
def chain(tmp_path_factory) -> dict[str, Path]:
    """T1 (mpc-ism) on the 3 s rest trajectory with the chapter-4 subject, a model learned on
    it, and T2 (lbmpc-ism) with that model."""
    root = tmp_path_factory.mktemp("chain")
    files = {name: root / f"{name}.h5" for name in ("mpc", "t1", "model", "t2", "smc")}
    run = [marse("tune-mpc", "--config", CONFIG, "--repair", "--out", files["mpc"])]
    common = ("--subject", "subject-ch45", "--trajectory", "rest", "--config", CONFIG)
    run.append(
        marse(
            "simulate",
            "--controller",
            "mpc-ism",
            *common,
            "--mpc",
            files["mpc"],
            "--out",
            files["t1"],
        )
    )
    run.append(marse("train-disturbance", files["t1"], "--out", files["model"], "--json"))
    files["report"] = json.loads(run[-1].stdout) if run[-1].returncode == 0 else None
    run.append(
        marse(
            "simulate",
            "--controller",
            "lbmpc-ism",
            *common,
            "--mpc",
            files["mpc"],
            "--disturbance",
            files["model"],
            "--out",
            files["t2"],
        )
    )
    run.append(marse("simulate", "--controller", "smc-erl", *common, "--out", files["smc"]))
    for result in run:
        assert result.returncode == 0, result.stderr
    return files


def test_learning_chain_runs_and_is_reported(chain):
    model = read_artifact(chain["model"], "marse.disturbance/1")
    assert model.attrs["m"] == 30 and model.attrs["controllers"] == ["mpc-ism"]
    assert model.data["points"].shape == (14, 30, 21)
    assert max(chain["report"]["r2_held_out"][7:]) > 0  # better than predicting zero
    t2 = read_artifact(chain["t2"], "marse.trial/1")
    assert t2.attrs["controller"] == "lbmpc-ism" and t2.attrs["learned_from"] == 1
    assert t2.attrs["ism_gains"] == [30, 30, 30, 10, 40, 10, 5]  # T4.3, from the config
    share = t2.attrs["compensation"]  # of a learned disturbance, by the tuned MPC's first input
    # it counteracts the disturbance: 91-106 % per joint with the 20 ms horizon and the LMI
    # terminal cost (the first input also corrects the deviation predicted over the horizon;
    # 24-67 % at 10 ms with the Lyapunov P), computed from the tuned MPC alone
    assert len(share) == 7 and all(0 < s < 1.5 for s in share)
    assert read_artifact(chain["t1"], "marse.trial/1").attrs["compensation"] is None
    result = json.loads(marse("evaluate", chain["t1"], chain["t2"], "--json").stdout)
    assert result["trials"][str(chain["t2"])]["learned_from"] == 1
    text = marse("evaluate", chain["t1"], chain["t2"], chain["smc"]).stdout
    assert "Fig. 4.10" not in text  # the rest trajectory is not the infinity exercise


def test_the_learning_residual_builds_a_tube(chain, tmp_path):
    out = tmp_path / "tube.h5"
    result = marse("build-tube", chain["model"], "--mpc", chain["mpc"], "--out", out, "--json")
    assert result.returncode == 0, result.stderr
    assert read_artifact(out, "marse.tube/1").data["vertices"].shape[0] == 7


def test_refusals(chain, tmp_path):
    out = tmp_path / "x.h5"
    assert_one_line_error(
        marse("train-disturbance", chain["smc"], "--out", out), "no logged MPC control"
    )
    learned = ("simulate", "--controller", "lbmpc-ism", "--trajectory", "rest", "--config", CONFIG)
    learned += ("--mpc", chain["mpc"], "--out", out)
    needs = "lbmpc-ism needs a learned disturbance model; give --disturbance"
    assert_one_line_error(marse(*learned), needs)
    assert_one_line_error(
        marse("train-disturbance", chain["t1"], "--points", "400", "--out", out), "too few"
    )
    for key, value, message in (
        ("arm", "another-arm:0", "trained for the arm 'another-arm:0'"),
        ("dt", 0.002, "control period of 0.002 s"),
    ):
        other = tmp_path / f"other_{key}.h5"
        other.write_bytes(chain["model"].read_bytes())
        with h5py.File(other, "r+") as h5:
            attrs = json.loads(h5.attrs["attrs"])
            attrs[key] = value
            h5.attrs["attrs"] = json.dumps(attrs)
        assert_one_line_error(marse(*learned, "--disturbance", other), message)
    assert not out.exists()


def test_a_trial_given_twice_is_refused(chain, tmp_path):
    """Issue 31: its data would be learned twice."""
    out = tmp_path / "model.h5"
    twice = marse("train-disturbance", chain["t1"], chain["t1"], "--out", out)
    assert_one_line_error(twice, "t1.h5: the trial is given twice; give each once")
    assert not out.exists()
