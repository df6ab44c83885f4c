"""Every result table, defined once: title, header, rows and the formatting of each cell, built
from the typed results of :mod:`marsecli.results` (``evaluation``, ``emg``, ``sweep``, ``swivel``).
The command line prints a table as text (:func:`marsecli.cli.app.echo_table`); the report draws
the same :class:`Table` in Markdown and HTML (:mod:`marsecli.report.document`)."""

from collections.abc import Sequence

from marsecli.control import catalogue
from marsecli.io.results import METHODS
from marsecli.report.document import Table
from marsecli.results.emg import EmgResult
from marsecli.results.evaluation import Evaluation
from marsecli.results.sweep import SweepSummary
from marsecli.results.swivel import HikResult
from marsecli.wrist.thesis import MOVEMENT_PAIRS

__all__ = [
    "cautious_table",
    "emg_table",
    "evaluation_tables",
    "holds",
    "learning_table",
    "mirror_table",
    "number",
    "offset_table",
    "projected_table",
    "query_time_table",
    "rms_table",
    "sweep_table",
    "swivel_table",
    "t44_tables",
    "training_table",
]


def number(value: float | None, digits: int = 1) -> str:
    """``value`` with ``digits`` decimals; ``-`` for a figure that is not there."""
    return "-" if value is None else f"{value:.{digits}f}"


def holds(flag: bool) -> str:
    return "holds" if flag else "does NOT hold"


def _yes(flag: bool | None) -> str:
    return "-" if flag is None else "yes" if flag else "no"


def _list(values: Sequence[float], digits: int) -> str:
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"


def training_table(hik: HikResult) -> Table:
    """T3.2: training time and RMS of the swivel-angle models, ours / thesis."""
    rows = []
    for method, (ours, theirs) in hik.training.items():
        rows.append(
            [
                method,
                f"{number(ours.get('training_s'), 2)} / {number(theirs.get('training_s'), 2)}",
                *(
                    f"{number(ours.get(k), 4)} / {number(theirs.get(k), 4)}"
                    for k in ("validation_rms", "test_rms")
                ),
            ]
        )
    return Table(
        ["method", "training (s)", "validation RMS (rad)", "test RMS (rad)"],
        rows,
        "T3.2: training of the swivel-angle models, ours / thesis",
    )


def query_time_table(hik: HikResult) -> Table:
    """T3.3: time per online query of each method, ours / thesis, and how ours was timed."""
    how = hik.query_method or "how it was timed is not recorded (a result written before)"
    return Table(
        ["method", "per query (ms), ours / thesis"],
        [[m, f"{ours:.4f} / {theirs}"] for m, (ours, theirs) in hik.per_query_ms.items()],
        f"T3.3: time per online query (ours in Python on this machine; {how})",
    )


def swivel_table(hik: HikResult) -> Table:
    """T3.6: RMS swivel error per motion and method, ours / thesis, and the ranking check."""
    rows = [
        [
            motion,
            *(f"{row.rms[m]:.4f} / {number(row.thesis.get(m), 4)}" for m in METHODS),
            holds(row.ranking_as_thesis),
        ]
        for motion, row in hik.t3_6.items()
    ]
    return Table(
        ["motion", *METHODS, "ranking as the thesis"],
        rows,
        "T3.6: RMS swivel error (rad), ours / thesis",
    )


def projected_table(hik: HikResult) -> Table:
    """T3.6 with each estimate projected onto its feasible swivel set."""
    rows = [
        [
            motion,
            *(
                f"{number(row.before[m], 4)} → {number(row.after[m], 4)} "
                f"({100 * row.projected_share[m]:.0f} %)"
                for m in METHODS
            ),
            holds(row.ranking_as_thesis),
        ]
        for motion, row in hik.projected.items()
    ]
    return Table(
        ["motion", *METHODS, "ranking as the thesis"],
        rows,
        "T3.6 with each estimate projected onto its feasible swivel set (joints 1-4 "
        "inside the limits): RMS before → after (rad), share of frames projected",
    )


