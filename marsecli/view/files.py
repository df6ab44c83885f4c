"""The view's file in: a trial or a live session's log (:mod:`marsecli.io.runs`) read into the
motion the page shows (:mod:`marsecli.view.render`)."""

from pathlib import Path

from marsecli.io.runs import read_run
from marsecli.robot.arm import Arm
from marsecli.view.motion import FPS, TrialMotion
from marsecli.view.render import run_motion, view_page

__all__ = ["read_motion", "render_view"]


def read_motion(path: Path) -> TrialMotion:
    """The motion of the trial or live log in ``path``; a file that is not one, or whose
    series are missing, malformed, not finite or of fewer than two steps, is refused in one
    line."""
    path = Path(path)
    return run_motion(read_run(path, min_steps=2), path.name)


def render_view(arm: Arm, trial: Path, fps: float = FPS) -> str:
    """The HTML page of the trial in ``trial`` (:func:`marsecli.view.render.view_page`)."""
    return view_page(arm, read_motion(trial), fps)
