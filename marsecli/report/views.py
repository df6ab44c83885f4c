"""The report's 3-D views: one MeshCat page (:mod:`marsecli.view`) of each chapter's
representative trial, written beside the report as ``view-<result>.html`` and named at the end
of that chapter's section.

The representative trial of a chapter is the last one of its chapter's controller, with a
wearer where there is one (the last trial of chapter 4's learning chain); of the fault campaign,
the first supervised trial that ended in a protective stop (its colour cue shows it).
"""

from collections.abc import Mapping
from pathlib import Path

from marsecli.control import catalogue
from marsecli.io.runs import Run
from marsecli.io.trial import TrialRecord
from marsecli.report.document import Link, Section
from marsecli.robot.arm import Arm
from marsecli.view.render import run_motion, view_page, write_page

__all__ = ["CHAPTERS", "add_views", "representative", "representatives", "view_link"]

#: Result key → (the start of its section's title, the chapter's controller).
CHAPTERS = {
    "ch3": ("Chapter 3: robust MPC", catalogue.proposed(3)),
    "ch4": ("Chapter 4", catalogue.proposed(4)),
    "ch5": ("Chapter 5", catalogue.proposed(5)),
    "faults": ("Safety", None),
}


def representative(key: str, result: dict) -> Path | None:
    """The trial that result ``key`` (:data:`CHAPTERS`) is shown by, or ``None``."""
    if key == "faults":
        stops = [
            c["trial"]
            for c in result.get("cells", [])
            if c.get("supervisor") and c.get("protective_stop_s") is not None
        ]
        return Path(stops[0]) if stops else None
    controller = CHAPTERS[key][1]
    trials = [(p, r) for p, r in result.get("trials", {}).items() if isinstance(r, dict)]
    chosen = [p for p, r in trials if r.get("controller") == controller] or [p for p, _ in trials]
    worn = [p for p in chosen if result["trials"][p].get("subject") not in (None, "none")]
    return Path((worn or chosen)[-1]) if chosen else None


def _shown(parts: list[Section], results: dict[str, dict]) -> dict[str, tuple[Section, Path]]:
    """Per chapter of ``results`` with a section in ``parts``, that section and its trial."""
    shown = {}
    for key, (title, _) in CHAPTERS.items():
        section = next((s for s in parts if s.title.startswith(title)), None)
        trial = representative(key, results[key]) if key in results else None
        if section is not None and trial is not None:
            shown[key] = (section, trial)
    return shown


def representatives(parts: list[Section], results: dict[str, dict]) -> list[Path]:
    """The trials :func:`add_views` shows."""
    return [trial for _, trial in _shown(parts, results).values()]


def add_views(
    arm: Arm,
    parts: list[Section],
    results: dict[str, dict],
    folder: Path,
    trials: Mapping[Path, TrialRecord],
) -> None:
    """Write the view of each chapter in ``results`` that has a section in ``parts`` (of its
    trial in ``trials``: :func:`representatives`, read) into ``folder`` and name it at the end
    of the section."""
    for key, (section, trial) in _shown(parts, results).items():
        section.blocks.append(view_link(arm, trial, trials[trial], folder, f"view-{key}.html"))


def view_link(arm: Arm, path: Path, trial: TrialRecord, folder: Path, name: str) -> Link:
    """The 3-D view of ``trial`` (read from ``path``) written into ``folder`` as ``name``, and
    the link to it."""
    page = view_page(arm, run_motion(Run.of_trial(trial), path.name))
    write_page(page, Path(folder) / name)
    return Link(
        f"3-D view of the trial {path.name} (simulated): an animation of the exoskeleton and "
        "its wearer with the reference and actual wrist paths, the swivel plane and the safety "
        "supervisor's colour cue (MeshCat; opens in a browser without a server or a network).",
        name,
        f"Open {name}",
    )
