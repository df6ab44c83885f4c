"""Stages of ``marse train-gp``, ``marse tune-discomfort`` and ``marse eval-hik``."""

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.angles import wrapped_rms
from marsecli.errors import InputError
from marsecli.io.artifacts import input_records
from marsecli.io.contracts import KINECT
from marsecli.io.distinct import distinct_inputs
from marsecli.io.swivel_set import SwivelSet
from marsecli.results.swivel import HikResult
from marsecli.robot.arm import Arm, JointLimits
from marsecli.robot.feasible import feasible_swivel, project_path
from marsecli.robot.kinematics import euler_to_rotation
from marsecli.settings import number
from marsecli.stages.results.swivel import DiscomfortResult, GpResult
from marsecli.swivel import thesis
from marsecli.swivel.discomfort import DiscomfortIK, DiscomfortWeights
from marsecli.swivel.discomfort_tuning import tune_discomfort
from marsecli.swivel.gp import SwivelGP, train_swivel_gp
from marsecli.swivel.jacobian import JacobianIK
from marsecli.swivel.store import load_discomfort, load_gp, save_discomfort, save_gp
from marsecli.swivel.timing import QUERY_ROWS, query_time

__all__ = [
    "check_gp_points",
    "check_search",
    "estimates",
    "estimators",
    "evaluate_hik",
    "train_gp",
    "tune_discomfort_weights",
]


def _sets(path: Path) -> tuple[dict, bool]:
    """Inputs h and swivel angles of each split of an ingested Kinect set, and whether it is
    synthetic."""
    motion = SwivelSet.read(path)
    splits = {"train": motion.train, "val": motion.val, "test": motion.test}
    sets = {name: (motion.h[idx], motion.psi[idx]) for name, idx in splits.items()}
    return sets, bool(motion.synthetic)


def train_gp(
    data: Path,
    out: Path,
    *,
    seed: int = 0,
    points: int = 20,
    initial: int = 100,
    elite: int = 4,
    iterations: int = 500,
) -> GpResult:
    """Train the swivel GP of T3.2 on an ingested Kinect set and save it."""
    check_gp_points(points)
    check_search(initial, elite, iterations)
    sets, synthetic = _sets(data)
    start = time.perf_counter()
    model, report = train_swivel_gp(
        *sets["train"],
        *sets["val"],
        np.random.default_rng(seed),
        points=points,
        initial=initial,
        elite=elite,
        iterations=iterations,
        h_test=sets["test"][0],
        psi_test=sets["test"][1],
    )
    seconds = time.perf_counter() - start
    summary = {
        "training_s": seconds,
        "validation_rms": report.validation_rms_chosen,
        "test_rms": report.test_rms,
        "elite_validation_rms": report.validation_rms,
        "lml": report.lml,
        "points": points,
        "initial": initial,
        "elite": elite,
        "iterations": iterations,
        "seed": seed,
        "synthetic_data": synthetic,
    }
    save_gp(out, model, summary, input_records([data]))
    return GpResult(out=str(out), **summary, thesis=thesis.T3_2["gp"])


def tune_discomfort_weights(
    data: Path,
    out: Path,
    arm: Arm,
    *,
    seed: int = 0,
    points: int = 300,
    initial: int = 100,
    elite: int = 4,
    iterations: int = 500,
) -> DiscomfortResult:
    """Tune the discomfort-index weights (T3.2, left column) and save them."""
    number(points, "the training targets", integer=True, min=1, max=100_000, remedy="gp_points")
    check_search(initial, elite, iterations)
    sets, synthetic = _sets(data)
    h, psi = sets["train"]
    if len(h) < points:
        raise InputError(f"{data}: {len(h)} training targets, fewer than the {points} asked for")
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(h), points, replace=False)
    start = time.perf_counter()
    weights, info = tune_discomfort(
        arm,
        h[pick],
        psi[pick],
        *sets["val"],
        rng,
        initial=initial,
        elite=elite,
        iterations=iterations,
    )
    seconds = time.perf_counter() - start
    summary = {
        "training_s": seconds,
        **info,
        "points": points,
        "seed": seed,
        "synthetic_data": synthetic,
        "e1": list(weights.e1),
        "e2": weights.e2,
        "e3": weights.e3,
        "psi_n": weights.psi_n,
    }
    save_discomfort(out, weights, summary, input_records([data]))
    return DiscomfortResult(out=str(out), **summary, thesis=thesis.T3_2["discomfort"])


