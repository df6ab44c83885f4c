"""Stage of ``marse eval-emg``: T5.2 on real recordings, the CNN of Fig. 5.4 beside Hudgins'
time-domain features with LDA and with an SVM, within-subject and leave-one-subject-out
(:mod:`marsecli.wrist.realeval`, :mod:`marsecli.ingest.real_series`)."""

from pathlib import Path

from marsecli.errors import InputError
from marsecli.ingest.real_series import read_real
from marsecli.results.emg import RealEmgResult
from marsecli.settings import number
from marsecli.wrist.realeval import VALIDATION, evaluate
from marsecli.wrist.td import TD_FEATURES, THRESHOLD

__all__ = ["eval_emg", "eval_emg_sets"]


def eval_emg_sets(
    folders: list[Path], names: list[str] | None = None, progress=None, **options
) -> RealEmgResult:
    """:func:`eval_emg` on each folder of recordings (a data set each, named by ``names`` or
    its folder), in one result."""
    folders = [Path(f) for f in folders]
    if not folders:
        raise InputError("give at least one folder of recordings")
    if names is not None and len(names) != len(folders):
        raise InputError(
            f"{len(names)} names for {len(folders)} folders of recordings", remedy="names"
        )
    sets = []
    for k, folder in enumerate(folders):
        label = names[k] if names else folder.name
        told = None if progress is None else (lambda text, at=label: progress(f"{at}: {text}"))
        sets.append(eval_emg(folder, name=label, progress=told, **options))
    return RealEmgResult(real=True, datasets=sets)


def eval_emg(
    recordings: Path,
    *,
    window_ms: float = 200.0,
    step_ms: float = 50.0,
    class_set: str = "t52",
    seed: int = 0,
    iterations: int = 500,
    max_train: int = 10_000,
    name: str | None = None,
    progress=None,
) -> dict:
    """Score the classifiers on every subject folder of ``recordings``; the JSON-ready result
    names the data set (``name``, else the folder's name) and says it is real."""
    recordings = Path(recordings)
    number(window_ms, "the window (ms)", min=10, max=10_000, remedy="window_ms")
    number(step_ms, "the window step (ms)", min=1, max=10_000, remedy="step_ms")
    number(iterations, "the iterations", integer=True, min=10, max=1_000_000, remedy="iterations")
    number(max_train, "the training windows", integer=True, min=10, max=10**7, remedy="max_train")
    data = read_real(recordings, class_set)
    rate = data["rate"]
    length, step = round(window_ms * rate / 1000), max(1, round(step_ms * rate / 1000))
    if length < 3:
        raise InputError(
            f"a window of {window_ms:g} ms is {length} samples at {rate:.1f} Hz; at least 3 are "
            "needed (SSC)",
            remedy="window_ms",
        )
    try:
        result = evaluate(
            data["series"],
            data["classes"],
            length,
            step,
            seed=seed,
            iterations=iterations,
            max_train=max_train,
            progress=progress,
        )
    except ValueError as exc:
        raise InputError(f"{recordings}: {exc}") from None
    if not any(result["folds"].values()):
        raise InputError(f"{recordings}: no fold to score (two subjects or two series needed)")
    return {
        "dataset": name or recordings.name,
        "real": True,
        "source": str(recordings),
        "layout": data["kind"],
        "class_set": class_set,
        "rate_hz": round(rate, 2),
        "rates_hz": [round(r, 2) for r in data["rates"]],
        "window_ms": window_ms,
        "step_ms": step_ms,
        "window_samples": length,
        "step_samples": step,
        "cnn": {"input": "wl_mav", "iterations": iterations, "validation": VALIDATION},
        "td": {"features": list(TD_FEATURES), "threshold_counts": THRESHOLD},
        "max_train": max_train,
        "seed": seed,
        **result,
    }
