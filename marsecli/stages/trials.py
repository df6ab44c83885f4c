"""The stage of ``marse simulate`` (and of a sweep's task, :func:`simulated_metrics`).

``marse simulate`` loads what a trial needs (its config, the Myo recording, the tuned MPC, the
disturbance model), builds the trial (:func:`~marsecli.sim.build.build_trial`), runs it
(:func:`~marsecli.sim.trial.run`) and writes its record (:class:`~marsecli.io.trial.
TrialRecord`)."""

import dataclasses
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.control.catalogue import Family
from marsecli.control.compensation import compensation
from marsecli.control.fixed_time import reaching_bound, settling_bound
from marsecli.control.mpc import MpcProblem, TubeMpc
from marsecli.disturbance.model import DisturbanceGP
from marsecli.ingest.myo import EMG_RATE, MyoSession, read_session
from marsecli.io.artifacts import input_records
from marsecli.io.paths import absolute, is_file
from marsecli.io.series import checked_series
from marsecli.io.trial import SERIES, SIGNAL_UNITS, TrialEvents, TrialMirror, TrialRecord
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.safety.supervisor import EVENTS, Event
from marsecli.sim.build import Trial, build_trial
from marsecli.sim.faults import check_within
from marsecli.sim.metrics import trial_metrics
from marsecli.sim.plant import PlantSettings
from marsecli.sim.references import MirrorReference
from marsecli.sim.trial import TrialLog, run
from marsecli.stages.disturbance import load_disturbance
from marsecli.stages.identify import read_wearer_model
from marsecli.stages.mpc import tuned_problem
from marsecli.stages.results.trials import TrialResult
from marsecli.stages.trial_config import (
    read_config,
    trial_limits,
    trial_reference,
    trial_settings,
)
from marsecli.stages.trial_request import TrialRequest
from marsecli.wrist.emg import saturated_seconds

__all__ = [
    "DisturbanceSource",
    "MpcSource",
    "exercise_seconds",
    "simulate",
    "simulated_metrics",
]

#: Where a trial's tuned MPC comes from when it is not built for the trial alone: (arm, request,
#: limits) → its problem and the MPC built from it (a sweep's worker builds each once).
MpcSource = Callable[[Arm, TrialRequest, str], tuple[MpcProblem, TubeMpc]]
#: Where a learning-based trial's disturbance model comes from: (file, arm, control period) →
#: the model and the trials it learned from (:func:`load_disturbance`; a sweep's worker loads
#: each file once).
DisturbanceSource = Callable[[Path, Arm, float], tuple[DisturbanceGP, list[str]]]


def simulate(arm: Arm, out: Path, request: TrialRequest) -> TrialResult:
    """Run one closed-loop trial at 1 kHz (``marse simulate``) and write it to ``out``.

    Parameters
    ----------
    arm
        The arm the trial's plant and controllers model (:func:`load_arm`).
    out
        The trial artifact to write (:class:`~marsecli.io.trial.TrialRecord`).
    request
        The trial: controller, exercise, wearer and the files it reads. ``lbmpc`` and
        ``lbmpc-ism`` need its ``disturbance`` model (``marse train-disturbance``), the
        ``mirror`` trajectory a Myo ``recording`` and the wrist classifier ``emg``.

    Returns
    -------
    dict
        A summary: ``out``, ``steps``, whether it ``diverged``, the MPC's ``fallbacks`` and
        ``relaxed`` solves, ``mean_rms_rad`` (the joints' mean tracking RMS, rad), and a mirror
        trial's wrist and swivel figures.
    """
    run_ = _simulated(arm, request)
    trial, log, events, session = run_.trial, run_.log, run_.events, run_.session
    settings, entry = trial.settings, trial.entry
    offset = request.offset_deg
    given = {
        "controller": request.controller,
        "trajectory": request.trajectory,
        "limits": settings.limits,
        "subject": request.subject or "none",
        "seed": request.seed,
        "offset_deg": offset if np.ndim(offset) == 0 else list(offset),
        "duration_s": request.duration,
        "parameter_scale": request.scale,
        "wearer_model": str(request.wearer_model) if request.wearer_model else None,
        "mpc_file": str(absolute(request.mpc_file)) if entry.uses_mpc else None,
        "emg_file": str(absolute(request.emg_file)) if session is not None else None,
    }
    attrs = {
        **given,
        **_run_attrs(trial, log),
        "disturbance": str(request.disturbance) if request.disturbance else None,
        "learned_from": len(run_.learned_from),
        "cautious": request.cautious,
        "compensation": list(compensation(run_.problem)) if entry.learned else None,
        **(_fixed_time_attrs(trial, run_.w, run_.w0) if entry.family == Family.FIXED_TIME else {}),
        **_supervisor_attrs(trial),
        "simulated": True,
        "plant": {f.name: getattr(settings.plant, f.name) for f in fields(PlantSettings)},
        "faults": [{**dataclasses.asdict(f), "joint": f.joint + 1} for f in request.faults],
    }
    mirrored = (request.emg_file, *session.files) if session is not None else ()
    extra = _mirror_attrs(session, run_.mirror)
    attrs.update(extra)
    models = (request.mpc_file, request.tube, request.disturbance) if entry.uses_mpc else ()
    sources = (request.config, request.trajectory, request.wearer_model, *mirrored, *models)
    inputs = input_records([Path(p) for p in sources if p and is_file(p)])
    _record(trial, log, events, run_.mirror, attrs, run_.config_text, inputs).write(out)
    rms = np.sqrt(np.mean((log.q - log.q_ref) ** 2, 0))
    return TrialResult(
        **extra,
        out=str(out),
        steps=len(log.t),
        diverged=log.diverged,
        fallbacks=int(trial.controller.fallbacks),
        relaxed=int(trial.controller.relaxed),
        mean_rms_rad=float(rms.mean()),
    )


