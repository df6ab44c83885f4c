"""Stage of ``marse faults``: a fault campaign over scenarios × controllers × exercises, each cell
run with the safety supervisor and without it, every trial kept as an artifact (simulated).

A scenario is a fault schedule (:func:`~marsecli.sim.faults.parse_faults`); the campaign adds
the fault-free scenario as each cell's baseline, and without scenarios it runs
:data:`DEFAULT_SCENARIOS`, one of every kind. Per cell the report gives the limit violations
(position, velocity, torque steps) and those beyond the cell's fault-free baseline, the
protective stop (when, and how long the true velocities took to fall under 1°/s), the
supervisor's events, whether every injected fault was answered by an event, and the tracking
degradation (mean RMS over the baseline's). A fault counts as answered when the supervisor
logged an event while it acted or within :data:`ANSWER_S` after; a fault that came after the
protective stop had finished (the arm already held) is counted apart, as ``after stop``. An
encoder spike the supervisor did not answer needs no answer (``not needed``) when it changed
nothing (:func:`_harmless`): one reading within what the arm can do (a jump under the
supervisor's plausibility bound, three times the joint's velocity limit over a period, e.g. a
milliradian on a wrist joint) cannot be told from motion by any check of the readings, and is
then no hazard either.

The campaign's checks (issue 8's must-shows): no violation in any supervised cell; every fault
answered; every protective stop under 1°/s within the stop time, within the torque limits; and,
without the supervisor, violations beyond the baseline for spasms, encoder spikes and
drop-outs (so the campaign can fail).
"""

from pathlib import Path

from marsecli.control import catalogue
from marsecli.errors import InputError
from marsecli.io.campaign import (
    HARMLESS_RMS,
    CampaignChecks,
    FaultCampaign,
    FaultCell,
    ViolationSteps,
)
from marsecli.io.jsontext import dumps
from marsecli.io.outputs import atomic_dir
from marsecli.io.textout import write_text
from marsecli.robot.arm import Arm
from marsecli.sim.faults import FAULT_KINDS, Fault, check_within, parse_faults
from marsecli.stages.evaluate import evaluate
from marsecli.stages.results.trials import TrialResult
from marsecli.stages.trial_request import (
    TrialRequest,
    check_duration,
    grid_mpc,
    learned_only,
)
from marsecli.stages.trials import exercise_seconds, simulate
from marsecli.tasks import check_scheduler, run_tasks

__all__ = ["ANSWER_S", "DEFAULT_SCENARIOS", "MUST_VIOLATE", "campaign"]

#: How long after a fault ends an event still counts as its answer, s.
ANSWER_S = 0.5
#: One scenario of every fault kind, each at 2 s into the exercise, sized to bite: an elbow
#: spasm of 12 N m (68 % of its drive), a 0.5 rad spike, a 100 ms drop-out, a frozen elbow
#: encoder, a lost elbow motor, the drives cut to 30 %, a payload of six times the hand's
#: mass taken up over a second, a 0.5 s armband gap, a second of duplicated packets, a jitter
#: burst of 0.05 rad, and a solver allowed no pivots for 0.5 s (MPC controllers only).
DEFAULT_SCENARIOS = (
    "spasm:4:2.0:0.3:12",
    "spike:2:2.0:0:0.5",
    "dropout:1:2.0:0.1:0",
    "freeze:4:2.0:0.2:0",
    "actuator-loss:4:2.0:0.5:0",
    "saturation:2:2.0:0.5:0.3",
    "mismatch:7:2.0:1.0:6",
    "myo-gap:1:2.0:0.5:0",
    "myo-duplicate:1:2.0:1.0:0",
    "jitter:4:2.0:1.0:0.05",
    "solver-cap:1:2.0:0.5:0",
)
#: Faults that must show violations without the supervisor somewhere in a campaign.
MUST_VIOLATE = ("spasm", "spike", "dropout")


def _answered(times: list[float], fault: Fault) -> bool:
    """Whether an event (its ``times``, s) came while ``fault`` acted or within
    :data:`ANSWER_S` after it."""
    return any(fault.start - 1e-9 <= t <= fault.start + fault.duration + ANSWER_S for t in times)


def _answer(supervisor: dict, faults: tuple[Fault, ...]) -> str | None:
    """'yes', 'NO' or 'after stop' for a supervised cell's faults; None without faults."""
    if not faults:
        return None
    stop, still = supervisor["protective_stop_s"], supervisor.get("still_after_s")
    held = None if stop is None or still is None else stop + still
    if held is not None and all(f.start > held for f in faults):
        return "after stop"
    return "yes" if all(_answered(supervisor["event_times_s"], f) for f in faults) else "NO"


