"""Stage of ``marse report``: the report of a run, from the results it wrote, as ``report.md``
and a self-contained ``index.html`` (:mod:`marsecli.report.document`). Each result given adds
its section (:mod:`marsecli.report.sections`, :mod:`marsecli.report.faults`); the first says
what is simulated and synthetic, with the versions and seeds, and the last lists every
deviation from the thesis."""

import json
from pathlib import Path

from marsecli.errors import InputError
from marsecli.io.artifacts import atomic_dir
from marsecli.io.inputs import read_text
from marsecli.report import RESULTS, sections
from marsecli.report.document import Figure, Section, Table, write_report
from marsecli.report.drive import drive_section
from marsecli.report.faults import fault_section
from marsecli.report.views import add_views
from marsecli.robot.arm import Arm
from marsecli.stages.sweep import summarise

__all__ = ["build_report"]


def _json(path: Path) -> dict:
    """A stage's JSON result (through the input layer), which must be a JSON object."""
    try:
        value = json.loads(read_text(Path(path), "result file"))
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not JSON ({exc.msg})") from None
    if not isinstance(value, dict):
        raise InputError(f"{path}: not a result of a marse stage (a JSON object is expected)")
    return value


def _sweep(path: Path, folder: Path) -> Section:
    summary = summarise(path)
    rows = [
        [
            controller,
            f"{entry['finished']} of {entry['tasks']}",
            "-"
            if entry["mean_rms_rad_quartiles"] is None
            else " / ".join(f"{v * 1e4:.1f}" for v in entry["mean_rms_rad_quartiles"]),
            str(entry["violation_steps"]),
        ]
        for controller, entry in summary["controllers"].items()
    ]
    blocks: list = [
        Table(
            [
                "controller",
                "finished",
                "mean RMS min / q1 / median / q3 / max (1e-4 rad)",
                "violations",
            ],
            rows,
            f"Sweep of {summary['tasks']} simulated trials ({path.name})",
        ),
        f"Failed tasks: {len(summary['failures'])}"
        + "".join(f"; {f['task']}: {f['error']}" for f in summary["failures"][:20]),
    ]
    if summary["plot"]:
        copy = folder / "sweep.png"
        copy.write_bytes(Path(summary["plot"]).read_bytes())
        blocks.append(Figure(copy, "Distribution of the mean RMS per controller over the sweep"))
    return Section("Sweep (simulated)", blocks)


def build_report(arm: Arm, out: Path, **results: Path | None) -> dict:
    """Write the report into the folder ``out`` (replaced whole, only once it is complete) from
    the ``results`` given (keys of :data:`RESULTS`); returns where it went and its sections."""
    unknown = set(results) - set(RESULTS)
    if unknown:
        raise InputError(f"unknown result '{sorted(unknown)[0]}'")
    given = {k: Path(v) for k, v in results.items() if v is not None}
    if not given:
        raise InputError("give at least one result to report, e.g. --faults campaign.json")
    for path in given.values():
        if not path.exists():
            raise InputError(f"{path}: no such file")
    data = {k: _json(p) for k, p in given.items() if p.suffix == ".json"}
    out = Path(out)
    with atomic_dir(out) as folder:

        def part(key: str, build, *args) -> None:
            """Add one section; a result file that is not what it needs is refused by name."""
            try:
                parts.append(build(*args))
            except (KeyError, TypeError, IndexError, AttributeError, ValueError) as exc:
                if isinstance(exc, InputError):
                    raise
                raise InputError(
                    f"{given[key]}: not the result file that `marse report --{key}` expects "
                    f"({type(exc).__name__}: {exc}); give the file its stage wrote"
                ) from None

        parts = [sections.about(given)]
        if "hik" in data:
            part("hik", sections.chapter3_ik, data["hik"], folder)
        if "ch3" in data:
            part("ch3", sections.chapter3_trials, data["ch3"], data.get("ch3_offset"), arm, folder)
        if "mpc" in given:
            part("mpc", sections.mpc_regions, arm, given["mpc"], given.get("tube"), folder)
        if "ch4" in data:
            part("ch4", sections.chapter4, data["ch4"], folder)
        if "ch3" in data or "ch4" in data:
            drive = (
                data.get("ch3"),
                data.get("ch3_explicit"),
                data.get("ch4"),
                data.get("ch4_explicit"),
            )
            part("ch3" if "ch3" in data else "ch4", drive_section, arm, folder, *drive)
        if "emg" in data and "ch5" in data:
            part("ch5", sections.chapter5, data["emg"], given.get("emg_model"), data["ch5"], folder)
        if "faults" in data:
            part("faults", fault_section, arm, data["faults"], folder)
        if "sweep" in given:
            part("sweep", _sweep, given["sweep"], folder)
        add_views(arm, parts, data, folder)
        parts.append(sections.deviations())
        write_report(folder, parts, "marse: learning-based upper-limb rehabilitation, reproduced")
    return {
        "out": str(out),
        "index": str(out / "index.html"),
        "markdown": str(out / "report.md"),
        "sections": [s.title for s in parts],
    }
