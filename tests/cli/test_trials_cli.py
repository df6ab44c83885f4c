"""simulate and evaluate from the command line."""

import json
from pathlib import Path

import numpy as np
import pytest

from marsecli.io.artifacts import Artifact, read_artifact, write_artifact
from marsecli.io.results import read_json
from marsecli.results.evaluation import Evaluation
from marsecli.robot.arm import N_JOINTS
from tests.cli.test_cli import TARGET_HEADER, assert_one_line_error, assert_usage_error, marse


def test_simulate_and_evaluate(tmp_path):
    out = tmp_path / "trial.h5"
    result = marse(
        "simulate",
        "--out",
        out,
        "--controller",
        "smc-erl",
        "--trajectory",
        "elbow-flexion",
        "--subject",
        "subject-2",
        "--config",
        "pipelines/chapter3.toml",
        "--json",
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["steps"] == 10001
    trial = read_artifact(out, "marse.trial/1")
    for name in ("t", "q", "dq", "q_ref", "dq_ref", "ddq_ref", "tau", "tau_cmd", "step_time"):
        assert name in trial.data and trial.units[name]
    assert trial.attrs["simulated"] is True and "[plant]" in trial.config
    printed = json.loads(marse("evaluate", out, "--json").stdout)
    metrics = printed["trials"][str(out)]
    assert len(metrics["rms_rad"]) == N_JOINTS and metrics["chattering_index"] > 0
    assert "simulated" in marse("evaluate", out).stdout
    _evaluate_writes_its_result_file(out, printed, tmp_path)


def _evaluate_writes_its_result_file(trial, printed: dict, tmp_path) -> None:
    """evaluate --out writes what --json prints, readable as the typed result; bad input
    leaves the file it would have replaced as it was."""
    saved = tmp_path / "evaluation.json"
    result = marse("evaluate", trial, "--out", saved)
    assert result.returncode == 0, result.stderr
    assert "simulated" in result.stdout
    assert json.loads(saved.read_text()) == printed
    evaluation = Evaluation.from_json(read_json(saved))
    assert evaluation.trials[str(trial)]["controller"] == "smc-erl"
    before = saved.read_bytes()
    junk = tmp_path / "junk.h5"
    junk.write_text("not a trial")
    for bad in (tmp_path / "none.h5", junk):
        assert_one_line_error(marse("evaluate", trial, bad, "--out", saved), bad.name)
        assert saved.read_bytes() == before
    assert_one_line_error(marse("evaluate", trial, "--out", trial), "trial.h5")
    assert read_artifact(trial, "marse.trial/1").attrs["controller"] == "smc-erl"


def test_bad_trial_inputs(tmp_path):
    out = tmp_path / "trial.h5"
    assert_usage_error(
        marse("simulate", "--out", out, "--controller", "pid"), "marse simulate", "'pid' is not one"
    )
    assert_one_line_error(
        marse("simulate", "--out", out, "--trajectory", "circle"), "unknown trajectory"
    )
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant]\nfriction = 3\n")
    assert_one_line_error(
        marse("simulate", "--out", out, "--config", bad), "[plant]: unknown key 'friction'"
    )
    assert_one_line_error(
        marse("simulate", "--out", out, "--config", tmp_path / "none.toml"),
        "none.toml: no such file",
    )
    far = tmp_path / "far.csv"
    far.write_text(
        TARGET_HEADER
        + ",psi\n0,0.32,0.18,0.36,3.1416,0.05,0.05,-0.2\n1,0.32,-0.30,0.36,3.1416,0.05,0.05,-0.2\n"
    )
    assert_one_line_error(
        marse("simulate", "--out", out, "--trajectory", far),
        "no swivel angle keeps joints 1-3 inside the 'exercise",
    )
    fast = tmp_path / "fast.csv"
    fast.write_text(
        TARGET_HEADER + ",psi\n0,0.32,0.18,0.36,3.1416,0.05,0.05,-0.2\n"
        "0.05,0.32,0.22,0.36,3.1416,0.05,0.05,-0.2\n0.1,0.32,0.18,0.36,3.1416,0.05,0.05,-0.2\n"
    )
    assert_one_line_error(
        marse("simulate", "--out", out, "--trajectory", fast), "exceeds the velocity limit"
    )
    assert not out.exists()
    assert_one_line_error(marse("evaluate", tmp_path / "none.h5"), "no such file")


@pytest.fixture(scope="module")
def tuned(tmp_path_factory) -> tuple[Path, dict]:
    """Chapter 3's MPC tuned with --repair (one tuning for the tests of this module), and what
    the command printed."""
    out = tmp_path_factory.mktemp("tuned") / "mpc.h5"
    result = marse(
        "tune-mpc", "--config", "pipelines/chapter3.toml", "--out", out, "--repair", "--json"
    )
    assert result.returncode == 0, result.stderr
    return out, json.loads(result.stdout)


