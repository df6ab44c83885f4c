"""Small synthetic recordings in the layouts of the real data sets ``marse eval-emg`` reads,
written by the tests: the UCI "EMG data for gestures" text files (rows every millisecond, each
real sample held over several rows) and Côté-Allard's ``classe_<i>.dat`` int16 files. Each
class raises its own pair of channels, so a classifier can tell them apart."""

from pathlib import Path

import numpy as np

HEADER = "time\t" + "\t".join(f"channel{k}" for k in range(1, 9)) + "\tclass"
#: The UCI classes written, in order, each followed by an unmarked pause (0).
UCI_CLASSES = (1, 3, 4, 5, 6, 2)


def pattern(rng: np.random.Generator, n: int, k: int) -> np.ndarray:
    """``n`` int8 samples of class pattern ``k``: noise, channels ``k`` and ``k + 3`` raised."""
    x = rng.normal(0, 3, (n, 8))
    x[:, [k % 8, (k + 3) % 8]] *= 6
    return np.clip(np.rint(x), -128, 127)


def held_rows(rng: np.random.Generator, samples: np.ndarray, hold=(5, 15)) -> np.ndarray:
    """How many 1 ms rows hold each sample (between ``hold`` rows)."""
    return rng.integers(hold[0], hold[1] + 1, len(samples))


def write_uci_series(path: Path, rng: np.random.Generator, per_class: int = 120) -> dict:
    """One UCI series file: each class of :data:`UCI_CLASSES` for ``per_class`` real samples
    then a pause of 40, every sample held over 5-15 rows at 1 ms; returns the real samples,
    their classes and the rows written."""
    samples, classes = [], []
    for c in UCI_CLASSES:
        samples += [pattern(rng, per_class, c), pattern(rng, 40, 0) * 0.3]
        classes += [c] * per_class + [0] * 40
    samples = np.rint(np.concatenate(samples))
    samples[:, 0] += np.arange(len(samples)) % 2  # no two real samples alike
    classes = np.array(classes)
    runs = held_rows(rng, samples)
    rows, t = [HEADER], 1
    for x, c, k in zip(samples, classes, runs, strict=True):
        cells = "\t".join(f"{v * 1e-5:g}" for v in x)
        for _ in range(k):
            rows.append(f"{t}\t{cells}\t{c}")
            t += 1
    path.write_text("\n".join(rows) + "\n")
    return {"samples": samples, "classes": classes, "rows": int(runs.sum())}


def write_uci(root: Path, subjects: int = 3, series: int = 2, seed: int = 0) -> Path:
    """A UCI-shaped folder: ``01/``, ``02/``, … each with ``series`` files."""
    rng = np.random.default_rng(seed)
    for s in range(1, subjects + 1):
        folder = root / f"{s:02d}"
        folder.mkdir(parents=True)
        for k in range(1, series + 1):
            write_uci_series(folder / f"{k}_raw_data_1{k}-00_22.03.16.txt", rng)
    return root


def write_cote_allard(
    root: Path, subjects: int = 3, series=("training0", "Test0"), n: int = 200, seed: int = 0
) -> Path:
    """A Côté-Allard-shaped folder: ``<subject>/<series>/classe_0…27.dat`` (int16, 8 channels
    interleaved), file ``i`` holding gesture ``i mod 7``."""
    rng = np.random.default_rng(seed)
    for s in range(subjects):
        for name in series:
            folder = root / f"Male{s}" / name
            folder.mkdir(parents=True)
            for i in range(28):
                x = pattern(rng, n, i % 7).astype("<i2")
                (folder / f"classe_{i}.dat").write_bytes(x.tobytes())
    return root
