"""What the command line adds to a library error: the option or command that fixes it.

The library names the problem and, in :attr:`~marsecli.errors.MarseError.remedy`, what the
caller can change; this table says it in the command line's words.
"""

from marsecli.errors import MarseError
from marsecli.io.project import BENCH_CONFIG, DISCOMFORT, EMG_CNN, MPC, SWIVEL_GP

__all__ = ["REMEDIES", "error_message"]

#: The command that makes the project's swivel GP from the pipeline's ingested swivel set.
_TRAIN_GP = f"`marse train-gp data/processed/swivel.h5 --out {SWIVEL_GP.path}`"

#: Remedy key of a library error → what to do on the command line.
REMEDIES: dict[str, str] = {
    "points": "lower --points",
    "restart": "give --restart to start the sweep over",
    "robot": "make it again with the same --robot",
    "arm_layout": "see `marse model show --toml` for the layout",
    "mpc": "give --mpc, a model of `marse tune-mpc`",
    "disturbance": "give --disturbance, a model of `marse train-disturbance`",
    "out": "give another --out",
    "swivel": "give --swivel: radians, a column, gp:MODEL.h5, discomfort:MODEL.h5 or jacobian",
    "arm": "give --arm right or left",
    "armband": "give --armband 1 or 2",
    "layout": "describe the file with --layout LAYOUT.toml (docs/formats.md)",
    "state_threshold": "use the raw file or give --state-threshold",
    "rate": "give the frame rate with --rate",
    "real_rate": "give the real rate with --rate",
    "lost_digits": "use the recorder's original file, or give --rate if the frame rate is known",
    "time_unit": "give it with --time-unit s|ms|us|ticks|datetime",
    "clock": "give the unit with --time-unit and the frame rate with --rate",
    "split": "give --split as whole counts (e.g. 333,300) or two fractions below 1 (e.g. 0.6,0.2)",
    "session": "choose one with --session STAMP",
    "gestures": "map your names with --gestures NAME=MOVEMENT,…",
    "max_gap": "cut the recording there or raise --max-gap",
    "max_gap_value": "give another --max-gap",
    "window": "give another --window",
    "step": "give another --step",
    "swivel_rate": "smooth it with `marse ik --swivel-rate`",
    "recording": "give --recording, a Myo session folder",
    "emg": "give --emg, a model of `marse train-emg`",
    "retune": "tune it again with `marse tune-mpc`",
    "repair": "pass --repair to use one that holds",
    "workers": "give another --workers",
    "scheduler": "give --scheduler local, none or tcp://host:port (none runs the tasks here)",
    "on_infeasible": "the option is --on-infeasible",
    "skip_unreachable": "leave such targets out (`marse ik` or `trajectory` --on-infeasible skip)",
    "repetitions": "give another --repetitions",
    "armbands": "give --armbands 1 or 2",
    "sessions": "give another --sessions",
    "duration": "give another --duration",
    "noise": "give another --noise",
    "gp_points": "give another --points",
    "initial": "give another --initial",
    "elite": "give another --elite (at most --initial)",
    "iterations": "give another --iterations",
    "period": "give another --period or --rate",
    "sample_rate": "give another --rate",
    "periods": "give another --periods",
    "harmonics": "give another --harmonics",
    "seeds": "give --seeds as numbers and ranges, e.g. 0-199",
    "no_disturbance": "leave out --disturbance",
    "scale": "give another --scale",
    "seed": "give another --seed",
    "std_max": "give another --std-max",
    "state_threshold_value": "give another --state-threshold",
    "swivel_rate_value": "give another --swivel-rate",
    "timeout": "give another --timeout",
    "stall": "give another --stall",
    "channels": "give another --channels",
    "linger": "give another --linger",
    "wait": "give another --wait",
    "cautious": "give another --cautious",
    "window_ms": "give another --window-ms",
    "step_ms": "give another --step-ms",
    "max_train": "give another --max-train",
    "names": "give one --name per folder of recordings, comma-separated",
    MPC.remedy: "pass --mpc FILE, or make one with "
    f"`marse tune-mpc --config pipelines/chapter3.toml --repair --out {MPC.path}`",
    EMG_CNN.remedy: "pass --emg FILE, or make one with "
    f"`marse train-emg data/processed/emg.h5 --out {EMG_CNN.path}`",
    SWIVEL_GP.remedy: f"pass --gp FILE, or make one with {_TRAIN_GP}",
    DISCOMFORT.remedy: "pass --discomfort FILE, or make one with "
    f"`marse tune-discomfort data/processed/swivel.h5 --out {DISCOMFORT.path}`",
    BENCH_CONFIG.remedy: "pass --config FILE (a TOML with an [mpc] section), or run from "
    "marse's checkout",
    "swivel_default": "give --swivel (radians, a column, gp:MODEL.h5, discomfort:MODEL.h5 or "
    f"jacobian), or make the GP with {_TRAIN_GP}",
    "psi_default": "add a psi column to the CSV (rad; `marse fk` writes one from joint angles), "
    f"or make the GP with {_TRAIN_GP}",
}


def error_message(exc: MarseError) -> str:
    """The one-line message of ``exc`` with its command-line remedy, when it has one."""
    remedy = REMEDIES.get(exc.remedy or "")
    return f"{exc}; {remedy}" if remedy else str(exc)
