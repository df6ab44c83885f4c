"""Stages of ``marse simulate`` and ``marse evaluate``.

``marse simulate`` loads what a trial needs (its config, the Myo recording, the tuned MPC, the
disturbance model), builds the trial (:func:`~marsecli.sim.build.build_trial`), runs it
(:func:`~marsecli.sim.trial.run`) and writes it as a trial artifact (``contracts.TRIAL``)."""

import dataclasses
import itertools
from dataclasses import fields
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.control.compensation import compensation
from marsecli.control.controllers import mpc_problem
from marsecli.control.fixed_time import reaching_bound, settling_bound
from marsecli.control.mpc import MpcProblem
from marsecli.control.registry import ControllerName, ControllerSpec, Family
from marsecli.errors import InputError
from marsecli.ingest.myo import EMG_RATE, MyoSession, read_session
from marsecli.io.artifacts import Artifact, input_records, require, write_artifact
from marsecli.io.contracts import TRIAL
from marsecli.robot.arm import Arm
from marsecli.safety.supervisor import EVENTS, STOPS, Event
from marsecli.sim import thesis
from marsecli.sim.build import Trial, build_trial
from marsecli.sim.faults import Fault
from marsecli.sim.metrics import funnel_metrics, stop_metrics, trial_metrics
from marsecli.sim.plant import PlantSettings
from marsecli.sim.references import MirrorReference, make_reference
from marsecli.sim.trial import TrialLog, run
from marsecli.stages.disturbance import load_disturbance
from marsecli.stages.trial_config import read_config, trial_settings
from marsecli.wrist.emg import saturated_seconds

__all__ = ["evaluate", "simulate", "simulated_metrics"]

_UNITS = {
    "t": "s",
    "q": "rad",
    "dq": "rad/s",
    "q_meas": "rad",
    "dq_meas": "rad/s",
    "q_ref": "rad",
    "dq_ref": "rad/s",
    "ddq_ref": "rad/s^2",
    "tau": "N m (delivered)",
    "tau_cmd": "N m (commanded)",
    "step_time": "s (controller computation per step)",
}
_EVENT_UNITS = {
    "events/t": "s",
    "events/code": "index into the attribute events",
    "events/joint": "joint 1..7",
    "events/value": "what tripped the check: rad, rad/s, N m (s for stop-complete)",
}
_SIGNAL_UNITS = {
    "z": "- (transformed error)",
    "eta": "rad (funnel half-width)",
    "mpc_status": "0 optimal, 1 relaxed (outside the feasible region), 2 fallback",
    "supervisor_mode": "0 run, 1 protective stop, 2 hold",
    "brakes": "1 where the joint's holding brake is engaged",
    "residual": "N m (the observer's estimate of unmodelled joint torque)",
    "tau_request": "N m (the controller's command before the supervisor; NaN in a stop)",
}


