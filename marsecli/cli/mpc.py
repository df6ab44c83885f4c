"""``marse tune-mpc`` and ``marse build-tube``: the MPC's terminal ingredients and its tube
(:mod:`marsecli.stages.mpc`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    RobotOption,
    app,
    echo_result,
    handles_errors,
)
from marsecli.cli.show import listing, number, quantity, saved_or_dumped
from marsecli.io import project
from marsecli.io.contracts import DISTURBANCE, MPC, TRIAL, TUBE
from marsecli.io.outputs import claim_outputs
from marsecli.robot.arm import load_arm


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

    claim_outputs([out], inputs=[config, robot])
    result = run(load_arm(robot), config, out, repair=repair)
    if saved_or_dumped(result, None, as_json):
        return
    checks = result.checks
    typer.echo(
        f"eta: {checks['eta']} (bound {number(checks['eta_bound'])}) -> {number(result.eta)}"
    )
    real = checks["real_eigenvalues_3_84"]
    if not real["holds"]:
        joints = listing(real["failing_joints"])
        typer.echo(f"note: k_i2^2 + 4 k_i1 > 0 (3.84) fails for joints {joints}")
    alpha = checks["alpha"]
    typer.echo(
        f"terminal level: {number(result.alpha)} (input bound "
        f"{number(alpha['input_bound'])}, state bound {number(alpha['state_bound'])}, "
        f"requested {quantity(alpha['requested'])})"
    )
    typer.echo(f"P11 ours {listing(result.P11)}")
    typer.echo(f"P11 thesis {listing(result.published_P['P11'])}")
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
    mpc: Annotated[
        Path | None,
        typer.Option(
            help=f"Tuned MPC (for K and the input box); default the project's {project.MPC.path}."
        ),
    ] = None,
    limits: Annotated[str, typer.Option(help="State limits to tighten.")] = "exercise",
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Tube set (2.75): per-joint convex hulls and ellipses of the measured model mismatch."""
    from marsecli.stages.mpc import build_tube as run

    mpc = mpc or project.find_default(project.MPC)
    claim_outputs([out], inputs=[trial, mpc, robot])
    echo_result(run(load_arm(robot), trial, mpc, out, limits), as_json)