def test_tune_mpc_refuses_the_published_eta_and_repairs_on_request(tmp_path, tuned):
    out = tmp_path / "mpc.h5"
    assert_one_line_error(
        marse("tune-mpc", "--config", "pipelines/chapter3.toml", "--out", out),
        "eta = 18.61 violates",
    )
    assert not out.exists()
    out, summary = tuned
    assert summary["eta"] < 4.0 and summary["checks"]["repaired"]["eta"]["given"] == 18.61
    saved = read_artifact(out, "marse.mpc/1")
    assert (
        saved.data["P"].shape == (2 * N_JOINTS, 2 * N_JOINTS)
        and saved.attrs["alpha"] == summary["alpha"]
    )
    region = saved.data["feasible/ok"]  # Fig. 3.9's grid, computed once here for the report
    assert region.shape == (61, 61) and 0 < region.sum() < region.size
    assert saved.attrs["feasible_joint"] == 3
    older = tmp_path / "older.h5"  # a file tuned before the grid was stored
    kept = {k: v for k, v in saved.data.items() if not k.startswith("feasible/")}
    write_artifact(older, Artifact("marse.mpc/1", kept, dict.fromkeys(kept, "-"), saved.attrs))
    assert_one_line_error(
        marse("report", "--mpc", older, "--out", tmp_path / "report"),
        f"{older}: no feasible-region grid (tuned by an older marse); "
        "tune it again with `marse tune-mpc`",
    )
    partial = tmp_path / "partial.toml"
    partial.write_text("[mpc]\nhorizon = 10\n")
    assert_one_line_error(
        marse("tune-mpc", "--config", partial, "--out", out), "[mpc] is missing dt, Q, R, K1, K2"
    )


def test_mpc_refuses_an_infeasible_initial_state(tmp_path, tuned):
    mpc = tuned[0]
    out = tmp_path / "trial.h5"
    result = marse(
        "simulate",
        "--controller",
        "mpc",
        "--trajectory",
        "elbow-flexion",
        "--offset",
        5,
        "--mpc",
        mpc,
        "--out",
        out,
    )
    assert_one_line_error(result, "outside the MPC's feasible region")
    assert not out.exists()
    missing = marse(
        "simulate", "--controller", "mpc-ism", "--mpc", tmp_path / "none.h5", "--out", out
    )
    assert_one_line_error(missing, "no such file")


def _trial_file(path, noise, seed=0):
    """A trial of the nominal double integrators with a known mismatch (no plant): measured and
    true states alike, the other series zero."""
    from marsecli.io.trial import TrialRecord

    rng = np.random.default_rng(seed)
    n, dt = 400, 1e-3
    nu = np.sin(np.arange(n)[:, None] * 0.01 + np.arange(N_JOINTS))
    q, dq = np.zeros((n, N_JOINTS)), np.zeros((n, N_JOINTS))
    for k in range(n - 1):
        q[k + 1] = q[k] + dt * dq[k] + 0.5 * dt * dt * nu[k] + rng.normal(0, noise[0], N_JOINTS)
        dq[k + 1] = dq[k] + dt * nu[k] + rng.normal(0, noise[1], N_JOINTS)
    zero = np.zeros((n, N_JOINTS))
    TrialRecord(
        t=np.arange(n) * dt,
        q=q,
        dq=dq,
        q_meas=q,
        dq_meas=dq,
        q_ref=zero,
        dq_ref=zero,
        ddq_ref=zero,
        tau=zero,
        tau_cmd=zero,
        step_time=np.zeros(n),
        signals={"nu": nu},
        signal_units={"nu": "rad/s^2"},
    ).write(path)


def test_build_tube_from_a_trial(tmp_path, tuned):
    mpc, tube = tuned[0], tmp_path / "tube.h5"
    small, large = tmp_path / "small.h5", tmp_path / "large.h5"
    _trial_file(small, (1e-6, 1e-3))
    _trial_file(large, (1e-6, 1.0))
    result = marse("build-tube", small, "--mpc", mpc, "--out", tube, "--json")
    assert result.returncode == 0, result.stderr
    saved = read_artifact(tube, "marse.tube/1")
    tuned = read_artifact(mpc, "marse.mpc/1")
    assert np.all(saved.data["v_hi"] < tuned.data["nu_max"]) and np.all(saved.data["v_hi"] > 0)
    assert json.loads(result.stdout)["samples"] == 399
    assert_one_line_error(
        marse("build-tube", large, "--mpc", mpc, "--out", tmp_path / "t2.h5"),
        "the tube is larger than the constraint sets",
    )
    assert not (tmp_path / "t2.h5").exists()