def simulate(
    arm: Arm,
    out: Path,
    *,
    controller: str,
    trajectory: str,
    subject: str | None = None,
    config: Path | None = None,
    seed: int = 0,
    offset_deg: float | tuple[float, ...] = 0.0,
    scale: float = 1.0,
    mpc: Path | None = None,
    tube: Path | None = None,
    disturbance: Path | None = None,
    cautious: float = 0.0,
    recording: Path | None = None,
    emg: Path = Path("models/emg_cnn.h5"),
    supervised: bool = False,
    faults: tuple[Fault, ...] = (),
    duration: float | None = None,
    discretisation: str | None = None,
) -> dict:
    """One closed-loop trial at 1 kHz, written as a ``TRIAL`` artifact; ``lbmpc`` and
    ``lbmpc-ism`` need the ``disturbance`` model of ``marse train-disturbance``, the ``mirror``
    trajectory a Myo ``recording`` and the wrist classifier ``emg``; ``duration`` (s) keeps only
    the exercise's start; ``discretisation`` replaces the config's ``[control]`` one."""
    run_ = _simulated(
        arm,
        controller=controller,
        trajectory=trajectory,
        subject=subject,
        config=config,
        seed=seed,
        offset_deg=offset_deg,
        scale=scale,
        mpc=mpc,
        tube=tube,
        disturbance=disturbance,
        cautious=cautious,
        recording=recording,
        emg=emg,
        supervised=supervised,
        faults=faults,
        duration=duration,
        discretisation=discretisation,
    )
    trial, log, events, session = run_.trial, run_.log, run_.events, run_.session
    settings, spec = trial.settings, trial.spec
    data, units = _datasets(trial, log, events)
    given = {
        "controller": controller,
        "trajectory": trajectory,
        "limits": settings.limits,
        "subject": subject or "none",
        "seed": seed,
        "offset_deg": offset_deg if np.ndim(offset_deg) == 0 else list(offset_deg),
        "duration_s": duration,
        "parameter_scale": scale,
    }
    attrs = {
        **given,
        **_run_attrs(trial, log),
        "disturbance": str(disturbance) if disturbance else None,
        "learned_from": len(run_.learned_from),
        "cautious": cautious,
        "compensation": list(compensation(run_.problem)) if spec.learned else None,
        **(_fixed_time_attrs(trial, run_.w, run_.w0) if spec.family is Family.FIXED_TIME else {}),
        **_supervisor_attrs(trial),
        "simulated": True,
        "plant": {f.name: getattr(settings.plant, f.name) for f in fields(PlantSettings)},
        "faults": [{**dataclasses.asdict(f), "joint": f.joint + 1} for f in faults],
    }
    mirrored = (emg, *session.files) if session is not None else ()
    extra = _mirror_parts(session, run_.mirror, data, units)
    attrs.update(extra)
    sources = (config, trajectory, *mirrored, *((mpc, tube, disturbance) if spec.uses_mpc else ()))
    inputs = input_records([Path(p) for p in sources if p and Path(p).is_file()])
    config_text = run_.config_text
    write_artifact(
        out, Artifact(TRIAL.schema, data, units, attrs=attrs, config=config_text, inputs=inputs)
    )
    rms = np.sqrt(np.mean((log.q - log.q_ref) ** 2, 0))
    return {
        **extra,
        "out": str(out),
        "steps": len(log.t),
        "diverged": log.diverged,
        "fallbacks": int(trial.controller.fallbacks),
        "relaxed": int(trial.controller.relaxed),
        "mean_rms_rad": float(rms.mean()),
    }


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
    *,
    controller: str,
    trajectory: str,
    subject: str | None = None,
    config: Path | None = None,
    seed: int = 0,
    offset_deg: float | tuple[float, ...] = 0.0,
    scale: float = 1.0,
    mpc: Path | None = None,
    tube: Path | None = None,
    disturbance: Path | None = None,
    cautious: float = 0.0,
    recording: Path | None = None,
    emg: Path = Path("models/emg_cnn.h5"),
    supervised: bool = False,
    faults: tuple[Fault, ...] = (),
    duration: float | None = None,
    discretisation: str | None = None,
) -> _Simulated:
    """Load what the trial of :func:`simulate`'s arguments needs, build it and run it."""
    cfg, cfg_text = read_config(config)
    spec = ControllerSpec.parse(controller)
    if disturbance is not None and not spec.learned:
        raise InputError("--disturbance is for the learning-based controllers lbmpc, lbmpc-ism")
    settings, w, w0 = trial_settings(
        cfg,
        trajectory,
        subject_given=subject is not None,
        seed=seed,
        supervised=supervised,
        discretisation=discretisation,
    )
    session = (
        read_session(Path(recording), need=("upperarm", "forearm"))
        if trajectory == "mirror" and recording
        else None
    )
    wrist = None
    if session is not None:  # the mirror loop's CNN: torch is loaded for it alone
        from marsecli.stages.emg import load_wrist_classifier

        wrist = load_wrist_classifier(Path(emg))
    reference = make_reference(
        arm, trajectory, limits=settings.limits, recording=session, wrist=wrist
    )
    mirror = reference if isinstance(reference, MirrorReference) else None
    if duration is not None:  # a shortened trial: the exercise's first ``duration`` seconds
        if not duration > 0:
            raise InputError(f"--duration must be positive, not {duration}")
        reference = reference.head(round(duration / reference.dt) + 1)
    problem = learned = None
    learned_from: list[str] = []
    if spec.uses_mpc:
        problem = mpc_problem(mpc or Path("models/mpc.h5"), arm, settings.limits, tube)
    if spec.learned:
        if disturbance is None:
            raise InputError(
                f"{controller} needs --disturbance (a model of marse train-disturbance)"
            )
        learned, learned_from = load_disturbance(disturbance, arm, problem.dt)
    trial = build_trial(
        arm,
        spec,
        reference,
        settings,
        problem=problem,
        disturbance=learned,
        cautious=cautious,
        faults=faults,
        seed=seed,
        offset_deg=offset_deg,
        scale=scale,
        subject=subject,
    )
    log, events = run(trial)
    return _Simulated(trial, log, events, cfg_text, session, mirror, problem, learned_from, w, w0)