def _harmless(faults: tuple[Fault, ...], on: dict, off: dict, baseline: dict) -> bool:
    """Whether the encoder spikes ``faults`` changed nothing: with the supervisor (the trial's
    metrics ``on``) and without it (``off``), no violation beyond the fault-free baseline's
    (``baseline``: by supervision, its metrics) and the mean RMS within :data:`HARMLESS_RMS` of
    the baseline's."""
    if not faults or any(f.kind != "spike" for f in faults):
        return False
    for row, base in ((on, baseline[True]), (off, baseline[False])):
        beyond = (
            ViolationSteps(**row["violations"]).total > ViolationSteps(**base["violations"]).total
        )
        if beyond or row["mean_rms_rad"] > (1 + HARMLESS_RMS) * base["mean_rms_rad"]:
            return False
    return True


def _cell(arm: Arm, path: Path, cell: TrialRequest) -> TrialResult:
    """One cell's trial, written to ``path``."""
    return simulate(arm, path, cell)


def campaign(
    arm: Arm,
    out: Path,
    *,
    scenarios: list[str] | tuple[str, ...] = DEFAULT_SCENARIOS,
    controllers: list[str],
    trajectories: list[str],
    subject: str | None = None,
    config: Path | None = None,
    mpc: Path | None = None,
    disturbance: Path | None = None,
    wearer_model: Path | None = None,
    seed: int = 0,
    duration: float | None = None,
    scheduler: str = "none",
    workers: int = 2,
) -> FaultCampaign:
    """Run every cell into the folder ``out`` (one trial artifact each) and report them;
    ``duration`` (s) shortens every trial to the exercise's start; ``disturbance`` is the
    learning-based controllers' model, ``wearer_model`` the identified wearer every
    controller's nominal model carries; the cells run as tasks
    (:func:`~marsecli.tasks.run_tasks`: here, or on a Dask cluster)."""
    if not scenarios or not controllers or not trajectories:
        raise InputError("a campaign needs at least one scenario, controller and trajectory")
    for name, given in (("controller", controllers), ("exercise", trajectories)):
        repeated = [v for k, v in enumerate(given) if v in given[:k]]
        if repeated:
            raise InputError(f"the {name} {repeated[0]} is given twice; give each once")
    schedules = [parse_faults(text) for text in scenarios]  # refuse bad text before running
    check_scheduler(scheduler)
    for k, schedule in enumerate(schedules):
        if not schedule:
            raise InputError(f"scenario {k + 1} is empty: the fault-free baseline runs anyway")
        first = [set(s) for s in schedules].index(set(schedule))
        if first < k:
            raise InputError(
                f"scenario '{scenarios[k]}' is given twice (as scenario {first + 1} and "
                f"{k + 1}); give each scenario once"
            )
    check_duration(duration)
    for trajectory in trajectories:  # a fault after the exercise's end would inject nothing
        seconds = exercise_seconds(arm, trajectory, config, duration)
        for schedule in schedules:
            check_within(schedule, seconds)
    mpc = grid_mpc(controllers, mpc)
    out = Path(out)
    labels = _trajectory_labels(trajectories)
    with atomic_dir(out) as folder:
        grid = (scenarios, schedules, controllers, trajectories, labels)
        models = {"mpc": mpc, "disturbance": disturbance, "wearer_model": wearer_model}
        options = (subject, config, models, seed, duration, scheduler, workers)
        result = _run_cells(arm, folder, out, grid, options)
        write_text(folder / "campaign.json", dumps(result.to_json(), indent=2) + "\n")
    return result


def _trajectory_labels(trajectories: list[str]) -> list[str]:
    """A file-name label per exercise, unique even when two exercises share a file name."""
    stems = [Path(t).stem for t in trajectories]
    return [
        stem if stems.count(stem) == 1 else f"{stem}-{stems[:k].count(stem) + 1}"
        for k, stem in enumerate(stems)
    ]


