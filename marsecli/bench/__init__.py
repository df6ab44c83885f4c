"""``marse bench``: the speed figures (docs/commands.md), each beside a reference of the same run.

Absolute times on shared machines are noisy, so every figure is reported with its reference (and
their ratio) from the same process, each timed as the best of several repeats (the online
swivel queries: the median of warm passes, as T3.3). The data are a synthetic subject's natural
reaches (:mod:`marsecli.human.motion`), generated on the spot.

Figures so far (chapter 3):

* GP single query (3.53) vs scikit-learn's ``GaussianProcessRegressor.predict`` on the same model
  — target ≤ 5 µs;
* GP batched throughput vs the same scikit-learn model (same kernel and training points, both
  with the BLAS threads the process has) — target ≥ 3× scikit-learn's;
* GP training (100 initial models → 4 elite × 500 iterations) vs scikit-learn's ``fit`` with 4
  L-BFGS starts on the same 20 points — target ≤ 5 s;
* Jacobian (3.39) and discomfort (3.46) online queries vs the GP single query — target: the GP
  ≥ 20× faster than both; these three are timed warm by :func:`marsecli.swivel.timing.query_time`,
  the measurement ``marse eval-hik`` reports as T3.3;
* each of those two baselines per query (compiled, T3.3's iterations and tolerances) vs the
  thesis's 0.81 and 1.44 ms (T3.3, fixed figures) — target: at or below them, so that T3.3
  compares methods, not interpreters.

Chapter 3's control, on the 16 s infinity exercise of the simulated plant (1 s with ``--quick``),
the MPC tuned from the ``[mpc]`` section of a pipeline config (the published η repaired):

* control step of each controller, median and 99th percentile — targets for ``mpc-ism``:
  median ≤ 0.10 ms, p99 ≤ 0.5 ms, and for ``lbmpc-ism`` (its GP learned, untimed, on the
  ``mpc-ism`` trial): median ≤ 0.20 ms, p99 ≤ 1 ms; the reference is the thesis's 0.387 ms
  (T3.5), a fixed figure;
* our MPC solve vs DAQP and Clarabel called directly on the same problems, per state class,
  cold and warm (:mod:`marsecli.bench.mpc`) — targets: median and p99 ≥ 2× faster than DAQP
  (classes A, C, D) and ≥ 50× faster than Clarabel (every class), the optima agreeing;
* real-time factor of the ``mpc-ism`` trial (simulated seconds per wall second, plant included)
  — target ≥ 50.
"""

import time
from pathlib import Path

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

from marsecli.bench.rows import BenchResult, BenchRow, best_time, row
from marsecli.human.anthropometry import subject_by_name
from marsecli.human.motion import generate_motion
from marsecli.io.project import BENCH_CONFIG, find_default
from marsecli.robot.arm import ets_marse
from marsecli.robot.hik import kinect_orientation
from marsecli.swivel.discomfort import DiscomfortIK
from marsecli.swivel.discomfort_tuning import tune_discomfort
from marsecli.swivel.gp import SwivelGP, train_swivel_gp
from marsecli.swivel.jacobian import JacobianIK
from marsecli.swivel.timing import QUERY_ROWS, query_time

__all__ = ["run_bench", "sklearn_twin"]


def sklearn_twin(model: SwivelGP) -> GaussianProcessRegressor:
    """scikit-learn's GP with our kernel (3.49) and hyperparameters, fitted to the same data."""
    hyper = model.hyperparameters
    kernel = ConstantKernel(hyper["sigma_f"] ** 2, "fixed") * RBF(
        hyper["length_scales"], "fixed"
    ) + WhiteKernel(hyper["sigma_n"] ** 2, "fixed")
    return GaussianProcessRegressor(kernel, alpha=0.0, optimizer=None).fit(model.x, model.y)