@dataclasses.dataclass(frozen=True)
class _Simulated:
    """A trial run by :func:`_simulated`, with what its artifact records of its making."""

    trial: Trial
    log: TrialLog
    events: list[Event]
    config_text: str
    session: MyoSession | None
    mirror: MirrorReference | None
    problem: MpcProblem | None
    learned_from: list[str]
    w: NDArray
    w0: NDArray


def _simulated(
    arm: Arm,
    request: TrialRequest,
    mpcs: MpcSource | None = None,
    disturbances: DisturbanceSource = load_disturbance,
) -> _Simulated:
    """Load what ``request``'s trial needs (its MPC from ``mpcs`` if given, its disturbance
    model from ``disturbances``), build it and run it."""
    cfg, cfg_text = read_config(request.config)
    entry, trajectory = request.entry, request.trajectory
    settings, w, w0 = trial_settings(
        cfg,
        trajectory,
        subject_given=request.subject is not None,
        seed=request.seed,
        supervised=request.supervised,
        discretisation=request.discretisation,
    )
    session = (
        read_session(Path(request.recording), need=("upperarm", "forearm"))
        if trajectory == "mirror" and request.recording
        else None
    )
    wrist = None
    if session is not None:  # the mirror loop's CNN: torch is loaded for it alone
        from marsecli.stages.emg import load_wrist_classifier

        wrist = load_wrist_classifier(Path(request.emg_file))
    reference = trial_reference(
        arm, trajectory, limits=settings.limits, recording=session, wrist=wrist
    )
    mirror = reference if isinstance(reference, MirrorReference) else None
    reference = _shortened(reference, request.duration)
    check_within(request.faults, _seconds(reference))
    problem = learned = built = None
    learned_from: list[str] = []
    if entry.uses_mpc and mpcs is not None:
        problem, built = mpcs(arm, request, settings.limits)
    elif entry.uses_mpc:
        problem = tuned_problem(arm, request.mpc_file, settings.limits, request.tube)
    if entry.learned:
        learned, learned_from = disturbances(Path(request.disturbance), arm, problem.dt)
    trial = build_trial(
        arm,
        entry,
        reference,
        settings,
        problem=problem,
        mpc=built,
        disturbance=learned,
        cautious=request.cautious,
        faults=request.faults,
        seed=request.seed,
        offset_deg=request.offset_deg,
        scale=request.scale,
        subject=request.subject,
        wearer_model=read_wearer_model(request.wearer_model) if request.wearer_model else None,
    )
    log, events = run(trial)
    return _Simulated(trial, log, events, cfg_text, session, mirror, problem, learned_from, w, w0)


def _shortened(reference: Reference, duration: float | None) -> Reference:
    """A shortened trial's reference: the exercise's first ``duration`` seconds (all of it for
    None)."""
    return reference if duration is None else reference.head(round(duration / reference.dt) + 1)


def _seconds(reference: Reference) -> float:
    return (len(reference.q) - 1) * reference.dt


def exercise_seconds(
    arm: Arm, trajectory: str, config: Path | None, duration: float | None
) -> float:
    """How long a trial of ``trajectory`` with ``config`` lasts (its first ``duration`` s), known
    without running it: what a campaign checks its faults against before any cell runs."""
    cfg, _ = read_config(config)
    reference = trial_reference(arm, trajectory, limits=trial_limits(cfg, trajectory))
    return _seconds(_shortened(reference, duration))


