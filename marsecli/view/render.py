"""The view's page of a run already read (:class:`~marsecli.io.runs.Run`): its motion, its
wearer, its caption and the HTML page (pure but for :func:`write_page`, which writes it
atomically through :mod:`marsecli.io.textout`)."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from marsecli.human.anthropometry import Subject, subject_by_name
from marsecli.io.runs import Run
from marsecli.io.textout import write_text
from marsecli.results import Result, fact, quantity
from marsecli.robot.arm import Arm
from marsecli.view.animation import view_commands
from marsecli.view.motion import FPS, TrialMotion
from marsecli.view.page import page_html

__all__ = ["PageResult", "legend", "run_motion", "view_page", "wearer", "write_page"]


def run_motion(run: Run, name: str) -> TrialMotion:
    """The motion of ``run`` (its series checked by its reader), the file it came from
    ``name``d in its title."""
    t, q, q_ref = run.series["t"], run.series["q"], run.series["q_ref"]
    n = len(t)
    mode = run.series.get("supervisor_mode")
    mode = np.zeros(n) if mode is None else np.asarray(mode, float).reshape(n, -1).max(1)
    attrs = run.attrs
    subject = attrs.get("subject")
    controller, trajectory = attrs.get("controller", "?"), attrs.get("trajectory", "?")
    return TrialMotion(
        t=np.asarray(t, float),
        q=np.asarray(q, float),
        q_ref=np.asarray(q_ref, float),
        mode=mode,
        event_t=np.asarray([when for when, _ in run.events], float),
        subject=None if subject in (None, "none") else str(subject),
        seed=int(attrs.get("seed", 0)),
        title=f"{name}: {controller} on {trajectory} "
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


def view_page(arm: Arm, motion: TrialMotion, fps: float = FPS) -> str:
    """The HTML page of ``motion`` (:func:`marsecli.view.page.page_html`)."""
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
