"""T5.2 on real recordings: the CNN of Fig. 5.4 and Hudgins' time-domain features with LDA and
with an SVM, on identical windows and splits of several subjects' series.

* Windows of ``length`` samples every ``step`` lie inside one segment of one series (never
  across a gap or a file) and inside one class; others are dropped.
* The CNN reads the T5.2 pair ``wl_mav`` of each window (WL and MAV of its 8 channels, 16
  values: the same window the baselines see, no predecessor needed); the baselines read
  :func:`~marsecli.wrist.td.td_features` (32 values), standardised.
* **Within-subject**: per subject with two series or more, train on its first series, test on
  the others; a subject of one series whose samples say their repetition (``repetition``)
  trains on the first half of its repetitions and tests on the others. **Cross-subject**:
  leave one subject out, train on all the others.
* Every classifier trains on the same windows: all the fold's training windows, or a stratified
  seeded draw of ``max_train`` of them when there are more (said in the result). The CNN keeps
  the parameters of its best accuracy on :data:`VALIDATION` of them (stratified, seeded),
  trained on the rest; LDA and the SVM see all of them.

Per fold: accuracy, balanced accuracy (the mean of the per-class recalls) and the confusion;
overall: their means over the folds and the summed confusion.
"""

from dataclasses import dataclass
from itertools import pairwise

import numpy as np
from numpy.typing import NDArray
from sklearn.metrics import balanced_accuracy_score, confusion_matrix

from marsecli.wrist.baselines import fit_baseline, stratified
from marsecli.wrist.cnn import CLASSES, train_cnn
from marsecli.wrist.emg import window_features, window_starts
from marsecli.wrist.td import td_features

__all__ = ["CLASSIFIERS", "VALIDATION", "Series", "evaluate", "series_windows"]

CLASSIFIERS = ("cnn", "td_lda", "td_svm")
#: Share of the training windows the CNN holds out to choose its iteration.
VALIDATION = 0.2


@dataclass(frozen=True)
class Series:
    """One series (a recording, or a set of repetitions) of one subject: raw EMG ``(n, 8)``,
    each sample's class (an index into the data set's classes, −1 none) and segment (windows
    never cross one), and where known its repetition (each segment one)."""

    subject: str
    name: str
    emg: NDArray
    label: NDArray
    segment: NDArray
    repetition: NDArray | None = None


def series_windows(series: Series, length: int, step: int) -> dict[str, NDArray]:
    """The windows of one series (module docstring): ``label`` (w,), ``pair`` (w, 16), ``td``
    (w, 32) and ``repetition`` (w,; −1 where the series does not say)."""
    label = np.asarray(series.label, np.int64)
    segment = np.asarray(series.segment)
    edges = np.r_[0, np.flatnonzero(np.diff(segment)) + 1, len(label)]
    changes = np.r_[0, np.cumsum(label[1:] != label[:-1])]
    repetition = (
        np.full(len(label), -1) if series.repetition is None else np.asarray(series.repetition)
    )
    parts = []
    for a, b in pairwise(edges):
        starts = a + window_starts(int(b - a), length, step)
        if not len(starts):
            continue
        first = label[starts]
        same = changes[starts + length - 1] == changes[starts]
        starts, first = starts[same & (first >= 0)], first[same & (first >= 0)]
        if not len(starts):
            continue
        emg = series.emg[a:b]
        mav, wl = window_features(emg, length, step)
        at = (starts - a) // step
        parts.append(
            {
                "label": first,
                "pair": np.concatenate([wl[at], mav[at]], axis=1),
                "td": td_features(series.emg, starts, length),
                "repetition": repetition[starts],
            }
        )
    if not parts:
        return {
            "label": np.zeros(0, np.int64),
            "pair": np.zeros((0, 16)),
            "td": np.zeros((0, 32)),
            "repetition": np.zeros(0, np.int64),
        }
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def _holdout(y: NDArray, rng: np.random.Generator) -> tuple[NDArray, NDArray]:
    """Indices (fit, validation): :data:`VALIDATION` of each class held out, at least one."""
    val = []
    for c in np.unique(y):
        where = rng.permutation(np.flatnonzero(y == c))
        if len(where) > 1:
            val.append(where[: max(1, round(VALIDATION * len(where)))])
    val = np.sort(np.concatenate(val)) if val else np.zeros(0, np.int64)
    fit = np.setdiff1d(np.arange(len(y)), val)
    return fit, (val if len(val) else fit)


