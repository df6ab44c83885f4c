"""Stage of ``marse report``: the report of a run, from the artifacts it made, written as
``report.md`` and a self-contained ``index.html`` (:mod:`marsecli.report.document`)."""

import json
from pathlib import Path

from marsecli.errors import InputError
from marsecli.io.artifacts import atomic_dir
from marsecli.report.document import write_report
from marsecli.report.faults import fault_section
from marsecli.robot.arm import Arm

__all__ = ["build_report"]


def _json(path: Path) -> dict:
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not JSON ({exc.msg})") from None


def build_report(arm: Arm, out: Path, *, faults: Path | None = None) -> dict:
    """Write the report into the folder ``out`` (replaced whole, only once it is complete) from
    the results given; returns where it went and its sections."""
    sources = {"faults": faults}
    if not any(sources.values()):
        raise InputError("give at least one result to report (e.g. --faults campaign.json)")
    campaign = _json(faults) if faults else None
    out = Path(out)
    with atomic_dir(out) as folder:
        sections = []
        if campaign is not None:
            sections.append(fault_section(arm, campaign, folder))
        write_report(folder, sections, "marse: learning-based upper-limb rehabilitation")
    return {
        "out": str(out),
        "index": str(out / "index.html"),
        "markdown": str(out / "report.md"),
        "sections": [s.title for s in sections],
    }
