"""The ``marse`` command line: a thin typer layer over :mod:`marsecli.stages`.

Each command parses its options, calls one stage function and prints a short result (or JSON
with ``--json``). Known bad input (:class:`~marsecli.errors.MarseError`, unreadable files) ends
in one ``error: …`` line on stderr and exit status 1, never a traceback.
"""

import math
import sys
from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli import inspect as _inspect_command  # noqa: F401  (registers its commands)
from marsecli.cli import kinect as _kinect_commands  # noqa: F401
from marsecli.cli import live as _live_commands  # noqa: F401
from marsecli.cli import view as _view_command  # noqa: F401
from marsecli.cli.app import (
    ControllersOption,
    DurationOption,
    ExercisesOption,
    JsonOption,
    LimitsOption,
    RobotOption,
    SchedulerOption,
    SeedOption,
    WorkersOption,
    app,
    echo_result,
    handles_errors,
    model_app,
    run,
    trajectory_app,
)
from marsecli.cli.myo import warn_saturation
from marsecli.errors import MarseError
from marsecli.io.artifacts import atomic_path
from marsecli.io.contracts import (
    DISCOMFORT,
    DISTURBANCE,
    EMG,
    EMG_MODEL,
    KINECT,
    MPC,
    SWIVEL_GP,
    TRIAL,
    TUBE,
)
from marsecli.io.jsontext import dumps
from marsecli.io.outputs import Stopped, install_signal_handlers
from marsecli.report import RESULTS
from marsecli.robot.arm import arm_to_toml, load_arm
from marsecli.stages import kinematics as kin_stage
from marsecli.stages import model as model_stage
from marsecli.swivel.store import STD_MAX

__all__ = ["app", "main"]


@app.command()
@handles_errors
def ik(
    targets: Annotated[
        Path, typer.Argument(help="CSV with t,wx,wy,wz,alpha,beta,gamma[,psi] (s, m, rad).")
    ],
    out: Annotated[Path, typer.Option("--out", help="Joint trajectory t,q1..q7 (.csv, or .h5).")],
    swivel: Annotated[
        str | None,
        typer.Option(
            "--swivel",
            help="Radians, a column name, gp:MODEL.h5, discomfort:MODEL.h5 or jacobian; default: "
            "the psi column, else the GP in models/swivel_gp.h5.",
        ),
    ] = None,
    std_max: Annotated[
        float, typer.Option(help="Flag targets whose GP swivel std exceeds this (rad).")
    ] = STD_MAX,
    on_infeasible: Annotated[
        str,
        typer.Option(
            "--on-infeasible",
            help="A preferred swivel angle outside the limits: 'project' it to the nearest "
            "feasible one, 'refuse' the file, or 'skip' the target. Unreachable targets are "
            "refused, or skipped with 'skip'.",
        ),
    ] = "project",
    swivel_rate: Annotated[
        float | None,
        typer.Option(
            "--swivel-rate",
            help="Smooth the projected swivel angle inside the feasible set: at most this "
            "rate (rad/s); a step it cannot keep is flagged as a discontinuity.",
        ),
    ] = None,
    robot: RobotOption = None,
    limits: LimitsOption = None,
    as_json: JsonOption = False,
) -> None:
    """Human-like inverse kinematics (3.17)-(3.30): task-space targets to joint angles, each
    swivel angle projected onto the feasible set of its target; status per target."""
    summary = kin_stage.inverse(
        load_arm(robot), targets, out, swivel, limits, std_max, on_infeasible, swivel_rate
    )
    if as_json:
        typer.echo(dumps(summary.__dict__))
        return
    counts = summary.status_counts
    typer.echo(
        f"{summary.rows} of {summary.targets_in} targets -> {out}; swivel from "
        f"{summary.swivel_source}; FK residual {summary.max_position_error_m:.2e} m, within "
        f"'{summary.limits}' limits"
    )
    if counts.get("projected"):
        typer.echo(
            f"{counts['projected']} swivel angles projected onto the feasible set (largest "
            f"{summary.max_shift_rad:.4f} rad, RMS {summary.rms_shift_rad:.4f} rad); the "
            "status column names them"
        )
    for name, what in (
        ("discontinuity", "jump between feasible swivel bands"),
        ("skipped", "left out"),
    ):
        rows = [row for row in summary.targets if name in row["status"]]
        if rows:
            where = ", ".join(
                str(row.get("line", row.get("sample")))
                + (f" ({row['reason']})" if "reason" in row else "")
                for row in rows[:10]
            )
            typer.echo(f"warning: {len(rows)} targets {what}, first: {where}", err=True)
    if summary.flagged:
        lines = ", ".join(map(str, summary.flagged_lines))
        typer.echo(
            f"warning: {summary.flagged} targets have a GP swivel std above {std_max} rad "
            f"(outside the training data), first lines: {lines}",
            err=True,
        )


