"""Stage of ``marse tune-mpc``: terminal ingredients from a config, every condition checked."""

import dataclasses
from pathlib import Path
from typing import Literal

import numpy as np

from marsecli.control.terminal import (
    enlarged_terminal_set,
    terminal_ingredients,
    virtual_input_box,
)
from marsecli.errors import InputError
from marsecli.io.artifacts import input_records
from marsecli.io.contracts import DISTURBANCE, TRIAL
from marsecli.io.disturbance_record import DisturbanceRecord
from marsecli.io.inputs import read_toml
from marsecli.io.mpc_record import Tube, TunedMpc
from marsecli.io.trial import TrialRecord
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.model import build_model
from marsecli.settings import bounded, build_settings
from marsecli.stages.results.mpc import TubeResult, TuneMpcResult

__all__ = [
    "MpcSettings",
    "build_tube",
    "mpc_ingredients",
    "problem_from_config",
    "tune_mpc",
    "tuned_problem",
]


@dataclasses.dataclass(frozen=True)
class MpcSettings:
    """A config's ``[mpc]`` section (docs/commands.md, ``tune-mpc``), each value bounded
    (:func:`~marsecli.settings.build_settings`): whole steps, never a truncated 2.5, and a horizon
    and period that keep the QP a real-time one; weights, gains and reserves >= 0; η, the level α
    and the error box positive."""

    horizon: int = bounded(min=1, max=200)
    dt: float = bounded(above=0.0, max=0.1)
    Q: tuple[float, ...] = bounded(min=0.0, max=1e9)
    R: tuple[float, ...] = bounded(min=0.0, max=1e9)
    K1: tuple[float, ...] = bounded(min=0.0, max=1e9)
    K2: tuple[float, ...] = bounded(min=0.0, max=1e9)
    eta: float | None = bounded(None, above=0.0, max=1e6)
    alpha: float | None = bounded(None, above=0.0, max=1e12)
    input_reserve: tuple[float, ...] = bounded((0.0,) * N_JOINTS, min=0.0, max=1e6)
    terminal_reserve: tuple[float, ...] | None = bounded(None, min=0.0, max=1e6)
    terminal_set: Literal["lmi", "chen-allgower"] = "lmi"
    terminal_error_box_deg: tuple[float, ...] | None = bounded(None, above=0.0, max=1e6)
    limits: str = "exercise"


#: The joint limits whose state box the stored feasible region is computed with.
_REGION_LIMITS = "exercise"
#: The thesis's P (§3.6), for comparison only: it cannot come from (3.85) with its K, Q, R, η.
PUBLISHED_P = {
    "P11": [662, 879, 600, 831, 661, 594, 589],
    "P12": [15.9, 18.9, 14.9, 18.2, 15.9, 14.8, 14.8],
    "P22": [0.78, 0.83, 0.77, 0.82, 0.78, 0.77, 0.77],
}


