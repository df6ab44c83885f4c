"""Classification figures of T5.2: accuracy per movement pair, and confusion matrices."""

import numpy as np
from numpy.typing import NDArray
from sklearn.metrics import confusion_matrix

from marsecli.wrist.emg import MOVEMENTS
from marsecli.wrist.thesis import MOVEMENT_PAIRS

__all__ = ["confusion", "pair_accuracy"]


def pair_accuracy(y_true: NDArray, y_pred: NDArray) -> dict[str, float]:
    """Per movement pair of T5.2, the share (%) of its test windows (true class one of the two)
    given exactly their class by the seven-class classifier; ``all``: over every window, rest
    included."""
    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    out = {}
    for name, pair in MOVEMENT_PAIRS.items():
        mask = np.isin(y_true, [MOVEMENTS.index(m) for m in pair])
        out[name] = 100.0 * float(np.mean(y_pred[mask] == y_true[mask])) if mask.any() else None
    out["all"] = 100.0 * float(np.mean(y_pred == y_true)) if len(y_true) else None
    return out


def confusion(y_true: NDArray, y_pred: NDArray) -> NDArray[np.int64]:
    """Counts (7, 7): row the true class, column the predicted one, in MOVEMENTS order."""
    return confusion_matrix(y_true, y_pred, labels=np.arange(len(MOVEMENTS)))