@app.command()
@handles_errors
def fk(
    joints: Annotated[Path, typer.Argument(help="Joint trajectory t,q1..q7 (rad), .csv or .h5.")],
    out: Annotated[
        Path, typer.Option("--out", help="Task-space CSV t,wx,wy,wz,alpha,beta,gamma,psi.")
    ],
    robot: RobotOption = None,
    limits: LimitsOption = None,
    as_json: JsonOption = False,
) -> None:
    """Forward kinematics (3.3)-(3.9): joint angles to wrist pose and swivel angle."""
    rows = kin_stage.forward(load_arm(robot), joints, out, limits)
    if as_json:
        typer.echo(dumps({"rows": rows, "out": str(out)}))
    else:
        typer.echo(f"{rows} configurations -> {out}")


@model_app.command("show")
@handles_errors
def model_show(
    robot: RobotOption = None,
    as_json: JsonOption = False,
    as_toml: Annotated[
        bool, typer.Option("--toml", help="Print the arm as an editable TOML file.")
    ] = False,
) -> None:
    """The mDH table, limits and masses, and a numerical check of the model."""
    description = load_arm(robot)
    if as_toml:
        typer.echo(arm_to_toml(description), nl=False)
        return
    info = model_stage.describe(description)
    if as_json:
        typer.echo(dumps(info, indent=2))
        return
    typer.echo(f"{info['name']}  (mDH, modified Denavit-Hartenberg)")
    typer.echo(" i   alpha_{i-1}(deg)   a_{i-1}(m)   d_i(m)   offset(deg)   mass(kg)")
    for row, mass in zip(info["mdh"], info["mass_kg"], strict=True):
        typer.echo(
            f"{row['joint']:>2}   {_deg(row['alpha_rad']):>14.1f}   {row['a_m']:>10.3f}   "
            f"{row['d_m']:>6.3f}   {_deg(row['theta_offset_rad']):>11.1f}   {mass:>8.2f}"
        )
    for name, box in info["joint_limits_deg"].items():
        typer.echo(f"limits '{name}' (deg): lower {_fmt(box['lower'])} upper {_fmt(box['upper'])}")
    typer.echo(f"torque (N m): min {_fmt(info['torque_min_nm'])} max {_fmt(info['torque_max_nm'])}")
    check = info["check"]
    typer.echo(
        f"check over {check['samples']} configurations: "
        f"FK closed form vs Pinocchio {check['fk_closed_form_vs_pinocchio']:.1e}, "
        f"URDF round trip M {check['urdf_mass_matrix_diff']:.1e} "
        f"G {check['urdf_gravity_diff_nm']:.1e}, "
        f"min eig(M) {check['min_mass_matrix_eigenvalue']:.3g}, "
        f"gravity within torque limits: {check['gravity_within_torque_limits']}"
    )


@model_app.command("export-urdf")
@handles_errors
def model_export_urdf(
    out: Annotated[Path, typer.Option("--out", help="URDF file to write.")],
    robot: RobotOption = None,
) -> None:
    """Write the arm as URDF (Pinocchio loads it back with identical kinematics and dynamics)."""
    model_stage.export_urdf(load_arm(robot), out)
    typer.echo(f"wrote {out}")


