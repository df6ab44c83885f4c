"""``marse evaluate``: the metrics and tables of simulated trials
(:mod:`marsecli.stages.trials`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    RobotOption,
    app,
    handles_errors,
)
from marsecli.io.jsontext import dumps
from marsecli.robot.arm import load_arm


@app.command()
@handles_errors
def evaluate(
    trials: Annotated[list[Path], typer.Argument(help="Trial artifacts (marse.trial/1).")],
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Tracking RMS per joint (and mean of seven), torque RMS, chattering, violations, timing;
    the commanded torque as a drive sees it (power above 50 Hz, slew, jumps), torque beyond its
    limits as commanded and as applied, the MPC's optimal / dual-mode / fallback shares."""
    from marsecli.stages.trials import evaluate as run

    result = run(load_arm(robot), trials)
    if as_json:
        typer.echo(dumps(result, indent=2))
        return
    for path, row in result["trials"].items():
        v = row["violations"]
        mpc = f", MPC relaxed/fallback steps {row['relaxed']}/{row['fallbacks']}"
        typer.echo(
            f"{path}: {row['controller']} on {row['trajectory']} (subject {row['subject']}, "
            f"simulated): mean RMS {row['mean_rms_rad'] * 1e4:.0f}e-4 rad, chattering "
            f"{row['chattering_index']:.3g}, violations pos/vel/torque {v['position_steps']}/"
            f"{v['velocity_steps']}/{v['torque_steps']}, "
            f"step {row['step_time_median_s'] * 1e3:.3f} ms median, "
            f"{row['step_time_p99_s'] * 1e3:.3f} ms p99"
            + (mpc if "mpc" in row["controller"] else "")
            + (", DIVERGED" if row["diverged"] else "")
        )
        d = row["drive"]

        def joints(values, form):
            return ", ".join(format(x, form) for x in values)

        typer.echo(
            f"  drive (commanded torque): power above 50 Hz {d['hf_share_total']:.1%} "
            f"({joints(d['hf_share'], '.1%')}); slew p99/max "
            f"{d['slew_p99_total_nm_per_ms']:.3g}/{d['slew_max_total_nm_per_ms']:.3g} N m/ms "
            f"(p99 {joints(d['slew_p99_nm_per_ms'], '.3g')}; max "
            f"{joints(d['slew_max_nm_per_ms'], '.3g')}); steps jumping > 20 % of the range "
            f"{d['jump_share_total']:.2%}"
        )
        b = row["torque_beyond_limits"]
        typer.echo(
            f"  torque beyond its limits: commanded {b['commanded_steps']} steps "
            f"({joints(b['commanded_per_joint'], 'd')}), applied {b['applied_steps']} "
            f"({joints(b['applied_per_joint'], 'd')})"
        )
        if "mpc" in row:
            m = row["mpc"]
            typer.echo(
                f"  MPC steps: optimal {m['optimal']:.1%}, dual mode {m['dual_mode']:.1%}, "
                f"fallback {m['fallback']:.1%} (of {m['steps']})"
            )
        if "supervisor" in row:
            sup = row["supervisor"]
            stop = sup["protective_stop_s"]
            counts = ", ".join(f"{code} {n}" for code, n in sup["events"].items()) or "none"
            typer.echo(
                "  supervisor: "
                + ("no protective stop" if stop is None else f"protective stop at {stop:.3f} s")
                + f"; events {counts}"
            )
        if "funnel" in row:
            f = row["funnel"]
            bounds = f["settling_bound_s"] or [float("nan")] * 7
            cells = ", ".join(
                ("-" if measured is None else f"{measured:.2f}") + f" ({bound:.2f})"
                for measured, bound in zip(f["offset_settling_s"], bounds, strict=True)
            )
            typer.echo(
                f"  funnel (5.42): outside {f['outside_steps']} steps, held at its edge "
                f"{f['edge_steps']}; settling from the initial offset per joint, s (fixed-time "
                f"bound (5.51)): {cells}"
            )
    tables = dict(result["tables"])
    for name in ("T5.4", "T5.5"):
        if name not in tables:
            continue
        entry = tables.pop(name)
        typer.echo(f"{name} (simulated mirror trial; per joint, ours / thesis):")
        for key, values in entry["ours"].items():
            cells = ", ".join(
                ("-" if v is None else f"{v:.4g}") + f" / {t:.4g}"
                for v, t in zip(values, entry["thesis"][key], strict=True)
            )
            typer.echo(f"  {key:18s} {cells}")
        checks = f"  outside the funnel {entry['outside_steps']} steps; inside after settling: "
        checks += "yes" if entry["inside_after_settling"] else "NO"
        if name == "T5.4":
            within = "yes" if entry["settles_within_bound"] else "NO"
            checks += (
                f"; offset joints {entry['offset_joints']} settle within their bound: {within}"
            )
        typer.echo(checks)
    for subject, entry in tables.pop("Fig4.10", {}).items():
        steps = ", ".join(
            f"{name} {rms * 1e4:.1f}"
            for name, rms in zip(entry["trials"], entry["mean_rms_rad"], strict=True)
        )
        falls = "falls" if entry["falls_trial_to_trial"] else "does NOT fall"
        share = entry.get("compensation")
        cancels = ""
        if share is not None:
            mean = sum(share) / len(share)
            cancels = (
                f"; its MPC cancels {min(share):.0%}-{max(share):.0%} (mean {mean:.0%}) of a "
                "constant learned disturbance"
            )
        typer.echo(
            f"Fig. 4.10 (simulated, {subject}; mean RMS 1e-4 rad): {steps}; {falls} trial to "
            f"trial; limit-violation steps {entry['violation_steps']}{cancels}"
        )
    for name, entry in tables.pop("cautious", {}).items():
        (plain, careful), (m0, m1) = entry["mean_rms_rad"], entry["margins"]
        typer.echo(
            f"cautious {entry['k']:g} sigma (simulated, {name}): mean RMS {plain * 1e4:.1f} -> "
            f"{careful * 1e4:.1f}e-4 rad; closest approach to a position limit "
            f"{m0['position_rad']:.4f} -> {m1['position_rad']:.4f} rad, to the velocity limit "
            f"{m0['velocity_rad_s']:.3f} -> {m1['velocity_rad_s']:.3f} rad/s"
        )
    for subject, entry in tables.pop("T4.4", {}).items():
        typer.echo(f"T4.4 (simulated, {subject}; ours / thesis):")
        for name, cell in entry["controllers"].items():
            ours, published = cell["ours"], cell["thesis"]
            typer.echo(
                f"  {name}: RMS {_fmt(ours['rms_rad'], 4)} / {_fmt(published['rms_rad'], 4)} rad, "
                f"mean {ours['mean_rad']:.4f} / {published['mean_rad']:.4f}, normalised "
                f"{ours['normalised']:.2f} / {published['normalised']:.2f}, step "
                f"{ours['step_ms']:.3f} / {published['step_ms']:.3f} ms"
            )
        holds = "holds" if entry["ranking_holds"] else "does NOT hold"
        typer.echo(
            f"  ranking {' < '.join(entry['ranking'])} {holds}; lbmpc-ism limit-violation steps "
            f"{entry['learned_violation_steps']}"
        )
    for table, columns in tables.items():
        typer.echo(f"{table} (simulated; mean RMS of seven joints, 1e-4 rad, ours / thesis):")
        for column, entry in columns.items():
            cells = ", ".join(
                f"{c} {v['ours']:.0f} / {'-' if v['thesis'] is None else v['thesis']}"
                for c, v in entry["rms_1e-4_rad"].items()
            )
            holds = "holds" if entry["ranking_holds"] else "does NOT hold"
            chatter = entry.get("smc_chatters_most")
            typer.echo(
                f"  {column}: {cells}; ranking {' < '.join(entry['ranking'])} {holds}; "
                f"MPC limit-violation steps {entry['mpc_violation_steps']}"
                + ("" if chatter is None else f"; smc chatters most: {'yes' if chatter else 'no'}")
            )


def _fmt(values: list[float], digits: int = 2) -> str:
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"
