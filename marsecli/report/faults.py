"""The fault campaign's section of the report (``marse faults``' ``campaign.json`` and trials):
the table of faults × controllers and one plotted trial per fault, with and without the
supervisor (simulated)."""

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from marsecli.control import catalogue
from marsecli.io.campaign import HARMLESS_RMS, CampaignChecks, FaultCampaign, FaultCell
from marsecli.io.trial import TrialRecord
from marsecli.report.document import Figure, Section, Table
from marsecli.report.figures import figure
from marsecli.robot.arm import Arm
from marsecli.sim.faults import parse_faults

__all__ = [
    "checks_sentence",
    "fault_section",
    "fault_table",
    "plot_fault_trials",
    "shown_trials",
]

#: Which controller's trial shows a fault, in order of preference (the thesis's proposals first).
_SHOWN = catalogue.ranked("faults")
#: Kinds that act on the whole system: the joint shown is the one the fault moved most.
_WHOLE = ("dropout", "saturation", "myo-gap", "myo-duplicate", "solver-cap")


def fault_table(campaign: FaultCampaign) -> Table:
    """The faults × controllers table: per cell, over the exercises, the
    violation steps with the supervisor / those beyond the fault-free baseline without it, how
    the fault was answered, and the longest time the protective stop took to bring every joint
    under 1°/s."""
    cells = campaign.cells
    controllers = list(dict.fromkeys(c.controller for c in cells))
    scenarios = list(dict.fromkeys(c.scenario for c in cells))
    rows = []
    for scenario in scenarios:
        row = [f"`{scenario}`"]
        for controller in controllers:
            mine = [c for c in cells if c.scenario == scenario and c.controller == controller]
            if not mine:
                row.append("n/a")
                continue
            on = [c for c in mine if c.supervisor]
            off = [c for c in mine if not c.supervisor]
            answers = {c.answered for c in on} - {None}
            answer = "NO" if "NO" in answers else ", ".join(sorted(answers)) or "-"
            still = [c.still_after_s for c in on if c.protective_stop_s is not None]
            stop = (
                "no stop"
                if not still
                else "never still"
                if None in still
                else f"still in {max(still):.2f} s"
            )
            row.append(
                f"{sum(c.violation_steps for c in on)} / "
                f"{sum(c.beyond_baseline_steps for c in off)}; {answer}; {stop}"
            )
        rows.append(row)
    return Table(
        ["fault", *controllers],
        rows,
        "violation steps with the supervisor / beyond the fault-free baseline without it; how "
        "the fault was answered; the longest time from a protective stop to every joint under "
        "1 deg/s",
    )


def _shown_cell(campaign: FaultCampaign, scenario: str) -> tuple[FaultCell, FaultCell] | None:
    """The supervised and unsupervised cells that show ``scenario``: the first exercise, the
    first preferred controller whose supervised run answered the fault."""
    cells = [c for c in campaign.cells if c.scenario == scenario]
    for controller in (*_SHOWN, *dict.fromkeys(c.controller for c in cells)):
        on = [c for c in cells if c.controller == controller and c.supervisor]
        if on and on[0].answered == "yes":
            off = next(
                c
                for c in cells
                if c.controller == controller
                and not c.supervisor
                and c.trajectory == on[0].trajectory
            )
            return on[0], off
    return None


def _shown_cells(campaign: FaultCampaign) -> dict[str, tuple[FaultCell, FaultCell]]:
    """Per scenario but the fault-free one, the cells that show it (:func:`_shown_cell`)."""
    cells = {s: _shown_cell(campaign, s) for s in dict.fromkeys(c.scenario for c in campaign.cells)}
    return {s: shown for s, shown in cells.items() if s != "none" and shown is not None}


def shown_trials(campaign: FaultCampaign) -> list[Path]:
    """The trials :func:`plot_fault_trials` draws."""
    return [Path(c.trial) for shown in _shown_cells(campaign).values() for c in shown]


