"""Seeded splits of ingested samples into training, validation and test sets."""

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.settings import number

__all__ = ["split_indices", "stratified_split"]


def split_indices(
    n: int, sizes: tuple[float, float] | None, rng: np.random.Generator
) -> dict[str, NDArray[np.int64]]:
    """Seeded random split into train / val / test (the rest).

    ``sizes`` are counts (the thesis's (333, 300), (3.38)) when ≥ 1, or fractions of ``n``;
    ``None`` puts every sample in the test set (recordings kept for evaluation only).
    """
    if sizes is None:
        empty = np.empty(0, dtype=np.int64)
        return {"train": empty, "val": empty, "test": np.arange(n)}
    train, val = (number(v, "the split", min=0, remedy="split") for v in sizes)
    if train < 1 and val < 1:
        train, val = round(train * n), round(val * n)
    elif train != int(train) or val != int(val):
        raise InputError(f"a split of {train:g},{val:g} mixes counts and fractions", remedy="split")
    train, val = int(train), int(val)
    if train <= 0 or val < 0 or train + val >= n:
        raise InputError(
            f"cannot split {n} frames into {train} training and {val} validation frames plus a "
            "test set; record more or split by fractions",
            remedy="split",
        )
    order = rng.permutation(n)
    return {
        "train": np.sort(order[:train]),
        "val": np.sort(order[train : train + val]),
        "test": np.sort(order[train + val :]),
    }


def stratified_split(
    labels: NDArray[np.int64], fractions: tuple[float, float], rng: np.random.Generator
) -> dict[str, NDArray[np.int64]]:
    """Seeded split of the labelled samples (label ≥ 0) per class: ``fractions`` of each class go
    to training and validation, the rest to test (70/15/15 for the EMG sets of T5.2)."""
    train_f, val_f = fractions
    if not (0 < train_f and 0 <= val_f and train_f + val_f < 1):
        raise InputError("split fractions must be positive and sum to less than 1, e.g. 0.7,0.15")
    parts: dict[str, list] = {"train": [], "val": [], "test": []}
    for cls in np.unique(labels[labels >= 0]):
        members = rng.permutation(np.flatnonzero(labels == cls))
        a, b = round(train_f * len(members)), round((train_f + val_f) * len(members))
        parts["train"].append(members[:a])
        parts["val"].append(members[a:b])
        parts["test"].append(members[b:])
    return {k: np.sort(np.concatenate(v)) if v else np.empty(0, np.int64) for k, v in parts.items()}
