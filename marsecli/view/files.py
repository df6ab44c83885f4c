"""The view's files: a trial or a live session's log in (:mod:`marsecli.io.runs`), one HTML
page out, written atomically (:mod:`marsecli.io.outputs`, docs/files.md)."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from marsecli.errors import InputError, MarseError
from marsecli.human.anthropometry import Subject, subject_by_name
from marsecli.io.artifacts import require
from marsecli.io.runs import read_run
from marsecli.io.textout import write_text
from marsecli.results import Result, fact, quantity
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.sim.metrics import checked_series
from marsecli.view.animation import view_commands
from marsecli.view.motion import FPS, TrialMotion
from marsecli.view.page import page_html

__all__ = ["legend", "read_motion", "render_view", "wearer", "write_page"]


def read_motion(path: Path) -> TrialMotion:
    """The motion of the trial in ``path``; a file that is not a trial, or whose time and
    joint datasets are missing, malformed or not finite, is refused in one line."""
    path = Path(path)
    run = read_run(path, ("t",))  # the joints are checked below, in their shape
    artifact = run.artifact
    try:
        t = require(artifact, "t")
        q, q_ref = require(artifact, "q", (N_JOINTS,)), require(artifact, "q_ref", (N_JOINTS,))
    except MarseError as exc:
        raise InputError(f"{path}: {exc}; not a complete trial") from None
    checked_series({"t": t, "q": q, "q_ref": q_ref}, path, min_steps=2)
    n = len(t)
    mode = run.series.get("supervisor_mode")
    mode = np.zeros(n) if mode is None else np.asarray(mode, float).reshape(n, -1).max(1)
    attrs = artifact.attrs
    subject = attrs.get("subject")
    controller, trajectory = attrs.get("controller", "?"), attrs.get("trajectory", "?")
    return TrialMotion(
        t=t,
        q=q,
        q_ref=q_ref,
        mode=mode,
        event_t=np.asarray([when for when, _ in run.events], float),
        subject=None if subject in (None, "none") else str(subject),
        seed=int(attrs.get("seed", 0)),
        title=f"{path.name}: {controller} on {trajectory} "
        + ("(a live session)" if run.live else "(simulated)"),
    )


def wearer(motion: TrialMotion) -> Subject | None:
    """The trial's simulated wearer (a thesis subject, or the random one of its seed)."""
    return None if motion.subject is None else subject_by_name(motion.subject, motion.seed)


def legend(motion: TrialMotion, subject: Subject | None) -> str:
    """The page's caption: what is drawn and what the colours mean."""
    who = "no wearer simulated" if subject is None else f"wearer {subject.name} (skin)"
    return (
        f"{motion.title}; {who}. Green: the ETS-MARSE, amber while the safety supervisor acts, "
        "red in a protective stop, dark red on the brakes. Yellow: the reference wrist path and "
        "target; pink: the wrist's path; blue sheet: the swivel plane."
    )


def render_view(arm: Arm, trial: Path, fps: float = FPS) -> str:
    """The HTML page of the trial in ``trial`` (:func:`marsecli.view.page.page_html`)."""
    motion = read_motion(trial)
    subject = wearer(motion)
    commands = view_commands(arm, motion, subject, fps)
    return page_html(commands, motion.title, legend(motion, subject))


@dataclass(frozen=True, kw_only=True)
class PageResult(Result):
    """``marse view``'s result: where its page is and its size."""

    out: str = fact()
    bytes: int = quantity("bytes", "size")


def write_page(page: str, out: Path) -> PageResult:
    """Write a view's page to ``out`` (only once complete); returns where and its size."""
    write_text(Path(out), page)
    return PageResult(out=str(out), bytes=len(page.encode("utf-8", "backslashreplace")))
