"""The stage of ``marse identify``: the wearer's segment parameters from trial artifacts
(:mod:`marsecli.robot.identify`), written as a wearer TOML (:mod:`marsecli.human.wearer_model`)
with the fit's quality and, for simulated trials of a known wearer, the true values.

Each trial gives its measured positions (``q_meas``, shifted back by the plant's reading delay
its artifact records) and its delivered torque (``tau``); both go through the same zero-phase
Savitzky–Golay filter, which also differentiates the positions. With two or more trials the
last is held out: the fit's torque prediction is compared with its torque."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tomli_w
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from marsecli.errors import InputError
from marsecli.human.anthropometry import THESIS_SUBJECTS, subject_by_name
from marsecli.human.wearer_model import segment_table, wearer_from_tables
from marsecli.io.inputs import read_toml
from marsecli.io.results import write_json
from marsecli.io.textout import write_text
from marsecli.io.trial import TrialRecord
from marsecli.robot import identify as idf
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.model import build_model
from marsecli.sim.wearer import wearer_inertias
from marsecli.stages.results.identify import IdentifyResult

__all__ = ["PRIOR_SUBJECT", "identify", "read_wearer_model"]

#: The wearer whose parameters decide what the trials leave unseen (docs/robot.md).
PRIOR_SUBJECT = THESIS_SUBJECTS[0]
#: The fewest stacked rows a fit takes (seven per sample).
_MIN_ROWS = 7 * 200


@dataclass(frozen=True)
class _Rows:
    """A trial's stacked rows: the wearer's and friction's columns, the measured torque minus
    the exoskeleton's own, which rows a fit keeps (every joint moving), and the measured
    torque."""

    y_w: NDArray
    friction: NDArray
    torque: NDArray
    moving: NDArray
    measured: NDArray


def _rows(arm: Arm, path: Path) -> tuple[_Rows, tuple]:
    """A trial's rows and its wearer (subject, seed, parameter scale)."""
    trial = TrialRecord.read(path)
    attrs = trial.attrs
    delay = int(attrs.get("plant", {}).get("delay", 0))
    t, q, tau = trial.t, trial.q_meas, trial.tau
    if len(t) < 2:
        raise InputError(f"{path}: too short a trial to identify from")
    dt = float(t[1] - t[0])
    q, v, a, torque = idf.smoothed(dt, q[delay:], tau[: len(tau) - delay])
    y_w, friction, known = idf.regressor(build_model(arm), q, v, a)
    measured = torque.reshape(-1)
    rows = _Rows(y_w, friction, measured - known, idf.moving_rows(v), measured)
    wearer = (attrs.get("subject", "none"), attrs.get("seed"), attrs.get("parameter_scale", 1.0))
    return rows, wearer


def _stack(parts: list[_Rows]) -> _Rows:
    kept = [
        (p.y_w[p.moving], p.friction[p.moving], p.torque[p.moving], p.measured[p.moving])
        for p in parts
    ]
    y_w, friction, torque, measured = (np.concatenate(x) for x in zip(*kept, strict=True))
    return _Rows(y_w, friction, torque, np.ones(len(torque), bool), measured)


