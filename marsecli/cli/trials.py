"""``marse simulate``: one simulated closed-loop trial (:mod:`marsecli.stages.trials`)."""

import math
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    DurationOption,
    JsonOption,
    RobotOption,
    SeedOption,
    app,
    echo_result,
    handles_errors,
)
from marsecli.cli.myo import warn_saturation
from marsecli.control import catalogue
from marsecli.errors import MarseError
from marsecli.io.contracts import TRIAL
from marsecli.io.outputs import claim_outputs
from marsecli.io.project import EMG_CNN, MPC
from marsecli.robot.arm import N_JOINTS, load_arm
from marsecli.settings import did_you_mean

#: ``--config`` of the commands that run trials (simulate, sweep).
TrialConfigOption = Annotated[
    Path | None,
    typer.Option(help="TOML of the trials' settings: \\[plant], \\[trial], \\[control], ..."),
]
#: ``--wearer-model`` of the commands that run trials.
WearerModelOption = Annotated[
    Path | None,
    typer.Option(help="Identified wearer (marse identify) in the controllers' nominal model."),
]
#: The controllers that learn, and those of the sliding-mode family, as help text names them.
_LEARNERS = " and ".join(catalogue.with_role(lambda e: e.learned))
_SLIDING = ", ".join(catalogue.with_role(lambda e: e.family == catalogue.Family.SLIDING))
#: ``--disturbance`` of the commands that run trials (read by the learning-based controllers).
DisturbanceOption = Annotated[
    Path | None,
    typer.Option(help=f"GP disturbance model (marse train-disturbance), for {_LEARNERS}."),
]


def controller_choice(choices: Callable[[], tuple[str, ...]]) -> Callable[[str], str]:
    """A ``--controller`` callback refusing a name not in ``choices()`` (the catalogue's, read
    when the command runs, so a registered controller is accepted) as a usage error."""

    def check(name: str) -> str:
        names = choices()
        if name not in names:
            listed = ", ".join(repr(n) for n in names)
            raise typer.BadParameter(f"{name!r} is not one of {listed}{did_you_mean(name, names)}")
        return name

    return check


#: ``--mpc`` of the commands that run trials.
MpcOption = Annotated[
    Path | None, typer.Option(help=f"Tuned MPC (marse tune-mpc); default the project's {MPC.path}.")
]


#: The controller a trial runs when given none (the catalogue's).
_CONTROLLER = catalogue.defaults("simulate")[0]


@app.command()
@handles_errors
def simulate(
    out: Annotated[Path, typer.Option("--out", help=f"Trial artifact to write ({TRIAL.schema}).")],
    controller: Annotated[
        str,
        typer.Option(
            help="The controller (docs/commands.md): "
            + "; ".join(f"{e.name}, {e.description}" for e in catalogue.entries())
            + ".",
            callback=controller_choice(catalogue.names),
        ),
    ] = _CONTROLLER,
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
    config: TrialConfigOption = None,
    offset: Annotated[
        str, typer.Option(help="Initial offset, deg: one value for every joint, or seven.")
    ] = "0",
    recording: Annotated[
        Path | None, typer.Option(help="mirror: the Myo session folder (left arm).")
    ] = None,
    emg: Annotated[
        Path | None,
        typer.Option(
            help=f"mirror: the wrist classifier of `marse train-emg`; default the project's "
            f"{EMG_CNN.path}."
        ),
    ] = None,
    scale: Annotated[float, typer.Option(help="True link parameters x this (ch. 5: 1.6).")] = 1.0,
    mpc: MpcOption = None,
    tube: Annotated[
        Path | None, typer.Option(help="Tube (marse build-tube) tightening the MPC's constraints.")
    ] = None,
    disturbance: DisturbanceOption = None,
    cautious: Annotated[
        float,
        typer.Option(help=f"{_LEARNERS}: tighten the state constraints by k std of the GP."),
    ] = 0.0,
    supervisor: Annotated[
        bool,
        typer.Option(
            "--supervisor",
            help="Run the controller inside the safety supervisor (the config's \\[safety]).",
        ),
    ] = False,
    faults: Annotated[
        str,
        typer.Option(
            help="Faults to inject: kind:joint:start:duration:size, comma-separated (joint "
            "1-7; start and duration in s). The size by kind: spike rad, spasm N m, saturation "
            "share of the torque limits kept (0-1), mismatch share of the link's mass added, "
            "jitter rad (standard deviation), solver-cap pivots per solve; dropout, freeze, "
            "actuator-loss, myo-gap and myo-duplicate take none (give 0)."
        ),
    ] = "",
    duration: DurationOption = None,
    discretisation: Annotated[
        str | None,
        typer.Option(
            help=f"Switching terms of {_SLIDING} and the ISM: implicit or explicit; "
            "default the config's \\[control] (implicit)."
        ),
    ] = None,
    wearer_model: WearerModelOption = None,
    seed: SeedOption = 0,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """One simulated closed-loop trial at 1 kHz on the true plant (robot + wearer + unknowns)."""
    from marsecli.sim.faults import parse_faults
    from marsecli.stages.trial_request import TrialRequest
    from marsecli.stages.trials import simulate as run

    mirror = emg if trajectory == "mirror" else None  # read only by the mirror trials
    known = [config, mpc, tube, disturbance, recording, mirror, robot, Path(trajectory)]
    claim_outputs([out], inputs=[*known, wearer_model])
    request = TrialRequest(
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
        wearer_model=wearer_model,
    )
    result = run(load_arm(robot), out, request)
    echo_result(result, as_json)
    if result.emg_saturated_s is not None:
        warn_saturation([recording], [result.emg_saturated_s])


def _offsets(text: str) -> float | tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    within = all(math.isfinite(v) and abs(v) <= 360 for v in values)
    if len(values) not in (1, N_JOINTS) or not within:
        raise MarseError(
            f"--offset needs one value or seven, comma-separated, each within +-360 deg, "
            f"not '{text}'"
        )
    return values[0] if len(values) == 1 else values
