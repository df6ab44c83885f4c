"""The report's section on the torque a drive sees (issue 17): per controller the commanded
torque's spectrum, its power share above 50 Hz, its slew and jumps, the limits and the MPC's
modes beside the tracking, for the implicit and the explicit sliding modes side by side; T3.8,
T3.9, T4.4 and Fig. 4.10 with both, their ranking checks stated for both."""

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from marsecli.control import catalogue
from marsecli.io.trial import TrialRecord
from marsecli.report.document import Figure, Section, Table
from marsecli.report.figures import figure
from marsecli.results.evaluation import Evaluation, RmsColumn, T44Entry
from marsecli.robot.arm import Arm
from marsecli.sim.metrics import HF_CUTOFF_HZ, spectrum_shares, torque_spectrum

__all__ = ["TARGETS", "drive_figures", "drive_section", "spectrum_trials", "torque_span"]

#: The issue's targets for mpc-ism and lbmpc-ism: HF share below, p99 slew per ms at most (of
#: the joint's torque range), MPC optimal share at least, mean RMS at most this times the
#: explicit / 10 ms / Chen–Allgöwer / no-drive baseline.
TARGETS = {"hf_share": 0.05, "slew_share": 0.10, "optimal": 0.95, "rms_factor": 2.0}
PROPOSED = (catalogue.proposed(3), catalogue.proposed(4))
KINDS = ("implicit", "explicit")


def torque_span(arm: Arm) -> np.ndarray:
    """Each joint's torque range τ_max − τ_min (N m)."""
    return np.asarray(arm.torque_max, float) - np.asarray(arm.torque_min, float)


def _name(path: str, row: dict) -> str:
    """ch3 trials by controller; ch4's chain by its file's stem (T1, T2, …)."""
    return row["controller"] if row["trajectory"] != "infinity" else Path(path).stem


def drive_figures(row: dict, span: np.ndarray) -> dict:
    """One trial's figures the :data:`TARGETS` are checked on, from its metrics ``row``
    (``evaluate``'s): ``hf``, the commanded torque's power share above 50 Hz; ``slew``, the p99
    slew of its worst joint as a share of that joint's range ``span`` (N m) per ms; ``jump``,
    the share of steps jumping by more than 20 % of a range; ``optimal``, the MPC's optimal
    share (None without an MPC)."""
    drive = row["drive"]
    return {
        "hf": drive["hf_share_total"],
        "slew": float(np.max(np.asarray(drive["slew_p99_nm_per_ms"]) / span)),
        "jump": drive["jump_share_total"],
        "optimal": row["mpc"]["optimal"] if row.get("mpc") else None,
    }


def _summary(trials: dict, span: np.ndarray, group) -> dict:
    """Per group of trials: the worst HF share, p99 slew (share of range per ms), jump share,
    the violation steps, commanded torque beyond the limits, the least optimal MPC share and
    the mean RMS (mean, and range)."""
    out: dict = {}
    for path, row in trials.items():
        out.setdefault(group(path, row), []).append(row)
    summary = {}
    for key, rows in out.items():
        drive = [drive_figures(r, span) for r in rows]
        mpc = [r["mpc"] for r in rows if r.get("mpc")]
        rms = np.array([r["mean_rms_rad"] for r in rows]) * 1e4
        summary[key] = {
            "trials": len(rows),
            "hf": max(d["hf"] for d in drive),
            "slew": max(d["slew"] for d in drive),
            "jump": max(d["jump"] for d in drive),
            "violations": sum(sum(r["violations"].values()) for r in rows),
            "commanded": sum(r["torque_beyond_limits"]["commanded_steps"] for r in rows),
            "optimal": min((d["optimal"] for d in drive if d["optimal"] is not None), default=None),
            "fallback": max((m["fallback"] for m in mpc), default=None),
            "rms": (float(rms.mean()), float(rms.min()), float(rms.max())),
        }
    return summary


