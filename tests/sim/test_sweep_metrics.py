"""A sweep's task keeps the metrics of its trial without writing it: ``simulated_metrics`` equals
``evaluate`` of the file ``simulate`` writes with the same arguments, value for value."""

from pathlib import Path

import numpy as np
import pytest

from marsecli.stages.evaluate import evaluate
from marsecli.stages.mpc import tune_mpc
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
    assert set(kept) <= set(written)
    timed = [key for key in kept if key.startswith("step_time")]  # the two runs' own clocks
    assert timed
    same = [key for key in kept if key not in timed]
    np.testing.assert_equal({k: kept[k] for k in same}, {k: written[k] for k in same})  # NaN too
    assert kept["mean_rms_rad"] > 0 and "chattering_index" in kept
