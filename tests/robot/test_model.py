"""The Pinocchio model and its URDF: same kinematics and dynamics after export and import."""

import numpy as np
import pinocchio as pin

from marsecli.robot.model import build_model, model_from_urdf, urdf_text


def _sym(mass):
    return np.triu(mass) + np.triu(mass, 1).T


def test_urdf_round_trip_gives_the_same_model(arm, q_inside):
    model = build_model(arm)
    loaded = model_from_urdf(urdf_text(arm), arm.gravity, arm.armature)
    data, ldata = model.createData(), loaded.createData()
    rng = np.random.default_rng(5)
    for q in q_inside[:200]:
        v = rng.normal(size=7)
        pin.framesForwardKinematics(model, data, q)
        pin.framesForwardKinematics(loaded, ldata, q)
        for j in range(1, 8):
            np.testing.assert_allclose(
                ldata.oMi[j].homogeneous, data.oMi[j].homogeneous, atol=1e-14
            )
        np.testing.assert_allclose(
            _sym(pin.crba(loaded, ldata, q)), _sym(pin.crba(model, data, q)), atol=1e-13
        )
        np.testing.assert_allclose(
            pin.computeGeneralizedGravity(loaded, ldata, q),
            pin.computeGeneralizedGravity(model, data, q),
            atol=1e-12,
        )
        np.testing.assert_allclose(
            pin.nonLinearEffects(loaded, ldata, q, v),
            pin.nonLinearEffects(model, data, q, v),
            atol=1e-12,
        )
    np.testing.assert_allclose(loaded.lowerPositionLimit, arm.limits().lower)
    np.testing.assert_allclose(
        loaded.effortLimit, np.maximum(-np.array(arm.torque_min), arm.torque_max)
    )


def test_gravity_points_down_the_hanging_arm(arm):
    """With the arm held forward (q2 = 90°), gravity along +z0 needs a positive shoulder torque
    equal to the static moment of the arm about the shoulder."""
    model = build_model(arm)
    data = model.createData()
    q = np.array([0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
    tau = pin.computeGeneralizedGravity(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    moment = 0.0
    for j in range(2, 8):
        com_world = data.oMi[j].act(model.inertias[j].lever)
        moment += model.inertias[j].mass * arm.gravity * com_world[0]
    assert tau[1] > 0
    np.testing.assert_allclose(tau[1], moment, rtol=1e-12)


def test_mass_matrix_is_symmetric_positive_definite(arm, q_inside):
    model = build_model(arm)
    data = model.createData()
    for q in q_inside[:200]:
        assert np.linalg.eigvalsh(_sym(pin.crba(model, data, q))).min() > 0
    assert sum(model.inertias[j].mass for j in range(1, 8)) == np.sum(arm.mass)


def test_mass_matrix_is_crba_made_symmetric(arm, q_inside):
    from marsecli.robot.model import mass_matrix

    model = build_model(arm)
    data = model.createData()
    for q in q_inside[:20]:
        np.testing.assert_array_equal(mass_matrix(model, data, q), _sym(pin.crba(model, data, q)))
