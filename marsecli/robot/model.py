"""The arm as a Pinocchio model, and its URDF.

:func:`build_model` turns an :class:`~marsecli.robot.arm.Arm` into a ``pinocchio.Model`` with
gravity along +z₀: joint i is a revolute joint about its own z axis whose placement in its
parent is ``R_x(α_{i-1}) D(a_{i-1}, 0, 0) D(0, 0, d_i) R_z(offset_i)`` — (3.1) with the constant
θ offset moved into the placement, so that Pinocchio's ``q`` is the thesis's q. Body i carries the
link's mass, centre of mass and inertia in link frame i. A frame ``wrist`` sits on joint 7.

:func:`urdf_text` writes the same tree as URDF; :func:`model_from_urdf` reads one back (URDF has
no gravity or armature element: both are set on the loaded model). The motors' reflected rotor
inertia is Pinocchio's ``armature``, added to the diagonal of the mass matrix.
"""

from xml.etree import ElementTree as ET

import numpy as np
import pinocchio as pin
from numba import njit
from numpy.typing import NDArray

from marsecli.robot.arm import Arm
from marsecli.robot.mdh import mdh_transform

__all__ = ["JOINT_NAMES", "build_model", "mass_matrix", "model_from_urdf", "urdf_text"]

#: Joint names (T2.1): shoulder, elbow, forearm and wrist motions of the right arm.
JOINT_NAMES = ("j1_sier", "j2_sfe", "j3_sier", "j4_efe", "j5_fps", "j6_wrud", "j7_wfe")
_LINK_NAMES = ("base", *(f"link{i}" for i in range(1, 8)))


def _placement(arm: Arm, i: int) -> pin.SE3:
    h = mdh_transform(arm.alpha[i], arm.a[i], arm.theta_offset[i], arm.d[i])
    return pin.SE3(h[:3, :3].copy(), h[:3, 3].copy())


def _inertia(arm: Arm, i: int) -> pin.Inertia:
    return pin.Inertia(arm.mass[i], np.asarray(arm.com[i], float), arm.inertia_matrices[i].copy())


def build_model(arm: Arm) -> pin.Model:
    """Pinocchio model of ``arm``: 7 revolute-z joints, gravity ``+arm.gravity`` along z₀."""
    model = pin.Model()
    model.name = arm.name
    parent = 0
    for i, name in enumerate(JOINT_NAMES):
        parent = model.addJoint(parent, pin.JointModelRZ(), _placement(arm, i), name)
        model.lowerPositionLimit[i] = arm.limits().lower[i]
        model.upperPositionLimit[i] = arm.limits().upper[i]
        model.velocityLimit[i] = arm.velocity_max[i]
        model.effortLimit[i] = max(-arm.torque_min[i], arm.torque_max[i])
        model.appendBodyToJoint(parent, _inertia(arm, i), pin.SE3.Identity())
        joint_frame = model.addJointFrame(parent)
        model.addBodyFrame(_LINK_NAMES[i + 1], parent, pin.SE3.Identity(), joint_frame)
    model.addFrame(
        pin.Frame("wrist", parent, joint_frame, pin.SE3.Identity(), pin.FrameType.OP_FRAME)
    )
    model.gravity.linear = np.array([0.0, 0.0, arm.gravity])
    model.armature = np.asarray(arm.armature, dtype=float)
    return model


def urdf_text(arm: Arm) -> str:
    """URDF of ``arm``: the kinematic tree and inertial parameters of :func:`build_model`."""
    robot = ET.Element("robot", name=arm.name.replace(" ", "_"))
    ET.SubElement(robot, "link", name=_LINK_NAMES[0])
    lower, upper = arm.limits().lower, arm.limits().upper
    for i, joint_name in enumerate(JOINT_NAMES):
        link = ET.SubElement(robot, "link", name=_LINK_NAMES[i + 1])
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=_vec(arm.com[i]), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=repr(float(arm.mass[i])))
        ixx, iyy, izz, ixy, ixz, iyz = (repr(float(x)) for x in arm.inertia[i])
        ET.SubElement(inertial, "inertia", ixx=ixx, ixy=ixy, ixz=ixz, iyy=iyy, iyz=iyz, izz=izz)
        joint = ET.SubElement(robot, "joint", name=joint_name, type="revolute")
        placement = _placement(arm, i)
        ET.SubElement(
            joint,
            "origin",
            xyz=_vec(placement.translation),
            rpy=_vec(pin.rpy.matrixToRpy(placement.rotation)),
        )
        ET.SubElement(joint, "parent", link=_LINK_NAMES[i])
        ET.SubElement(joint, "child", link=_LINK_NAMES[i + 1])
        ET.SubElement(joint, "axis", xyz="0 0 1")
        effort = max(-arm.torque_min[i], arm.torque_max[i])
        ET.SubElement(
            joint,
            "limit",
            lower=repr(float(lower[i])),
            upper=repr(float(upper[i])),
            velocity=repr(float(arm.velocity_max[i])),
            effort=repr(float(effort)),
        )
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def model_from_urdf(text: str, gravity: float = 9.81, armature=None) -> pin.Model:
    """Load a URDF string into Pinocchio, with gravity ``+gravity`` along z₀ and the motors'
    reflected inertia ``armature`` (7,) kg m² (URDF has no element for either)."""
    model = pin.buildModelFromXML(text)
    model.gravity.linear = np.array([0.0, 0.0, gravity])
    if armature is not None:
        model.armature = np.asarray(armature, dtype=float)
    return model


def mass_matrix(model: pin.Model, data: pin.Data, q: NDArray) -> NDArray:
    """M(q) from Pinocchio's CRBA, which fills only the upper triangle, made symmetric (in the
    array CRBA returns, a new one per call)."""
    mass = pin.crba(model, data, q)
    _mirror(mass)
    return mass


@njit(cache=True)
def _mirror(upper):
    """The strict lower triangle of ``upper`` mirrored from its upper one, in place."""
    n = upper.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            upper[j, i] = upper[i, j]


def _vec(values) -> str:
    return " ".join(repr(float(x)) for x in values)
