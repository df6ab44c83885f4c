"""The supervisor: faulty controllers and sensors end in a logged protective stop that brings
every joint under 1°/s within the stop time, never past a torque or position limit; a bad
reference is clamped before the trial; without the supervisor the same faults break limits."""

import numpy as np
import pytest

from marsecli.control.controllers import make_controller
from marsecli.control.fixed_time import REAL_TIME
from marsecli.robot.arm import ets_marse
from marsecli.robot.model import build_model
from marsecli.safety.supervisor import SafetySettings, Supervisor, safe_reference
from marsecli.sim.plant import Plant, PlantSettings
from marsecli.sim.references import make_reference
from marsecli.sim.trial import run_trial

ARM = ets_marse()


class Faulty:
    """A working controller whose torque a fault replaces from ``start`` on (a test double of a
    failing controller: NaN, or a runaway torque on one joint)."""

    def __init__(self, inner, start: int, fault: str) -> None:
        self.inner, self.start, self.fault = inner, start, fault

    def reset(self, steps: int) -> None:
        self.inner.reset(steps)

    def signals(self, steps):
        return self.inner.signals(steps)

    def step(self, k, q, dq):
        tau = self.inner.step(k, q, dq)
        if k >= self.start and self.fault == "nan":
            return np.full(7, np.nan)
        if k >= self.start and self.fault == "runaway":
            tau = tau.copy()
            tau[1] = 2 * ARM.torque_max[1]  # shoulder flexion driven towards its upper limit
        return tau


@pytest.fixture(scope="module")
def setting(arm):
    model = build_model(arm)
    return model, make_reference(arm, "elbow-flexion")


def _trial(arm, setting, fault, supervised, steps=3000, start=800):
    model, reference = setting
    law = Faulty(
        make_controller("fxt-sta-ppc", model, reference, fixed_time=REAL_TIME), start, fault
    )
    if supervised:
        law = Supervisor(law, model, arm, reference, "exercise", SafetySettings())
    plant = Plant(model, PlantSettings(), arm.torque_min, arm.torque_max)
    return law, run_trial(law, plant, reference, reference.q[0], steps, reference.dq[0])


@pytest.mark.parametrize("fault", ["nan", "runaway"])
def test_a_faulty_controller_ends_in_a_logged_protective_stop(arm, setting, fault):
    law, log = _trial(arm, setting, fault, supervised=True)
    codes = [code for _, code, _, _ in law.events]
    assert law.stop_at is not None and law.stop_at >= 0.8
    assert "stop-complete" in codes
    stopped = next(e for e in law.events if e[1] == "stop-complete")
    assert stopped[3] <= SafetySettings().stop_time_s  # under 1 deg/s within the stop time
    after = log.t >= stopped[0]
    assert np.abs(log.dq[after]).max() < np.radians(2.0)  # and held there
    assert np.all(np.isfinite(log.tau_cmd))
    assert np.all(log.tau_cmd >= arm.torque_min) and np.all(log.tau_cmd <= arm.torque_max)
    box = arm.limits("exercise")
    assert np.all(log.q >= box.lower) and np.all(log.q <= box.upper)
    mode = log.signals["supervisor_mode"][:, 0]
    assert mode[0] == 0 and mode[-1] == 2


def test_without_the_supervisor_the_runaway_breaks_the_limits(arm, setting):
    _, log = _trial(arm, setting, "runaway", supervised=False)
    box = arm.limits("exercise")
    beyond = (log.q < box.lower) | (log.q > box.upper) | (np.abs(log.dq) > arm.velocity_max)
    assert beyond.any()  # so the supervised run above shows what the supervisor prevents


def test_a_frozen_sensor_is_stale(arm, setting):
    model, reference = setting

    class Frozen(Plant):
        def measure(self):
            q, dq = super().measure()
            if self.t > 1.0:
                if not hasattr(self, "frozen"):
                    self.frozen = (q, dq)
                return self.frozen[0].copy(), self.frozen[1].copy()
            return q, dq

    inner = make_controller("fxt-sta-ppc", model, reference, fixed_time=REAL_TIME)
    law = Supervisor(inner, model, arm, reference, "exercise", SafetySettings())
    plant = Frozen(model, PlantSettings(), arm.torque_min, arm.torque_max)
    run_trial(law, plant, reference, reference.q[0], 2500, reference.dq[0])
    stale = [e for e in law.events if e[1] == "stale"]
    assert stale and 1.0 < stale[0][0] < 1.0 + 0.02


def test_the_reference_is_clamped_and_rate_limited(arm, setting):
    _, reference = setting
    box = arm.limits("exercise")
    bad = reference.q.copy()
    bad[1000:, 0] = box.upper[0] + 0.2  # a jump past joint 1's limit
    from marsecli.control.base import Reference

    safe, events = safe_reference(
        arm,
        Reference(bad, reference.dq, reference.ddq, reference.dt),
        "exercise",
        SafetySettings(),
    )
    margin = np.radians(SafetySettings().position_margin_deg)
    assert safe.q[:, 0].max() <= box.upper[0] - margin + 1e-12
    assert (
        np.abs(np.diff(safe.q, axis=0)).max() <= 0.8 * max(arm.velocity_max) * reference.dt + 1e-12
    )
    assert [(code, joint) for _, code, joint, _ in events] == [("reference-clamped", 0)]
    same, none = safe_reference(arm, reference, "exercise", SafetySettings())
    assert same is reference and none == []
