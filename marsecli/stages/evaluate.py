"""The stage of ``marse evaluate``: every trial's metrics read back from its file
(:func:`~marsecli.sim.metrics.trial_metrics`), a live session's log's as far as it has them,
both read by :func:`~marsecli.io.runs.read_run` (a trial as its
:class:`~marsecli.io.trial.TrialRecord`), and the chapters' tables the simulated trials
cover (T3.8/T3.9, T4.4 and Fig. 4.10, T5.4/T5.5) beside the thesis's figures."""

import itertools
from collections import Counter
from pathlib import Path

import numpy as np

from marsecli.control import catalogue
from marsecli.errors import InputError, SchemaError
from marsecli.io.distinct import distinct_inputs
from marsecli.io.jsontext import MAYBE, field
from marsecli.io.runs import Run, read_run
from marsecli.io.trial import TrialRecord
from marsecli.results.evaluation import Evaluation
from marsecli.robot.arm import Arm
from marsecli.safety.supervisor import STOPS
from marsecli.sim import thesis
from marsecli.sim.metrics import funnel_metrics, run_figures, stop_metrics, trial_metrics

__all__ = ["chapter3_tables", "chapter4_tables", "chapter5_tables", "evaluate"]


def evaluate(arm: Arm, trials: list[Path]) -> Evaluation:
    """Every trial's or live session's metrics read back from its file (``marse evaluate``),
    through :func:`~marsecli.io.runs.read_run`.

    Parameters
    ----------
    arm
        The arm the trials ran on (its limits and kinematics give the margins and the
        Cartesian error).
    trials
        Trial artifacts (:func:`simulate`) or live sessions' logs (``marse live``), each given
        once.

    Returns
    -------
    dict
        ``trials``: one row per file, keyed by its path as given: the trial's controller,
        exercise, wearer and seed, and its metrics (``rms_rad``, ``mean_rms_rad``,
        ``torque_rms_nm``, ``chattering_index``, ``cartesian_rms_m``, ``settling_time_s``,
        ``overshoot_percent``, ``margins``, ``violations``; a supervised trial's
        ``supervisor`` events, a funnel controller's ``funnel``; ``live``: whether it is a live
        session's log). ``tables``: the chapters' tables the simulated trials cover
        (T3.8/T3.9, T4.4, T5.4/T5.5), ours beside the thesis's.
    """
    if not trials:
        raise InputError("give at least one trial file")
    distinct_inputs(trials, "trial")  # else read and counted twice in the tables
    results = {}
    for path in trials:
        run = read_run(path)
        results[str(path)] = _live_row(arm, run, path) if run.live else _trial_row(arm, run, path)
    rows = [row for row in results.values() if not row["live"]]
    tables = {**chapter3_tables(rows), **chapter4_tables(rows), **chapter5_tables(rows)}
    return Evaluation(trials=results, tables=tables)


def _trial_row(arm: Arm, run: Run, path: Path) -> dict:
    """A simulated trial's metrics (:func:`~marsecli.sim.metrics.trial_metrics`), its
    supervisor's and its funnel's."""
    trial = run.trial
    data, attrs = trial.series, trial.attrs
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
        "live": False,
        **{k: attrs.get(k) for k in keys},
        **trial_metrics(arm, data, attrs.get("limits", "exercise"), dict(trial.signals)),
    }
    if trial.events is not None:
        stop_at = attrs.get("protective_stop_s")
        row["supervisor"] = {
            **_supervisor(run, stop_at),
            "stop_time_s": _stop_time(trial, path),
            **(
                {}
                if stop_at is None
                else stop_metrics(arm, data["t"], data["dq"], data["tau_cmd"], stop_at)
            ),
        }
    if "eta" in trial.signals:
        row["funnel"] = {
            **funnel_metrics(data["t"], data["q"] - data["q_ref"], trial.signals["eta"]),
            "edge_steps": attrs.get("funnel_exits"),
            "settling_bound_s": attrs.get("settling_bound_s"),
        }
    return row


def _stop_time(trial: TrialRecord, path: Path) -> float | None:
    """The stop time a supervised trial's ``supervisor`` attribute records (None: no stop),
    refused when that attribute is malformed."""
    try:
        return field(field(trial.attrs, "supervisor", dict), "stop_time_s", MAYBE)
    except InputError as exc:
        raise SchemaError(f"{path}: its supervisor's attributes are malformed ({exc})") from None


