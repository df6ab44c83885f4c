"""The supervisor: faulty controllers and sensors end in a logged protective stop that brings
every joint under 1°/s within the stop time, never past a torque or position limit; a bad
reference is clamped and caught up before the trial; the observer measures an injected torque;
a drop-out is seen from the packet counter; the velocity barrier holds a runaway joint; without
the supervisor the same faults break limits."""

import numpy as np
import pytest

from marsecli.control import catalogue
from marsecli.control.catalogue import make_controller
from marsecli.control.controllers import ControlSettings
from marsecli.control.fixed_time import REAL_TIME
from marsecli.control.protocol import ControlLoop
from marsecli.errors import InputError
from marsecli.robot.arm import ets_marse
from marsecli.robot.model import build_model
from marsecli.safety.modes import Mode
from marsecli.safety.supervisor import SafetySettings, Supervisor, safe_reference
from marsecli.sim.build import TrialSettings, build_trial
from marsecli.sim.faults import Fault, parse_faults
from marsecli.sim.plant import Plant, PlantSettings
from marsecli.sim.references import default_limits, make_reference
from marsecli.sim.trial import run, run_trial

ARM = ets_marse()


class Faulty(ControlLoop):
    """A working controller whose torque a fault replaces from ``start`` on (a test double of a
    failing controller: NaN, or a runaway torque on one joint)."""

    def __init__(self, inner, start: int, fault: str) -> None:
        self.inner, self.start, self.fault = inner, start, fault

    def reset(self, steps: int) -> None:
        self.inner.reset(steps)

    def signals(self, steps):
        return self.inner.signals(steps)

    @property
    def mpc_status(self):
        return self.inner.mpc_status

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


def _supervised(arm, model, reference, faults, steps, controller=None, settings=None):
    """A supervised trial on the default plant with ``faults``, the supervisor reading the
    plant's packet counter."""
    plant = Plant(model, PlantSettings(), arm.torque_min, arm.torque_max, faults=faults)
    inner = controller or make_controller("fxt-sta-ppc", model, reference, fixed_time=REAL_TIME)
    law = Supervisor(
        inner,
        model,
        arm,
        reference,
        "exercise",
        settings or SafetySettings(),
        sequence=lambda: plant.sequence,
    )
    return law, run_trial(law, plant, reference, reference.q[0], steps, reference.dq[0])


def test_the_observer_sees_an_external_torque(arm, setting):
    """The momentum observer's residual against the torque injected (a spasm below the stop
    threshold, so the controller keeps the arm): a second, independent account of it."""
    model, reference = setting
    law, log = _supervised(arm, model, reference, (Fault("spasm", 3, 1.0, 0.4, 6.0),), 1600)
    residual = log.signals["residual"][:, 3]
    before = residual[900:1000].mean()
    during = residual[1200:1400].mean() - before
    assert abs(during - 6.0) < 1.0 and abs(residual[1500:].mean() - before) < 1.0
    assert law.stop_at is None  # 6 N m is a third of the elbow's drive: no stop


def test_a_spasm_is_logged_and_braked(arm, setting):
    model, reference = setting
    law, log = _supervised(arm, model, reference, (Fault("spasm", 3, 1.0, 0.3, 12.0),), 2000)
    first = next(e for e in law.events if e[1] == "external-torque")
    assert first[2] == 3 and 1.0 < first[0] < 1.06
    assert ("brake", 3) in [(code, joint) for _, code, joint, _ in law.events]
    assert log.signals["brakes"][-1].all() and log.signals["supervisor_mode"][-1, 0] == 2


def test_a_dropout_is_seen_at_once_and_the_stop_waits_for_readings(arm, setting):
    model, reference = setting
    law, log = _supervised(arm, model, reference, (Fault("dropout", 0, 1.0, 0.5, 0.0),), 2500)
    dropout = next(e for e in law.events if e[1] == "dropout")
    assert 1.0 < dropout[0] <= 1.0 + 0.006  # a few periods, not the frozen-sensor count
    done = next(e for e in law.events if e[1] == "stop-complete")
    assert done[0] >= 1.5  # not before fresh readings say the arm is still
    braked = [e[0] for e in law.events if e[1] == "brake"]
    assert len(braked) == 7 and max(braked) <= dropout[0] + 0.21  # blind: the brakes took over
    assert np.abs(log.dq[log.t > dropout[0] + SafetySettings().stop_time_s]).max() < np.radians(1)


def test_the_velocity_barrier_keeps_a_runaway_wrist_inside_its_limit(arm, setting):
    model, reference = setting

    class Runaway(Faulty):
        def step(self, k, q, dq):
            tau = self.inner.step(k, q, dq).copy()
            tau[5] = arm.torque_max[5]  # the wrist driven flat out
            return tau

    inner = Runaway(make_controller("fxt-sta-ppc", model, reference, fixed_time=REAL_TIME), 0, "")
    law, log = _supervised(arm, model, reference, (), 1500, controller=inner)
    assert np.abs(log.dq).max(0)[5] <= arm.velocity_max[5]
    assert "velocity-limited" in [code for _, code, _, _ in law.events]


