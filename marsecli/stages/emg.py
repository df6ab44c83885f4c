"""Stage of ``marse train-emg``: the CNN of Fig. 5.4 and the baselines on the three feature pairs
of an EMG window set, T5.2 beside the thesis, and loading the chosen CNN for streaming."""

from pathlib import Path

import numpy as np
import torch

from marsecli.errors import InputError
from marsecli.io.artifacts import Artifact, input_records, require, write_artifact
from marsecli.io.contracts import EMG_MODEL
from marsecli.io.emg_set import EmgSet
from marsecli.io.paths import is_file
from marsecli.results.emg import EmgResult
from marsecli.settings import number
from marsecli.wrist.baselines import BASELINES, GP_POINTS, fit_baseline
from marsecli.wrist.cnn import WristCnn, train_cnn
from marsecli.wrist.emg import FEATURE_PAIRS, MOVEMENTS
from marsecli.wrist.metrics import confusion, pair_accuracy
from marsecli.wrist.stream import WristClassifier
from marsecli.wrist.thesis import T5_2

__all__ = ["load_wrist_classifier", "load_wrist_cnn", "train"]


def _splits(emg_set: EmgSet, path: Path) -> dict[str, np.ndarray]:
    """The set's splits, their labelled windows only; refused unless each has one and the
    training split holds every class."""
    labels = emg_set.label.astype(np.int64)
    splits = {}
    for name in ("train", "val", "test"):
        index = getattr(emg_set, name)
        index = index[labels[index] >= 0]
        if len(index) == 0:
            raise InputError(f"{path}: the {name} split has no labelled window")
        splits[name] = index
    missing = sorted(set(range(len(MOVEMENTS))) - set(labels[splits["train"]].tolist()))
    if missing:
        names = ", ".join(MOVEMENTS[k] for k in missing)
        raise InputError(f"{path}: no training window of {names}; all 7 classes are needed")
    return splits


def train(path: Path, out: Path, *, seed: int = 0, iterations: int = 1000) -> EmgResult:
    """Train and compare every classifier on every feature pair; write the CNNs (the one with
    the best validation accuracy chosen for streaming) and the T5.2 figures."""
    path = Path(path)
    number(iterations, "the iterations", integer=True, min=10, max=1_000_000, remedy="iterations")
    emg_set = EmgSet.read(path)
    classes = list(MOVEMENTS if emg_set.classes is None else emg_set.classes)
    if classes != list(MOVEMENTS):
        raise InputError(
            f"{path}: its classes are {', '.join(classes)}; the T5.2 classifiers are trained on "
            f"the seven wrist movements ({', '.join(MOVEMENTS)}): ingest without a label set "
            "of its own, or map its gestures onto these"
        )
    splits = _splits(emg_set, path)
    y = emg_set.label.astype(np.int64)
    y_train, y_val, y_test = (y[splits[k]] for k in ("train", "val", "test"))
    data, units = {}, {}
    accuracy: dict = {"cnn": {}, **{name: {} for name in BASELINES}}
    validation, best_iterations = {}, {}
    for pair in FEATURE_PAIRS:
        x = getattr(emg_set, pair)
        x_train, x_val, x_test = (x[splits[k]] for k in ("train", "val", "test"))
        cnn, info = train_cnn(x_train, y_train, x_val, y_val, seed, iterations)
        validation[pair], best_iterations[pair] = info.val_accuracy, info.best_iteration
        predicted = {"cnn": cnn.predict(x_test)}
        for name in BASELINES:
            model = fit_baseline(name, x_train, y_train, np.random.default_rng(seed))
            predicted[name] = model.predict(x_test)
        for name, y_pred in predicted.items():
            accuracy[name][pair] = pair_accuracy(y_test, y_pred)
            data[f"confusion/{name}/{pair}"] = confusion(y_test, y_pred)
            units[f"confusion/{name}/{pair}"] = "windows (row: true class, column: predicted)"
        for key, value in cnn.state_dict().items():
            data[f"cnn/{pair}/{key}"] = value.numpy()
            units[f"cnn/{pair}/{key}"] = "counts" if key in ("mean", "std") else "-"
    chosen = max(FEATURE_PAIRS, key=lambda p: (validation[p], -FEATURE_PAIRS.index(p)))
    attrs = {
        "classes": list(MOVEMENTS),
        "feature_pairs": list(FEATURE_PAIRS),
        "chosen": chosen,
        "parameters": WristCnn().parameters_count(),
        "iterations": iterations,
        "best_iteration": best_iterations,
        "val_accuracy_cnn": validation,
        "gp_points": GP_POINTS,
        "accuracy": accuracy,
        "thesis_T5_2": T5_2,
        "seed": seed,
        "windows": {k: len(v) for k, v in splits.items()},
        "synthetic": bool(emg_set.synthetic),
        "source": emg_set.source,
        "window": emg_set.window,
        "step": emg_set.step,
    }
    write_artifact(
        out, Artifact(EMG_MODEL.schema, data, units, attrs=attrs, inputs=input_records([path]))
    )
    return EmgResult(
        out=str(out),
        chosen=chosen,
        synthetic=attrs["synthetic"],
        accuracy=accuracy,
        thesis=T5_2,
    )


def load_wrist_cnn(path: Path) -> tuple[WristCnn, str, dict]:
    """The chosen CNN of a ``marse train-emg`` model, its feature pair and the model's attrs."""
    artifact = EMG_MODEL.read(path)
    pair = artifact.attrs["chosen"]
    model = WristCnn()
    state = {
        key: torch.as_tensor(require(artifact, f"cnn/{pair}/{key}")) for key in model.state_dict()
    }
    model.load_state_dict(state)
    return model, pair, dict(artifact.attrs)


def load_wrist_classifier(path: Path) -> WristClassifier:
    """The chosen CNN of a ``marse train-emg`` model with its feature pair and windows, for the
    mirror loop; a missing file is named with how to make one."""
    if not is_file(path):
        raise InputError(f"{path}: no wrist classifier", remedy="emg")
    model, pair, attrs = load_wrist_cnn(path)
    return WristClassifier(model, pair, attrs["window"], attrs["step"])
