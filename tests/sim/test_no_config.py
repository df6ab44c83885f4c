"""A new user's first trial, without ``--config``: every controller knows the plant it runs on
(its estimator and the drive's delay and lag follow the trial's ``[plant]``), so the trial on
elbow flexion with subject-1 meets the drive targets the report checks (``TARGETS``), on the
metrics ``evaluate`` reads (``simulated_metrics`` is them, tests/sim/test_sweep_metrics.py)."""

from dataclasses import replace
from pathlib import Path

import pytest

from marsecli.control import catalogue
from marsecli.control.controllers import ControlSettings
from marsecli.report.drive import TARGETS, drive_figures, torque_span
from marsecli.sim.build import TrialSettings, build_trial, knowing_plant
from marsecli.sim.plant import PlantSettings
from marsecli.sim.references import make_reference
from marsecli.stages.disturbance import train
from marsecli.stages.mpc import tune_mpc
from marsecli.stages.trial_request import TrialRequest
from marsecli.stages.trials import simulate, simulated_metrics

#: The MPC is tuned as the pipeline tunes it (``tune-mpc`` has no defaults); the trials are not.
CONFIG = Path(__file__).parents[2] / "pipelines" / "chapter3.toml"
CONTROLLERS = ("smc", "smc-erl", "mpc", "mpc-ism", "lbmpc-ism", "fxt-sta-ppc")
#: s: long enough for the spectrum above 50 Hz, the slew and the MPC's modes to settle.
SHORT = 2.0


def _request(controller: str, models: tuple[Path, Path | None], duration: float | None):
    mpc, disturbance = models
    return TrialRequest(
        controller,
        "elbow-flexion",
        subject="subject-1",
        mpc=mpc,
        disturbance=disturbance if controller.startswith("lbmpc") else None,
        duration=duration,
    )


@pytest.fixture(scope="module")
def models(arm, tmp_path_factory) -> tuple[Path, Path]:
    """The tuned MPC, and the disturbance model learned on a no-config mpc-ism trial."""
    folder = tmp_path_factory.mktemp("models")
    mpc, trial, disturbance = folder / "mpc.h5", folder / "T1.h5", folder / "disturbance.h5"
    tune_mpc(arm, CONFIG, mpc, repair=True)
    simulate(arm, trial, _request("mpc-ism", (mpc, None), SHORT))
    train(arm, [trial], disturbance, seed=0)
    return mpc, disturbance


def _assert_meets_targets(arm, request: TrialRequest) -> None:
    metrics = simulated_metrics(arm, request)
    figures = drive_figures(metrics, torque_span(arm))
    assert not metrics["diverged"]
    assert figures["hf"] < TARGETS["hf_share"], figures
    assert figures["slew"] <= TARGETS["slew_share"], figures
    if figures["optimal"] is not None:
        assert figures["optimal"] >= TARGETS["optimal"], figures


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_a_short_trial_without_a_config_meets_the_drive_targets(arm, models, controller):
    _assert_meets_targets(arm, _request(controller, models, SHORT))


@pytest.mark.slow
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_the_whole_trial_without_a_config_meets_the_drive_targets(arm, models, controller):
    _assert_meets_targets(arm, _request(controller, models, None))


def test_the_controller_knows_the_plant_it_runs_on_unless_told(arm):
    plant = PlantSettings(delay=2, actuator_lag=0.005)
    assert knowing_plant(ControlSettings(), plant) == ControlSettings(
        reading_delay=2, drive_lag=0.005
    )
    told = ControlSettings(reading_delay=0, drive_lag=0.0)
    assert knowing_plant(told, plant) == told
    reference = make_reference(arm, "elbow-flexion").head(10)
    trial = build_trial(arm, catalogue.entry("smc"), reference, TrialSettings(plant))
    assert trial.settings.control.reading_delay == 2  # what the trial's file records
    assert trial.controller.observer.settings.delay == 2


@pytest.mark.parametrize("controller", ("mpc-ism", "fxt-sta-ppc"))
def test_the_supervisor_leaves_a_fault_free_trial_nearly_alone(arm, models, controller):
    """Supervised (the sweep's default), the whole elbow flexion with subject 1: the drive
    targets hold and the velocity barrier, above the reference's own speed bound, cuts in at
    few steps (at the reference's bound it cut fxt-sta-ppc's command at 144 steps, chattering)."""
    request = replace(_request(controller, models, None), supervised=True)
    _assert_meets_targets(arm, request)
    metrics = simulated_metrics(arm, request)
    assert metrics["protective_stop_s"] is None
    assert metrics["supervisor_events"] < 50, metrics["supervisor_events"]
