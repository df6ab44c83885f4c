"""Stages of ``marse simulate`` and ``marse evaluate``."""

import dataclasses
import itertools
from dataclasses import fields
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.control.compensation import compensation
from marsecli.control.controllers import (
    CONTROLLERS,
    MPC_CONTROLLERS,
    ControlSettings,
    make_controller,
    mpc_problem,
)
from marsecli.control.fixed_time import (
    REAL_TIME,
    SIMULATION,
    FixedTimeSettings,
    reaching_bound,
    settling_bound,
)
from marsecli.control.sliding import ErlGains
from marsecli.errors import InputError
from marsecli.human.anthropometry import subject_by_name
from marsecli.ingest.myo import EMG_RATE, read_session
from marsecli.io.artifacts import Artifact, input_records, read_artifact, require, write_artifact
from marsecli.io.inputs import read_toml
from marsecli.robot.arm import Arm
from marsecli.robot.model import build_model
from marsecli.safety.supervisor import EVENTS, STOPS, SafetySettings, Supervisor, safe_reference
from marsecli.settings import build_settings, check_sections, number
from marsecli.sim import thesis
from marsecli.sim.faults import Fault, SolverCap, corrupt_reference
from marsecli.sim.metrics import funnel_metrics, stop_metrics, trial_metrics
from marsecli.sim.plant import Plant, PlantSettings
from marsecli.sim.references import MirrorReference, default_limits, make_reference
from marsecli.sim.trial import TRIAL_SCHEMA, run_trial
from marsecli.sim.wearer import add_wearer, scale_model
from marsecli.stages.disturbance import load_disturbance
from marsecli.wrist.emg import saturated_seconds

__all__ = ["TRIAL_SCHEMA", "evaluate", "simulate"]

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


#: The sections a trial's config may have (each is checked key by key where it is read).
CONFIG_SECTIONS = ("plant", "trial", "mpc", "ism", "control", "safety", "fxt")


def _config(path: Path | None) -> tuple[dict, str]:
    """A trial config's tables and text; an unknown section is refused with the nearest."""
    if path is None:
        return {}, ""
    data, text = read_toml(Path(path), "config file")
    check_sections(data, CONFIG_SECTIONS, str(path))
    for key in data.get("trial", {}):
        if key != "limits":
            raise InputError(f"{path}: unknown key '{key}' in [trial] (known: limits)")
    return data, text


def _plant_settings(section: dict, subject_given: bool, seed: int) -> PlantSettings:
    """``[plant]`` checked key by key (marsecli.settings); the wearer's force only with a
    wearer (10 N unless set)."""
    settings = build_settings(PlantSettings, {"seed": seed, **section}, "[plant]")
    force = section.get("wearer_force", 10.0) if subject_given else 0.0
    return dataclasses.replace(settings, wearer_force=float(force))


def _ism_gains(section: dict | None) -> ErlGains | None:
    """The ``[ism]`` section's reaching-law gains (k, and optionally delta, alpha, p), or None
    for the controller's own defaults."""
    return None if section is None else build_settings(ErlGains, section, "[ism]")


def _fixed_time(section: dict | None) -> tuple[FixedTimeSettings, NDArray, NDArray]:
    """The ``[fxt]`` section: ``preset`` ("simulation", §5.5.2, or "real-time", §5.5.4), any
    field of :class:`FixedTimeSettings` to override, and the disturbance bounds ``w`` (|ẇ|) and
    ``w0`` (|w(0)|) for the fixed-time bound (5.56) (0 by default: the nominal bound)."""
    section = dict(section or {})
    presets = {"simulation": SIMULATION, "real-time": REAL_TIME}
    preset = section.pop("preset", "simulation")
    if preset not in presets:
        raise InputError(f"[fxt] preset must be one of {', '.join(presets)}, not '{preset}'")
    bounds = []
    for key in ("w", "w0"):
        given = section.pop(key, 0.0)
        values = given if isinstance(given, list) else [given]
        if len(values) not in (1, 7):
            raise InputError(f"[fxt] {key} needs one value or seven")
        bounds.append(np.array([number(v, f"[fxt] {key}", min=0.0) for v in values]))
    settings = build_settings(FixedTimeSettings, section, "[fxt]", base=presets[preset])
    return settings, bounds[0], bounds[1]


