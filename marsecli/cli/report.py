"""``marse report``: the report of a run (:mod:`marsecli.stages.report`)."""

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
from marsecli.report import RESULTS
from marsecli.robot.arm import load_arm


def _result_option(name: str):
    return typer.Option(help=f"{RESULTS[name][0].upper()}{RESULTS[name][1:]}.")


@app.command()
@handles_errors
def report(
    out: Annotated[Path, typer.Option("--out", help="Folder of report.md and index.html.")] = Path(
        "reports/thesis"
    ),
    hik: Annotated[Path | None, _result_option("hik")] = None,
    swivel_loso: Annotated[Path | None, _result_option("swivel_loso")] = None,
    ch3: Annotated[Path | None, _result_option("ch3")] = None,
    ch3_explicit: Annotated[Path | None, _result_option("ch3_explicit")] = None,
    ch3_offset: Annotated[Path | None, _result_option("ch3_offset")] = None,
    mpc: Annotated[Path | None, _result_option("mpc")] = None,
    tube: Annotated[Path | None, _result_option("tube")] = None,
    ch4: Annotated[Path | None, _result_option("ch4")] = None,
    ch4_explicit: Annotated[Path | None, _result_option("ch4_explicit")] = None,
    emg: Annotated[Path | None, _result_option("emg")] = None,
    emg_model: Annotated[Path | None, _result_option("emg_model")] = None,
    emg_real: Annotated[Path | None, _result_option("emg_real")] = None,
    ch5: Annotated[Path | None, _result_option("ch5")] = None,
    faults: Annotated[Path | None, _result_option("faults")] = None,
    sweep: Annotated[Path | None, _result_option("sweep")] = None,
    identify: Annotated[Path | None, _result_option("identify")] = None,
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
        swivel_loso=swivel_loso,
        ch3=ch3,
        ch3_explicit=ch3_explicit,
        ch3_offset=ch3_offset,
        mpc=mpc,
        tube=tube,
        ch4=ch4,
        ch4_explicit=ch4_explicit,
        emg=emg,
        emg_model=emg_model,
        emg_real=emg_real,
        ch5=ch5,
        faults=faults,
        sweep=sweep,
        identify=identify,
    )
    if as_json:
        echo_result(result, True)
        return
    typer.echo(f"report ({len(result.sections)} sections) -> {result.index}")
    for title in result.sections:
        typer.echo(f"  {title}")