def _data(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    motion = generate_motion(subject_by_name("subject-1"), "reaching", rng, duration=60.0)
    arm = ets_marse()
    wrist = motion.wrist + arm.shoulder
    h = np.column_stack([wrist, kinect_orientation(motion.wrist, motion.hand)])
    return h[::5], motion.psi[::5]


def run_bench(quick: bool = False, seed: int = 0, config: Path | None = None) -> BenchResult:
    """Every figure as a row (module docstring); ``config`` holds the ``[mpc]`` section
    (default the project's :data:`~marsecli.io.project.BENCH_CONFIG`)."""
    config = config or find_default(BENCH_CONFIG)
    repeats = 2 if quick else 5
    calls = 2_000 if quick else 20_000
    batch = 100_000 if quick else 1_000_000
    h, psi = _data(seed)
    n = len(h)
    train, val = slice(0, n // 2), slice(n // 2, n)
    results: dict[str, BenchRow] = {}

    start = time.perf_counter()
    model, _ = train_swivel_gp(h[train], psi[train], h[val], psi[val], np.random.default_rng(seed))
    ours_train = time.perf_counter() - start
    kernel = ConstantKernel(1.0) * RBF(np.ones(6)) + WhiteKernel(0.01)
    reference = GaussianProcessRegressor(kernel, n_restarts_optimizer=3, random_state=seed)
    ref_train = best_time(lambda: reference.fit(model.x, model.y), 1)
    results["gp_training"] = row(
        ours_train,
        ref_train,
        "<= 5 s",
        ours_train <= 5.0,
        f"ours {ours_train:.2f} s (100 -> 4 x 500), scikit-learn fit {ref_train:.2f} s",
    )

    twin = sklearn_twin(model)
    query = h[n // 3].copy()
    ours_one = best_time(lambda: [model.predict_one(query) for _ in range(calls)], repeats) / calls
    few = max(calls // 20, 50)
    ref_one = best_time(lambda: [twin.predict(query[None]) for _ in range(few)], repeats) / few
    results["gp_single_query"] = row(
        ours_one,
        ref_one,
        "<= 5 us",
        ours_one <= 5e-6,
        f"ours {ours_one * 1e6:.2f} us, scikit-learn {ref_one * 1e6:.1f} us",
    )

    queries = h[np.random.default_rng(seed).integers(0, n, batch)]
    ours_batch = best_time(lambda: model.predict(queries), repeats)
    ref_batch = best_time(lambda: twin.predict(queries), 2)
    rate = batch / ours_batch
    results["gp_batch_throughput"] = row(
        ours_batch,
        ref_batch,
        ">= 3x scikit-learn's queries/s",
        ref_batch >= 3 * ours_batch,
        f"ours {rate:.3g} /s, scikit-learn {batch / ref_batch:.3g} /s "
        f"({ref_batch / ours_batch:.1f}x)",
    )

    arm = ets_marse()
    weights, _ = tune_discomfort(
        arm,
        h[train][:100],
        psi[train][:100],
        h[val][:50],
        psi[val][:50],
        np.random.default_rng(seed),
        initial=20,
        elite=1,
        iterations=20,
    )
    rows = h[: 50 if quick else QUERY_ROWS]
    jac = query_time(lambda: JacobianIK(arm).swivel, rows, passes=repeats).per_query_s
    dis = query_time(lambda: DiscomfortIK(arm, weights).swivel, rows, passes=repeats).per_query_s
    gp_seq = query_time(lambda: model.predict_one, rows, passes=repeats).per_query_s
    slower = min(jac, dis) / gp_seq
    results["online_ik_vs_gp"] = row(
        gp_seq,
        min(jac, dis),
        "GP >= 20x faster than both",
        slower >= 20,
        f"Jacobian {jac * 1e3:.3f} ms, discomfort {dis * 1e3:.3f} ms, GP {gp_seq * 1e3:.4f} ms "
        f"({slower:.0f}x)",
    )
    results.update(_baseline_rows(jac, dis))
    results.update(_control_rows(quick, config))
    return BenchResult(rows=results)


#: The baselines' online time per query in T3.3 (s): Jacobian, discomfort.
THESIS_BASELINES = {"jacobian": 0.81e-3, "discomfort": 1.44e-3}


def _baseline_rows(jacobian: float, discomfort: float) -> dict[str, BenchRow]:
    """Per-query time of each baseline against the thesis's (module docstring)."""
    rows = {}
    for name, ours in (("jacobian", jacobian), ("discomfort", discomfort)):
        thesis = THESIS_BASELINES[name]
        rows[f"{name}_query"] = row(
            ours,
            thesis,
            f"<= {thesis * 1e3:.2f} ms (thesis T3.3)",
            ours <= thesis,
            f"ours {ours * 1e3:.3f} ms, thesis {thesis * 1e3:.2f} ms",
        )
    return rows


def _control_rows(quick: bool, config: Path) -> dict[str, BenchRow]:
    """Control-step, MPC-solve and real-time figures (module docstring)."""
    from marsecli.bench.mpc import mpc_peer_rows
    from marsecli.control import catalogue
    from marsecli.control.catalogue import make_controller
    from marsecli.control.controllers import ControlSettings
    from marsecli.disturbance.data import disturbance_data
    from marsecli.disturbance.model import train_disturbance
    from marsecli.io.inputs import read_toml
    from marsecli.robot.model import build_model
    from marsecli.settings import build_settings
    from marsecli.sim.build import knowing_plant
    from marsecli.sim.plant import Plant, PlantSettings
    from marsecli.sim.references import default_limits, make_reference
    from marsecli.sim.trial import run_trial
    from marsecli.stages.mpc import problem_from_config

    arm = ets_marse()
    model = build_model(arm)
    problem = problem_from_config(arm, config, repair=True, limits=default_limits("infinity"))
    # the controllers as the pipeline configures them (the observer, the implicit step's horizon)
    tables = read_toml(Path(config), "config file")[0]
    given = build_settings(ControlSettings, tables.get("control", {}), f"{config}: [control]")
    control = knowing_plant(given, PlantSettings())
    reference = make_reference(arm, "infinity")
    steps = 1000 if quick else len(reference.q)
    rows = {}
    learned = None  # chapter 4's disturbance model, learned on chapter 3's trial (not timed)
    first = catalogue.proposed(3)
    for name in catalogue.ranked("bench"):
        roles = catalogue.entry(name).roles
        runs = []
        for _ in range(1 if quick else 2):  # the better of two runs, as the other rows
            plant = Plant(model, PlantSettings(), arm.torque_min, arm.torque_max)
            law = make_controller(
                name,
                model,
                reference,
                problem,
                (arm.torque_min, arm.torque_max),
                disturbance=learned,
                control=control,
            )
            start = time.perf_counter()
            log = run_trial(law, plant, reference, reference.q[0], steps, reference.dq[0])
            runs.append((time.perf_counter() - start, log))
        wall, log = min(runs, key=lambda run: run[0])
        step_time = log.step_time
        if name == first:
            data = disturbance_data(log.q_meas, log.dq_meas, log.signals["v_mpc"], 1e-3, 2)
            learned, _ = train_disturbance(data, np.random.default_rng(0))
        median, p99 = float(np.median(step_time)), float(np.percentile(step_time, 99))
        limit = roles.targets.get("step_s")
        target = (
            "report"
            if limit is None
            else (f"median <= {limit[0] * 1e3:.2f} ms, p99 <= {limit[1] * 1e3:.1f} ms")
        )
        passed = limit is None or (median <= limit[0] and p99 <= limit[1])
        own = roles if "step_s" in roles.published else catalogue.entry(first).roles
        published = (own.published["step_s"], own.label)
        rows[f"control_step_{name}"] = row(
            median,
            published[0],
            target,
            passed,
            f"median {median * 1e3:.3f} ms, p99 {p99 * 1e3:.3f} ms "
            f"(thesis {published[1]} {published[0] * 1e3:.3f} ms)",
        )
        if name == first:
            factor = steps * 1e-3 / wall
            rows["real_time_factor_mpc_ism"] = row(
                wall,
                steps * 1e-3,
                ">= 50x real time",
                factor >= 50,
                f"{factor:.2f}x real time ({steps} steps in {wall:.2f} s)",
            )
    rows.update(mpc_peer_rows(problem, quick))
    return rows
