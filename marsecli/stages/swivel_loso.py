"""Stage of ``marse eval-swivel``: T3.6 on several people, leave one subject out.

Each ingested Kinect set (``contracts.KINECT``) is one subject's recordings, named by its file
stem. For each subject in turn, the GP swivel model (T3.2's search) and the discomfort weights
are trained on the frames of every *other* subject — a share of them held out for validation —
and the three methods of T3.6 (GP, discomfort, Jacobian) are scored on every frame of the
held-out subject: RMS of the estimated against the measured swivel angle. Each subject's row
names the subjects its models were trained on, so that no subject is ever in both.
"""

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.angles import wrapped_rms
from marsecli.errors import InputError
from marsecli.io.contracts import KINECT
from marsecli.io.distinct import distinct_inputs
from marsecli.io.results import METHODS
from marsecli.io.swivel_set import SwivelSet
from marsecli.results.swivel import LosoResult
from marsecli.robot.arm import Arm
from marsecli.settings import number
from marsecli.stages.swivel import (
    check_gp_points,
    check_search,
    estimates,
    estimators,
)
from marsecli.swivel import thesis
from marsecli.swivel.discomfort_tuning import tune_discomfort
from marsecli.swivel.gp import train_swivel_gp

__all__ = ["evaluate_loso"]


def _subjects(sets: list[Path]) -> dict[str, tuple[NDArray, NDArray, bool]]:
    """Each set's frames (h, psi) and whether they are synthetic, by subject (file stem)."""
    if len(sets) < 2:
        raise InputError(
            f"leave-one-subject-out needs at least 2 subjects' sets ({KINECT.schema}), "
            f"{len(sets)} given"
        )
    distinct_inputs(sets, "subject's set")
    subjects = {}
    for path in sets:
        name = Path(path).stem
        if name in subjects:
            raise InputError(
                f"{path}: a second set named {name!r}; give each subject's set its own name"
            )
        motion = SwivelSet.read(path)
        subjects[name] = (motion.h, motion.psi, bool(motion.synthetic))
    return subjects


def _held_out(
    subjects: dict[str, tuple[NDArray, NDArray, bool]],
    test: str,
    arm: Arm,
    rng: np.random.Generator,
    search: dict,
    gp_points: int,
    discomfort_points: int,
    val_frames: int,
) -> dict:
    """Train on every subject but ``test``, score the three methods on ``test``'s frames."""
    trained_on = [name for name in subjects if name != test]
    h = np.concatenate([subjects[name][0] for name in trained_on])
    psi = np.concatenate([subjects[name][1] for name in trained_on])
    order = rng.permutation(len(h))
    n_val = min(val_frames, max(1, len(h) // 3))
    val, train = order[:n_val], order[n_val:]
    if len(train) < max(gp_points, 2):
        raise InputError(
            f"the subjects other than {test!r} hold {len(train)} training frames, fewer than "
            f"the {gp_points} GP points",
            remedy="gp_points",
        )
    model, report = train_swivel_gp(
        h[train], psi[train], h[val], psi[val], rng, points=gp_points, **search
    )
    pick = rng.choice(train, min(discomfort_points, len(train)), replace=False)
    weights, info = tune_discomfort(arm, h[pick], psi[pick], h[val], psi[val], rng, **search)
    h_test, psi_test, synthetic = subjects[test]
    makers = estimators(arm, model, weights)
    rms = {m: wrapped_rms(estimates(makers[m], h_test), psi_test) for m in METHODS}
    return {
        "frames": len(psi_test),
        "synthetic": synthetic,
        "trained_on": trained_on,
        "train_frames": len(train),
        "val_frames": len(val),
        "rms_rad": rms,
        "validation_rms_rad": {
            "gp": report.validation_rms_chosen,
            "discomfort": info["validation_rms"],
        },
        "ranking_as_thesis": rms["gp"] < rms["discomfort"] < rms["jacobian"],
    }


def evaluate_loso(
    sets: list[Path],
    arm: Arm,
    *,
    dataset: str | None = None,
    seed: int = 0,
    gp_points: int = 20,
    discomfort_points: int = 300,
    initial: int = 100,
    elite: int = 4,
    iterations: int = 500,
    val_frames: int = 300,
) -> LosoResult:
    """T3.6 per held-out subject and overall (module docstring). ``overall`` pools every
    held-out frame (each subject weighted by its frames); ``mean`` averages the subjects."""
    check_gp_points(gp_points)
    number(discomfort_points, "the discomfort training targets", integer=True, min=2, max=100_000)
    number(val_frames, "the validation frames", integer=True, min=1, max=1_000_000)
    check_search(initial, elite, iterations)
    subjects = _subjects(sets)
    rng = np.random.default_rng(seed)
    search = {"initial": initial, "elite": elite, "iterations": iterations}
    rows = {
        name: _held_out(subjects, name, arm, rng, search, gp_points, discomfort_points, val_frames)
        for name in subjects
    }
    frames = np.array([row["frames"] for row in rows.values()], float)
    overall = {
        m: float(
            np.sqrt(
                np.sum(frames * np.array([r["rms_rad"][m] for r in rows.values()]) ** 2)
                / frames.sum()
            )
        )
        for m in METHODS
    }
    mean = {m: float(np.mean([r["rms_rad"][m] for r in rows.values()])) for m in METHODS}
    synthetic = [row["synthetic"] for row in rows.values()]
    return LosoResult(
        evaluation="leave-one-subject-out",
        dataset=dataset,
        synthetic_data=all(synthetic),
        real_data=not any(synthetic),
        subjects=rows,
        overall_rms_rad=overall,
        mean_rms_rad=mean,
        ranking_holds=all(row["ranking_as_thesis"] for row in rows.values()),
        ranking_holds_overall=overall["gp"] < overall["discomfort"] < overall["jacobian"],
        settings={
            "seed": seed,
            "gp_points": gp_points,
            "discomfort_points": discomfort_points,
            "val_frames": val_frames,
            **search,
        },
        thesis_t3_6_rms_rad=thesis.T3_6,
        inputs=[str(path) for path in sets],
    )