@trajectory_app.command("infinity")
@handles_errors
def trajectory_infinity(
    out: Annotated[Path, typer.Option("--out", help="Task-space CSV to write.")],
    period: Annotated[
        float, typer.Option(help="Period T_sim in seconds (8 in ch. 2, 16 in ch. 4).")
    ] = 16.0,
    rate: Annotated[float, typer.Option(help="Samples per second.")] = 1000.0,
    as_published: Annotated[
        bool,
        typer.Option("--as-published", help="Use (2.44) unshifted (it leaves the T4.1 workspace)."),
    ] = False,
    swivel: Annotated[
        str | None,
        typer.Option(help="Let a model choose psi: gp:MODEL.h5, discomfort:MODEL.h5 or jacobian."),
    ] = None,
    on_infeasible: Annotated[
        str | None,
        typer.Option(
            "--on-infeasible",
            help="project, refuse or skip a psi outside the limits; default: project a "
            "model's psi, refuse the exercise's own.",
        ),
    ] = None,
    swivel_rate: Annotated[
        float | None,
        typer.Option("--swivel-rate", help="Bound on the projected swivel rate (rad/s)."),
    ] = None,
    robot: RobotOption = None,
    limits: LimitsOption = None,
) -> None:
    """The infinity-shaped exercise (2.44), checked against the joint limits before writing."""
    targets, solution = kin_stage.write_infinity(
        load_arm(robot),
        out,
        period,
        rate,
        as_published,
        limits,
        swivel,
        on_infeasible,
        swivel_rate,
    )
    typer.echo(f"{len(targets.t)} targets over {period:g} s -> {out}")
    moved = int((solution.status[solution.kept] & 1).sum())
    jumps = int((solution.jump != 0).sum())
    if moved or jumps:
        typer.echo(
            f"{moved} swivel angles projected onto the feasible set (largest "
            f"{float(abs(solution.shift[solution.kept]).max()):.4f} rad), {jumps} discontinuities"
        )


def _swivel_stages():
    """The swivel stages, imported on first use (they load torch)."""
    from marsecli.stages import swivel

    return swivel


@app.command("train-gp")
@handles_errors
def train_gp(
    data: Annotated[
        Path, typer.Argument(help=f"Ingested Kinect set ({KINECT.schema}) with splits.")
    ],
    out: Annotated[Path, typer.Option("--out", help=f"GP model to write ({SWIVEL_GP.schema}).")],
    points: Annotated[int, typer.Option(help="Training points p of the GP (T3.2: 20).")] = 20,
    initial: Annotated[int, typer.Option(help="Random initial models.")] = 100,
    elite: Annotated[int, typer.Option(help="Best initial models refined.")] = 4,
    iterations: Annotated[
        int, typer.Option(help="Gradient-ascent iterations per elite model.")
    ] = 500,
    seed: SeedOption = 0,
    as_json: JsonOption = False,
) -> None:
    """Train the GP swivel model (3.47)-(3.54): multi-start, elite, LML gradient ascent (T3.2)."""
    result = _swivel_stages().train_gp(
        data, out, seed=seed, points=points, initial=initial, elite=elite, iterations=iterations
    )
    echo_result(result, as_json)


