"""Stage of ``marse report``: the report of a run, from the results it wrote, as ``report.md``
and a self-contained ``index.html`` (:mod:`marsecli.report.document`). Each result given adds
its section (:mod:`marsecli.report.sections`, :mod:`marsecli.report.faults`); the first says
what is simulated and synthetic, with the versions and seeds, and the last lists every
deviation from the thesis."""

from collections.abc import Iterable
from pathlib import Path

from marsecli.control.tuned import mpc_problem
from marsecli.errors import InputError
from marsecli.io.artifacts import atomic_dir, read_provenance
from marsecli.io.campaign import FaultCampaign
from marsecli.io.contracts import EMG_MODEL
from marsecli.io.identification import Identification
from marsecli.io.mpc_record import Tube, TunedMpc
from marsecli.io.outputs import claim_outputs
from marsecli.io.paths import exists
from marsecli.io.results import read_json
from marsecli.io.trial import TrialRecord
from marsecli.report import RESULTS, sections
from marsecli.report.document import Figure, Section, write_report
from marsecli.report.drive import drive_section, spectrum_trials
from marsecli.report.faults import fault_section, shown_trials
from marsecli.report.identification import identification_section
from marsecli.report.real_emg import real_emg_section
from marsecli.report.regions import mpc_regions
from marsecli.report.swivel_real import loso_section
from marsecli.report.tables import sweep_table
from marsecli.report.views import add_views, representatives, view_link
from marsecli.results.emg import EmgResult, RealEmgResult
from marsecli.results.evaluation import Evaluation
from marsecli.results.sweep import SweepSummary
from marsecli.results.swivel import HikResult, LosoResult
from marsecli.robot.arm import Arm
from marsecli.stages.results.report import ReportResult
from marsecli.stages.sweep_summary import summarise, worst_path

__all__ = ["build_report"]


def _sweep(arm: Arm, path: Path, folder: Path) -> Section:
    """The sweep's section, its box plot drawn into the report's folder (never beside the
    table), and each controller's worst wearer: the command that replays it and, when the
    sweep wrote its trial beside the table, that trial's 3-D view."""
    plot = folder / "sweep.png"
    summary = SweepSummary.from_json(summarise(path, plot))
    blocks: list = [
        f"Every controller {'inside' if summary.supervised else 'without'} the safety supervisor.",
        sweep_table(summary, path.name),
        f"Failed tasks: {len(summary.failed)}"
        + "".join(f"; {task}: {error}" for task, error in summary.failed[:20]),
    ]
    if summary.plot:
        blocks.append(Figure(plot, "Distribution of the mean RMS per controller over the sweep"))
    worst = {c: e.worst for c, e in summary.spreads.items() if e.worst is not None}
    written = _trials((worst_path(path, c) for c in worst), existing=True)
    for controller, (task, _, replay) in worst.items():
        blocks.append(f"Worst wearer of {controller}: {task}; replay: {replay}")
        trial = worst_path(path, controller)
        if trial in written:
            blocks.append(
                view_link(arm, trial, written[trial], folder, f"view-sweep-{controller}.html")
            )
    return Section("Sweep (simulated)", blocks)


#: How each JSON result reads (the others are taken as their stage wrote them).
_KINDS = {
    "hik": HikResult.from_json,
    "ch3": Evaluation.from_json,
    "ch3_explicit": Evaluation.from_json,
    "ch3_offset": Evaluation.from_json,
    "ch4": Evaluation.from_json,
    "ch4_explicit": Evaluation.from_json,
    "ch5": Evaluation.from_json,
    "emg": EmgResult.from_json,
    "emg_real": RealEmgResult.from_json,
    "faults": FaultCampaign.from_json,
    "swivel_loso": LosoResult.from_json,
    "identify": Identification.from_json,
}


def _typed(key: str, path: Path, value: dict):
    """The result ``value`` of ``--key`` typed; refused by name when it is not that result."""
    if key not in _KINDS:
        return value
    try:
        return _KINDS[key](value)
    except InputError as exc:
        raise InputError(
            f"{path}: not the result file that `marse report --{key}` expects ({exc}); give "
            "the file its stage wrote"
        ) from None


def _trials(paths: Iterable[Path | None], *, existing: bool = False) -> dict[Path, TrialRecord]:
    """The trials at ``paths`` (None: none) that a section draws, read; only those that exist
    when ``existing``."""
    wanted = dict.fromkeys(p for p in paths if p is not None and (not existing or exists(p)))
    return {p: TrialRecord.read(p, min_steps=2) for p in wanted}


