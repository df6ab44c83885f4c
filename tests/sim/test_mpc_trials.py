"""Closed-loop MPC trials on the plant with a wearer: the torque command never leaves the limits,
dual-mode and fallback steps are counted, the ISM improves the tracking, and a solver capped
by a fault falls back to the terminal controller while the cap lasts."""

from pathlib import Path

import numpy as np
import pytest

from marsecli.control import catalogue
from marsecli.control.catalogue import make_controller
from marsecli.control.protocol import MpcStatus
from marsecli.errors import InputError
from marsecli.robot.model import build_model
from marsecli.sim.build import TrialSettings, build_trial
from marsecli.sim.faults import Fault, SolverCap
from marsecli.sim.plant import Plant, PlantSettings
from marsecli.sim.references import make_reference
from marsecli.sim.trial import run, run_trial
from marsecli.stages.mpc import problem_from_config

CONFIG = Path(__file__).parents[2] / "pipelines" / "chapter3.toml"


@pytest.fixture(scope="module")
def problem(arm):
    return problem_from_config(arm, CONFIG, repair=True)


def _trial(arm, problem, name, steps=1500):
    settings = PlantSettings(
        coulomb=(1.0, 1.0, 0.8, 0.8, 0.3, 0.2, 0.2), wearer_force=10.0, actuator_lag=0.003
    )
    reference = make_reference(arm, "pick-and-place").head(steps)
    spec = catalogue.entry(name)
    trial = build_trial(
        arm, spec, reference, TrialSettings(settings), problem=problem, subject="subject-3"
    )
    return trial.controller, run(trial)[0]


@pytest.mark.parametrize("name", ["mpc", "mpc-ism"])
def test_mpc_commands_stay_within_the_torque_limits(arm, problem, name):
    law, log = _trial(arm, problem, name)
    assert not log.diverged
    assert np.all(log.tau_cmd <= np.asarray(arm.torque_max))
    assert np.all(log.tau_cmd >= np.asarray(arm.torque_min))
    status = log.signals["mpc_status"][:, 0]
    assert set(np.unique(status)) <= {int(s) for s in MpcStatus}
    assert (status == 1).sum() == law.relaxed and (status == 2).sum() == law.fallbacks
    box = arm.limits("exercise")
    assert np.all((log.q >= box.lower) & (log.q <= box.upper))
    assert np.all(np.abs(log.dq) <= np.asarray(arm.velocity_max))


def test_the_ism_improves_on_the_mpc_alone(arm, problem):
    rms = {}
    for name in ("mpc", "mpc-ism"):
        _, log = _trial(arm, problem, name)
        rms[name] = np.sqrt(np.mean((log.q - log.q_ref) ** 2))
    assert rms["mpc-ism"] < rms["mpc"]


def test_a_capped_solver_falls_back_while_the_cap_lasts(arm, problem):
    nominal = build_model(arm)
    reference = make_reference(arm, "pick-and-place")
    law = make_controller("mpc", nominal, reference, problem, (arm.torque_min, arm.torque_max))
    capped = SolverCap(law, (Fault("solver-cap", 0, 0.2, 0.1, 0.0),), reference.dt)
    plant = Plant(nominal, PlantSettings(), arm.torque_min, arm.torque_max)
    log = run_trial(capped, plant, reference, reference.q[0], 400)
    status = log.signals["mpc_status"][:, 0]
    assert np.all(status[200:300] == 2) and law.fallbacks == 100  # no pivots: every solve fails
    assert np.all(status[:200] == 0) and law.mpc.cap is None
    solved = np.all(status[300:] < 2) and capped.mpc_status < MpcStatus.FALLBACK
    assert solved  # solved again (relaxed, if outside)
    with pytest.raises(InputError, match="MPC controller"):
        SolverCap(make_controller("smc", nominal, reference), capped.caps, reference.dt)