def simulated_metrics(
    arm: Arm,
    *,
    controller: str,
    trajectory: str,
    subject: str | None = None,
    config: Path | None = None,
    seed: int = 0,
    mpc: Path | None = None,
    duration: float | None = None,
) -> dict:
    """The trial :func:`simulate` would write for these arguments, reduced in memory to the
    metrics ``evaluate`` reads from its file (:func:`~marsecli.sim.metrics.trial_metrics`, the
    same arrays, checked the same way) and whether it diverged: what a sweep's task keeps."""
    run_ = _simulated(
        arm,
        controller=controller,
        trajectory=trajectory,
        subject=subject,
        config=config,
        seed=seed,
        mpc=mpc,
        duration=duration,
    )
    log = run_.log
    data = _checked({name: getattr(log, name) for name in _UNITS}, "the simulated trial")
    limits = run_.trial.settings.limits
    return {"diverged": log.diverged, **trial_metrics(arm, data, limits, log.signals)}


def _datasets(
    trial: Trial, log: TrialLog, events: list[Event]
) -> tuple[dict[str, NDArray], dict[str, str]]:
    """A trial's datasets and their units: the log, the supervisor's events, the signals."""
    data = {name: getattr(log, name) for name in _UNITS}
    units = dict(_UNITS)
    if trial.supervisor is not None:
        data.update(
            {
                "events/t": np.array([e[0] for e in events], float),
                "events/code": np.array([EVENTS.index(e[1]) for e in events], np.int64),
                "events/joint": np.array([e[2] + 1 for e in events], np.int64),
                "events/value": np.array([e[3] for e in events], float),
            }
        )
        units.update(_EVENT_UNITS)
    sigma = "1/s" if trial.spec.family is Family.FIXED_TIME else "rad/s"
    for name, values in log.signals.items():
        data[f"signals/{name}"] = values
        units[f"signals/{name}"] = sigma if name == "sigma" else _SIGNAL_UNITS.get(name, "rad/s^2")
    return data, units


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


def _mirror_parts(
    session: MyoSession | None,
    mirror: MirrorReference | None,
    data: dict[str, NDArray],
    units: dict[str, str],
) -> dict:
    """A mirror trial's EMG saturation and projected swivel angle (attributes, returned), and
    the swivel's datasets (added to ``data`` and ``units``)."""
    extra = {}
    if session is not None:
        extra["emg_saturated_s"] = {
            band: saturated_seconds(x, EMG_RATE) for band, x in session.emg.items()
        }
    if mirror is not None:  # where the swivel angle was projected, per armband sample
        extra["mirror_swivel"] = mirror.swivel.summary(mirror.swivel_t)
        swivel_data, swivel_units = mirror.swivel_datasets()
        data.update(swivel_data)
        units.update(swivel_units)
    return extra