def _live_row(arm: Arm, run: Run, path: Path) -> dict:
    """A live session's metrics: tracking against the reference the loop followed, the
    commanded torque as a drive sees it and beyond its limits, the reference held, the ticks'
    schedule, the supervisor's events and stop and a Kinect session's frame counts (the loop's
    log keeps no velocities or step times: the metrics of those are a trial's only)."""
    attrs, series = run.attrs, run.series
    figures = run_figures(
        arm,
        series["t"],
        series["q"],
        series["q_ref"],
        series["tau_cmd"],
        attrs.get("limits", "exercise"),
    )
    applied = figures.applied
    streams = attrs.get("streams") if isinstance(attrs.get("streams"), dict) else {}
    stop_at = attrs.get("protective_stop_s")
    held = series.get("held")
    counts = attrs.get("frame_counts")
    return {
        "live": True,
        "controller": str(attrs.get("controller", "?")),
        "trajectory": "live kinect" if "skeleton" in streams else "live mirror",
        "subject": "none",
        "streams": streams,
        "wearer_model": attrs.get("wearer_model"),
        "rms_rad": figures.rms.tolist(),
        "mean_rms_rad": float(figures.rms.mean()),
        "torque_rms_nm": np.sqrt(np.mean(series["tau_cmd"] ** 2, 0)).tolist(),
        "violations": {
            "position_steps": int(figures.position.sum()),
            "torque_steps": applied["steps"],
        },
        "torque_beyond_limits": {
            "applied_steps": applied["steps"],
            "applied_per_joint": applied["per_joint"],
        },
        "drive": figures.drive,
        "reference_held_ticks": 0 if held is None else int(np.count_nonzero(held)),
        "ticks": attrs.get("ticks"),
        "duration_s": figures.duration_s,
        "supervisor": {**_supervisor(run, stop_at), "stop_cause": attrs.get("stop_cause")},
        **({"frame_counts": counts} if isinstance(counts, dict) else {}),
    }


def _supervisor(run: Run, stop_at: float | None) -> dict:
    """The supervisor's events of ``run`` (counts by name, times), its protective stop's time
    and the stop events at that time."""
    names = [name for _, name in run.events]
    return {
        "events": dict(Counter(names)),
        "event_times_s": [t for t, _ in run.events],
        "protective_stop_s": stop_at,
        "stop_causes": sorted(
            {
                name
                for t, name in run.events
                if name in STOPS and stop_at is not None and abs(t - stop_at) < 1e-9
            }
        ),
    }


def chapter5_tables(rows: list[dict]) -> dict:
    """T5.4 (the mirror trial on a plant with scaled parameters) and T5.5 (on the nominal one)
    from the ``fxt-sta-ppc`` mirror trials, ours beside the thesis's per joint, with the checks
    the thesis claims: no step outside the funnel, every joint inside it after its settling
    time, and (T5.4) each offset joint settled before its fixed-time bound."""
    tables: dict = {}
    for row in rows:
        if row["controller"] != catalogue.proposed(5) or row["trajectory"] != "mirror":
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
    ranking (:data:`~marsecli.sim.thesis.RANKING`) per column, no limit violation by the MPC
    controllers, and the conventional SMC's chattering the highest of them (Fig. 3.20; the
    controllers chapter 3's tables list but do not rank are listed, not ranked). Columns
    without the needed trials are left out."""
    rows = [r for r in rows if r["controller"] in catalogue.compared(3)]
    by = {(r["controller"], r["trajectory"], r["subject"]): r for r in rows}
    motions = sorted({r["trajectory"] for r in rows} & set().union(*thesis.T3_8.values()))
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
        mpc_rows = [row for c, row in present.items() if catalogue.entry(c).uses_mpc]
        checks = {
            "ranking": ranked,
            "ranking_holds": len(ranked) >= 2 and all(a < b for a, b in itertools.pairwise(rms)),
            "mpc_violation_steps": sum(sum(row["violations"].values()) for row in mpc_rows),
        }
        chatterer = catalogue.ranked("Fig3.20")[0]
        if chatterer in present:  # among the controllers chapter 3 compares (T3.8, Fig. 3.20)
            chatter = {c: present[c]["chattering_index"] for c in ranked}
            checks["smc_chatters_most"] = max(chatter, key=chatter.get) == chatterer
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
        for first, learner in catalogue.learning_chains():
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
        proposed = catalogue.proposed(4)
        baselines = [c for c in thesis.RANKING_CH4 if c != proposed]
        learned = [r for r in mine if r["controller"] == proposed]
        present = {c: r for r in mine for c in baselines if r["controller"] == c}
        if not learned or not present:
            continue
        present = {proposed: max(learned, key=lambda r: r.get("learned_from") or 0), **present}
        reference = present[proposed]["mean_rms_rad"]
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
            "learned_violation_steps": sum(present[proposed]["violations"].values()),
        }
    return tables


def _thesis(table: str, controller: str, motion: str, subject: str) -> float | None:
    if table == "T3.8":
        return thesis.T3_8.get(controller, {}).get(motion)
    return thesis.T3_9.get(controller, {}).get(motion, {}).get(subject)