def _chapter3(arm: Arm, ch3: Evaluation, offset: Evaluation | None, folder: Path) -> Section:
    """Chapter 3's section, the trial whose tracking it draws read."""
    shown = sections.tracking_trial(ch3)
    return sections.chapter3_trials(ch3, offset, arm, folder, _trials([shown]).get(shown))


def _mpc_regions(arm: Arm, mpc: Path, tube: Path | None, folder: Path) -> Section:
    """The MPC's section from its file and the tube's, read."""
    tuned = TunedMpc.read(mpc)
    tubes = None if tube is None else Tube.read(tube)
    return mpc_regions(mpc_problem(tuned, arm, "exercise"), mpc, tuned, tubes, folder)


def _drive(arm: Arm, folder: Path, *drive: Evaluation | None) -> Section:
    """The drive's section, the trials whose spectra it draws read (those that exist)."""
    return drive_section(arm, folder, *drive, _trials(spectrum_trials(*drive), existing=True))


def _chapter5(emg: EmgResult, model: Path | None, ch5: Evaluation, folder: Path) -> Section:
    """Chapter 5's section, the EMG model and the trial whose funnel it draws read."""
    shown = sections.funnel_trial(ch5)
    emg_model = None if model is None else EMG_MODEL.read(model)
    return sections.chapter5(emg, emg_model, ch5, folder, _trials([shown]).get(shown))


def _faults(arm: Arm, campaign: FaultCampaign, folder: Path) -> Section:
    """The fault campaign's section, the trials it draws read."""
    return fault_section(arm, campaign, folder, _trials(shown_trials(campaign)))


def build_report(arm: Arm, out: Path, **results: Path | None) -> ReportResult:
    """Write the report into the folder ``out`` (replaced whole, only once it is complete) from
    the ``results`` given (keys of :data:`RESULTS`); returns where it went and its sections."""
    unknown = set(results) - set(RESULTS)
    if unknown:
        raise InputError(f"unknown result '{sorted(unknown)[0]}'")
    given = {k: Path(v) for k, v in results.items() if v is not None}
    if not given:
        raise InputError("give at least one result to report, e.g. --faults campaign.json")
    claim_outputs(folders=[out], inputs=given.values())
    for path in given.values():
        if not exists(path):
            raise InputError(f"{path}: no such file")
    data = {k: read_json(p) for k, p in given.items() if p.suffix == ".json"}
    typed = {k: _typed(k, given[k], v) for k, v in data.items()}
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

        said = {k: data[k] if k in data else read_provenance(p) for k, p in given.items()}
        parts = [sections.about(given, said)]
        if "hik" in typed:
            part("hik", sections.chapter3_ik, typed["hik"], folder)
        if "swivel_loso" in typed:
            part("swivel_loso", loso_section, typed["swivel_loso"], typed.get("hik"))
        if "ch3" in typed:
            offset = typed.get("ch3_offset")
            part("ch3", _chapter3, arm, typed["ch3"], offset, folder)
        if "mpc" in given:
            part("mpc", _mpc_regions, arm, given["mpc"], given.get("tube"), folder)
        if "ch4" in typed:
            part("ch4", sections.chapter4, typed["ch4"], folder)
        if "ch3" in data or "ch4" in data:
            drive = (
                typed.get("ch3"),
                typed.get("ch3_explicit"),
                typed.get("ch4"),
                typed.get("ch4_explicit"),
            )
            part("ch3" if "ch3" in data else "ch4", _drive, arm, folder, *drive)
        if "emg" in typed and "ch5" in typed:
            emg, ch5 = typed["emg"], typed["ch5"]
            part("ch5", _chapter5, emg, given.get("emg_model"), ch5, folder)
        if "emg_real" in typed:
            part("emg_real", real_emg_section, typed["emg_real"])
        if "faults" in typed:
            part("faults", _faults, arm, typed["faults"], folder)
        if "sweep" in given:
            part("sweep", _sweep, arm, given["sweep"], folder)
        if "identify" in typed:
            part("identify", identification_section, typed["identify"])
        add_views(arm, parts, data, folder, _trials(representatives(parts, data)))
        parts.append(sections.deviations())
        write_report(folder, parts, "marse: learning-based upper-limb rehabilitation, reproduced")
    return ReportResult(
        out=str(out),
        index=str(out / "index.html"),
        markdown=str(out / "report.md"),
        sections=[s.title for s in parts],
    )
