"""A sweep's task keeps the metrics of its trial without writing it: ``simulated_metrics`` equals
``evaluate`` of the file ``simulate`` writes with the same arguments, value for value."""

from pathlib import Path

import numpy as np
import pytest

from marsecli.stages.evaluate import evaluate
from marsecli.stages.mpc import tune_mpc
from marsecli.stages.sweep import run_sweep
from marsecli.stages.sweep_summary import logarithmic
from marsecli.stages.sweep_worker import WorkerState
from marsecli.stages.trial_request import TrialRequest
from marsecli.stages.trials import simulate, simulated_metrics

CONFIG = Path(__file__).parents[2] / "pipelines" / "chapter3.toml"


@pytest.fixture(scope="module")
def mpc(arm, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("mpc") / "mpc.h5"
    tune_mpc(arm, CONFIG, out, repair=True)
    return out


@pytest.mark.parametrize(
    ("controller", "subject", "seed"),
    [("mpc-ism", "random", 4), ("smc-erl", None, 0), ("fxt-sta-ppc", "subject-1", 2)],
)
def test_in_memory_metrics_are_those_of_the_written_trial(
    arm, mpc, tmp_path, controller, subject, seed
):
    request = TrialRequest(
        controller=controller,
        trajectory="elbow-flexion",
        subject=subject,
        config=CONFIG,
        seed=seed,
        mpc=mpc,
        duration=0.4,
    )
    path = tmp_path / "trial.h5"
    simulate(arm, path, request)
    written = evaluate(arm, [path])["trials"][str(path)]
    kept = simulated_metrics(arm, request)
    supervisor = {"supervisor_events", "protective_stop_s"}  # the sweep's, from the run itself
    assert kept["supervisor_events"] == 0 and kept["protective_stop_s"] is None
    kept = {k: v for k, v in kept.items() if k not in supervisor}
    assert set(kept) <= set(written)
    timed = [key for key in kept if key.startswith("step_time")]  # the two runs' own clocks
    assert timed
    same = [key for key in kept if key not in timed]
    np.testing.assert_equal({k: kept[k] for k in same}, {k: written[k] for k in same})  # NaN too
    assert kept["mean_rms_rad"] > 0 and "chattering_index" in kept


def test_a_sweep_worker_builds_its_mpc_once_and_its_tasks_run_as_simulate_does(arm, mpc, tmp_path):
    """Issue 32, Build 6: the MPC built once per worker (counted), each task given a copy as
    built, so every row is the trial `marse simulate` runs with an MPC of its own."""
    state = WorkerState()
    requests = [
        TrialRequest("mpc-ism", "elbow-flexion", "random", CONFIG, seed, mpc=mpc, duration=0.3)
        for seed in (0, 1, 2)
    ]
    shared = [state.metrics(arm, request) for request in requests]
    assert state.mpc_builds == 1
    own = [simulated_metrics(arm, request) for request in requests]
    assert [m["mean_rms_rad"] for m in shared] == [m["mean_rms_rad"] for m in own]
    summary = run_sweep(
        arm,
        tmp_path / "sweep.h5",
        controllers=["mpc-ism", "smc-erl"],
        trajectories=["elbow-flexion"],
        subjects=["random"],
        seeds=[0, 1, 2],
        config=CONFIG,
        mpc=mpc,
        duration=0.3,
        scheduler="none",
    )
    assert summary["throughput"]["mpc_builds_here"] == 1  # three mpc-ism tasks


def test_the_sweep_box_plot_goes_logarithmic_when_controllers_are_decades_apart():
    """A controller the supervisor stops (mean RMS 0.27 rad) beside ones at 1e-3 rad: on a
    linear axis the good ones' boxes are a line at zero."""
    good, stopped = np.full(5, 1.2e-3), np.full(5, 0.27)
    assert logarithmic([good, stopped])
    assert not logarithmic([good, 3 * good])
    assert not logarithmic([good, np.array([0.0, 0.3])])  # a zero has no logarithm
    assert not logarithmic([good, np.array([np.nan])])
