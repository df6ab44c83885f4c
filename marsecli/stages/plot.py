"""``marse plot``: one figure of one simulated trial (``contracts.TRIAL``) or live session's log
(``contracts.LIVE``), drawn by :mod:`marsecli.report.trial_plots` to a PNG."""

from pathlib import Path

import numpy as np

from marsecli.errors import InputError
from marsecli.io.artifacts import Artifact
from marsecli.io.contracts import LIVE, TRIAL, read_either
from marsecli.report.trial_plots import plot_trial
from marsecli.robot.arm import Arm
from marsecli.safety.supervisor import EVENTS
from marsecli.sim.metrics import checked_series

__all__ = ["plot", "read_run"]


def read_run(path: Path) -> tuple[Artifact, dict[str, np.ndarray], list[tuple[float, str]]]:
    """A trial or a live log at ``path``: the artifact, its series (a trial's ``signals/``
    without the prefix) and its supervisor's events as (time s, name); anything else, or one
    without its time, joints and commanded torque, is refused in one line."""
    path = Path(path)
    artifact = read_either(path, TRIAL, LIVE)
    data = {k.removeprefix("signals/"): v for k, v in artifact.data.items()}
    for name in ("t", "q", "q_ref", "tau_cmd"):
        if name not in data:
            raise InputError(f"{path}: no dataset {name!r}; not a complete trial or live log")
    checked_series({n: data[n] for n in ("t", "q", "q_ref", "tau_cmd")}, path, min_steps=2)
    if "event_log" in artifact.attrs:  # a live log: [t, name, joint, value] each
        events = [(float(e[0]), str(e[1])) for e in artifact.attrs["event_log"]]
    else:
        names = list(artifact.attrs.get("events", EVENTS))
        when = np.asarray(data.get("events/t", np.zeros(0)), float).ravel()
        codes = np.asarray(data.get("events/code", np.zeros(0, int))).ravel()
        if len(when) != len(codes) or not np.isin(codes, np.arange(len(names))).all():
            raise InputError(f"{path}: its events do not match their list of names")
        events = [(float(t), names[int(c)]) for t, c in zip(when, codes, strict=True)]
    return artifact, data, events


def plot(arm: Arm, path: Path, what: str, out: Path) -> dict:
    """Draw the figure ``what`` of the trial or live log ``path`` to ``out`` (PNG)."""
    artifact, data, events = read_run(path)
    plot_trial(arm, data, artifact.attrs, what, out, events)
    kind = "live session" if "ticks" in artifact.attrs else "simulated trial"
    return {"out": str(out), "what": what, "source": str(path), "of": kind}