def rms_table(evaluation: Evaluation, name: str) -> Table:
    """T3.8 or T3.9: mean RMS of the seven joints per controller and column, ours / thesis,
    the ranking, the MPC's violations and whether the conventional SMC chatters most."""
    columns = evaluation.t3_8 if name == "T3.8" else evaluation.t3_9
    controllers = list(next(iter(columns.values())).rms)
    rows = [
        [
            column,
            *(
                f"{ours:.0f} / {'-' if thesis is None else thesis}"
                for ours, thesis in entry.rms.values()
            ),
            f"{' < '.join(entry.ranking)} {holds(entry.ranking_holds)}",
            str(entry.mpc_violation_steps),
            _yes(entry.smc_chatters_most),
        ]
        for column, entry in columns.items()
    ]
    return Table(
        ["motion / wearer", *controllers, "ranking", "MPC violation steps", "smc chatters most"],
        rows,
        f"{name}: mean RMS of the seven joints (1e-4 rad), ours / thesis (simulated)",
    )


def offset_table(evaluation: Evaluation) -> Table:
    """The regulation from an initial offset: settling time and overshoot per joint."""
    rows = [
        [
            row["controller"],
            " ".join(f"{s:.2f}" for s in row["settling_time_s"]),
            " ".join(f"{o:.0f}" for o in row["overshoot_percent"]),
        ]
        for row in evaluation.trials.values()
    ]
    return Table(
        ["controller", "settling time per joint (s)", "overshoot per joint (%)"],
        rows,
        "Regulation at rest from a 0.3 deg offset on every joint (simulated)",
    )


def t44_tables(evaluation: Evaluation) -> list[Table]:
    """T4.4 per wearer: the learned controller against the SMC baselines, ours / thesis."""
    tables = []
    for subject, entry in evaluation.t4_4.items():
        rows = [
            [
                controller,
                f"{pair.ours.mean_rad * 1e4:.1f} / {pair.thesis.mean_rad * 1e4:.1f}",
                f"{pair.ours.normalised:.2f} / {pair.thesis.normalised:.2f}",
                f"{pair.ours.step_ms:.3f} / {pair.thesis.step_ms:.3f}",
                f"{_list(pair.ours.rms_rad, 4)} / {_list(pair.thesis.rms_rad, 4)}",
            ]
            for controller, pair in entry.controllers.items()
        ]
        tables.append(
            Table(
                ["controller", "mean RMS (1e-4 rad)", "normalised", "step (ms)", "RMS (rad)"],
                rows,
                f"T4.4 (simulated, {subject}), ours / thesis; ranking "
                f"{' < '.join(entry.ranking)} {holds(entry.ranking_holds)}; "
                f"{catalogue.proposed(4)} limit-violation steps {entry.learned_violation_steps}",
            )
        )
    return tables


def learning_table(evaluation: Evaluation) -> Table:
    """Fig. 4.10: the mean RMS of each trial of every learning chain."""
    rows = [
        [
            name,
            " / ".join(f"{v * 1e4:.1f}" for v in chain.mean_rms_rad),
            _yes(chain.falls_trial_to_trial),
            "-"
            if chain.compensation is None
            else " ".join(f"{100 * c:.0f}" for c in chain.compensation),
            " / ".join(map(str, chain.violation_steps)),
        ]
        for name, chain in evaluation.fig4_10.items()
    ]
    return Table(
        [
            "chain",
            "T1 / T2 / T3 mean RMS (1e-4 rad)",
            "falls trial to trial",
            "compensated (%)",
            "limit-violation steps",
        ],
        rows,
        "Fig. 4.10: learning from trial to trial (simulated); the share of a constant "
        "learned disturbance the MPC's first input cancels, per joint",
    )


