"""Learning from trial to trial in simulation (chapter 4): with nothing to learn the model
learns ≈ 0 and lbmpc-ism tracks as mpc-ism; with the wearer pushing, learning helps."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

from marsecli.control import catalogue
from marsecli.control.controllers import ISM_GAINS_CH4, ControlSettings
from marsecli.disturbance.data import DisturbanceData, disturbance_data
from marsecli.disturbance.model import train_disturbance
from marsecli.sim.build import TrialSettings, build_trial
from marsecli.sim.plant import PlantSettings
from marsecli.sim.references import make_reference
from marsecli.sim.trial import run
from marsecli.stages.mpc import problem_from_config

CONFIG = Path("pipelines/chapter4.toml")
IDEAL = PlantSettings.ideal()  # the plant as the nominal model sees it
# its exact readings taken as they come: nothing for an observer to estimate
EXACT = ControlSettings(velocity="encoder")
# the chains on the trial plant (its delay and lag) run the controllers as chapter 4 configures
# them: the velocity observer and the implicit step to the command's effect
CONTROL = ControlSettings(**tomllib.loads(CONFIG.read_text())["control"])


@pytest.fixture(scope="module")
def setting(arm):
    problem = problem_from_config(arm, CONFIG, repair=True, limits="workspace")
    return make_reference(arm, "infinity"), problem


def _trial(arm, setting, name, subject, settings, steps, model=None, control=None):
    """The first ``steps`` of the exercise with ``name`` on the plant of ``settings``, with the
    ``subject``'s arm (None: none), as ``marse simulate`` builds and runs it."""
    reference, problem = setting
    trial = build_trial(
        arm,
        catalogue.entry(name),
        reference.head(steps),
        TrialSettings(settings, control or EXACT, ISM_GAINS_CH4),
        problem=problem,
        disturbance=model,
        subject=subject,
    )
    log, _ = run(trial)
    data = disturbance_data(log.q_meas, log.dq_meas, log.signals["v_mpc"], 1e-3, settings.delay + 1)
    return log, data


def test_with_nothing_to_learn_the_model_learns_zero(arm, setting):
    log1, data = _trial(arm, setting, "mpc-ism", None, IDEAL, 3000)
    model, _ = train_disturbance(data, np.random.default_rng(0))
    learned = np.sqrt(np.mean(model.predict(data.zeta)[:, 7:] ** 2, 0))
    # What is left is the ISM's own chattering (its reaching law escalates at 1 kHz), smoothed:
    # under 0.1 rad/s², against several rad/s² with the wearer (the test below).
    assert learned.max() < 0.1, learned
    log2, _ = _trial(arm, setting, "lbmpc-ism", None, IDEAL, 3000, model)
    rms1 = np.sqrt(np.mean((log1.q - log1.q_ref) ** 2))
    rms2 = np.sqrt(np.mean((log2.q - log2.q_ref) ** 2))
    assert rms2 == pytest.approx(rms1, rel=0.01)


def _chain(arm, setting, steps, trials, first="mpc", learner="lbmpc"):
    """Logs of T1 (``first``), T2, … (``learner``, learned on all earlier trials), and the RMS
    per velocity output of the first learned model over T1's data."""
    pushing = PlantSettings(wearer_force=10.0)
    logs, datas, learned = [], [], None
    for _ in range(trials):
        model = None
        if datas:
            model, _ = train_disturbance(
                DisturbanceData.concatenate(datas), np.random.default_rng(0)
            )
            if learned is None:
                learned = np.sqrt(np.mean(model.predict(datas[0].zeta)[:, 7:] ** 2, 0))
        name = learner if model else first
        log, data = _trial(arm, setting, name, "subject-ch45", pushing, steps, model, CONTROL)
        logs.append(log), datas.append(data)
    return logs, learned


def _rms(log) -> float:
    return float(np.sqrt(np.mean((log.q - log.q_ref) ** 2, 0)).mean())


def _violations(arm, log) -> int:
    box = arm.limits("workspace")
    position = (log.q < box.lower) | (log.q > box.upper)
    return int(np.sum(position | (np.abs(log.dq) > np.asarray(arm.velocity_max))))


def test_a_learned_model_improves_the_mpc_short(arm, setting):
    """4 s of the infinity exercise: with the MPC alone, T2 (lbmpc, learned on T1) tracks
    better than T1, its model having learned a disturbance of over 1 rad/s² (RMS)."""
    logs, learned = _chain(arm, setting, 4000, 2)
    assert _rms(logs[1]) < _rms(logs[0])
    assert learned.max() > 1.0, learned


def test_the_learned_mpc_with_ism_keeps_every_limit_short(arm, setting):
    """With the ISM the disturbance is rejected before it can be learned; the learned
    controller then tracks as T1 did (within 10 %), without a limit violation."""
    logs, _ = _chain(arm, setting, 4000, 2, "mpc-ism", "lbmpc-ism")
    assert _rms(logs[1]) == pytest.approx(_rms(logs[0]), rel=0.1)
    assert [_violations(arm, g) for g in logs] == [0, 0]


@pytest.mark.slow
def test_learning_chains_on_the_whole_exercise(arm, setting):
    """16 s, three trials: learning improves the MPC alone from T1 to T2 and never makes it worse
    after; with the ISM every trial keeps every limit and stays within 10 % of T1."""
    plain, _ = _chain(arm, setting, 16001, 3)
    rms = [_rms(g) for g in plain]
    assert rms[1] < 0.95 * rms[0] and rms[2] <= rms[1] * 1.02, rms
    ism, _ = _chain(arm, setting, 16001, 3, "mpc-ism", "lbmpc-ism")
    assert [_violations(arm, g) for g in ism] == [0, 0, 0]
    assert all(_rms(g) == pytest.approx(_rms(ism[0]), rel=0.1) for g in ism)