def _fixed_time_attrs(trial: Trial, w: NDArray, w0: NDArray) -> dict:
    """The fixed-time controller's parameters, funnel-edge count and bounds (5.51), (5.56)."""
    settings = trial.settings.fixed_time
    return {
        "fixed_time": dataclasses.asdict(settings),
        "funnel_exits": int(trial.controller.funnel_exits),
        "disturbance_bounds": {
            "w": np.broadcast_to(w, 7).tolist(),
            "w0": np.broadcast_to(w0, 7).tolist(),
        },
        "reaching_bound_s": reaching_bound(settings, w, w0).tolist(),
        "settling_bound_s": settling_bound(settings, w, w0).tolist(),
    }


def _trial_data(artifact: Artifact, path: Path) -> dict[str, NDArray]:
    """A trial's time series, checked (:func:`_checked`)."""
    return _checked({name: require(artifact, name) for name in _UNITS}, path)


def _checked(data: dict[str, NDArray], path: Path | str) -> dict[str, NDArray]:
    """A trial's time series ``data``, checked: one row per step, seven joints, finite
    values."""
    steps = len(data["t"])
    for name, values in data.items():
        shape = (steps,) if name in ("t", "step_time") else (steps, 7)
        if values.shape != shape:
            raise InputError(f"{path}: dataset '{name}' has shape {values.shape}, not {shape}")
        if not np.all(np.isfinite(values)):
            raise InputError(
                f"{path}: dataset '{name}' holds NaN or infinite values; not a trial marse wrote"
            )
    return data


def evaluate(arm: Arm, trials: list[Path]) -> dict:
    """Metrics of every trial, keyed by file name, and the chapter-3 tables they cover."""
    if not trials:
        raise InputError("give at least one trial file")
    results = {}
    for path in trials:
        artifact = TRIAL.read(path)
        data = _trial_data(artifact, path)
        keys = (
            "controller",
            "trajectory",
            "subject",
            "seed",
            "diverged",
            "fallbacks",
            "relaxed",
            "learned_from",
            "cautious",
            "compensation",
            "parameter_scale",
        )
        row = {
            **{k: artifact.attrs.get(k) for k in keys},
            **trial_metrics(
                arm,
                data,
                artifact.attrs.get("limits", "exercise"),
                {
                    name.removeprefix("signals/"): artifact.data[name]
                    for name in artifact.data
                    if name.startswith("signals/")
                },
            ),
        }
        if "events/code" in artifact.data:
            names = artifact.attrs["events"]
            codes = artifact.data["events/code"]
            stop_at = artifact.attrs.get("protective_stop_s")
            row["supervisor"] = {
                "events": {names[c]: int((codes == c).sum()) for c in np.unique(codes)},
                "event_times_s": artifact.data["events/t"].tolist(),
                "protective_stop_s": stop_at,
                "stop_causes": sorted(
                    {
                        names[c]
                        for c, t in zip(codes, artifact.data["events/t"], strict=True)
                        if names[c] in STOPS and stop_at is not None and abs(t - stop_at) < 1e-9
                    }
                ),
                "stop_time_s": artifact.attrs["supervisor"]["stop_time_s"],
                **(
                    {}
                    if stop_at is None
                    else stop_metrics(arm, data["t"], data["dq"], data["tau_cmd"], stop_at)
                ),
            }
        if "signals/eta" in artifact.data:
            row["funnel"] = {
                **funnel_metrics(
                    data["t"], data["q"] - data["q_ref"], artifact.data["signals/eta"]
                ),
                "edge_steps": artifact.attrs.get("funnel_exits"),
                "settling_bound_s": artifact.attrs.get("settling_bound_s"),
            }
        results[str(path)] = row
    rows = list(results.values())
    tables = {**chapter3_tables(rows), **chapter4_tables(rows), **chapter5_tables(rows)}
    return {"trials": results, "tables": tables}


