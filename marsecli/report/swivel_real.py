"""T3.6 leave-one-subject-out (``marse eval-swivel``): the table and the report section
of its result (:class:`~marsecli.results.swivel.LosoResult`), labelled real or synthetic
with the data set's name, beside the synthetic T3.6 of ``marse eval-hik`` when given."""

from collections.abc import Mapping

from marsecli.io.results import METHODS
from marsecli.report.document import Section, Table
from marsecli.report.tables import holds
from marsecli.results.swivel import HikResult, LosoResult

__all__ = ["loso_section", "loso_table"]


def _mean(rms: Mapping[str, Mapping[str, float]], method: str) -> float:
    return sum(row[method] for row in rms.values()) / len(rms)


def loso_table(result: LosoResult, hik: HikResult | None = None) -> Table:
    """T3.6's RMS per held-out subject and method, pooled and averaged, beside the synthetic
    T3.6 (ours, when ``hik`` is given) and the thesis's, each the mean over its motions."""
    rows = [
        [
            subject,
            str(row.frames),
            ", ".join(row.trained_on),
            *(f"{row.rms[m]:.4f}" for m in METHODS),
            holds(row.ranking_as_thesis),
        ]
        for subject, row in result.held_out.items()
    ]
    frames = str(sum(row.frames for row in result.held_out.values()))
    rows.append(["overall (every held-out frame)", frames, "-", *_cells(result.overall), "-"])
    rows.append(["mean over the subjects", frames, "-", *_cells(result.mean), "-"])
    if hik is not None and hik.t3_6:
        ours = {name: row.rms for name, row in hik.t3_6.items()}
        synthetic = {m: _mean(ours, m) for m in METHODS}
        label = "synthetic T3.6, ours (mean of its motions)"
        rows.append([label, "-", "-", *_cells(synthetic), "-"])
    if result.thesis:
        published = {m: _mean(result.thesis, m) for m in METHODS}
        rows.append(["thesis T3.6 (mean of its motions)", "-", "-", *_cells(published), "-"])
    return Table(
        ["held-out subject", "frames", "trained on", *METHODS, "ranking as the thesis"],
        rows,
        f"T3.6 leave-one-subject-out ({result.label}): RMS swivel error (rad) on each held-out "
        "subject, the GP and the discomfort weights trained on the other subjects",
    )


def _cells(rms: Mapping[str, float]) -> list[str]:
    return [f"{rms[m]:.4f}" for m in METHODS]


def loso_section(result: LosoResult, hik: HikResult | None) -> Section:
    """The section: what was done, the table, and the ranking stated plainly."""
    kind = "real" if result.real_data else "synthetic" if result.synthetic_data else "mixed"
    return Section(
        f"Chapter 3: swivel models on {kind} people, leave one subject out ({result.label})",
        [
            f"{len(result.held_out)} subjects ({result.label}). For each subject in turn, the GP "
            "swivel model and the discomfort weights were trained on the other subjects' "
            "recordings and the three methods scored on every frame of the held-out one. "
            "Ranking gp < discomfort < jacobian on every held-out subject: "
            f"{holds(result.ranking_holds)}.",
            loso_table(result, hik),
        ],
    )