def mpc_ingredients(arm: Arm, config: Path, *, repair: bool = False):
    """The ``[mpc]`` section of ``config`` checked and turned into terminal ingredients:
    (ingredients, section, config text, input reserve).

    The input box carries ``input_reserve`` (reference acceleration and friction) besides K ē;
    the terminal set is certified for the MPC's nominal prediction, where the terminal
    controller carries the reference's acceleration only (``terminal_reserve``, default the
    whole ``input_reserve``): K Ω ⊆ U ⊖ terminal_reserve. ``terminal_set = "lmi"`` (default)
    enlarges Chen–Allgöwer's Ω_α to the largest certified ellipsoid at the level ``alpha``
    (:func:`~marsecli.control.terminal.enlarged_terminal_set`); ``"chen-allgower"`` keeps it.
    The ingredients' P and α are those of the set used; Chen–Allgöwer's are in
    ``checks["terminal_set"]``."""
    data, text = read_toml(Path(config), "config file")
    if "mpc" not in data:
        raise InputError(f"{config}: no [mpc] section")
    fields = dataclasses.fields(MpcSettings)
    missing = [
        f.name for f in fields if f.default is dataclasses.MISSING and f.name not in data["mpc"]
    ]
    if missing:
        raise InputError(f"{config}: [mpc] is missing {', '.join(missing)}")
    section = build_settings(MpcSettings, data["mpc"], f"{config}: [mpc]")
    box = section.terminal_error_box_deg
    reserve = np.asarray(section.input_reserve, float)
    if reserve.shape != (N_JOINTS,):
        raise InputError(f"{config}: [mpc] input_reserve needs 7 values >= 0 (rad/s^2)")
    given = section.terminal_reserve
    inner = reserve if given is None else np.asarray(given, float)
    if inner.shape != (N_JOINTS,) or np.any(inner > reserve):
        raise InputError(
            f"{config}: [mpc] terminal_reserve needs 7 values between 0 and input_reserve"
        )
    method = section.terminal_set
    model = build_model(arm)
    result = terminal_ingredients(
        -np.asarray(section.K1, float),
        -np.asarray(section.K2, float),
        np.asarray(section.Q, float),
        np.asarray(section.R, float),
        lambda shape: virtual_input_box(arm, model, section.limits, shape=shape, reserve=reserve),
        eta=section.eta,
        repair=repair,
        level=section.alpha,
        error_box=None if box is None else np.radians(np.asarray(box, float)),
        reserve=inner,
    )
    if method == "lmi":
        if box is None:
            raise InputError(f"{config}: [mpc] terminal_set = 'lmi' needs terminal_error_box_deg")
        enlarged = enlarged_terminal_set(
            result,
            section.dt,
            result.nu_max - inner,
            np.radians(np.asarray(box, float)),
            section.alpha,
        )
        checks = dict(result.checks)
        checks["terminal_set"] = {
            **enlarged.checks,
            "alpha_chen_allgower": enlarged.alpha_ca,
            "P_chen_allgower": {
                "P11": np.diag(enlarged.p_ca)[:N_JOINTS].tolist(),
                "P12": np.diag(enlarged.p_ca, N_JOINTS).tolist(),
                "P22": np.diag(enlarged.p_ca)[N_JOINTS:].tolist(),
            },
        }
        result = dataclasses.replace(result, p=enlarged.p, alpha=enlarged.alpha, checks=checks)
    else:
        checks = dict(result.checks)
        checks["terminal_set"] = {"method": "chen-allgower", "alpha_chen_allgower": result.alpha}
        result = dataclasses.replace(result, checks=checks)
    return result, section, text, reserve


def _problem(arm: Arm, terminal, section: MpcSettings, limits: str):
    """The MPC problem of terminal ingredients and their ``[mpc]`` section, with the state box
    of ``limits``."""
    from marsecli.control.base import state_box
    from marsecli.control.mpc import MpcProblem

    z_lo, z_hi = state_box(arm, limits)
    return MpcProblem.from_ingredients(
        terminal.k,
        terminal.q,
        terminal.r,
        terminal.p,
        terminal.alpha,
        terminal.nu_max,
        z_lo,
        z_hi,
        section.horizon,
        section.dt,
    )


def problem_from_config(arm: Arm, config: Path, *, repair: bool = False, limits: str = "exercise"):
    """The MPC problem (:class:`~marsecli.control.mpc.MpcProblem`) tuned from ``config`` directly,
    with the state box of ``limits`` (what ``tune-mpc`` then ``simulate`` would use)."""
    terminal, section, _, _ = mpc_ingredients(arm, config, repair=repair)
    return _problem(arm, terminal, section, limits)


def tune_mpc(arm: Arm, config: Path, out: Path, *, repair: bool = False) -> TuneMpcResult:
    """Check and compute K_mpc, η, P, the terminal level and the input box, and the feasible
    region of the MPC they make with the exercise limits' state box (the report's Fig. 3.9,
    :func:`~marsecli.control.regions.feasible_grid`); write them."""
    from marsecli.control.regions import feasible_grid

    result, section, text, reserve = mpc_ingredients(arm, config, repair=repair)
    box = arm.limits(_REGION_LIMITS)
    region = feasible_grid(
        _problem(arm, result, section, _REGION_LIMITS),
        0.5 * (np.asarray(box.lower) + np.asarray(box.upper)),
    )
    inner = result.checks["terminal_set"].get("P_chen_allgower")
    chen_allgower = None
    if inner is not None:  # block-diagonal per joint: its three diagonals are the whole of it
        p11, p12, p22 = (np.asarray(inner[key]) for key in ("P11", "P12", "P22"))
        chen_allgower = np.diag(np.r_[p11, p22]) + np.diag(p12, N_JOINTS) + np.diag(p12, -N_JOINTS)
    TunedMpc(
        K=result.k,
        Q=result.q,
        R=result.r,
        P=result.p,
        nu_max=result.nu_max,
        input_reserve=reserve,
        horizon=section.horizon,
        dt=section.dt,
        feasible_e=region.e,
        feasible_de=region.de,
        feasible_ok=region.feasible.astype(np.int8),
        P_chen_allgower=chen_allgower,
        alpha=result.alpha,
        eta=result.eta,
        terminal_set=result.checks["terminal_set"]["method"],
        alpha_chen_allgower=result.checks["terminal_set"]["alpha_chen_allgower"],
        checks=result.checks,
        published_P=PUBLISHED_P,
        feasible_joint=region.joint,
        feasible_limits=_REGION_LIMITS,
        config=text,
        inputs=input_records([config]),
    ).write(out)
    return TuneMpcResult(
        out=str(out),
        eta=result.eta,
        alpha=result.alpha,
        terminal_set=result.checks["terminal_set"]["method"],
        checks=result.checks,
        P11=np.diag(result.p)[:N_JOINTS].tolist(),
        P12=np.diag(result.p, N_JOINTS).tolist(),
        P22=np.diag(result.p)[N_JOINTS:].tolist(),
        published_P=PUBLISHED_P,
    )