def chapter5_tables(rows: list[dict]) -> dict:
    """T5.4 (the mirror trial on a plant with scaled parameters) and T5.5 (on the nominal one)
    from the ``fxt-sta-ppc`` mirror trials, ours beside the thesis's per joint, with the checks
    the thesis claims: no step outside the funnel, every joint inside it after its settling
    time, and (T5.4) each offset joint settled before its fixed-time bound."""
    tables: dict = {}
    for row in rows:
        if row["controller"] != ControllerName.FXT_STA_PPC or row["trajectory"] != "mirror":
            continue
        funnel = row["funnel"]
        checks = {
            "outside_steps": funnel["outside_steps"],
            "inside_after_settling": all(funnel["inside_after_settling"]),
        }
        if (row.get("parameter_scale") or 1.0) > 1.0:
            settle, bound = funnel["offset_settling_s"], funnel["settling_bound_s"]
            offset = [s is not None for s in settle]
            tables["T5.4"] = {
                "ours": {
                    "rms_rad": row["rms_rad"],
                    "settling_s": settle,
                    "bound_s": bound,
                    "overshoot_percent": funnel["offset_overshoot_percent"],
                },
                "thesis": thesis.T5_4,
                **checks,
                "offset_joints": [j + 1 for j, o in enumerate(offset) if o],
                "settles_within_bound": all(
                    s <= b for s, b, o in zip(settle, bound, offset, strict=True) if o
                ),
            }
        else:
            tables["T5.5"] = {
                "ours": {"rms_rad": row["rms_rad"], "torque_rms_nm": row["torque_rms_nm"]},
                "thesis": thesis.T5_5,
                **checks,
            }
    return tables


def chapter3_tables(rows: list[dict]) -> dict:
    """T3.8 (no subject) and T3.9 (subjects 1–3) from the trials that cover them, ours beside
    the thesis's (mean RMS of seven joints, 1e-4 rad), with the checks the thesis claims: the
    ranking mpc-ism < mpc < smc per column, no limit violation by the MPC controllers, and the
    conventional SMC's chattering the highest of the three (smc-erl, a chapter-4 baseline, is
    listed but not ranked). Columns without the needed trials are left out."""
    rows = [r for r in rows if r["controller"] in ("smc", "smc-erl", "mpc", "mpc-ism")]
    by = {(r["controller"], r["trajectory"], r["subject"]): r for r in rows}
    motions = sorted({r["trajectory"] for r in rows} & set(thesis.T3_8["smc"]))
    controllers = sorted({r["controller"] for r in rows})
    subjects = sorted({r["subject"] for r in rows} - {"none"})
    tables: dict = {}
    columns = [(m, "none") for m in motions] + [(m, s) for m in motions for s in subjects]
    for motion, subject in columns:
        present = {c: by[(c, motion, subject)] for c in controllers if (c, motion, subject) in by}
        if not present:
            continue
        name = "T3.8" if subject == "none" else "T3.9"
        column = {
            c: {"ours": 1e4 * row["mean_rms_rad"], "thesis": _thesis(name, c, motion, subject)}
            for c, row in present.items()
        }
        ranked = [c for c in thesis.RANKING if c in present]
        rms = [present[c]["mean_rms_rad"] for c in ranked]
        mpc_rows = [row for c, row in present.items() if ControllerSpec.parse(c).uses_mpc]
        checks = {
            "ranking": ranked,
            "ranking_holds": len(ranked) >= 2 and all(a < b for a, b in itertools.pairwise(rms)),
            "mpc_violation_steps": sum(sum(row["violations"].values()) for row in mpc_rows),
        }
        if "smc" in present:  # among the controllers chapter 3 compares (T3.8, Fig. 3.20)
            chatter = {c: present[c]["chattering_index"] for c in ranked}
            checks["smc_chatters_most"] = max(chatter, key=chatter.get) == "smc"
        tables.setdefault(name, {})[f"{motion}/{subject}"] = {"rms_1e-4_rad": column, **checks}
    return tables


