"""``marse model show`` and ``marse model export-urdf``: the robot model
(:mod:`marsecli.stages.model`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    ResultOption,
    RobotOption,
    handles_errors,
    model_app,
)
from marsecli.cli.show import listing, saved_or_dumped, yes_no
from marsecli.robot.arm import arm_to_toml, load_arm
from marsecli.stages import model as model_stage


@model_app.command("show")
@handles_errors
def model_show(
    robot: RobotOption = None,
    out: ResultOption = None,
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
    if saved_or_dumped(info, out, as_json):
        return
    typer.echo(f"{info.name}  (mDH, modified Denavit-Hartenberg)")
    typer.echo(" i   alpha_{i-1}(deg)   a_{i-1}(m)   d_i(m)   offset(deg)   mass(kg)")
    for row, mass in zip(info.mdh, info.mass_kg, strict=True):
        typer.echo(
            f"{row.joint:>2}   {_deg(row.alpha_rad):>14.1f}   {row.a_m:>10.3f}   "
            f"{row.d_m:>6.3f}   {_deg(row.theta_offset_rad):>11.1f}   {mass:>8.2f}"
        )
    for name, box in info.joint_limits_deg.items():
        lower, upper = listing(box["lower"], "deg"), listing(box["upper"], "deg")
        typer.echo(f"limits '{name}': lower {lower}; upper {upper}")
    low, high = listing(info.torque_min_nm, "N m"), listing(info.torque_max_nm, "N m")
    typer.echo(f"torque: min {low}; max {high}")
    check = info.check
    typer.echo(
        f"check over {check.samples} configurations: "
        f"FK closed form vs Pinocchio {check.fk_closed_form_vs_pinocchio:.1e}, "
        f"URDF round trip M {check.urdf_mass_matrix_diff:.1e} "
        f"G {check.urdf_gravity_diff_nm:.1e}, "
        f"min eig(M) {check.min_mass_matrix_eigenvalue:.3g}, "
        f"gravity within torque limits: {yes_no(check.gravity_within_torque_limits)}"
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


def _deg(rad: float) -> float:
    return rad * 180.0 / 3.141592653589793