def evaluate_hik(
    motions: list[Path], gp: Path, discomfort: Path, arm: Arm, limits: str | None = "workspace"
) -> HikResult:
    """T3.6 (RMS swivel error per motion and method) and T3.3 (time per warm online query,
    :func:`~marsecli.swivel.timing.query_time`, as ``marse bench``), with
    the measured swivel angle and every method's estimate, frame by frame — and the same with
    each estimate projected onto its target's feasible swivel set (issue 18): the share of
    targets projected per method, the RMS before and after, the ranking with projection, and
    the feasible band of every frame.

    The sets keep joints 1–4 inside ``limits``: the orientation of a Kinect target (3.35) is
    the hand direction with α = π, not the wearer's hand frame, and for most frames no swivel
    angle puts joints 5–7 inside the limits at it (``unreachable_share_all_joints``)."""
    if not motions:
        raise InputError(f"give at least one ingested motion ({KINECT.schema})")
    distinct_inputs(motions, "motion")
    model, gp_attrs = load_gp(gp)
    weights, dis_attrs = load_discomfort(discomfort)
    box = arm.limits(limits)
    methods = estimators(arm, model, weights)
    results, counts, synthetic, queried = {}, 0, True, []
    series: dict[str, dict[str, list[float]]] = {}
    projected_rms: dict[str, dict] = {}
    bands: dict[str, dict] = {}
    for path in motions:
        motion = SwivelSet.read(path)
        h, psi = motion.h, motion.psi
        synthetic &= bool(motion.synthetic)
        name = Path(path).stem
        results[name] = {}
        series[name] = {"psi": psi.tolist()}
        rotation = euler_to_rotation(*h[:, 3:].T)
        full = feasible_swivel(arm, h[:, :3], rotation, box)
        sets = feasible_swivel(arm, h[:, :3], rotation, _arm_joints(box))
        live = ~sets.empty
        after: dict = {
            "limits": f"{box.name}, joints 1-4",
            "unreachable_share": float(np.mean(~live)),
            "unreachable_share_all_joints": float(np.mean(full.empty)),
            "measured_feasible_share_all_joints": float(np.mean(full.contains(psi))),
            "measured_feasible_share": float(np.mean(sets.contains(psi)[live]))
            if live.any()
            else 0.0,
        }
        queried.append(h)
        for method, make in methods.items():
            estimate = estimates(make, h)
            results[name][method] = wrapped_rms(estimate, psi)
            series[name][method] = estimate.tolist()
            projection = project_path(sets, estimate)
            moved = projection.shift[live] != 0
            after[method] = {
                "rms_before": wrapped_rms(estimate[live], psi[live]) if live.any() else None,
                "rms_after": wrapped_rms(projection.psi[live], psi[live]) if live.any() else None,
                "projected_share": float(np.mean(moved)) if live.any() else 0.0,
                "max_shift_rad": float(np.abs(projection.shift[live]).max(initial=0.0)),
                "discontinuities": int(np.count_nonzero(projection.jump)),
            }
            series[name][f"{method}_projected"] = _listed(projection.psi)
        results[name]["ranking_as_thesis"] = (
            results[name]["gp"] < results[name]["discomfort"] < results[name]["jacobian"]
        )
        after["ranking_as_thesis"] = (
            after["gp"]["rms_after"]
            < after["discomfort"]["rms_after"]
            < after["jacobian"]["rms_after"]
            if live.any()
            else False
        )
        projected_rms[name] = after
        bands[name] = {"lower": _listed(sets.lower), "upper": _listed(sets.upper)}
        if name in thesis.T3_6:
            results[name]["thesis"] = thesis.T3_6[name]
        counts += len(h)
    rows = np.concatenate(queried)[:QUERY_ROWS]
    timed = {m: query_time(make, rows) for m, make in methods.items()}
    per_query_ms = {m: 1000.0 * t.per_query_s for m, t in timed.items()}
    return HikResult(
        t3_6_rms_rad=results,
        t3_6_projected=projected_rms,
        t3_3_per_query_ms={"ours": per_query_ms, "thesis": thesis.T3_3_MS},
        t3_3_method=f"{timed['gp'].method}; {len(rows)} targets of the test motions",
        t3_2_training={
            "ours": {
                "gp": {k: gp_attrs.get(k) for k in ("training_s", "validation_rms", "test_rms")},
                "discomfort": {k: dis_attrs.get(k) for k in ("training_s", "validation_rms")},
            },
            "thesis": thesis.T3_2,
        },
        ranking_holds=all(r["ranking_as_thesis"] for r in results.values()),
        ranking_holds_projected=all(r["ranking_as_thesis"] for r in projected_rms.values()),
        synthetic_data=synthetic,
        samples=counts,
        swivel_series_rad=series,  # measured ψ and each method's estimate, frame by frame
        feasible_band_rad=bands,  # arcs (lower, upper) of the feasible ψ of every frame
    )


Estimator = Callable[[], Callable[[NDArray], float]]


def estimators(arm: Arm, model: SwivelGP, weights: DiscomfortWeights) -> dict[str, Estimator]:
    """The three methods of T3.6, each a maker of a fresh online estimator (target -> psi)."""
    return {
        "jacobian": lambda: JacobianIK(arm).swivel,
        "discomfort": lambda: DiscomfortIK(arm, weights).swivel,
        "gp": lambda: model.predict_one,
    }


def estimates(make: Estimator, h: NDArray) -> NDArray:
    """The swivel angle a fresh estimator gives each target of ``h`` (n, 6), in sequence."""
    estimator = make()
    return np.array([estimator(row) for row in h])


def _arm_joints(box: JointLimits) -> JointLimits:
    """``box`` on joints 1–4, joints 5–7 free."""
    return JointLimits(
        f"{box.name}, joints 1-4",
        (*box.lower[:4], -np.pi, -np.pi, -np.pi),
        (*box.upper[:4], np.pi, np.pi, np.pi),
    )


def _listed(values: np.ndarray) -> list:
    """``values`` as nested lists with None for NaN (JSON has no NaN)."""
    return np.where(np.isfinite(values), values, None).tolist()


def check_gp_points(points: int) -> None:
    """Refuse a number of GP training points that is not a whole number within its bounds."""
    number(points, "the GP's training points", integer=True, min=2, max=100_000, remedy="gp_points")


def check_search(initial: int, elite: int, iterations: int) -> None:
    """Refuse a multistart search (initial models, the elite refined, their iterations) that is
    not whole numbers within its bounds."""
    number(initial, "the initial models", integer=True, min=1, max=100_000, remedy="initial")
    number(elite, "the elite models", integer=True, min=1, max=initial, remedy="elite")
    number(iterations, "the iterations", integer=True, min=0, max=1_000_000, remedy="iterations")
