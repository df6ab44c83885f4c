"""``marse evaluate``: the metrics and tables of simulated trials, and the metrics of live
sessions' logs (:mod:`marsecli.stages.evaluate`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    ResultOption,
    RobotOption,
    app,
    echo_table,
    handles_errors,
)
from marsecli.cli.show import saved_or_dumped
from marsecli.control import catalogue
from marsecli.io.contracts import LIVE, TRIAL
from marsecli.io.outputs import claim_outputs
from marsecli.report.tables import evaluation_tables
from marsecli.robot.arm import N_JOINTS, load_arm


@app.command()
@handles_errors
def evaluate(
    trials: Annotated[
        list[Path],
        typer.Argument(help=f"Trial artifacts ({TRIAL.schema}) or live logs ({LIVE.schema})."),
    ],
    out: ResultOption = None,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Tracking RMS per joint (and mean of seven), torque RMS, chattering, violations, timing;
    the commanded torque as a drive sees it (power above 50 Hz, slew, jumps), torque beyond its
    limits as commanded and as applied, the MPC's optimal / dual-mode / fallback shares; the
    tables the trials cover (T3.8, T3.9, T4.4, Fig. 4.10, T5.4, T5.5). A live session's log
    (marse live ... --out): its tracking against the reference the loop followed, the drive,
    the ticks and the supervisor."""
    from marsecli.stages.evaluate import evaluate as run

    claim_outputs([out], inputs=[*trials, robot])
    result = run(load_arm(robot), trials)
    if saved_or_dumped(result, out, as_json):
        return
    for path, row in result.trials.items():
        if row["live"]:
            _echo_live(path, row)
            continue
        v = row["violations"]
        mpc = f", MPC relaxed/fallback steps {row['relaxed']}/{row['fallbacks']}"
        typer.echo(
            f"{path}: {row['controller']} on {row['trajectory']} (subject {row['subject']}, "
            f"simulated): mean RMS {row['mean_rms_rad'] * 1e4:.0f}e-4 rad, chattering "
            f"{row['chattering_index']:.3g}, violations pos/vel/torque {v['position_steps']}/"
            f"{v['velocity_steps']}/{v['torque_steps']}, "
            f"step {row['step_time_median_s'] * 1e3:.3f} ms median, "
            f"{row['step_time_p99_s'] * 1e3:.3f} ms p99"
            + (mpc if catalogue.entry(row["controller"]).uses_mpc else "")
            + (", DIVERGED" if row["diverged"] else "")
        )
        _echo_drive(row["drive"])
        b = row["torque_beyond_limits"]
        typer.echo(
            f"  torque beyond its limits: commanded {b['commanded_steps']} steps "
            f"({_joints(b['commanded_per_joint'], 'd')}), applied {b['applied_steps']} "
            f"({_joints(b['applied_per_joint'], 'd')})"
        )
        if "mpc" in row:
            m = row["mpc"]
            typer.echo(
                f"  MPC steps: optimal {m['optimal']:.1%}, dual mode {m['dual_mode']:.1%}, "
                f"fallback {m['fallback']:.1%} (of {m['steps']})"
            )
        if "supervisor" in row:
            _echo_supervisor(row["supervisor"])
        if "funnel" in row:
            f = row["funnel"]
            bounds = f["settling_bound_s"] or [float("nan")] * N_JOINTS
            cells = ", ".join(
                ("-" if measured is None else f"{measured:.2f}") + f" ({bound:.2f})"
                for measured, bound in zip(f["offset_settling_s"], bounds, strict=True)
            )
            typer.echo(
                f"  funnel (5.42): outside {f['outside_steps']} steps, held at its edge "
                f"{f['edge_steps']}; settling from the initial offset per joint, s (fixed-time "
                f"bound (5.51)): {cells}"
            )
    for table in evaluation_tables(result):
        echo_table(table)


def _joints(values, form: str) -> str:
    return ", ".join(format(x, form) for x in values)


def _echo_live(path: str, row: dict) -> None:
    """A live session's lines: tracking, ticks, the drive, the torque beyond its limits, the
    supervisor."""
    ticks = row["ticks"] or {}
    typer.echo(
        f"{path}: {row['controller']} on {row['trajectory'].removeprefix('live ')} "
        f"(a live session, {row['duration_s']:.3f} s): mean RMS "
        f"{row['mean_rms_rad'] * 1e4:.0f}e-4 rad against the reference it followed (held "
        f"{row['reference_held_ticks']} ticks), position outside the limits "
        f"{row['violations']['position_steps']} steps; {ticks.get('ticks', '?')} ticks, "
        f"{ticks.get('deadline_misses', '?')} deadline misses"
    )
    _echo_drive(row["drive"])
    b = row["torque_beyond_limits"]
    typer.echo(
        f"  torque beyond its limits: commanded {b['applied_steps']} steps "
        f"({_joints(b['applied_per_joint'], 'd')})"
    )
    _echo_supervisor(row["supervisor"])
    if "frame_counts" in row:
        counts = ", ".join(f"{name} {n}" for name, n in row["frame_counts"].items())
        typer.echo(f"  skeleton frames: {counts}")


def _echo_drive(d: dict) -> None:
    typer.echo(
        f"  drive (commanded torque): power above 50 Hz {d['hf_share_total']:.1%} "
        f"({_joints(d['hf_share'], '.1%')}); slew p99/max "
        f"{d['slew_p99_total_nm_per_ms']:.3g}/{d['slew_max_total_nm_per_ms']:.3g} N m/ms "
        f"(p99 {_joints(d['slew_p99_nm_per_ms'], '.3g')}; max "
        f"{_joints(d['slew_max_nm_per_ms'], '.3g')}); steps jumping > 20 % of the range "
        f"{d['jump_share_total']:.2%}"
    )


def _echo_supervisor(sup: dict) -> None:
    stop = sup["protective_stop_s"]
    counts = ", ".join(f"{code} {n}" for code, n in sup["events"].items()) or "none"
    cause = f" ({sup['stop_cause']})" if stop is not None and sup.get("stop_cause") else ""
    typer.echo(
        "  supervisor: "
        + ("no protective stop" if stop is None else f"protective stop at {stop:.3f} s{cause}")
        + f"; events {counts}"
    )
