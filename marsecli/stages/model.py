"""Stages of ``marse model``: the model's description, its self-check, and URDF export."""

from pathlib import Path

import numpy as np
import pinocchio as pin

from marsecli.io.textout import write_text
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.kinematics import forward_kinematics
from marsecli.robot.model import build_model, mass_matrix, model_from_urdf, urdf_text
from marsecli.stages.results.model import MdhRow, ModelCheck, ModelDescription

__all__ = ["describe", "export_urdf"]


def export_urdf(arm: Arm, out: Path) -> None:
    """Write the URDF of ``arm`` atomically."""
    write_text(Path(out), urdf_text(arm))


def describe(arm: Arm, samples: int = 500, seed: int = 0) -> ModelDescription:
    """The mDH table, limits and masses of ``arm`` and a numerical check of its model.

    The check draws ``samples`` configurations inside the first joint-limit set and reports the
    largest disagreement between the closed-form wrist (3.9)/frame (3.3) and Pinocchio, between
    the model and its URDF round trip (mass matrix, gravity), the smallest eigenvalue of the mass
    matrix, and the range of gravity torque per joint against the torque limits.
    """
    model = build_model(arm)
    data = model.createData()
    urdf = model_from_urdf(urdf_text(arm), arm.gravity, arm.armature)
    urdf_data = urdf.createData()
    limits = arm.limits()
    q = np.random.default_rng(seed).uniform(limits.lower, limits.upper, (samples, N_JOINTS))
    pose = forward_kinematics(arm, q)
    wrist_frame = model.getFrameId("wrist")
    fk_err = urdf_err = gravity_err = 0.0
    min_eig = np.inf
    gravity_lo, gravity_hi = np.zeros(N_JOINTS), np.zeros(N_JOINTS)
    for k in range(samples):
        pin.framesForwardKinematics(model, data, q[k])
        placement = data.oMf[wrist_frame]
        fk_err = max(
            fk_err,
            np.abs(placement.translation - pose.wrist[k]).max(),
            np.abs(placement.rotation - pose.rotation[k]).max(),
        )
        mass = mass_matrix(model, data, q[k])
        urdf_mass = mass_matrix(urdf, urdf_data, q[k])
        grav = pin.computeGeneralizedGravity(model, data, q[k])
        urdf_grav = pin.computeGeneralizedGravity(urdf, urdf_data, q[k])
        urdf_err = max(urdf_err, np.abs(mass - urdf_mass).max())
        gravity_err = max(gravity_err, np.abs(grav - urdf_grav).max())
        min_eig = min(min_eig, np.linalg.eigvalsh(mass).min())
        gravity_lo, gravity_hi = np.minimum(gravity_lo, grav), np.maximum(gravity_hi, grav)
    return ModelDescription(
        name=arm.name,
        mdh=[
            MdhRow(
                joint=i + 1,
                alpha_rad=arm.alpha[i],
                a_m=arm.a[i],
                d_m=arm.d[i],
                theta_offset_rad=arm.theta_offset[i],
            )
            for i in range(N_JOINTS)
        ],
        mass_kg=list(arm.mass),
        com_m=[list(c) for c in arm.com],
        joint_limits_deg={
            lim.name: {
                "lower": np.degrees(lim.lower).tolist(),
                "upper": np.degrees(lim.upper).tolist(),
            }
            for lim in arm.joint_limits
        },
        velocity_max_deg_s=np.degrees(arm.velocity_max).tolist(),
        torque_min_nm=list(arm.torque_min),
        torque_max_nm=list(arm.torque_max),
        check=ModelCheck(
            samples=samples,
            limits=limits.name,
            fk_closed_form_vs_pinocchio=float(fk_err),
            urdf_mass_matrix_diff=float(urdf_err),
            urdf_gravity_diff_nm=float(gravity_err),
            min_mass_matrix_eigenvalue=float(min_eig),
            gravity_torque_range_nm=[gravity_lo.tolist(), gravity_hi.tolist()],
            gravity_within_torque_limits=bool(
                np.all(gravity_lo >= arm.torque_min) and np.all(gravity_hi <= arm.torque_max)
            ),
        ),
    )