def simulated_metrics(
    arm: Arm,
    request: TrialRequest,
    mpcs: MpcSource | None = None,
    disturbances: DisturbanceSource = load_disturbance,
) -> dict:
    """The trial :func:`simulate` would write for ``request`` (its MPC from ``mpcs`` if given,
    its disturbance model from ``disturbances``), reduced in memory to the metrics ``evaluate``
    reads from its file (:func:`~marsecli.sim.metrics.trial_metrics`, the same arrays, checked
    the same way), whether it diverged, the supervisor's events and its protective stop (s;
    None without one): what a sweep's task keeps."""
    run_ = _simulated(arm, request, mpcs, disturbances)
    log = run_.log
    series = {name: getattr(log, name) for name in SERIES}
    data = checked_series(series, "the simulated trial")
    limits = run_.trial.settings.limits
    supervisor = run_.trial.supervisor
    return {
        "diverged": log.diverged,
        "supervisor_events": len(run_.events),
        "protective_stop_s": None if supervisor is None else supervisor.stop_at,
        **trial_metrics(arm, data, limits, log.signals),
    }


def _record(
    trial: Trial,
    log: TrialLog,
    events: list[Event],
    mirror: MirrorReference | None,
    attrs: dict,
    config: str,
    inputs: list[dict[str, str]],
) -> TrialRecord:
    """The trial's record: the log, the supervisor's events, the signals (their units the
    supervisor's and the controller's entry's), a mirror trial's swivel, and ``attrs``."""
    recorded = None
    if trial.supervisor is not None:
        recorded = TrialEvents(
            t=np.array([e[0] for e in events], float),
            code=np.array([EVENTS.index(e[1]) for e in events], np.int64),
            joint=np.array([e[2] + 1 for e in events], np.int64),
            value=np.array([e[3] for e in events], float),
        )
    signal_units = {**SIGNAL_UNITS, **trial.entry.logs}
    swivel = None
    if mirror is not None:  # where the swivel angle was projected, per armband sample
        s = mirror.swivel
        swivel = TrialMirror(
            t=mirror.swivel_t,
            psi=s.psi,
            psi_shift=s.shift,
            psi_jump=s.jump,
            projected=s.projected.astype(np.int8),
        )
    return TrialRecord(
        **{name: getattr(log, name) for name in SERIES},
        signals=dict(log.signals),
        signal_units={name: signal_units.get(name, "rad/s^2") for name in log.signals},
        events=recorded,
        mirror=swivel,
        attrs=attrs,
        config=config,
        inputs=inputs,
    )


def _run_attrs(trial: Trial, log: TrialLog) -> dict:
    """What the run and its controller say: divergence, the MPC's counts, the ISM's gains and
    the controllers' settings."""
    law = trial.controller
    return {
        "diverged": log.diverged,
        "fallbacks": int(law.fallbacks),
        "relaxed": int(law.relaxed),
        "ism_gains": None if trial.ism_gains is None else list(trial.ism_gains.k),
        "control": dataclasses.asdict(trial.settings.control),
    }


def _supervisor_attrs(trial: Trial) -> dict:
    """The supervisor's settings, event names and protective stop (none without one)."""
    if trial.supervisor is None:
        return {}
    return {
        "supervisor": dataclasses.asdict(trial.supervisor.settings),
        "events": list(EVENTS),
        "protective_stop_s": trial.supervisor.stop_at,
    }


def _mirror_attrs(session: MyoSession | None, mirror: MirrorReference | None) -> dict:
    """A mirror trial's EMG saturation and projected swivel angle (attributes)."""
    extra = {}
    if session is not None:
        extra["emg_saturated_s"] = {
            band: saturated_seconds(x, EMG_RATE) for band, x in session.emg.items()
        }
    if mirror is not None:
        extra["mirror_swivel"] = mirror.swivel.summary(mirror.swivel_t)
    return extra


def _fixed_time_attrs(trial: Trial, w: NDArray, w0: NDArray) -> dict:
    """The fixed-time controller's parameters, funnel-edge count and bounds (5.51), (5.56)."""
    settings = trial.settings.fixed_time
    return {
        "fixed_time": dataclasses.asdict(settings),
        "funnel_exits": int(trial.controller.funnel_exits),
        "disturbance_bounds": {
            "w": np.broadcast_to(w, N_JOINTS).tolist(),
            "w0": np.broadcast_to(w0, N_JOINTS).tolist(),
        },
        "reaching_bound_s": reaching_bound(settings, w, w0).tolist(),
        "settling_bound_s": settling_bound(settings, w, w0).tolist(),
    }
