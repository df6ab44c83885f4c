"""The therapy loop live: LSL streams in (two armbands for the mirror loop, §5.3; an LSL-Kinect
skeleton for the swivel-GP loop, §3), the exoskeleton's controller on the simulated plant at
1 kHz in real time, its reference and state out as LSL streams (:data:`REFERENCE`,
:data:`STATE`), the session recorded.

Two processes: the **planner** (:mod:`marsecli.live.planner`) reads the streams through its
feed and writes the reference rows into shared memory; the **loop** ticks at 1 kHz
(:class:`~marsecli.live.ticker.Ticker`, which defines its deadline misses) from ``margin_s``
after the reference's first row, kept free of what makes a tick late (:func:`_realtime`): on a
core of its own, the planner on the others
(:func:`~marsecli.live.ticker.keep_off_loop_core`; not ``marse replay``: on a loaded machine one
core for it, the planner and the rest stalls the streams), under the FIFO real-time policy
(else a nice of −10, else as it was: the summary says which), the collector frozen and paused.
Each tick: the plant's reading, the supervised controller's step
(:class:`~marsecli.safety.supervisor.Supervisor`), the plant's step, and every ``chunk`` ticks
the outlets. The reference trails the streams by the feed's delay (the mirror's
:func:`~marsecli.live.mirror_stream.delay_s`, 1.21 s; a Kinect frame period) plus the margin.
Before the first tick the same controller, supervisor and plant run a few steps on copies
(:func:`_warm_up`: Numba compiles on a first call).

Faults, handled as the supervisor handles their offline kinds:

* the reference runs dry (the streams are late): it holds its last row, as under a Myo gap
  (``myo-gap`` of :mod:`marsecli.sim.faults`), and the late rows take over when they come;
* dry for longer than ``dry_s`` (0.2 s, the longest orientation gap the offline loop bridges,
  :data:`~marsecli.ingest.myo.MAX_ORIENTATION_GAP_S`), a stream gone or stalled
  (:meth:`~marsecli.live.planner.Feed.fault`), or the feed refusing a pose (no feasible
  swivel angle): a **protective stop**. The stream fault reaches the supervisor as the
  drop-out it knows: the packet counter it watches stops until it has latched its stop (its
  ``dropout`` event), then counts on, and the stop runs on the arm's readings. The session ends
  ``hold_s`` after the arm rests on its brakes;
* a stream gone or stalled once the streams are open but before the reference's first row (a
  Kinect whose frames all lack a feasible swivel angle gives none): the session ends in a
  protective stop at 0 s before its first tick, the arm never driven, its log the feed's so far.
"""

import contextlib
import dataclasses
import gc
import multiprocessing
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.control import catalogue
from marsecli.control.base import Reference
from marsecli.control.catalogue import make_controller
from marsecli.control.controllers import ControlSettings
from marsecli.control.fixed_time import SIMULATION
from marsecli.errors import InputError
from marsecli.ingest.myo import MAX_ORIENTATION_GAP_S
from marsecli.live.lsl import StreamSpec, outlet
from marsecli.live.operator import REFRESH_TICKS, Operator
from marsecli.live.planner import (
    PlannerJob,
    SharedReference,
    Source,
    fault_word,
    finished,
    plan,
    started,
)
from marsecli.live.ticker import Ticker, keep_off_loop_core
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.model import build_model
from marsecli.safety.supervisor import SafetySettings, Supervisor
from marsecli.sim.build import knowing_plant
from marsecli.sim.plant import Plant, PlantSettings
from marsecli.sim.wearer import with_inertias

__all__ = ["LIVE_LIMITS", "LiveLog", "LiveSettings", "run_live"]

#: The joint limits a live session's reference and supervisor keep to.
LIVE_LIMITS = "exercise"
REFERENCE = StreamSpec("marse-reference", "Position", N_JOINTS, 1000.0)
STATE = StreamSpec("marse-state", "Position", 2 * N_JOINTS, 1000.0)


@dataclass(frozen=True)
class LiveSettings:
    """The session's length (s; None: until a stream stops, at most ``longest_s``), the margin
    before the first tick, the dry spell and hold of the module docstring, the outlets'
    chunk (ticks) and how long to wait for the first reference row (s)."""

    duration: float | None = None
    margin_s: float = 0.1
    dry_s: float = MAX_ORIENTATION_GAP_S
    hold_s: float = 0.5
    chunk: int = 10
    longest_s: float = 300.0
    start_timeout_s: float = 60.0


@dataclass(frozen=True)
class LiveLog:
    """Per tick: reference (q, q̇), true and measured joints, commanded torque, whether the
    reference was held (dry), supervisor mode; the supervisor's events; what ended the
    session; the schedule's summary; the feed's summary and the recording's files."""

    q_ref: NDArray
    dq_ref: NDArray
    q: NDArray
    q_meas: NDArray
    tau: NDArray
    held: NDArray
    mode: NDArray
    events: list
    stop_at: float | None
    cause: str | None
    timing: dict
    feed: dict = field(default_factory=dict)
    recorded: list | None = None
    record_error: str | None = None