@app.command("tune-discomfort")
@handles_errors
def tune_discomfort(
    data: Annotated[
        Path, typer.Argument(help=f"Ingested Kinect set ({KINECT.schema}) with splits.")
    ],
    out: Annotated[Path, typer.Option("--out", help=f"Weights to write ({DISCOMFORT.schema}).")],
    points: Annotated[int, typer.Option(help="Training targets used (T3.2: 300).")] = 300,
    initial: Annotated[int, typer.Option(help="Random initial weight sets.")] = 100,
    elite: Annotated[int, typer.Option(help="Best initial sets refined.")] = 4,
    iterations: Annotated[int, typer.Option(help="Gradient iterations per elite set.")] = 500,
    seed: SeedOption = 0,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Fit the discomfort-index weights E1, E2, E3, psi_n (3.42)-(3.45) to measured swivel."""
    result = _swivel_stages().tune_discomfort_weights(
        data,
        out,
        load_arm(robot),
        seed=seed,
        points=points,
        initial=initial,
        elite=elite,
        iterations=iterations,
    )
    echo_result(result, as_json)


@app.command("eval-hik")
@handles_errors
def eval_hik(
    motions: Annotated[
        list[Path], typer.Argument(help=f"Ingested test motions ({KINECT.schema}).")
    ],
    gp: Annotated[Path, typer.Option(help="GP model.")] = Path("models/swivel_gp.h5"),
    discomfort: Annotated[Path, typer.Option(help="Discomfort weights.")] = Path(
        "models/discomfort.h5"
    ),
    out: Annotated[Path | None, typer.Option(help="Also write the results as JSON here.")] = None,
    robot: RobotOption = None,
    limits: Annotated[
        str, typer.Option("--limits", help="Joint limits of the feasible swivel sets.")
    ] = "workspace",
    as_json: JsonOption = False,
) -> None:
    """T3.6 and T3.3: RMS swivel error per motion, time per query: GP, discomfort, Jacobian;
    T3.6 again with each estimate projected onto its target's feasible swivel set."""
    result = _swivel_stages().evaluate_hik(motions, gp, discomfort, load_arm(robot), limits)
    if out is not None:
        with atomic_path(out) as tmp:
            tmp.write_text(dumps(result, indent=2) + "\n")
    if as_json:
        typer.echo(dumps(result, indent=2))
        return
    label = " (synthetic recordings)" if result["synthetic_data"] else ""
    typer.echo(f"T3.6 RMS swivel error (rad){label}: ours | thesis")
    for motion, row in result["T3.6_rms_rad"].items():
        cells = []
        for method in ("jacobian", "discomfort", "gp"):
            ref = row.get("thesis", {}).get(method)
            cells.append(
                f"{method} {row[method]:.4f}" + (f" | {ref:.4f}" if ref is not None else "")
            )
        typer.echo(
            f"  {motion:18s} "
            + "   ".join(cells)
            + ("" if row["ranking_as_thesis"] else "  (ranking differs)")
        )
    per = result["T3.3_per_query_ms"]
    typer.echo(
        "T3.3 time per query (ms): "
        + ", ".join(
            f"{m} {per['ours'][m]:.4f} | {per['thesis'][m]}"
            for m in ("jacobian", "discomfort", "gp")
        )
    )
    typer.echo(f"ranking GP < discomfort < Jacobian on every motion: {result['ranking_holds']}")
    typer.echo(
        "T3.6 with projection onto the feasible swivel set (rad): RMS before -> after, "
        "share projected"
    )
    for motion, row in result["T3.6_projected"].items():
        cells = [
            f"{m} {row[m]['rms_before']:.4f} -> {row[m]['rms_after']:.4f} "
            f"({100 * row[m]['projected_share']:.0f} %)"
            for m in ("jacobian", "discomfort", "gp")
            if row[m]["rms_after"] is not None
        ]
        typer.echo(
            f"  {motion:18s} "
            + "   ".join(cells)
            + ("" if row["ranking_as_thesis"] else "  (ranking differs)")
        )
    typer.echo(
        "ranking GP < discomfort < Jacobian with projection on every motion: "
        f"{result['ranking_holds_projected']}"
    )


@app.command()
@handles_errors
def bench(
    as_json: JsonOption = False,
    quick: Annotated[bool, typer.Option(help="Fewer repetitions (for a smoke test).")] = False,
    config: Annotated[
        Path, typer.Option(help="Pipeline config with the \\[mpc] section to tune.")
    ] = Path("pipelines/chapter3.toml"),
) -> None:
    """Performance figures (docs/commands.md), each against a reference measured in the same run."""
    from marsecli.bench import run_bench

    result = run_bench(quick=quick, config=config)
    if as_json:
        typer.echo(dumps(result, indent=2))
        return
    for name, row in result.items():
        verdict = "ok" if row["pass"] else "MISSED"
        typer.echo(f"{name:28s} {row['summary']}  target {row['target']}  {verdict}")


@app.command("tune-mpc")
@handles_errors
def tune_mpc(
    config: Annotated[
        Path, typer.Option(help="TOML with an \\[mpc] section (K1, K2, Q, R, eta, …).")
    ],
    out: Annotated[Path, typer.Option("--out", help=f"Terminal ingredients ({MPC.schema}).")],
    repair: Annotated[
        bool, typer.Option("--repair", help="Replace a failing eta by one that holds, recorded.")
    ] = False,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Terminal ingredients (3.83)-(3.87): check K_mpc and eta, solve P, the terminal level."""
    from marsecli.stages.mpc import tune_mpc as run

    result = run(load_arm(robot), config, out, repair=repair)
    if as_json:
        typer.echo(dumps(result, indent=2))
        return
    checks = result["checks"]
    typer.echo(f"eta: {checks['eta']} (bound {checks['eta_bound']:.4g}) -> {result['eta']:.4g}")
    real = checks["real_eigenvalues_3_84"]
    if not real["holds"]:
        typer.echo(f"note: k_i2^2 + 4 k_i1 > 0 (3.84) fails for joints {real['failing_joints']}")
    alpha = checks["alpha"]
    typer.echo(
        f"terminal level: {result['alpha']:.4g} (input bound {alpha['input_bound']:.4g}, "
        f"state bound {alpha['state_bound']:.4g}, requested {alpha['requested']})"
    )
    typer.echo("P11 ours " + ", ".join(f"{x:.1f}" for x in result["P11"]))
    typer.echo("P11 thesis " + ", ".join(f"{x:g}" for x in result["published_P"]["P11"]))
    typer.echo(f"-> {out}")


@app.command("build-tube")
@handles_errors
def build_tube(
    trial: Annotated[
        Path,
        typer.Argument(
            help=f"A trial ({TRIAL.schema}) whose mismatch builds the tube, or a disturbance "
            f"model ({DISTURBANCE.schema}) whose learning residual does."
        ),
    ],
    out: Annotated[Path, typer.Option("--out", help=f"Tube artifact ({TUBE.schema}).")],
    mpc: Annotated[Path, typer.Option(help="Tuned MPC (for K and the input box).")] = Path(
        "models/mpc.h5"
    ),
    limits: Annotated[str, typer.Option(help="State limits to tighten.")] = "exercise",
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Tube set (2.75): per-joint convex hulls and ellipses of the measured model mismatch."""
    from marsecli.stages.mpc import build_tube as run

    echo_result(run(load_arm(robot), trial, mpc, out, limits), as_json)


@app.command()
@handles_errors
def simulate(
    out: Annotated[Path, typer.Option("--out", help=f"Trial artifact to write ({TRIAL.schema}).")],
    controller: Annotated[
        str, typer.Option(help="smc, smc-erl, mpc, mpc-ism, lbmpc, lbmpc-ism or fxt-sta-ppc.")
    ] = "smc-erl",
    trajectory: Annotated[
        str,
        typer.Option(
            help="pick-and-place, diagonal-reaching, elbow-flexion, infinity, rest, or a task CSV."
        ),
    ] = "pick-and-place",
    subject: Annotated[
        str | None,
        typer.Option(help="Wearer (subject-1..3, subject-ch45, random); none if absent."),
    ] = None,
    config: Annotated[
        Path | None, typer.Option(help="TOML with \\[plant] and \\[trial] settings.")
    ] = None,
    offset: Annotated[
        str, typer.Option(help="Initial offset, deg: one value for every joint, or seven.")
    ] = "0",
    recording: Annotated[
        Path | None, typer.Option(help="mirror: the Myo session folder (left arm).")
    ] = None,
    emg: Annotated[
        Path, typer.Option(help="mirror: the wrist classifier of `marse train-emg`.")
    ] = Path("models/emg_cnn.h5"),
    scale: Annotated[float, typer.Option(help="True link parameters x this (ch. 5: 1.6).")] = 1.0,
    mpc: Annotated[
        Path | None, typer.Option(help="Tuned MPC (marse tune-mpc); default models/mpc.h5.")
    ] = None,
    tube: Annotated[
        Path | None, typer.Option(help="Tube (marse build-tube) tightening the MPC's constraints.")
    ] = None,
    disturbance: Annotated[
        Path | None,
        typer.Option(help="GP disturbance model (marse train-disturbance), for lbmpc(-ism)."),
    ] = None,
    cautious: Annotated[
        float,
        typer.Option(help="lbmpc(-ism): tighten the state constraints by k std of the GP."),
    ] = 0.0,
    supervisor: Annotated[
        bool,
        typer.Option(
            "--supervisor", help="Run the controller inside the safety supervisor ([safety])."
        ),
    ] = False,
    faults: Annotated[
        str,
        typer.Option(help="Faults to inject: kind:joint:start:duration:size, comma-separated."),
    ] = "",
    duration: DurationOption = None,
    discretisation: Annotated[
        str | None,
        typer.Option(
            help="Switching terms of smc, smc-erl and the ISM: implicit or explicit; "
            "default the config's \\[control] (implicit)."
        ),
    ] = None,
    seed: SeedOption = 0,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """One simulated closed-loop trial at 1 kHz on the true plant (robot + wearer + unknowns)."""
    from marsecli.sim.faults import parse_faults
    from marsecli.stages.trials import simulate as run

    result = run(
        load_arm(robot),
        out,
        controller=controller,
        trajectory=trajectory,
        subject=subject,
        config=config,
        seed=seed,
        offset_deg=_offsets(offset),
        scale=scale,
        mpc=mpc,
        tube=tube,
        disturbance=disturbance,
        cautious=cautious,
        recording=recording,
        emg=emg,
        supervised=supervisor,
        faults=parse_faults(faults),
        duration=duration,
        discretisation=discretisation,
    )
    echo_result(result, as_json)
    if "emg_saturated_s" in result:
        warn_saturation([recording], [result["emg_saturated_s"]])


def _offsets(text: str) -> float | tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) not in (1, 7) or not all(math.isfinite(v) and abs(v) <= 360 for v in values):
        raise MarseError(
            f"--offset needs one value or seven, comma-separated, each within +-360 deg, "
            f"not '{text}'"
        )
    return values[0] if len(values) == 1 else values


@app.command()
@handles_errors
def faults(
    scenarios: Annotated[
        list[str] | None,
        typer.Argument(
            help="Fault schedules, each kind:joint:start:duration:size[,...]; default: one of "
            "every kind (marsecli.stages.faults.DEFAULT_SCENARIOS)."
        ),
    ] = None,
    out: Annotated[
        Path, typer.Option("--out", help="Folder for the campaign's trials and campaign.json.")
    ] = Path("reports/faults"),
    controllers: ControllersOption = "smc,smc-erl,mpc,mpc-ism,fxt-sta-ppc",
    trajectories: ExercisesOption = "elbow-flexion,pick-and-place",
    subject: Annotated[
        str | None,
        typer.Option(help="Wearer (subject-1..3, subject-ch45, random); none if absent."),
    ] = None,
    config: Annotated[Path | None, typer.Option(help="TOML config for every cell.")] = None,
    mpc: Annotated[Path | None, typer.Option(help="Tuned MPC for the MPC controllers.")] = None,
    duration: DurationOption = None,
    scheduler: SchedulerOption = "none",
    workers: WorkersOption = 2,
    seed: SeedOption = 0,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """A fault campaign: every scenario x controller x exercise, with the supervisor and without
    (simulated); limit violations, protective stops and events per cell, and the checks that no
    violation gets through the supervisor, written to OUT/campaign.json."""
    from marsecli.stages.faults import DEFAULT_SCENARIOS, campaign

    result = campaign(
        load_arm(robot),
        out,
        scenarios=scenarios or DEFAULT_SCENARIOS,
        controllers=[c for c in controllers.split(",") if c],
        trajectories=[t for t in trajectories.split(",") if t],
        subject=subject,
        config=config,
        mpc=mpc,
        seed=seed,
        duration=duration,
        scheduler=scheduler,
        workers=workers,
    )
    if as_json:
        echo_result(result, True)
        return
    typer.echo(
        f"fault campaign (simulated, subject {result['subject']}): scenario | controller | "
        "exercise | supervisor | violation steps pos/vel/torque (beyond baseline) | protective "
        "stop (under 1 deg/s after) | fault answered | RMS x baseline"
    )
    for cell in result["cells"]:
        v = cell["violations"]
        stop, still = cell["protective_stop_s"], cell["still_after_s"]
        stopped = "-" if stop is None else f"{stop:.3f} s"
        if stop is not None:
            stopped += " (never)" if still is None else f" ({still:.3f} s)"
        typer.echo(
            f"  {cell['scenario']} | {cell['controller']} | {cell['trajectory']} | "
            f"{'on' if cell['supervisor'] else 'off'} | {v['position_steps']}/"
            f"{v['velocity_steps']}/{v['torque_steps']} ({cell['beyond_baseline_steps']}) | "
            f"{stopped} | {cell['answered'] or '-'} | {cell['rms_ratio']:.2f}"
        )
    checks = result["checks"]
    shown = ", ".join(
        f"{k} {'yes' if v else 'NO'}" for k, v in checks["unsupervised_violations_shown"].items()
    )
    typer.echo(
        f"violation steps: supervisor on {checks['supervised_violation_steps']}, off "
        f"{checks['unsupervised_violation_steps']}; unanswered faults "
        f"{len(checks['unanswered'])}; stops {checks['stops']}, late "
        f"{len(checks['stops_late'])} (stop time {checks['stop_time_s']} s); without the "
        f"supervisor, violations beyond the baseline for: {shown or '-'}"
    )
    typer.echo(
        f"campaign checks: {'passed' if checks['passed'] else 'FAILED'} -> {out / 'campaign.json'}"
    )


@app.command("train-disturbance")
@handles_errors
def train_disturbance(
    trials: Annotated[
        list[Path], typer.Argument(help=f"Trials of an MPC controller ({TRIAL.schema}).")
    ],
    out: Annotated[Path, typer.Option("--out", help=f"Disturbance model ({DISTURBANCE.schema}).")],
    points: Annotated[int, typer.Option(help="Inducing points m per GP (thesis: 30).")] = 30,
    seed: SeedOption = 0,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """GP disturbance model (4.27)-(4.33) from one or more trials, for lbmpc-ism."""
    from marsecli.stages.disturbance import train as run

    echo_result(run(load_arm(robot), trials, out, points=points, seed=seed), as_json)


@app.command("train-emg")
@handles_errors
def train_emg(
    windows: Annotated[Path, typer.Argument(help=f"EMG windows of `marse ingest` ({EMG.schema}).")],
    out: Annotated[Path, typer.Option("--out", help=f"Classifier model ({EMG_MODEL.schema}).")],
    iterations: Annotated[int, typer.Option(help="Adam iterations of each CNN.")] = 1000,
    seed: SeedOption = 0,
    as_json: JsonOption = False,
) -> None:
    """The CNN of Fig. 5.4 (313 parameters) and the GP/LDA/SVM baselines on T5.2's three
    feature pairs; prints T5.2 beside the thesis."""
    from marsecli.stages.emg import train as run
    from marsecli.wrist.thesis import MOVEMENT_PAIRS

    result = run(windows, out, seed=seed, iterations=iterations)
    if as_json:
        echo_result(result, True)
        return
    typer.echo(f"out: {result['out']}, streaming CNN on {result['chosen']}")
    kind = "synthetic EMG" if result["synthetic"] else "EMG"
    typer.echo(
        f"T5.2 test accuracy on {kind}, % (ours / thesis): flexion-extension, ulnar-radial, "
        "pronation-supination; all seven classes"
    )
    for name, pairs in result["accuracy"].items():
        for pair, ours in pairs.items():
            thesis = result["thesis"].get(name, {}).get(pair, {})
            cells = ", ".join(
                f"{ours[m]:.2f} / " + (f"{thesis[m]:.2f}" if m in thesis else "-")
                for m in MOVEMENT_PAIRS
            )
            typer.echo(f"  {name:4s} {pair:8s} {cells}; {ours['all']:.2f}")


@app.command()
@handles_errors
def evaluate(
    trials: Annotated[list[Path], typer.Argument(help=f"Trial artifacts ({TRIAL.schema}).")],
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


@app.command()
@handles_errors
def sweep(
    out: Annotated[
        Path, typer.Option("--out", help="The sweep's HDF5 table (resumed if it exists).")
    ] = Path("reports/sweep/sweep.h5"),
    controllers: ControllersOption = "smc-erl,mpc-ism,fxt-sta-ppc",
    trajectories: ExercisesOption = "elbow-flexion,pick-and-place",
    subjects: Annotated[
        str,
        typer.Option(help="Wearers: none, subject-1..3, subject-ch45, random (one per seed)."),
    ] = "random",
    seeds: Annotated[
        str, typer.Option(help="Seeds: 0,1,5 or ranges 0-199 (at most 100000 tasks in a grid).")
    ] = "0-3",
    config: Annotated[Path | None, typer.Option(help="TOML config for every task.")] = None,
    mpc: Annotated[Path | None, typer.Option(help="Tuned MPC for the MPC controllers.")] = None,
    duration: DurationOption = None,
    scheduler: SchedulerOption = "local",
    workers: WorkersOption = 2,
    restart: Annotated[
        bool,
        typer.Option(
            "--restart",
            help="Start over when the finished tasks were run with another config or grid "
            "(the table is replaced once the new one is complete).",
        ),
    ] = False,
    retry_failed: Annotated[
        bool, typer.Option("--retry-failed", help="Run the failed tasks again.")
    ] = False,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """A grid of simulated trials (controller x exercise x wearer x seed) as independent tasks;
    each finished task is journalled beside the table, so a sweep stopped in any way resumes
    when run again (finished tasks are not run again); the table is built at the end."""
    from marsecli.io.sweeptable import journal_path
    from marsecli.stages.sweep import parse_seeds, run_sweep

    def progress(row: dict) -> None:
        if not as_json:
            outcome = row["error"] or f"mean RMS {row['mean_rms_rad'] * 1e4:.1f}e-4 rad"
            typer.echo(f"  {row['task']}: {outcome} ({row['elapsed_s']:.1f} s)")

    try:
        result = run_sweep(
            load_arm(robot),
            out,
            controllers=[c for c in controllers.split(",") if c],
            trajectories=[t for t in trajectories.split(",") if t],
            subjects=[s for s in subjects.split(",") if s],
            seeds=parse_seeds(seeds),
            config=config,
            mpc=mpc,
            duration=duration,
            scheduler=scheduler,
            workers=workers,
            restart=restart,
            retry_failed=retry_failed,
            inputs=() if robot is None else (robot,),
            progress=progress,
        )
    except (KeyboardInterrupt, Stopped):
        if not as_json:
            typer.echo(
                f"sweep interrupted: the finished tasks are kept in {journal_path(out)}; run "
                "the same command again to resume"
            )
        raise
    if as_json:
        echo_result(result, True)
        return
    if result["torn_rows_dropped"]:
        typer.echo(
            f"warning: {journal_path(out)}: dropped its last row, cut short by a killed run; "
            "that task ran again",
            err=True,
        )
    merged = "; ".join(
        f"{k} {v if isinstance(v, str) else ', '.join(v)}" for k, v in result["merged"].items()
    )
    typer.echo(
        f"sweep (simulated): {result['tasks']} tasks in {out} ({result['ran']} run now, "
        f"{result['skipped']} already there)"
        + (f"; duplicate grid entries run once: {merged}" if merged else "")
    )
    for controller, entry in result["controllers"].items():
        q = entry["mean_rms_rad_quartiles"]
        spread = "-" if q is None else " / ".join(f"{v * 1e4:.1f}" for v in q)
        typer.echo(
            f"  {controller}: {entry['finished']} of {entry['tasks']} finished; mean RMS "
            f"min / q1 / median / q3 / max {spread} (1e-4 rad); violation steps "
            f"{entry['violation_steps']}"
        )
    for failure in result["failures"]:
        typer.echo(f"  failed: {failure['task']}: {failure['error']}")
    if result["failures"]:
        typer.echo("  (--retry-failed runs the failed tasks again)")
    if result["plot"]:
        typer.echo(f"  box plot: {result['plot']}")


def _result_option(name: str):
    return typer.Option(help=f"{RESULTS[name][0].upper()}{RESULTS[name][1:]}.")


@app.command()
@handles_errors
def report(
    out: Annotated[Path, typer.Option("--out", help="Folder of report.md and index.html.")] = Path(
        "reports/thesis"
    ),
    hik: Annotated[Path | None, _result_option("hik")] = None,
    ch3: Annotated[Path | None, _result_option("ch3")] = None,
    ch3_explicit: Annotated[Path | None, _result_option("ch3_explicit")] = None,
    ch3_offset: Annotated[Path | None, _result_option("ch3_offset")] = None,
    mpc: Annotated[Path | None, _result_option("mpc")] = None,
    tube: Annotated[Path | None, _result_option("tube")] = None,
    ch4: Annotated[Path | None, _result_option("ch4")] = None,
    ch4_explicit: Annotated[Path | None, _result_option("ch4_explicit")] = None,
    emg: Annotated[Path | None, _result_option("emg")] = None,
    emg_model: Annotated[Path | None, _result_option("emg_model")] = None,
    ch5: Annotated[Path | None, _result_option("ch5")] = None,
    faults: Annotated[Path | None, _result_option("faults")] = None,
    sweep: Annotated[Path | None, _result_option("sweep")] = None,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """The report of a run: a section for every result given, as report.md and a
    self-contained index.html (figures embedded; opens without a server)."""
    from marsecli.stages.report import build_report

    result = build_report(
        load_arm(robot),
        out,
        hik=hik,
        ch3=ch3,
        ch3_explicit=ch3_explicit,
        ch3_offset=ch3_offset,
        mpc=mpc,
        tube=tube,
        ch4=ch4,
        ch4_explicit=ch4_explicit,
        emg=emg,
        emg_model=emg_model,
        ch5=ch5,
        faults=faults,
        sweep=sweep,
    )
    if as_json:
        echo_result(result, True)
        return
    typer.echo(f"report ({len(result['sections'])} sections) -> {result['index']}")
    for title in result["sections"]:
        typer.echo(f"  {title}")


def _deg(rad: float) -> float:
    return rad * 180.0 / 3.141592653589793


def _fmt(values: list[float], digits: int = 2) -> str:
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"


def main() -> None:
    """Console entry point."""
    install_signal_handlers()
    sys.exit(run())