def _fold(train: dict, test: dict, k: int, seed: int, iterations: int, max_train: int) -> dict:
    """Every classifier trained on ``train`` (at most about ``max_train`` of its windows), its
    scores on ``test``, and how many windows it trained on (``trained_on``)."""
    rng = np.random.default_rng(seed)
    if len(train["label"]) > max_train:
        keep = stratified(train["label"], max_train, rng)
        train = {key: value[keep] for key, value in train.items()}
    y = train["label"]
    fit, val = _holdout(y, rng)
    cnn, _ = train_cnn(train["pair"][fit], y[fit], train["pair"][val], y[val], seed, iterations)
    lda = fit_baseline("lda", train["td"], y, rng)
    svm = fit_baseline("svm", train["td"], y, rng)
    predicted = {
        "cnn": cnn.predict(test["pair"]),
        "td_lda": lda.predict(test["td"]),
        "td_svm": svm.predict(test["td"]),
    }
    out: dict = {"trained_on": len(y)}
    for name, p in predicted.items():
        truth = test["label"]
        out[name] = {
            "accuracy": 100.0 * float(np.mean(p == truth)),
            "balanced_accuracy": 100.0 * float(balanced_accuracy_score(truth, p)),
            "confusion": confusion_matrix(truth, p, labels=np.arange(k)).tolist(),
        }
    return out


def _join(parts: list[dict]) -> dict:
    return {key: np.concatenate([p[key] for p in parts]) for key in ("label", "pair", "td")}


def _by_repetition(name: str, w: dict) -> tuple[list, list] | None:
    """One series' windows split into its first half of repetitions and the rest, named; None
    when it says fewer than two repetitions."""
    reps = np.unique(w["repetition"][w["repetition"] >= 0])
    if len(reps) < 2:
        return None
    first = reps[: len(reps) // 2]
    parts = []
    for chosen in (np.isin(w["repetition"], first), ~np.isin(w["repetition"], first)):
        kept = {key: value[chosen] for key, value in w.items()}
        which = np.unique(kept["repetition"])
        parts.append([(f"{name} repetitions {', '.join(str(int(r)) for r in which)}", kept)])
    return parts[0], parts[1]


def _summary(folds: list[dict], k: int) -> dict:
    out = {}
    for name in CLASSIFIERS:
        scores = [f["scores"][name] for f in folds]
        if not scores:
            empty = np.zeros((k, k), int).tolist()
            out[name] = {"accuracy": None, "balanced_accuracy": None, "confusion": empty}
            continue
        out[name] = {
            "accuracy": float(np.mean([s["accuracy"] for s in scores])),
            "balanced_accuracy": float(np.mean([s["balanced_accuracy"] for s in scores])),
            "confusion": np.sum([s["confusion"] for s in scores], axis=0).tolist(),
        }
    return out


def evaluate(
    series: list[Series],
    classes: list[str],
    length: int,
    step: int,
    *,
    seed: int = 0,
    iterations: int = 500,
    max_train: int = 10_000,
    progress=None,
) -> dict:
    """Within-subject and leave-one-subject-out scores of :data:`CLASSIFIERS` (module
    docstring); ``classes`` names the labels; only the classes with windows are kept, renumbered
    in their order. ``progress(text)`` is told of each fold."""
    windows = [(s, series_windows(s, length, step)) for s in series]
    present = sorted({int(c) for _, w in windows for c in w["label"]})
    if len(present) < 2:
        raise ValueError("fewer than two classes have windows")
    if len(present) > CLASSES:
        raise ValueError(f"{len(present)} classes: the CNN of Fig. 5.4 has {CLASSES} outputs")
    renumber = np.full(max(present) + 1, -1)
    renumber[present] = np.arange(len(present))
    for _, w in windows:
        w["label"] = renumber[w["label"]]
    k = len(present)
    by_subject: dict[str, list] = {}
    for s, w in windows:
        by_subject.setdefault(s.subject, []).append((f"{s.subject}/{s.name}", w))
    folds: dict[str, list] = {"within": [], "cross": []}
    plans = []
    for subject, items in by_subject.items():
        if len(items) >= 2:
            plans.append(("within", subject, items[:1], items[1:]))
        elif (halves := _by_repetition(*items[0])) is not None:
            plans.append(("within", subject, *halves))
    for subject, items in by_subject.items():
        others = [it for other, its in by_subject.items() if other != subject for it in its]
        if others:
            plans.append(("cross", subject, others, items))
    for number, (kind, subject, train, test) in enumerate(plans):
        a, b = _join([w for _, w in train]), _join([w for _, w in test])
        if not len(b["label"]) or len(np.unique(a["label"])) < 2:
            continue
        if progress is not None:
            progress(f"{kind} {subject} ({number + 1}/{len(plans)})")
        scores = _fold(a, b, k, seed, iterations, max_train)
        trained_on = scores.pop("trained_on")
        folds[kind].append(
            {
                "subject": subject,
                "train": [name for name, _ in train],
                "test": [name for name, _ in test],
                "train_windows": len(a["label"]),
                "trained_on": trained_on,
                "test_windows": len(b["label"]),
                "scores": scores,
            }
        )
    return {
        "classes": [classes[c] for c in present],
        "subjects": len(by_subject),
        "series": len(series),
        "windows": int(sum(len(w["label"]) for _, w in windows)),
        "per_class": {
            classes[c]: int(sum((w["label"] == i).sum() for _, w in windows))
            for i, c in enumerate(present)
        },
        "results": {kind: _summary(f, k) for kind, f in folds.items()},
        "folds": folds,
    }