def cautious_table(evaluation: Evaluation) -> Table:
    """The cautious learned trials beside the plain ones learned from as many trials."""
    rows = [
        [
            name,
            f"{entry.k:g}",
            " -> ".join(f"{v * 1e4:.1f}" for v in entry.mean_rms_rad),
            " -> ".join(f"{v:.4f}" for v in entry.position_margin_rad),
            " -> ".join(f"{v:.3f}" for v in entry.velocity_margin_rad_s),
        ]
        for name, entry in evaluation.cautious.items()
    ]
    return Table(
        [
            "chain",
            "k (sigma)",
            "mean RMS (1e-4 rad)",
            "position-limit margin (rad)",
            "velocity-limit margin (rad/s)",
        ],
        rows,
        "Cautious learned trials (simulated): plain -> cautious",
    )


def mirror_table(evaluation: Evaluation, name: str) -> Table:
    """T5.4 or T5.5: per quantity and joint, ours / thesis, with the funnel's checks."""
    table = evaluation.mirror[name]
    rows = [
        [
            key,
            *(
                f"{o:.4g} / {t:.4g}" if o is not None else f"- / {t:.4g}"
                for o, t in zip(values, table.thesis[key], strict=True)
            ),
        ]
        for key, values in table.ours.items()
    ]
    settles = (
        ""
        if table.settles_within_bound is None
        else f"; offset joints {list(table.offset_joints or ())} settle within their "
        f"fixed-time bound: {_yes(table.settles_within_bound)}"
    )
    return Table(
        ["quantity", *(f"joint {j}" for j in range(1, 8))],
        rows,
        f"{name} (simulated), ours / thesis; funnel left {table.outside_steps} "
        f"steps, inside after settling: {table.inside_after_settling}{settles}",
    )


def emg_table(emg: EmgResult) -> Table:
    """T5.2: test accuracy per model, feature pair and movement pair, ours / thesis."""
    rows = []
    for model, features in emg.accuracy.items():
        for combo, accuracy in features.items():
            thesis = emg.thesis.get(model, {}).get(combo, {})
            rows.append(
                [
                    model,
                    combo,
                    *(f"{accuracy[p]:.1f} / {number(thesis.get(p))}" for p in MOVEMENT_PAIRS),
                    number(accuracy.get("all")),
                ]
            )
    kind = "synthetic EMG" if emg.synthetic else "EMG"
    return Table(
        [
            "model",
            "features",
            "flexion-extension",
            "ulnar-radial",
            "pronation-supination",
            "all seven classes",
        ],
        rows,
        f"T5.2: accuracy (%) per movement pair on {kind}, ours / thesis",
    )


def sweep_table(summary: SweepSummary, name: str) -> Table:
    """A sweep per controller: tasks finished, the spread of the mean RMS, the violations, the
    supervisor's interventions and the worst wearer."""
    rows = [
        [
            controller,
            f"{entry.finished} of {entry.tasks}",
            "-"
            if entry.quartiles is None
            else " / ".join(f"{v * 1e4:.1f}" for v in entry.quartiles),
            str(entry.violation_steps),
            f"{entry.interventions} in {entry.trials_with_interventions} trials, "
            f"{entry.protective_stops} stops"
            if summary.supervised
            else "unsupervised",
            "-" if entry.worst is None else f"{entry.worst[0]} ({entry.worst[1] * 1e4:.1f})",
        ]
        for controller, entry in summary.spreads.items()
    ]
    return Table(
        [
            "controller",
            "finished",
            "mean RMS min / q1 / median / q3 / max (1e-4 rad)",
            "violations",
            "supervisor's events",
            "worst wearer (mean RMS, 1e-4 rad)",
        ],
        rows,
        f"Sweep of {summary.tasks} simulated trials ({name})",
    )


def evaluation_tables(evaluation: Evaluation) -> list[Table]:
    """Every table an evaluation covers: T5.4, T5.5, Fig. 4.10, the cautious trials, T4.4,
    T3.8 and T3.9."""
    found = [mirror_table(evaluation, n) for n in ("T5.4", "T5.5") if n in evaluation.mirror]
    if evaluation.fig4_10:
        found.append(learning_table(evaluation))
    if evaluation.cautious:
        found.append(cautious_table(evaluation))
    found += t44_tables(evaluation)
    return found + [
        rms_table(evaluation, name)
        for name, columns in (("T3.8", evaluation.t3_8), ("T3.9", evaluation.t3_9))
        if columns
    ]