def _safety(section: dict, plant: PlantSettings) -> SafetySettings:
    """The ``[safety]`` section: any field of :class:`SafetySettings` (defaults documented in
    :mod:`marsecli.safety.supervisor`); the drive's slew limit, unless given, is the plant's
    (``[plant] torque_slew_share``: the drive's specification)."""
    values = {"torque_slew_share": plant.torque_slew_share, **section}
    return build_settings(SafetySettings, values, "[safety]")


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
    """One closed-loop trial at 1 kHz, written as a ``marse.trial/1`` artifact; ``lbmpc`` and
    ``lbmpc-ism`` need the ``disturbance`` model of ``marse train-disturbance``, the ``mirror``
    trajectory a Myo ``recording`` and the wrist classifier ``emg``; ``duration`` (s) keeps only
    the exercise's start; ``discretisation`` replaces the config's ``[control]`` one."""
    cfg, cfg_text = _config(config)
    if controller not in CONTROLLERS:
        raise InputError(f"unknown controller '{controller}'; available: {', '.join(CONTROLLERS)}")
    uses_mpc = controller in MPC_CONTROLLERS
    learning = controller.startswith("lb")
    if disturbance is not None and not learning:
        raise InputError("--disturbance is for the learning-based controllers lbmpc, lbmpc-ism")
    ism = _ism_gains(cfg.get("ism"))
    control_section = cfg.get("control", {})
    if discretisation is not None:
        control_section = {**control_section, "discretisation": discretisation}
    control = build_settings(ControlSettings, control_section, "[control]")
    settings = _plant_settings(cfg.get("plant", {}), subject is not None, seed)
    limits = cfg.get("trial", {}).get("limits", default_limits(trajectory))
    session = (
        read_session(Path(recording), need=("upperarm", "forearm"))
        if trajectory == "mirror" and recording
        else None
    )
    wrist = None
    if session is not None:  # the mirror loop's CNN: torch is loaded for it alone
        from marsecli.stages.emg import load_wrist_classifier

        wrist = load_wrist_classifier(Path(emg))
    reference = make_reference(arm, trajectory, limits=limits, recording=session, wrist=wrist)
    mirror = reference if isinstance(reference, MirrorReference) else None
    if duration is not None:  # a shortened trial: the exercise's first ``duration`` seconds
        if not duration > 0:
            raise InputError(f"--duration must be positive, not {duration}")
        steps = min(len(reference.q), round(duration / reference.dt) + 1)
        reference = Reference(
            reference.q[:steps], reference.dq[:steps], reference.ddq[:steps], reference.dt
        )
    reference = corrupt_reference(reference, faults, seed)
    safety = _safety(cfg.get("safety", {}), settings) if supervised else None
    events: list = []
    if safety is not None:
        reference, events = safe_reference(arm, reference, limits, safety)
    nominal = build_model(arm)
    true_model = scale_model(nominal, scale) if scale != 1.0 else nominal
    if subject is not None:
        true_model = add_wearer(true_model, arm, subject_by_name(subject, seed))
    plant = Plant(true_model, settings, arm.torque_min, arm.torque_max, faults=faults)
    q0 = reference.q[0] + np.radians(offset_deg)
    problem = learned = None
    learned_from: list[str] = []
    if uses_mpc:
        problem = mpc_problem(mpc or Path("models/mpc.h5"), arm, limits, tube)
    if learning:
        if disturbance is None:
            raise InputError(
                f"{controller} needs --disturbance (a model of marse train-disturbance)"
            )
        learned, learned_from = load_disturbance(disturbance, arm, problem.dt)
    fixed_time, w, w0 = _fixed_time(cfg.get("fxt"))
    law = make_controller(
        controller,
        nominal,
        reference,
        problem,
        (arm.torque_min, arm.torque_max),
        ism=ism,
        disturbance=learned,
        cautious=cautious,
        fixed_time=fixed_time,
        control=control,
    )
    if problem is not None:
        horizon = np.stack([reference.q, reference.dq], -1)[: problem.horizon + 1]
        z0 = np.column_stack([q0, reference.dq[0]])
        if len(horizon) == problem.horizon + 1 and not law.mpc.solve(z0, horizon).ok:
            raise InputError(
                f"the initial state (offset {offset_deg} deg) is outside the MPC's feasible "
                "region (Fig. 3.9): start closer to the reference or use a longer horizon"
            )
    capped = any(f.kind == "solver-cap" for f in faults)
    driven = SolverCap(law, faults, reference.dt) if capped else law
    runner = (
        driven
        if safety is None
        else Supervisor(
            driven, nominal, arm, reference, limits, safety, sequence=lambda: plant.sequence
        )
    )
    # The arm starts on the reference's state (a periodic exercise is joined in motion), its
    # position offset by ``offset_deg``.
    log = run_trial(runner, plant, reference, q0, len(reference.q), reference.dq[0])
    if safety is not None:
        events = sorted(events + runner.events)
    data = {name: getattr(log, name) for name in _UNITS}
    units = dict(_UNITS)
    if safety is not None:
        data.update(
            {
                "events/t": np.array([e[0] for e in events], float),
                "events/code": np.array([EVENTS.index(e[1]) for e in events], np.int64),
                "events/joint": np.array([e[2] + 1 for e in events], np.int64),
                "events/value": np.array([e[3] for e in events], float),
            }
        )
        units.update(
            {
                "events/t": "s",
                "events/code": "index into the attribute events",
                "events/joint": "joint 1..7",
                "events/value": "what tripped the check: rad, rad/s, N m (s for stop-complete)",
            }
        )
    for name, values in log.signals.items():
        data[f"signals/{name}"] = values
        units[f"signals/{name}"] = {
            "sigma": "1/s" if controller == "fxt-sta-ppc" else "rad/s",
            "z": "- (transformed error)",
            "eta": "rad (funnel half-width)",
            "mpc_status": "0 optimal, 1 relaxed (outside the feasible region), 2 fallback",
            "supervisor_mode": "0 run, 1 protective stop, 2 hold",
            "brakes": "1 where the joint's holding brake is engaged",
            "residual": "N m (the observer's estimate of unmodelled joint torque)",
            "tau_request": "N m (the controller's command before the supervisor; NaN in a stop)",
        }.get(name, "rad/s^2")
    attrs = {
        "controller": controller,
        "trajectory": trajectory,
        "limits": limits,
        "subject": subject or "none",
        "seed": seed,
        "offset_deg": offset_deg if np.ndim(offset_deg) == 0 else list(offset_deg),
        "duration_s": duration,
        "parameter_scale": scale,
        "diverged": log.diverged,
        "fallbacks": int(getattr(law, "fallbacks", 0)),
        "relaxed": int(getattr(law, "relaxed", 0)),
        "ism_gains": None if getattr(law, "ism", None) is None else list(law.ism.k),
        "control": dataclasses.asdict(control),
        "disturbance": str(disturbance) if disturbance else None,
        "learned_from": len(learned_from),
        "cautious": cautious,
        "compensation": list(compensation(problem)) if learning else None,
        **(_fixed_time_attrs(law, fixed_time, w, w0) if controller == "fxt-sta-ppc" else {}),
        **(
            {}
            if safety is None
            else {
                "supervisor": dataclasses.asdict(safety),
                "events": list(EVENTS),
                "protective_stop_s": runner.stop_at,
            }
        ),
        "simulated": True,
        "plant": {f.name: getattr(settings, f.name) for f in fields(PlantSettings)},
        "faults": [{**dataclasses.asdict(f), "joint": f.joint + 1} for f in faults],
    }
    mirrored = (emg, *session.files) if session is not None else ()
    if session is not None:
        attrs["emg_saturated_s"] = {
            band: saturated_seconds(x, EMG_RATE) for band, x in session.emg.items()
        }
    if mirror is not None:  # where the swivel angle was projected, per armband sample
        attrs["mirror_swivel"] = mirror.swivel.summary(mirror.swivel_t)
        swivel_data, swivel_units = mirror.swivel_datasets()
        data.update(swivel_data)
        units.update(swivel_units)
    sources = (config, trajectory, *mirrored, *((mpc, tube, disturbance) if uses_mpc else ()))
    inputs = input_records([Path(p) for p in sources if p and Path(p).is_file()])
    write_artifact(
        out, Artifact(TRIAL_SCHEMA, data, units, attrs=attrs, config=cfg_text, inputs=inputs)
    )
    rms = np.sqrt(np.mean((log.q - log.q_ref) ** 2, 0))
    extra = {"emg_saturated_s": attrs["emg_saturated_s"]} if session is not None else {}
    if mirror is not None:
        extra["mirror_swivel"] = attrs["mirror_swivel"]
    return {
        **extra,
        "out": str(out),
        "steps": len(log.t),
        "diverged": log.diverged,
        "fallbacks": int(getattr(law, "fallbacks", 0)),
        "relaxed": int(getattr(law, "relaxed", 0)),
        "mean_rms_rad": float(rms.mean()),
    }


def _fixed_time_attrs(law, settings: FixedTimeSettings, w: NDArray, w0: NDArray) -> dict:
    """The fixed-time controller's parameters, funnel-edge count and bounds (5.51), (5.56)."""
    return {
        "fixed_time": dataclasses.asdict(settings),
        "funnel_exits": int(law.funnel_exits),
        "disturbance_bounds": {
            "w": np.broadcast_to(w, 7).tolist(),
            "w0": np.broadcast_to(w0, 7).tolist(),
        },
        "reaching_bound_s": reaching_bound(settings, w, w0).tolist(),
        "settling_bound_s": settling_bound(settings, w, w0).tolist(),
    }


def _trial_data(artifact: Artifact, path: Path) -> dict[str, NDArray]:
    """A trial's time series, checked: one row per step, seven joints, finite values."""
    data = {name: require(artifact, name) for name in _UNITS}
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
        artifact = read_artifact(path, TRIAL_SCHEMA)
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
        if row["controller"] != "fxt-sta-ppc" or row["trajectory"] != "mirror":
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
        mpc_rows = [row for c, row in present.items() if c.startswith("mpc")]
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