def test_a_jump_in_the_reference_is_caught_up_without_overshoot(arm, setting):
    _, reference = setting
    bad = reference.q.copy()
    bad[1000:, 0] += 0.3  # the shoulder's reference jumps by 0.3 rad
    from marsecli.control.base import Reference

    dq = np.gradient(bad, reference.dt, axis=0)
    safe, events = safe_reference(
        arm,
        Reference(bad, dq, np.gradient(dq, reference.dt, axis=0), reference.dt),
        "exercise",
        SafetySettings(),
    )
    settings = SafetySettings()
    velocity = np.diff(safe.q[:, 0]) / reference.dt
    accel = np.diff(velocity) / reference.dt
    assert np.abs(velocity).max() <= settings.reference_velocity_share * arm.velocity_max[0] + 1e-9
    assert np.abs(accel).max() <= settings.reference_acceleration + 1e-6
    gap = bad[:, 0] - safe.q[:, 0]
    assert gap.min() > -1e-3 and np.abs(gap[2000:]).max() < 1e-6  # caught up from below
    assert ("reference-rate-limited", 0) in [(code, joint) for _, code, joint, _ in events]


class Chattering(Faulty):
    """A working controller with ±8 N m added on the elbow, alternating every step from
    ``start`` on: 16 N m jumps, beyond the drive's slew (10 % of 35 N m per ms)."""

    def step(self, k, q, dq):
        tau = self.inner.step(k, q, dq).copy()
        if k >= self.start:
            tau[3] += 8.0 if k % 2 else -8.0
        return tau


@pytest.mark.parametrize("share", [0.1, 0.0])
def test_the_command_stays_within_the_drive_slew(arm, setting, share):
    """Every command, from the drives' zero torque at the start on, changes by at most the
    drive's slew in a period; the cut is logged, the controller's request kept as a signal;
    a share of 0 leaves the jumps through."""
    model, reference = setting
    inner = Chattering(
        make_controller("fxt-sta-ppc", model, reference, fixed_time=REAL_TIME), 300, ""
    )
    law, log = _supervised(
        arm, model, reference, (), 600, inner, SafetySettings(torque_slew_share=share)
    )
    steps = np.abs(np.diff(np.vstack([np.zeros(7), log.tau_cmd]), axis=0))
    span = np.asarray(arm.torque_max) - np.asarray(arm.torque_min)
    request = log.signals["tau_request"]
    cut = [(code, joint) for _, code, joint, _ in law.events if code == "torque-slew-limited"]
    assert law.stop_at is None
    if share:
        assert np.all(steps <= share * span + 1e-9)
        assert ("torque-slew-limited", 3) in cut
        assert np.median(np.abs(np.diff(request[300:, 3]))) > 15.0  # the request still jumps
    else:
        assert steps[300:, 3].max() > 15.0 and not cut
        np.testing.assert_allclose(request, log.tau_cmd)  # nothing else cut it


def test_the_slew_share_is_checked():
    with pytest.raises(InputError, match="torque_slew_share"):
        SafetySettings(torque_slew_share=-1.0)


#: The controllers' state before their defaults knew the plant (issue 32): the encoder's readings.
THEN = ControlSettings(velocity="encoder", reading_delay=0, drive_lag=0.0)


def test_the_mode_sequence_of_a_spasm_trial_is_unchanged(arm):
    """An elbow spasm of 12 N m at 0.5 s under smc-erl, as `marse simulate --supervisor` builds
    it: the supervisor runs, stops when the observer sees the push and holds once the arm is
    still, at the steps the supervisor took before it was split into its parts (533, 683),
    with the barrier where it was then (80 % of the velocity limit, 200 s⁻¹)."""
    limits = default_limits("elbow-flexion")
    slew = PlantSettings().torque_slew_share
    safety = SafetySettings(torque_slew_share=slew, barrier_share=0.8, barrier_rate=200.0)
    trial = build_trial(
        arm,
        catalogue.entry("smc-erl"),
        make_reference(arm, "elbow-flexion", limits=limits).head(1501),
        TrialSettings(control=THEN, safety=safety, limits=limits),
        faults=parse_faults("spasm:4:0.5:0.3:12"),
    )
    log, events = run(trial)
    mode = log.signals["supervisor_mode"][:, 0]
    changes = np.flatnonzero(np.diff(mode)) + 1
    assert changes.tolist() == [533, 683]
    assert [Mode(m) for m in mode[[0, *changes]]] == [Mode.RUN, Mode.STOP, Mode.HOLD]
    assert trial.supervisor.stop_at == pytest.approx(0.533)
    at_stop = [(code, joint) for t, code, joint, _ in events if t == trial.supervisor.stop_at]
    assert ("external-torque", 3) in at_stop and ("brake", 3) in at_stop  # the elbow, braked
    complete = [t for t, code, _, _ in events if code == "stop-complete"]
    assert complete == [pytest.approx(0.683)] and events == sorted(events)