def _pct(value) -> str:
    return "-" if value is None else f"{100 * value:.1f}"


def _modes_table(results: dict[str, Evaluation], span: np.ndarray, title: str) -> Table:
    rows = []
    summaries = {k: _summary(v.trials, span, _name) for k, v in results.items()}
    names = list(dict.fromkeys(n for s in summaries.values() for n in s))
    for name in names:
        for kind, summary in summaries.items():
            if name not in summary:
                continue
            s = summary[name]
            mean, lo, hi = s["rms"]
            rows.append(
                [
                    name,
                    kind,
                    str(s["trials"]),
                    f"{mean:.2f} ({lo:.2f}-{hi:.2f})",
                    _pct(s["hf"]),
                    _pct(s["slew"]),
                    _pct(s["jump"]),
                    f"{s['violations']} / {s['commanded']}",
                    _pct(s["optimal"]),
                    _pct(s["fallback"]),
                ]
            )
    return Table(
        [
            "controller",
            "switching terms",
            "trials",
            "mean RMS, mean (range) (1e-4 rad)",
            "HF share > 50 Hz, worst (%)",
            "p99 slew, worst joint (% of range / ms)",
            "jumps > 20 % range (% of steps)",
            "limit violation steps / torque commanded beyond limits",
            "MPC optimal, least (%)",
            "MPC fallback, most (%)",
        ],
        rows,
        title,
    )


def _table(result: Evaluation, name: str) -> Mapping[str, RmsColumn | T44Entry]:
    """The ranked table ``name`` (T3.8, T3.9 or T4.4) of ``result``, by column."""
    return {"T3.8": result.t3_8, "T3.9": result.t3_9, "T4.4": result.t4_4}[name]


def _rms(entry: RmsColumn | T44Entry) -> dict[str, float]:
    """Each controller's mean RMS (1e-4 rad), ours, in one column of T3.8, T3.9 or T4.4."""
    if isinstance(entry, RmsColumn):
        return {c: ours for c, (ours, _) in entry.rms.items()}
    return {c: row.ours.mean_rad * 1e4 for c, row in entry.controllers.items()}


def _rankings(results: dict[str, Evaluation], names: tuple[str, ...]) -> tuple[list, list]:
    """T3.8 / T3.9 (or T4.4) side by side: rows per column with each controller's RMS for
    every discretisation and the ranking check of each; the checks in words."""
    rows, words = [], []
    for table in names:
        columns = {k: _table(v, table) for k, v in results.items()}
        keys = list(dict.fromkeys(c for cols in columns.values() for c in cols))
        for column in keys:
            entries = {k: cols[column] for k, cols in columns.items() if column in cols}
            controllers = list(_rms(next(iter(entries.values()))))
            cells, checks = [], []
            for kind, entry in entries.items():
                every = _rms(entry)
                rms = {c: every[c] for c in controllers}
                cells.append(f"{kind}: " + ", ".join(f"{c} {v:.1f}" for c, v in rms.items()))
                ours = sorted((c for c in entry.ranking if c in rms), key=rms.get)
                checks.append(
                    f"{kind}: {' < '.join(ours)}; the thesis's {' < '.join(entry.ranking)} "
                    f"{'holds' if entry.ranking_holds else 'fails'}"
                )
            rows.append([table, column, "; ".join(cells), "; ".join(checks)])
        for kind, cols in columns.items():
            if cols:
                held = sum(e.ranking_holds for e in cols.values())
                words.append(
                    f"{table}, {kind}: the thesis's ranking holds in {held} of {len(cols)}"
                )
    return rows, words


def _learning(results: dict[str, Evaluation]) -> list:
    rows = []
    for kind, result in results.items():
        for chain, entry in result.fig4_10.items():
            rows.append(
                [
                    chain,
                    kind,
                    " / ".join(f"{v * 1e4:.2f}" for v in entry.mean_rms_rad),
                    "yes" if entry.falls_trial_to_trial else "no",
                ]
            )
    return rows


