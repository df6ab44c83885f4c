"""The ETS-MARSE's parameters: T5.3's lengths and masses, the limits of docs/robot.md, and the
inertias and reflected rotor inertias this package assumes where the thesis publishes none.

Inertia assumption for the ETS-MARSE (:func:`ets_marse`)
--------------------------------------------------------
The thesis publishes masses and centre-of-mass distances (T5.3) but no inertia tensors. We model
each massive body as a uniform solid cylinder whose axis runs along the segment it belongs to and
whose centre is the published centre of mass:

========  ==============================  ======  ===========  ==========  ==========
body      segment                         mass    COM from     length (m)  radius (m)
========  ==============================  ======  ===========  ==========  ==========
1         base → shoulder (along z₀)      3.40    base, 0.0968  0.145       0.050
3         upper arm, shoulder → elbow     3.40    shoulder, 0.193  0.250    0.045
5         forearm, elbow → wrist          1.98    elbow, 0.164   0.267      0.040
6         wrist mechanism, past the wrist 0.78    wrist, 0.0417  0.0834     0.035
7         handle, past the wrist          0.50    wrist, 0.0622  0.1244     0.030
========  ==============================  ======  ===========  ==========  ==========

T5.3 puts a centre-of-mass value on rows 2 and 4, whose masses are 0, and 0 m on rows 3 and 5,
which carry the upper-arm and forearm masses. We read those two values as belonging to the
massive segments (0.193 m along the 0.25 m upper arm, 0.164 m along the 0.267 m forearm): the only
reading in which every published number describes a body that has mass. The hand bodies 6 and 7
extend beyond the wrist along the forearm axis with the wrist in its neutral pose (q₆ = q₇ = 0),
and their cylinders are twice as long as their centre-of-mass distance. Bodies 2 and 4 are
massless. The radii are our assumption (sizes of an exoskeleton link with its cuff).
"""

import math

import numpy as np
from numpy.typing import NDArray

from marsecli.robot.description import ETS_ALPHA, ETS_THETA_OFFSET, N_JOINTS, Arm, JointLimits
from marsecli.robot.mdh import mdh_transform

__all__ = ["ARMATURE", "cylinder_inertia", "ets_marse"]

#: Reflected rotor inertia, kg m²: brushless motors through 1:100 harmonic drives (inertia × ratio²)
#: — shoulder and elbow 2.6e-5 kg m² rotors (0.26), forearm and wrist 4e-6 kg m² rotors (0.04).
#: A stated assumption: the thesis does not publish its drive train.
ARMATURE = (0.26, 0.26, 0.26, 0.26, 0.04, 0.04, 0.04)


def cylinder_inertia(
    mass: float, length: float, radius: float, axis: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Inertia of a uniform solid cylinder about its centre, axis along unit vector ``axis``.

    Returns the ``(3, 3)`` tensor ``m[(3r² + L²)/12 (I − nnᵀ) + r²/2 nnᵀ]``, kg m².
    """
    n = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    nn = np.outer(n, n)
    return mass * ((3 * radius**2 + length**2) / 12 * (np.eye(3) - nn) + radius**2 / 2 * nn)


def _tensor_to_six(tensor: NDArray[np.float64]) -> tuple[float, ...]:
    return tuple(float(x) for x in tensor[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]])


def ets_marse() -> Arm:
    """The ETS-MARSE: parameters of T5.3, limits of docs/robot.md (assumptions: see the module)."""
    d_s, d_e, d_w = 0.145, 0.25, 0.267
    d = (d_s, 0.0, d_e, 0.0, d_w, 0.0, 0.0)
    mass = (3.4, 0.0, 3.4, 0.0, 1.98, 0.78, 0.5)
    # Forearm axis z5 in the frames of bodies 6 and 7 at q6 = q7 = 0 (hand in line with it).
    r56 = mdh_transform(ETS_ALPHA[5], 0.0, ETS_THETA_OFFSET[5], 0.0)[:3, :3]
    r67 = mdh_transform(ETS_ALPHA[6], 0.0, 0.0, 0.0)[:3, :3]
    z = np.array([0.0, 0.0, 1.0])
    hand6, hand7 = np.round(r56.T @ z, 12) + 0.0, np.round((r56 @ r67).T @ z, 12) + 0.0
    # (COM in link frame, cylinder axis, length, radius) for each massive body.
    geometry = {
        0: (np.array([0.0, 0.0, 0.0968 - d_s]), z, d_s, 0.050),
        2: (np.array([0.0, 0.0, 0.193 - d_e]), z, d_e, 0.045),
        4: (np.array([0.0, 0.0, 0.164 - d_w]), z, d_w, 0.040),
        5: (0.0417 * hand6, hand6, 2 * 0.0417, 0.035),
        6: (0.0622 * hand7, hand7, 2 * 0.0622, 0.030),
    }
    com, inertia = [], []
    for i in range(N_JOINTS):
        if i in geometry:
            c, axis, length, radius = geometry[i]
            tensor = cylinder_inertia(mass[i], length, radius, axis)
        else:
            c, tensor = np.zeros(3), np.zeros((3, 3))
        com.append(tuple(float(x) + 0.0 for x in np.round(c, 15)))
        inertia.append(_tensor_to_six(tensor))
    deg = math.radians
    workspace = JointLimits(
        "workspace",
        tuple(deg(x) for x in (0, 0, -85, 0, -85, -30, -50)),
        tuple(deg(x) for x in (140, 140, 75, 120, 85, 20, 60)),
    )
    exercise = JointLimits(
        "exercise",
        tuple(-deg(x) for x in (20, 5, 85, 5, 85, 25, 55)),
        tuple(deg(x) for x in (70, 120, 80, 115, 85, 20, 60)),
    )
    return Arm(
        name="ETS-MARSE",
        d=d,
        mass=mass,
        com=tuple(com),
        inertia=tuple(inertia),
        joint_limits=(workspace, exercise),
        velocity_max=(deg(100.0),) * N_JOINTS,
        torque_min=(-25.38, -16.92, -30.60, -17.62, -15.93, -6.37, -6.37),
        torque_max=(25.38, 50.76, 30.60, 17.62, 15.93, 6.37, 6.37),
        armature=ARMATURE,
    )
