"""Stage of ``marse train-disturbance``: the GP disturbance model from one or more trials, and the
check that a model fits the arm and the control period it is used with."""

import dataclasses
import hashlib
from pathlib import Path

import numpy as np

from marsecli.control import catalogue
from marsecli.disturbance.data import SMOOTH, WINDOW, DisturbanceData, disturbance_data, one_step
from marsecli.disturbance.model import DisturbanceGP, train_disturbance
from marsecli.errors import InputError
from marsecli.io.artifacts import input_records
from marsecli.io.distinct import distinct_inputs
from marsecli.io.disturbance_record import GP_ARRAYS, DisturbanceRecord
from marsecli.io.trial import TrialRecord
from marsecli.robot.arm import Arm
from marsecli.stages.results.disturbance import DisturbanceResult

__all__ = ["arm_fingerprint", "load_disturbance", "train"]


def arm_fingerprint(arm: Arm) -> str:
    """The arm's name and a hash of its whole description (mDH table, inertias, limits)."""
    digest = hashlib.sha256(repr(dataclasses.astuple(arm)).encode()).hexdigest()[:16]
    return f"{arm.name}:{digest}"


def _trial_data(path: Path) -> tuple[DisturbanceData, float, str]:
    trial = TrialRecord.read(path)
    controller = str(trial.attrs.get("controller", "?"))
    if "v_mpc" not in trial.signals:
        raise InputError(
            f"{path}: no logged MPC control 'signals/v_mpc' (controller '{controller}'); "
            "the disturbance model learns from trials of the MPC controllers "
            f"({', '.join(catalogue.with_role(lambda e: e.uses_mpc))})"
        )
    if len(trial.t) < 2:
        raise InputError(f"{path}: a trial of {len(trial.t)} steps has no period")
    dt = float(trial.t[1] - trial.t[0])
    lead = int(trial.attrs.get("plant", {}).get("delay", 1)) + 1
    v_mpc = trial.signal("v_mpc", path)
    return disturbance_data(trial.q_meas, trial.dq_meas, v_mpc, dt, lead), dt, controller


def train(
    arm: Arm, trials: list[Path], out: Path, *, points: int = 30, seed: int = 0
) -> DisturbanceResult:
    """Train on the trials' disturbance data and write the model with its learning residual."""
    if not trials:
        raise InputError("give at least one trial file")
    if points < 2:
        raise InputError("the disturbance model needs at least 2 inducing points")
    distinct_inputs(trials, "trial")
    parts = [_trial_data(Path(p)) for p in trials]
    periods = {round(dt, 12) for _, dt, _ in parts}
    if len(periods) != 1:
        raise InputError(f"the trials have different control periods {sorted(periods)} s")
    dt = parts[0][1]
    data = DisturbanceData.concatenate([d for d, _, _ in parts])
    model, report = train_disturbance(data, np.random.default_rng(seed), m=points)
    residual = one_step(data.xi - model.predict(data.zeta), dt)  # builds the learned tube
    DisturbanceRecord(
        **{name: getattr(model, name) for name in GP_ARRAYS},
        mismatch=residual,
        r2_greedy=report.r2_greedy,
        r2_random=report.r2_random,
        lml=report.lml,
        arm=arm_fingerprint(arm),
        dt=dt,
        m=points,
        seed=seed,
        trials=tuple(str(p) for p in trials),
        controllers=tuple(c for _, _, c in parts),
        samples=report.samples,
        held_out=report.held_out,
        filter={"derivative_window": WINDOW, "smoothing_window": SMOOTH},
        simulated=True,
        inputs=input_records(list(trials)),
    ).write(out)
    return DisturbanceResult(
        out=str(out),
        trials=len(trials),
        samples=report.samples,
        points=points,
        r2_held_out=report.r2_greedy.round(3).tolist(),
        r2_random_points=report.r2_random.round(3).tolist(),
        residual_max_velocity_rad_s=float(np.abs(residual[..., 1]).max()),
    )


def load_disturbance(path: Path, arm: Arm, dt: float) -> tuple[DisturbanceGP, list[str]]:
    """A trained model and the trials it learned from, refused if it was trained for another
    arm or control period."""
    record = DisturbanceRecord.read(path)
    if record.arm != arm_fingerprint(arm):
        raise InputError(
            f"{path}: trained for the arm '{record.arm}', not '{arm_fingerprint(arm)}'; "
            "retrain it on trials of this arm"
        )
    if not np.isclose(record.dt, dt, rtol=1e-9, atol=0):
        raise InputError(
            f"{path}: trained at a control period of {record.dt:g} s, not {dt:g} s; retrain it"
        )
    return DisturbanceGP(**record.gp_arrays), list(record.trials)