def _preference(key: tuple[str, str]) -> int:
    """Which chapter-3 trial the spectrum shows: elbow flexion with subject 1 (the issue's
    baseline), else any with subject 1, else any."""
    return 0 if key == ("elbow-flexion", "subject-1") else 1 if key[1] == "subject-1" else 2


def _shown(results: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> dict[str, dict[str, Path]]:
    """The trials the spectrum shows (``results``: per discretisation, the trials' metrics by
    file): per label, the trial of each discretisation."""
    shown: dict = {}
    chosen: dict = {}  # per chapter-3 controller the (motion, wearer) shown, the same for both
    for kind, trials in results.items():
        for trial, row in trials.items():
            name = _name(trial, row)
            key = (row["trajectory"], row["subject"])
            if row["trajectory"] == "infinity":
                if name not in ("T1", "T3", *catalogue.compared(4)):
                    continue
                label = f"{row['controller']} ({name}, ch. 4)"
            else:
                best = chosen.get(name)
                if best is None or _preference(key) < _preference(best):
                    chosen[name] = best = key
                if key != best:
                    continue
                label = f"{name} ({key[0]}, {key[1]})"
            shown.setdefault(label, {})[kind] = Path(trial)
    keep = {f"{n} ({k[0]}, {k[1]})" for n, k in chosen.items()}
    return {k: v for k, v in shown.items() if "ch. 4" in k or k in keep}


def _merged(
    ch3: Evaluation | None,
    ch3_explicit: Evaluation | None,
    ch4: Evaluation | None,
    ch4_explicit: Evaluation | None,
) -> dict[str, dict[str, Mapping[str, Any]]]:
    """Per discretisation, the trials of both chapters' evaluations given, by file."""
    spectra = {k: v for k, v in zip(KINDS, (ch3, ch3_explicit), strict=True) if v}
    extra = {k: v for k, v in zip(KINDS, (ch4, ch4_explicit), strict=True) if v}
    return {
        kind: {
            **(spectra[kind].trials if kind in spectra else {}),
            **(extra[kind].trials if kind in extra else {}),
        }
        for kind in KINDS
        if kind in spectra or kind in extra
    }


def spectrum_trials(
    ch3: Evaluation | None = None,
    ch3_explicit: Evaluation | None = None,
    ch4: Evaluation | None = None,
    ch4_explicit: Evaluation | None = None,
) -> list[Path]:
    """The trials whose spectra :func:`drive_section` draws, where they exist."""
    shown = _shown(_merged(ch3, ch3_explicit, ch4, ch4_explicit))
    return list(dict.fromkeys(p for kinds in shown.values() for p in kinds.values()))


def _spectrum(path: Path, shown: dict[str, dict[str, TrialRecord]]) -> Figure | None:
    """Per controller the Welch spectrum of the commanded torque (summed over the joints) of
    one trial (``shown``: per label, the trial of each discretisation), implicit and explicit
    overlaid, the 50 Hz line marked."""
    if not shown:
        return None
    cols = min(3, len(shown))
    rows = -(-len(shown) // cols)
    with figure(path, rows, cols, size=(4.2 * cols, 3.2 * rows)) as axes:
        for ax, (label, kinds) in zip(axes.flat, shown.items(), strict=False):
            for kind, trial in kinds.items():
                tau, dt = trial.tau_cmd, float(trial.t[1] - trial.t[0])
                freq, power = torque_spectrum(tau, dt)
                _, share = spectrum_shares(freq, power)
                style = "-" if kind == "implicit" else "--"
                ax.semilogy(freq, power.sum(1), style, lw=1,
                            label=f"{kind}: {100 * share:.1f} % > {HF_CUTOFF_HZ:g} Hz")  # fmt: skip
            ax.axvline(HF_CUTOFF_HZ, color="k", lw=0.6, ls=":")
            ax.set_title(label, fontsize=9)
            ax.set_xlabel("frequency (Hz)")
            ax.set_ylabel("torque PSD, sum of joints (N² m²/Hz)")
            ax.legend(fontsize=7)
        for ax in list(axes.flat)[len(shown) :]:
            ax.set_visible(False)
    return Figure(
        path,
        "Spectrum of the commanded torque per controller (chapter 3: elbow flexion with subject 1 "
        "where it was run; chapter 4: the infinity exercise), implicit (solid) and explicit "
        "(dashed) switching terms (simulated)",
    )


def drive_section(
    arm: Arm,
    folder: Path,
    ch3: Evaluation | None = None,
    ch3_explicit: Evaluation | None = None,
    ch4: Evaluation | None = None,
    ch4_explicit: Evaluation | None = None,
    trials: Mapping[Path, TrialRecord] | None = None,
) -> Section:
    """The section of the module docstring from the evaluations given (``marse evaluate
    --json``): the chapter-3 grid and the chapter-4 chain, implicit, and their explicit
    re-runs; the spectra of those of ``trials`` (:func:`spectrum_trials`, read) it shows."""
    span = torque_span(arm)
    blocks: list = [
        "The commanded torque as a drive sees it (marse evaluate): its power share above 50 Hz "
        "(Welch), its 99th-percentile slew in per cent of the joint's torque range per "
        "millisecond, the share of steps jumping by more than a fifth of the range, the steps "
        "beyond any limit, and the MPC's optimal (terminal constraint kept) and fallback "
        "shares, beside the tracking. Implicit: the switching terms solved for the surface when "
        "the command shows in the reading (5 ms: one period, the reading's delay, the drive's "
        "lag), with the velocity observer; explicit: the sign at the sample, the same observer "
        f"and gains ({' and '.join(catalogue.with_role(lambda e: e.uses_mpc and e.ism is None))} "
        "have no switching term: their trials are shared). "
        f"Targets for {' and '.join(PROPOSED)}: HF share below "
        f"{100 * TARGETS['hf_share']:.0f} %, p99 slew at most {100 * TARGETS['slew_share']:.0f} "
        f"% of the range per ms, no violation, the MPC optimal in at least "
        f"{100 * TARGETS['optimal']:.0f} % of steps.",
    ]
    for chapter, implicit, explicit in (("3", ch3, ch3_explicit), ("4", ch4, ch4_explicit)):
        results = {k: v for k, v in zip(KINDS, (implicit, explicit), strict=True) if v}
        if not results:
            continue
        blocks.append(
            _modes_table(
                results,
                span,
                f"Chapter {chapter}: torque, limits and MPC modes per "
                "controller beside tracking (simulated; worst trial of each group)",
            )
        )
        names = ("T3.8", "T3.9") if chapter == "3" else ("T4.4",)
        rows, words = _rankings(results, names)
        if rows:
            blocks.append(
                Table(
                    ["table", "column", "mean RMS (1e-4 rad)", "ranking, ours and the thesis's"],
                    rows,
                    f"{', '.join(names)} re-run: "
                    + " / ".join(results)
                    + " switching terms side by side (simulated)",
                )
            )
            blocks.append("Ranking checks: " + "; ".join(words) + ".")
        if chapter == "4":
            learning = _learning(results)
            if learning:
                blocks.append(
                    Table(
                        ["chain", "switching terms", "T1 / T2 / T3 mean RMS (1e-4 rad)", "falls"],
                        learning,
                        "Fig. 4.10 re-run, implicit and explicit (simulated)",
                    )
                )
    trials = trials or {}
    shown = {
        label: {kind: trials[p] for kind, p in kinds.items()}
        for label, kinds in _shown(_merged(ch3, ch3_explicit, ch4, ch4_explicit)).items()
        if all(p in trials for p in kinds.values())
    }
    spectrum = _spectrum(folder / "torque_spectrum.png", shown)
    if spectrum is not None:
        blocks.append(spectrum)
    return Section(
        "The torque a drive sees: implicit and explicit sliding modes (simulated)", blocks
    )
