"""T5.2 on real recordings (``marse eval-emg``): the CNN of Fig. 5.4 beside Hudgins' TD
features with LDA and SVM, within-subject and leave-one-subject-out, per real data set."""

from marsecli.report.document import Section, Table
from marsecli.results.emg import RealEmgResult

__all__ = ["real_emg_section", "real_emg_table"]

_NAMES = {"cnn": "CNN (Fig. 5.4, 313 parameters)", "td_lda": "TD + LDA", "td_svm": "TD + SVM"}


def _cell(scores: dict | None, key: str) -> str:
    value = None if scores is None else scores.get(key)
    return "-" if value is None else f"{value:.1f}"


def real_emg_table(result: RealEmgResult) -> Table:
    """Per real data set and classifier: within-subject and cross-subject (LOSO) accuracy and
    balanced accuracy (%, means over the folds)."""
    rows = []
    for d in result.datasets:
        within, cross = d["results"].get("within", {}), d["results"].get("cross", {})
        for name in _NAMES:
            rows.append(
                [
                    f"{d['dataset']} (real, {d['subjects']} subjects, {len(d['classes'])} classes)",
                    _NAMES[name],
                    *(_cell(within.get(name), k) for k in ("accuracy", "balanced_accuracy")),
                    *(_cell(cross.get(name), k) for k in ("accuracy", "balanced_accuracy")),
                ]
            )
    return Table(
        [
            "data set",
            "classifier",
            "within accuracy",
            "within balanced",
            "cross (LOSO) accuracy",
            "cross (LOSO) balanced",
        ],
        rows,
        "T5.2 on real recordings: accuracy (%) over each data set's classes (t52: rest, "
        "flexion/extension, radial/ulnar deviation; all: every class it holds), fold means",
    )


def real_emg_section(result: RealEmgResult) -> Section:
    """The real-data T5.2, beside the synthetic one of chapter 5, with how it was scored."""
    said = [
        f"{d['dataset']}: {d['subjects']} subjects, {d['series']} series, classes "
        f"{', '.join(d['classes'])}; windows of {d['window_ms']:g} ms every {d['step_ms']:g} ms "
        f"({d['window_samples']}/{d['step_samples']} samples at {d['rate_hz']} Hz); CNN "
        f"{d['cnn']['iterations']} iterations; every model trained on at most "
        f"{d['max_train']} windows per fold."
        for d in result.datasets
    ]
    return Section(
        "T5.2 on real recordings (real)",
        [
            "Real recordings, not synthetic: within-subject trains on a subject's first series "
            "and tests on the others; cross-subject leaves one subject out.",
            *said,
            real_emg_table(result),
        ],
    )
