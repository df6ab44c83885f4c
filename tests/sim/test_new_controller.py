"""Adding a controller is one module and one catalogue entry (docs/architecture.md, "Adding a
controller"): a PD law written here and registered by a fixture runs through ``simulate`` (the
stage and the command line), ``evaluate``, a ``sweep`` and the report with no other edit."""

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest
from numpy.typing import NDArray
from typer.testing import CliRunner

from marsecli.cli.app import app
from marsecli.control import catalogue
from marsecli.control.base import FeedbackLinearisation, Reference, SignalLog
from marsecli.control.catalogue import ControllerBuild, ControllerEntry, ControllerRoles
from marsecli.control.protocol import Controller, WithoutSolver
from marsecli.io.contracts import TRIAL
from marsecli.io.results import write_json
from marsecli.stages.evaluate import evaluate
from marsecli.stages.report import build_report
from marsecli.stages.sweep import run_sweep
from marsecli.stages.trial_request import TrialRequest
from marsecli.stages.trials import simulate

NAME = "pd-test"


# ---- the new controller's module: its settings, its law and its builder ----------------------
@dataclass(frozen=True)
class PdGains:
    """Proportional (1/s²) and derivative (1/s) gains of every joint."""

    kp: float = 400.0
    kd: float = 40.0


@dataclass
class PdLaw(SignalLog, WithoutSolver, Controller):
    """Γ = M₀ν + h₀ with ν = q̈_d − kp e − kd ė, held within the torque limits; logs ν."""

    model: pin.Model
    gains: PdGains
    reference: Reference
    torque_limits: tuple[NDArray, NDArray] | None = None

    names = ("nu",)
    funnel_exits = 0

    def __post_init__(self) -> None:
        self.fl = FeedbackLinearisation(self.model)

    def reset(self, steps: int) -> None:
        self._record(steps)

    def step(self, k: int, q: NDArray, dq: NDArray) -> NDArray:
        q_d, dq_d, ddq_d = self.reference.at(k)
        nu = ddq_d - self.gains.kp * (q - q_d) - self.gains.kd * (dq - dq_d)
        self.log[k, 0] = nu
        tau = self.fl.torque(q, dq, nu)
        if self.torque_limits is not None:
            tau = np.clip(tau, *self.torque_limits)
        return tau


def _build(entry: ControllerEntry, build: ControllerBuild) -> Controller:
    return PdLaw(build.model, entry.settings, build.reference, build.limits)


PD = ControllerEntry(
    NAME, "pd", "a PD law (a test's)", PdGains(), _build, {"nu": "rad/s^2"}, ControllerRoles("PD")
)


# ---- the test ------------------------------------------------------------------------------
@pytest.fixture
def registered():
    catalogue.register(PD)
    yield PD
    catalogue.unregister(NAME)


def test_a_registered_pd_controller_runs_through_every_stage(arm, tmp_path, registered):
    trial = tmp_path / "trials" / f"{NAME}.h5"
    trial.parent.mkdir()
    simulate(arm, trial, TrialRequest(NAME, "elbow-flexion", duration=0.3))
    written = TRIAL.read(trial)
    assert written.attrs["controller"] == NAME
    assert written.units["signals/nu"] == "rad/s^2"  # the units its entry declares
    # the command line takes the registered name (its choices are the catalogue's at run time)
    by_cli = tmp_path / "cli.h5"
    given = ["--controller", NAME, "--trajectory", "elbow-flexion", "--duration", "0.3"]
    ran = CliRunner().invoke(app, ["simulate", *given, "--out", str(by_cli)])
    assert ran.exit_code == 0, ran.output

    result = evaluate(arm, [trial, by_cli])
    rows = list(result["trials"].values())
    assert [r["controller"] for r in rows] == [NAME, NAME]
    assert rows[0]["mean_rms_rad"] == rows[1]["mean_rms_rad"] < 1e-2  # it tracks
    evaluation = tmp_path / "evaluation.json"
    write_json(evaluation, result)

    table = tmp_path / "sweep" / "sweep.h5"
    summary = run_sweep(
        arm,
        table,
        controllers=[NAME],
        trajectories=["elbow-flexion"],
        subjects=["none"],
        seeds=[0],
        duration=0.3,
        supervised=False,
        scheduler="none",
    )
    assert list(summary["controllers"]) == [NAME]

    report = tmp_path / "report"
    built = build_report(arm, report, ch3=evaluation, sweep=table)
    text = next(report.glob("*.md")).read_text()
    assert NAME in text and built