def plot_fault_trials(
    arm: Arm, campaign: FaultCampaign, folder: Path, trials: Mapping[Path, TrialRecord]
) -> list[tuple[str, Path]]:
    """One figure per scenario (PNG in ``folder``) from its ``trials`` (:func:`shown_trials`,
    read): the faulted joint's position and speed with the supervisor and without, the fault's
    window, the protective stop and the events."""
    out = []
    for scenario, shown in _shown_cells(campaign).items():
        on, off = (trials[Path(c.trial)] for c in shown)
        faults = parse_faults(scenario)
        t = on.t
        lost = np.abs(off.q - on.q).max(0)
        joint = faults[0].joint if faults[0].kind not in _WHOLE else int(np.argmax(lost))
        path = Path(folder) / f"fault-{faults[0].kind}.png"
        with figure(path, 2, 1, size=(8.0, 5.5)) as axes:
            top, bottom = axes[0, 0], axes[1, 0]
            top.plot(t, np.degrees(on.q_ref[:, joint]), "k:", lw=1, label="reference")
            for trial, name, style in ((off, "supervisor off", "C3"), (on, "on", "C0")):
                top.plot(t, np.degrees(trial.q[:, joint]), style, lw=1.2, label=name)
                bottom.plot(t, np.abs(trial.dq[:, joint]), style, lw=1.2)
            box = arm.limits(on.attrs["limits"])
            for edge in (box.lower[joint], box.upper[joint]):
                top.axhline(np.degrees(edge), color="0.5", lw=0.8, ls="--")
            bottom.axhline(arm.velocity_max[joint], color="0.5", lw=0.8, ls="--", label="limit")
            for ax in (top, bottom):
                for f in faults:
                    ax.axvspan(f.start, f.start + max(f.duration, 0.01), color="C1", alpha=0.2)
                if on.attrs.get("protective_stop_s") is not None:
                    ax.axvline(on.attrs["protective_stop_s"], color="C2", lw=1, label="stop")
                ax.set_xlim(max(faults[0].start - 1.0, 0.0), min(faults[0].start + 3.0, t[-1]))
            marks = [
                (tt, n)
                for tt, n in on.event_list()
                if n not in ("torque-clamped", "torque-slew-limited", "velocity-limited")
            ]
            for tt, _ in marks:
                bottom.plot(tt, 0.0, "kv", ms=4)
            top.set_ylabel(f"joint {joint + 1} (deg)")
            bottom.set_ylabel(f"|joint {joint + 1} velocity| (rad/s)")
            bottom.set_xlabel("time (s)")
            top.set_title(f"{scenario} on {shown[0].controller}, {shown[0].trajectory} (simulated)")
            top.legend(loc="best", fontsize=8)
            bottom.legend(loc="best", fontsize=8)
        out.append((scenario, path))
    return out


def checks_sentence(checks: CampaignChecks) -> str:
    """The campaign's checks in one sentence (the report's and the command line's)."""
    shown = ", ".join(
        f"{kind} {'yes' if ok else 'NO'}"
        for kind, ok in checks.unsupervised_violations_shown.items()
    )
    return (
        f"Checks: violation steps with the supervisor {checks.supervised_violation_steps} "
        f"(without it {checks.unsupervised_violation_steps}); unanswered faults "
        f"{len(checks.unanswered)}; protective stops {checks.stops}, late "
        f"{len(checks.stops_late)} (stop time {checks.stop_time_s} s); violations beyond "
        f"the baseline without the supervisor for: {shown or '-'}. "
        f"{'Passed' if checks.passed else 'FAILED'}."
    )


def fault_section(
    arm: Arm, campaign: FaultCampaign, folder: Path, trials: Mapping[Path, TrialRecord]
) -> Section:
    """The section, its figures (of ``trials``: :func:`shown_trials`, read) written into
    ``folder``."""
    blocks: list = [
        f"Every fault x controller x exercise, with the safety supervisor and without, on the "
        f"simulated plant with wearer {campaign.subject}. A fault counts as answered when the "
        "supervisor logged an event while it acted or within 0.5 s; 'after stop': the arm was "
        "already held on its brakes when it came; 'not needed': an encoder spike within what "
        "the arm can do (a jump under the supervisor's plausibility bound, three times the "
        "joint's velocity limit over a period), which no check of the readings can tell from "
        "motion, and which changed nothing: no violation beyond the fault-free baseline and "
        f"the mean RMS within {HARMLESS_RMS:.0%} of the baseline's, with the supervisor and "
        "without.",
        fault_table(campaign),
        checks_sentence(campaign.checks),
    ]
    for scenario, path in plot_fault_trials(arm, campaign, folder, trials):
        blocks.append(
            Figure(
                path,
                f"{scenario}: the faulted joint with the supervisor (blue) and without (red); "
                "the fault's window shaded, the protective stop in green, events as triangles "
                "(simulated).",
            )
        )
    return Section("Safety: fault campaign (simulated)", blocks)