def chapter4_tables(rows: list[dict]) -> dict:
    """T4.4 and Fig. 4.10 from the infinity trials, per subject: the RMS of each trial of a
    learning chain (T1 ``mpc-ism``, then ``lbmpc-ism`` trained on 1, 2, … earlier trials; the
    same for ``mpc`` → ``lbmpc`` without the ISM) and whether it falls from trial to trial; and
    the last learned ``lbmpc-ism`` trial against ``smc-erl`` and ``smc`` — RMS per joint, mean,
    the mean normalised by the learned controller's, computation time — beside the thesis's,
    with T4.4's ranking and the learned controller's violations."""
    tables: dict = {}
    infinity = [r for r in rows if r["trajectory"] == "infinity"]
    for subject in sorted({r["subject"] for r in infinity}):
        mine = [r for r in infinity if r["subject"] == subject]
        for first, learner in (("mpc-ism", "lbmpc-ism"), ("mpc", "lbmpc")):
            chain = [r for r in mine if r["controller"] == first and not r.get("learned_from")]
            chain += sorted(
                (r for r in mine if r["controller"] == learner and not r.get("cautious")),
                key=lambda r: r.get("learned_from") or 0,
            )
            for cautious in (r for r in mine if r["controller"] == learner and r.get("cautious")):
                plain = [r for r in chain[1:] if r["learned_from"] == cautious["learned_from"]]
                if plain:
                    tables.setdefault("cautious", {})[f"{subject}/{learner}"] = {
                        "k": cautious["cautious"],
                        "mean_rms_rad": [plain[0]["mean_rms_rad"], cautious["mean_rms_rad"]],
                        "margins": [plain[0]["margins"], cautious["margins"]],
                    }
            if len(chain) < 2 or chain[0]["controller"] != first:
                continue
            rms = [r["mean_rms_rad"] for r in chain]
            tables.setdefault("Fig4.10", {})[f"{subject}/{learner}"] = {
                "trials": [f"T{k + 1}" for k in range(len(chain))],
                "mean_rms_rad": rms,
                "falls_trial_to_trial": all(a > b for a, b in itertools.pairwise(rms)),
                "violation_steps": [sum(r["violations"].values()) for r in chain],
                "compensation": chain[-1].get("compensation"),
            }
        learned = [r for r in mine if r["controller"] == "lbmpc-ism"]
        present = {c: r for r in mine for c in ("smc-erl", "smc") if r["controller"] == c}
        if not learned or not present:
            continue
        present = {"lbmpc-ism": max(learned, key=lambda r: r.get("learned_from") or 0), **present}
        reference = present["lbmpc-ism"]["mean_rms_rad"]
        columns = {
            c: {
                "ours": {
                    "rms_rad": r["rms_rad"],
                    "mean_rad": r["mean_rms_rad"],
                    "normalised": r["mean_rms_rad"] / reference,
                    "step_ms": 1e3 * r["step_time_median_s"],
                },
                "thesis": thesis.T4_4[c],
            }
            for c, r in present.items()
        }
        ranked = [c for c in thesis.RANKING_CH4 if c in present]
        means = [present[c]["mean_rms_rad"] for c in ranked]
        tables.setdefault("T4.4", {})[subject] = {
            "controllers": columns,
            "ranking": ranked,
            "ranking_holds": len(ranked) >= 2 and all(a < b for a, b in itertools.pairwise(means)),
            "learned_violation_steps": sum(present["lbmpc-ism"]["violations"].values()),
        }
    return tables


def _thesis(table: str, controller: str, motion: str, subject: str) -> float | None:
    if table == "T3.8":
        return thesis.T3_8.get(controller, {}).get(motion)
    return thesis.T3_9.get(controller, {}).get(motion, {}).get(subject)
