"""``marse evaluate``: the metrics and tables of simulated trials
(:mod:`marsecli.stages.evaluate`)."""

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
from marsecli.control import catalogue
from marsecli.io.contracts import TRIAL
from marsecli.io.jsontext import dumps
from marsecli.io.outputs import claim_outputs
from marsecli.io.results import Evaluation, write_json
from marsecli.report.tables import evaluation_tables
from marsecli.robot.arm import N_JOINTS, load_arm


@app.command()
@handles_errors
def evaluate(
    trials: Annotated[list[Path], typer.Argument(help=f"Trial artifacts ({TRIAL.schema}).")],
    out: ResultOption = None,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Tracking RMS per joint (and mean of seven), torque RMS, chattering, violations, timing;
    the commanded torque as a drive sees it (power above 50 Hz, slew, jumps), torque beyond its
    limits as commanded and as applied, the MPC's optimal / dual-mode / fallback shares; the
    tables the trials cover (T3.8, T3.9, T4.4, Fig. 4.10, T5.4, T5.5)."""
    from marsecli.stages.evaluate import evaluate as run

    claim_outputs([out], inputs=[*trials, robot])
    result = run(load_arm(robot), trials)
    if out is not None:
        write_json(out, result)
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
            + (mpc if catalogue.entry(row["controller"]).uses_mpc else "")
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
    for table in evaluation_tables(Evaluation.from_json(result)):
        echo_table(table)