def identify(
    arm: Arm, trials: list[Path], out: Path, summary_out: Path | None = None
) -> IdentifyResult:
    """Fit the wearer on ``trials`` (all but the last when there are two or more, the last then
    validates) and write the wearer TOML ``out`` (and, if given, the JSON ``summary_out``: the
    fit, the segments identified and true, the base parameters; the report's input); returns
    its summary."""
    fitting = trials[:-1] if len(trials) > 1 else trials
    read = [_rows(arm, Path(p)) for p in trials]
    wearers = {w for _, w in read}
    if len(wearers) > 1:
        raise InputError("the trials are of different wearers (subject, seed or scale)")
    rows = _stack([r for r, _ in read[: len(fitting)]])
    if len(rows.torque) < _MIN_ROWS:
        raise InputError(
            f"{', '.join(map(str, fitting))}: {len(rows.torque) // 7} samples with every joint "
            f"moving (faster than {idf.MOVING} rad/s), fewer than the {_MIN_ROWS // 7} a fit "
            "needs; identify from an excitation (marse trajectory excitation)"
        )
    prior = idf.parameters_of(wearer_inertias(arm, PRIOR_SUBJECT))
    with threadpool_limits(1):
        ident = idf.identifiability(rows.y_w)
        fit = idf.fit_wearer(rows.y_w, rows.friction, rows.torque, prior)
        sd, size, known = idf.identified(ident, rows.y_w, rows.friction, fit, prior)
    summary = {
        "trials": [str(p) for p in fitting],
        "rows": len(rows.torque),
        "rank": ident.rank,
        "condition_number": ident.condition,
        "residual_rms_nm": fit.residual_rms.tolist(),
        "coulomb_nm": fit.coulomb.tolist(),
        "viscous_nms": fit.viscous.tolist(),
        "min_pseudo_inertia_eigenvalue": fit.min_eigenvalues.tolist(),
        "unidentified": list(ident.unidentified_names),
        "weakly_identified": [n for n, k in zip(ident.base_names, known, strict=True) if not k],
    }
    if len(trials) > 1:
        summary.update(_validation(read[-1][0], fit, trials[-1]))
    estimate = ident.base @ fit.theta
    base = {
        "names": list(ident.base_names),
        "estimate": estimate.tolist(),
        "sd": sd.tolist(),
        "scale": size.tolist(),
        "identified": known.tolist(),
    }
    doc = {"fit": summary, **_segments(fit.theta), "base": base}
    result = {"fit": summary, "segments": _segments(fit.theta), "base": base, "true": None}
    subject, seed, scale = next(iter(wearers))
    if subject != "none" and seed is not None and scale == 1.0:
        truth = idf.parameters_of(wearer_inertias(arm, subject_by_name(subject, int(seed))))
        truth_base = ident.base @ truth
        base["truth"] = truth_base.tolist()
        errors = np.abs(estimate - truth_base) / size
        summary["worst_identified_error_share"] = float(errors[known].max(initial=0.0))
        doc["true"] = {"subject": subject, "seed": int(seed), **_segments(truth)}
        result["true"] = {"subject": subject, "seed": int(seed), "segments": _segments(truth)}
    write_text(out, tomli_w.dumps(doc))
    if summary_out is not None:
        write_json(summary_out, {**result, "simulated": True})
    return IdentifyResult(out=str(out), **summary)


def _segments(theta: NDArray) -> dict:
    inertias = idf.segment_inertias(theta)
    return {
        name: segment_table(inertias[joint])
        for name, joint in zip(idf.SEGMENT_NAMES, idf.WEARER_JOINTS, strict=True)
    }


def _validation(rows: _Rows, fit: idf.Fit, path: Path) -> dict:
    """The fit's torque prediction on a held-out trial, every sample: RMS error per joint and
    its share of the torque's RMS (measured torque, the exoskeleton's part included)."""
    x = np.concatenate([fit.theta, fit.coulomb, fit.viscous])
    error = (np.hstack([rows.y_w, rows.friction]) @ x - rows.torque).reshape(-1, N_JOINTS)
    rms = np.sqrt(np.mean(error**2, axis=0))
    size = np.sqrt(np.mean(rows.measured.reshape(-1, N_JOINTS) ** 2, axis=0))
    return {
        "validation": str(path),
        "validation_rms_nm": rms.tolist(),
        "validation_share_per_joint": (rms / size).tolist(),
        "validation_share": float(np.sqrt(np.mean(error**2) / np.mean(size**2))),
    }


def read_wearer_model(path: Path) -> dict:
    """The segment inertias (Pinocchio joint → ``pin.Inertia``) of a wearer TOML."""
    tables, _ = read_toml(path, "wearer model")
    return wearer_from_tables(tables, str(path))