_SETTINGS, _PLANT, _SAFETY = LiveSettings(), PlantSettings(), SafetySettings()


def run_live(
    arm: Arm,
    source: Source,
    controller: str,
    settings: LiveSettings = _SETTINGS,
    plant_settings: PlantSettings = _PLANT,
    safety: SafetySettings = _SAFETY,
    limits: str = LIVE_LIMITS,
    record: Path | None = None,
    wearer: dict | None = None,
    operator: Operator | None = None,
) -> LiveLog:
    """The live session of the module docstring, the planner's feed opened from ``source``,
    its streams recorded into ``record`` when given, the controller's nominal model carrying
    the identified ``wearer`` (joint → inertia) when given, the ``operator`` told how it goes;
    refused before the first tick when the streams cannot be opened or give no reference row
    within the start's timeout (a stream's fault once they are open ends it untouched: module
    docstring)."""
    if controller not in catalogue.live_names():
        raise InputError(
            f"controller '{controller}' is not run live; choose one of "
            f"{', '.join(catalogue.live_names())}"
        )
    dt = 1e-3
    steps = round((settings.duration or settings.longest_s) / dt) + 1
    shared = SharedReference(steps, dt)
    context = multiprocessing.get_context("spawn")
    queue, stop = context.Queue(), context.Event()
    planner = context.Process(
        target=plan,
        args=(
            PlannerJob(
                arm=arm,
                source=source,
                limits=limits,
                safety=safety,
                memory=shared.memory.name,
                steps=steps,
                dt=dt,
                record=record,
            ),
            queue,
            stop,
        ),
        name="marse-planner",
        daemon=True,
    )
    planner.start()
    cores = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    loop_cpu = keep_off_loop_core(planner.pid)
    summary: dict = {}
    try:
        keep_off_loop_core()  # the outlets' threads, made before the loop takes its core, too
        nominal = _nominal(arm, wearer)
        _warm_up(arm, nominal, controller, plant_settings, safety, limits)  # as the planner starts
        timeout = settings.start_timeout_s + source.timeout
        log = _loop(
            arm,
            nominal,
            shared,
            queue,
            (controller, settings, plant_settings, safety, limits),
            lambda: started(planner, queue, shared, timeout, source.waiting, operator),
            loop_cpu,
            operator,
        )
    finally:
        if cores is not None:
            os.sched_setaffinity(0, cores)
        stop.set()
        summary = finished(planner, queue)
        shared.close(unlink=True)
    events = sorted(summary.pop("events", []) + log.events)
    return dataclasses.replace(
        log,
        events=events,
        recorded=summary.pop("recorded", None),
        record_error=summary.pop("record_error", None),
        feed=summary,
    )


def _nominal(arm: Arm, wearer: dict | None):
    """The controller's nominal model: the arm's, carrying the identified ``wearer``."""
    nominal = build_model(arm)
    return nominal if wearer is None else with_inertias(nominal, wearer)


def _warm_up(arm: Arm, nominal, controller: str, plant_settings, safety, limits: str) -> None:
    """A few steps of the same controller, supervisor and plant on copies at the middle of the
    limits, so that their first calls (Numba's compilation, Pinocchio's buffers) are done
    before the first tick."""
    box = arm.limits(limits)
    middle = 0.5 * (np.asarray(box.lower) + np.asarray(box.upper))
    still = Reference(middle[None], np.zeros((1, N_JOINTS)), np.zeros((1, N_JOINTS)), 1e-3)
    plant = Plant(build_model(arm), plant_settings, arm.torque_min, arm.torque_max, still.dt)
    torque = (arm.torque_min, arm.torque_max)
    control = knowing_plant(ControlSettings(), plant_settings)
    law = make_controller(
        controller, nominal, still, None, torque, fixed_time=SIMULATION, control=control
    )
    runner = Supervisor(law, nominal, arm, still, limits, safety, sequence=lambda: plant.sequence)
    plant.reset(still.q[0])
    runner.reset(3)
    for k in range(3):
        plant.apply(runner.step(k, *plant.measure()), runner.brakes)


