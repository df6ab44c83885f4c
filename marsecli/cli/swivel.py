"""``marse train-gp``, ``marse tune-discomfort`` and ``marse eval-hik``: the swivel-angle models
of chapter 3 (:mod:`marsecli.stages.swivel`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    RobotOption,
    SeedOption,
    app,
    echo_result,
    handles_errors,
)
from marsecli.io.artifacts import atomic_path
from marsecli.io.jsontext import dumps
from marsecli.robot.arm import load_arm


def _swivel_stages():
    """The swivel stages, imported on first use (they load torch)."""
    from marsecli.stages import swivel

    return swivel


@app.command("train-gp")
@handles_errors
def train_gp(
    data: Annotated[Path, typer.Argument(help="Ingested Kinect set (marse.kinect/1) with splits.")],
    out: Annotated[Path, typer.Option("--out", help="GP model to write (marse.swivel-gp/1).")],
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
    data: Annotated[Path, typer.Argument(help="Ingested Kinect set (marse.kinect/1) with splits.")],
    out: Annotated[Path, typer.Option("--out", help="Weights to write (marse.discomfort/1).")],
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
    motions: Annotated[list[Path], typer.Argument(help="Ingested test motions (marse.kinect/1).")],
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
