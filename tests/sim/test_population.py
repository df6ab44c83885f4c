"""Every controller on a population of adults (issue 32): on the heaviest and the lightest
wearer the population holds, and over 200 random ones (slow), each keeps its own guarantee
unsupervised — no divergence and no limit violated; fxt-sta-ppc inside its funnel; the MPC with
an ISM in its terminal mode, the MPC alone never falling back — and none is beyond 3× its
controller's median RMS; supervised, no step violates a limit. The exercise is chapter 4's
infinity, with its config (the 10 N push, friction, lag, the drive, the observer)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from marsecli.control import catalogue
from marsecli.disturbance.data import disturbance_data
from marsecli.disturbance.model import train_disturbance
from marsecli.human.anthropometry import extreme_subjects
from marsecli.sim.build import build_trial
from marsecli.sim.metrics import trial_metrics
from marsecli.sim.plant import Plant
from marsecli.sim.references import make_reference
from marsecli.sim.trial import run
from marsecli.sim.wearer import add_wearer
from marsecli.stages.mpc import problem_from_config
from marsecli.stages.trial_config import read_config, trial_settings

CONFIG = Path("pipelines/chapter4.toml")
CONTROLLERS = ("smc", "smc-erl", "mpc", "mpc-ism", "lbmpc-ism", "fxt-sta-ppc")
SHORT = 3000  # steps of the fast trials


@pytest.fixture(scope="module")
def exercise(arm):
    return make_reference(arm, "infinity", limits="workspace")


@pytest.fixture(scope="module")
def problem4(arm):
    """The chapter-4 MPC."""
    return problem_from_config(arm, CONFIG, repair=True, limits="workspace")


@pytest.fixture(scope="module")
def learned(arm, exercise, problem4):
    """A GP learned on chapter 4's T1 (mpc-ism, subject-ch45, the first 3 s)."""
    first = _trial(arm, (exercise, problem4, None), "mpc-ism", "subject-ch45", 0, SHORT)[1]
    data = disturbance_data(first.q_meas, first.dq_meas, first.signals["v_mpc"], 1e-3, 2)
    return train_disturbance(data, np.random.default_rng(0))[0]


@pytest.fixture(scope="module")
def setting(request, exercise):
    """What a controller's trial needs, built once and only for the controllers that need it:
    ``setting(name)`` is (reference, MPC problem or None, GP or None)."""

    def of(name: str) -> tuple:
        spec = catalogue.entry(name)
        problem = request.getfixturevalue("problem4") if spec.uses_mpc else None
        gp = request.getfixturevalue("learned") if spec.learned else None
        return exercise, problem, gp

    return of


def _trial(arm, setting, name, subject, seed, steps, supervised=False):
    """The first ``steps`` of the exercise with controller ``name`` on wearer ``subject`` (a
    name, or a :class:`~marsecli.human.anthropometry.Subject` put on the plant), as
    ``marse simulate --config pipelines/chapter4.toml`` builds it: the trial and its log."""
    reference, problem, learned = setting
    cfg, _ = read_config(CONFIG)
    settings, _, _ = trial_settings(
        cfg,
        "infinity",
        subject_given=True,
        seed=seed,
        supervised=supervised,
        discretisation=None,
    )
    spec = catalogue.entry(name)
    trial = build_trial(
        arm,
        spec,
        reference.head(steps),
        settings,
        problem=problem,
        disturbance=learned,
        seed=seed,
        subject=subject if isinstance(subject, str) else None,
    )
    if not isinstance(subject, str):
        true = add_wearer(trial.plant.model, arm, subject)
        plant = Plant(true, settings.plant, arm.torque_min, arm.torque_max)
        trial = dataclasses.replace(trial, plant=plant)
    log, _ = run(trial)
    return trial, log


def _outcome(arm, trial, log) -> dict:
    """What a controller's guarantee is judged on: RMS, violation steps (position, velocity,
    torque), funnel exits, the MPC's shares."""
    series = {name: getattr(log, name) for name in ("t", "q", "dq", "q_ref", "tau", "tau_cmd")}
    metrics = trial_metrics(arm, {**series, "step_time": log.step_time}, "workspace", log.signals)
    return {
        "rms": metrics["mean_rms_rad"],
        "violations": sum(metrics["violations"].values()),
        "exits": int(getattr(trial.controller, "funnel_exits", 0)),
        "mpc": metrics.get("mpc"),
        "diverged": log.diverged,
    }


def _keeps_its_guarantee(name: str, outcome: dict) -> bool:
    """No divergence, no violation and the controller's own promise (module docstring)."""
    ok = not outcome["diverged"] and outcome["violations"] == 0 and outcome["exits"] == 0
    shares = outcome["mpc"]
    if shares is not None:
        ok &= shares["fallback"] == 0.0
        if catalogue.entry(name).ism:
            ok &= shares["optimal"] >= 0.95
    return ok


@pytest.mark.parametrize("which", [0, 1], ids=["heaviest", "lightest"])
@pytest.mark.parametrize("name", CONTROLLERS)
def test_every_controller_keeps_its_guarantee_on_the_extreme_wearers(arm, setting, name, which):
    trial, log = _trial(arm, setting(name), name, extreme_subjects()[which], 0, SHORT)
    outcome = _outcome(arm, trial, log)
    assert _keeps_its_guarantee(name, outcome), outcome
    assert outcome["rms"] < 0.05, outcome


#: The population's seeds: none of them is used by another test.
SEEDS = range(1000, 1200)


def population(arm, setting, seeds=SEEDS, steps=3001) -> dict:
    """Per controller and supervision, the outcomes of the first ``steps`` on random wearers
    ``seeds``, and their median and largest RMS."""
    table = {}
    for name in CONTROLLERS:
        for supervised in (False, True):
            rows = [
                _outcome(arm, *_trial(arm, setting(name), name, "random", s, steps, supervised))
                for s in seeds
            ]
            rms = np.array([r["rms"] for r in rows])
            table[name, supervised] = {
                "rows": rows,
                "median": float(np.median(rms)),
                "max": float(rms.max()),
                "exits": sum(r["exits"] for r in rows),
                "violations": sum(r["violations"] for r in rows),
                "broken": sum(not _keeps_its_guarantee(name, r) for r in rows),
            }
    return table


@pytest.mark.slow
def test_two_hundred_wearers(arm, setting):
    for (name, supervised), row in population(arm, setting).items():
        if supervised:
            assert row["violations"] == 0, (name, row["violations"])
        else:
            assert row["max"] <= 3 * row["median"], (name, row["median"], row["max"])
            assert row["broken"] == 0, (name, row["broken"])