def _loop(
    arm: Arm,
    nominal,
    shared: SharedReference,
    queue,
    setup: tuple,
    started,
    cpu: int | None,
    operator: Operator | None,
) -> LiveLog:
    """Build the plant (the arm's model), the controller on ``nominal``, the supervisor and
    the outlets, wait for the reference (``started``), then tick on ``cpu`` (module
    docstring), the ``operator`` told the session's status every
    :data:`~marsecli.live.operator.REFRESH_TICKS`."""
    controller, settings, plant_settings, safety, limits = setup
    reference = shared.reference
    dt, steps = reference.dt, len(reference.q)
    plant = Plant(build_model(arm), plant_settings, arm.torque_min, arm.torque_max, dt)
    law = make_controller(
        controller,
        nominal,
        reference,
        None,
        (arm.torque_min, arm.torque_max),
        fixed_time=SIMULATION,
        control=knowing_plant(ControlSettings(), plant_settings),
    )
    frozen: list[int] = []  # the packet counter the supervisor sees while a fault stops it

    def sequence() -> int:
        return frozen[0] if frozen else plant.sequence

    runner = Supervisor(law, nominal, arm, reference, limits, safety, sequence=sequence)
    joints = range(1, N_JOINTS + 1)
    ref_out = outlet(REFERENCE, "marse-live-reference", [f"q{j}" for j in joints], "rad")
    state_out = outlet(
        STATE, "marse-live-state", [f"q{j}" for j in joints] + [f"dq{j}" for j in joints], "rad"
    )
    early = started()  # a stream's fault before the first row: no tick runs
    plant.reset(reference.q[0], reference.dq[0])
    runner.reset(steps)
    log = np.full((steps, 4, N_JOINTS), 0.0)  # q_ref, q, q_meas, tau; touched before the ticks
    held = np.full(steps, False)
    cause, dry, rested = early, 0, None
    dry_ticks = round(settings.dry_s / dt)
    chunk = np.zeros((settings.chunk, 3 * N_JOINTS))
    ticker = Ticker(steps, dt)
    from marsecli.live.lsl import pylsl

    clock = pylsl().local_clock
    gc.collect()
    gc.freeze()  # what exists now is never scanned again
    gc.disable()
    scheduling = _realtime(cpu)
    done = 0 if early else steps
    time.sleep(0.0 if early else max(settings.margin_s, 0.0))
    ticker.start()
    try:
        for k in range(done):
            ticker.wait(k)
            if k >= shared.ready and k:  # dry: hold the last row (a Myo gap)
                reference.q[k] = reference.q[k - 1]
                reference.dq[k] = 0.0
                reference.ddq[k] = 0.0
                held[k], dry = True, dry + 1
            else:
                dry = 0
            if cause is None and (dry > dry_ticks or shared.faulted):
                cause = (
                    fault_word(queue)
                    if shared.faulted
                    else (f"the reference ran dry for {settings.dry_s:g} s (the streams are late)")
                )
                frozen.append(plant.sequence)
            if frozen and runner.mode != 0:
                frozen.clear()  # the stop is latched: the readings count again
            q_meas, dq_meas = plant.measure()
            tau = runner.step(k, q_meas, dq_meas)
            entry = log[k]
            entry[0], entry[1], entry[2], entry[3] = reference.q[k], plant.q, q_meas, tau
            plant.apply(tau, runner.brakes)
            row = k % settings.chunk
            line = chunk[row]
            line[:N_JOINTS] = reference.q[k]
            line[N_JOINTS : 2 * N_JOINTS], line[2 * N_JOINTS :] = q_meas, dq_meas
            if row == settings.chunk - 1:
                stamp = clock()
                ref_out.push_chunk(chunk[:, :N_JOINTS], stamp)
                state_out.push_chunk(chunk[:, N_JOINTS:], stamp)
            ticker.done(k)
            if operator is not None and k % REFRESH_TICKS == REFRESH_TICKS - 1:
                operator.status(k + 1, ticker.misses(), runner.mode)
            if runner.mode == 2 and rested is None:
                rested = k
            if rested is not None and (k - rested) * dt >= settings.hold_s:
                done = k + 1
                break
    finally:
        _normal(scheduling)
        gc.enable()
        gc.unfreeze()
        if operator is not None and done:
            operator.end(ticker.ticks, ticker.misses(), runner.mode)
    if cause is None and runner.stop_at is not None:
        cause = "the supervisor's own checks"
    return LiveLog(
        log[:done, 0],
        reference.dq[:done].copy(),
        log[:done, 1],
        log[:done, 2],
        log[:done, 3],
        held[:done],
        runner.signals(done)["supervisor_mode"][:, 0],
        list(runner.events),
        0.0 if early else runner.stop_at,
        cause,
        {**ticker.summary(), "scheduling": scheduling, "cpu": cpu},
    )


def _realtime(cpu: int | None) -> str:
    """Move this thread (the loop) onto ``cpu`` and raise its priority as far as the system
    allows: the FIFO real-time policy (root or CAP_SYS_NICE; the loop then preempts the
    machine's other work), else a nice of −10, else none. Which one is in effect."""
    if cpu is not None:
        with contextlib.suppress(OSError):
            os.sched_setaffinity(0, {cpu})
    with contextlib.suppress(PermissionError, OSError, AttributeError):
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
        return "fifo"
    try:
        os.nice(-10)
    except (PermissionError, OSError):
        return "normal"
    return "nice -10"


def _normal(scheduling: str) -> None:
    """Undo :func:`_realtime`'s priority (:func:`run_live` gives the cores back)."""
    with contextlib.suppress(PermissionError, OSError, AttributeError):
        if scheduling == "fifo":
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        elif scheduling == "nice -10":
            os.nice(10)