def _run_cells(arm: Arm, folder: Path, out: Path, grid: tuple, options: tuple) -> FaultCampaign:
    """Run every cell into ``folder`` (the campaign's folder ``out`` until it is committed)."""
    scenarios, schedules, controllers, trajectories, labels = grid
    subject, config, models, seed, duration, scheduler, workers = options
    cells, tasks = [], []
    for controller in controllers:
        given = {**models, "disturbance": learned_only(controller, models["disturbance"])}
        for trajectory, label in zip(trajectories, labels, strict=True):
            for k, faults in enumerate([(), *schedules]):
                if not catalogue.entry(controller).uses_mpc and any(
                    f.kind == "solver-cap" for f in faults
                ):
                    continue  # no solver to cap
                for supervised in (True, False):
                    name = f"{controller}_{label}_{k}_{'on' if supervised else 'off'}"
                    path = folder / f"{name}.h5"
                    cell = TrialRequest(
                        controller=controller,
                        trajectory=trajectory,
                        subject=subject,
                        config=config,
                        seed=seed,
                        **given,
                        supervised=supervised,
                        faults=faults,
                        duration=duration,
                    )
                    tasks.append((path, cell))
                    cells.append((controller, trajectory, k, supervised, path))
    run_tasks(_cell, tasks, lambda _: None, shared=(arm,), scheduler=scheduler, workers=workers)
    rows = evaluate(arm, [c[-1] for c in cells])["trials"]
    baseline = {(c, t, s): rows[str(p)] for c, t, k, s, p in cells if k == 0}
    paths = {(c, t, k, s): p for c, t, k, s, p in cells}
    report = []
    for controller, trajectory, k, supervised, path in cells:
        row = rows[str(path)]
        base = baseline[(controller, trajectory, supervised)]
        violations = ViolationSteps(**row["violations"])
        faults = () if k == 0 else schedules[k - 1]
        supervisor = row.get("supervisor")
        answered = None if supervisor is None else _answer(supervisor, faults)
        twin = rows[str(paths[(controller, trajectory, k, False)])]
        bases = {s: baseline[(controller, trajectory, s)] for s in (True, False)}
        if answered == "NO" and _harmless(faults, row, twin, bases):
            answered = "not needed"
        report.append(
            FaultCell(
                controller=controller,
                trajectory=trajectory,
                scenario="none" if k == 0 else scenarios[k - 1],
                kinds=tuple(sorted({f.kind for f in faults})),
                supervisor=supervised,
                trial=str(out / path.name),
                violations=violations,
                violation_steps=violations.total,
                beyond_baseline_steps=max(
                    violations.total - ViolationSteps(**base["violations"]).total, 0
                ),
                stop_causes=() if supervisor is None else tuple(supervisor["stop_causes"]),
                protective_stop_s=None if supervisor is None else supervisor["protective_stop_s"],
                still_after_s=None if supervisor is None else supervisor.get("still_after_s"),
                stop_torque_within_limits=None
                if supervisor is None
                else supervisor.get("torque_within_limits"),
                events={} if supervisor is None else dict(supervisor["events"]),
                answered=answered,
                rms_ratio=row["mean_rms_rad"] / max(base["mean_rms_rad"], 1e-12),
                duration_s=row["duration_s"],
            )
        )
    return FaultCampaign(
        out=str(out),
        subject=subject or "none",
        cells=tuple(report),
        checks=_checks(report, stop_time=_stop_time(rows)),
    )


def _stop_time(rows: dict) -> float | None:
    times = {r["supervisor"]["stop_time_s"] for r in rows.values() if "supervisor" in r}
    return min(times) if times else None


def _checks(cells: list[FaultCell], stop_time: float | None) -> CampaignChecks:
    """The campaign's must-shows (module docstring), each with what breaks it."""
    on = [c for c in cells if c.supervisor]
    off = [c for c in cells if not c.supervisor]
    stops = [c for c in on if c.protective_stop_s is not None]
    late = tuple(  # a stop the trial ended during, before its time was up, is not late
        c.trial
        for c in stops
        if stop_time is not None
        and (
            (c.still_after_s is None and c.duration_s >= c.protective_stop_s + stop_time)
            or (c.still_after_s or 0.0) > stop_time + 1e-9
            or not c.stop_torque_within_limits
        )
    )
    shown = {
        kind: any(c.beyond_baseline_steps > 0 for c in off if kind in c.kinds)
        for kind in MUST_VIOLATE
        if any(kind in c.kinds for c in off)
    }
    return CampaignChecks(
        supervised_violation_steps=sum(c.violation_steps for c in on),
        unsupervised_violation_steps=sum(c.violation_steps for c in off),
        unanswered=tuple(c.trial for c in on if c.answered == "NO"),
        after_stop=tuple(c.trial for c in on if c.answered == "after stop"),
        stops=len(stops),
        stops_late=late,
        stop_time_s=stop_time,
        unsupervised_violations_shown=shown,
        kinds=tuple(sorted({k for c in cells for k in c.kinds}, key=FAULT_KINDS.index)),
        passed=bool(
            not any(c.violation_steps for c in on)
            and not any(c.answered == "NO" for c in on)
            and not late
            and all(shown.values())
        ),
    )