def _mismatch(source: Path):
    """One-step mismatch (T, 7, 2) of a trial (measured against the nominal prediction under the
    applied ν) or of a disturbance model (the residual of its learning, §4.4.2)."""
    from marsecli.control.tube import mismatch
    from marsecli.errors import SchemaError

    try:
        trial = TrialRecord.read(source, min_steps=2)
    except SchemaError:
        try:
            return DisturbanceRecord.read(source).mismatch
        except SchemaError:
            raise InputError(
                f"{source}: neither a trial ({TRIAL.schema}) nor a disturbance model "
                f"({DISTURBANCE.schema})"
            ) from None
    if "nu" not in trial.signals:
        raise InputError(f"{source}: no logged virtual control 'signals/nu'; re-run the trial")
    nu = trial.signal("nu", source)
    return mismatch(trial.q_meas, trial.dq_meas, nu, float(trial.t[1] - trial.t[0]))


def tuned_problem(arm: Arm, mpc: Path, limits: str = "exercise", tube: Path | None = None):
    """The MPC problem (:func:`~marsecli.control.tuned.mpc_problem`) of the tuned MPC at ``mpc``
    with the state box of ``limits``, tightened by the tube at ``tube`` when given."""
    from marsecli.control.tuned import mpc_problem

    tuned = TunedMpc.read(mpc)
    return mpc_problem(tuned, arm, limits, None if tube is None else Tube.read(tube))


def build_tube(arm: Arm, trial: Path, mpc: Path, out: Path, limits: str = "exercise") -> TubeResult:
    """Tube set from a trial's one-step mismatch, or from the residual of a disturbance model's
    learning (the learned controller's tube), and the constraints it tightens (3.76)."""
    from marsecli.control.tube import joint_tubes, tightened

    psi = _mismatch(trial)
    problem = tuned_problem(arm, mpc, limits)
    tubes = joint_tubes(psi)
    tz_lo, tz_hi, tv_lo, tv_hi = tightened(
        tubes, problem.k, problem.z_lo, problem.z_hi, problem.v_lo, problem.v_hi
    )
    width = max(len(tb.vertices) for tb in tubes)
    faces = max(len(tb.equations) for tb in tubes)
    vertices = np.full((N_JOINTS, width, 2), np.nan)
    equations = np.full((N_JOINTS, faces, 3), np.nan)
    for j, tb in enumerate(tubes):
        vertices[j, : len(tb.vertices)] = tb.vertices
        equations[j, : len(tb.equations)] = tb.equations
    Tube(
        vertices=vertices,
        equations=equations,
        ellipse_a=np.stack([tb.ellipse_a for tb in tubes]),
        ellipse_b=np.stack([tb.ellipse_b for tb in tubes]),
        mismatch=psi,
        z_lo=tz_lo,
        z_hi=tz_hi,
        v_lo=tv_lo,
        v_hi=tv_hi,
        limits=limits,
        inputs=input_records([trial, mpc]),
    ).write(out)
    return TubeResult(
        out=str(out),
        samples=len(psi),
        max_position_mismatch_rad=float(np.abs(psi[..., 0]).max()),
        max_velocity_mismatch_rad_s=float(np.abs(psi[..., 1]).max()),
        input_margin_lost=(problem.v_hi - tv_hi).tolist(),
    )
