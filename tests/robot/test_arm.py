"""The Arm description: published values, TOML round trip, and refusals."""

import dataclasses

import numpy as np
import pytest

from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS
from marsecli.robot.arm_toml import arm_from_dict, arm_from_toml, arm_to_toml
from marsecli.robot.ets_marse import cylinder_inertia, ets_marse


def test_published_values(arm):
    assert (arm.d_s, arm.d_e, arm.d_w) == (0.145, 0.25, 0.267)
    assert arm.mass == (3.4, 0.0, 3.4, 0.0, 1.98, 0.78, 0.5)
    np.testing.assert_allclose(
        np.degrees(arm.limits("workspace").upper), [140, 140, 75, 120, 85, 20, 60]
    )
    np.testing.assert_allclose(
        np.degrees(arm.limits("exercise").lower), [-20, -5, -85, -5, -85, -25, -55]
    )
    assert arm.limits() is arm.limits("workspace")
    # Centres of mass (T5.3 read as in the module docstring), measured along each segment.
    assert arm.d_s + arm.com[0][2] == pytest.approx(0.0968)
    assert arm.d_e + arm.com[2][2] == pytest.approx(0.193)
    assert arm.d_w + arm.com[4][2] == pytest.approx(0.164)
    assert np.linalg.norm(arm.com[5]) == pytest.approx(0.0417)


def test_toml_round_trip(tmp_path, arm):
    path = tmp_path / "arm.toml"
    path.write_text(arm_to_toml(arm))
    assert arm_from_toml(path) == arm


def test_other_arm_from_its_own_table(tmp_path, arm):
    longer = dataclasses.replace(arm, name="tall", d=(0.15, 0.0, 0.31, 0.0, 0.28, 0.0, 0.0))
    path = tmp_path / "tall.toml"
    path.write_text(arm_to_toml(longer))
    loaded = arm_from_toml(path)
    assert (loaded.d_e, loaded.d_w) == (0.31, 0.28)


def test_cylinder_inertia_against_integration():
    """Principal moments of a solid cylinder by Monte Carlo integration over its volume."""
    rng = np.random.default_rng(0)
    mass, length, radius = 2.0, 0.3, 0.05
    pts = rng.uniform([-radius, -radius, -length / 2], [radius, radius, length / 2], (400_000, 3))
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) <= radius]
    numeric = mass * np.mean(
        np.sum(pts**2, 1)[:, None, None] * np.eye(3) - pts[:, :, None] * pts[:, None, :], 0
    )
    np.testing.assert_allclose(
        cylinder_inertia(mass, length, radius, [0, 0, 1]), numeric, rtol=0.01, atol=2e-5
    )


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"d": (0.1, 0.05, 0.25, 0.0, 0.267, 0.0, 0.0)}, "must be 0 for joint"),
        ({"alpha": (0.0,) * N_JOINTS}, "joint structure"),
        ({"mass": (1.0, -1.0, 1.0, 0.0, 1.0, 1.0, 1.0)}, "non-negative"),
        ({"velocity_max": (1.0,) * (N_JOINTS - 1)}, f"needs {N_JOINTS} values"),
        ({"torque_min": (30.0,) * N_JOINTS}, "below torque_max"),
    ],
)
def test_inconsistent_arms_are_refused(arm, change, message):
    with pytest.raises(InputError, match=message):
        dataclasses.replace(arm, **change)


def test_bad_toml_files(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[arm\nname=")
    with pytest.raises(InputError, match="not valid TOML"):
        arm_from_toml(path)
    path.write_text("[arm]\nname = 'x'\n")
    with pytest.raises(InputError, match=r"missing table \[arm\.mdh\]"):
        arm_from_toml(path)
    with pytest.raises(InputError, match=r"absent\.toml: no such file"):
        arm_from_toml(tmp_path / "absent.toml")


def test_unknown_limits_name(arm):
    with pytest.raises(InputError, match="this arm has: workspace, exercise"):
        arm.limits("chapter9")


def test_arm_is_immutable():
    arm = ets_marse()
    with pytest.raises(dataclasses.FrozenInstanceError):
        arm.name = "x"
    assert not arm.inertia_matrices.flags.writeable


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d["arm"].__setitem__("gravity", float("nan")), "gravity .* finite"),
        (
            lambda d: d["arm"]["links"]["mass"].__setitem__(0, "3.4"),
            r"mass\[0\] must be a number, not '3.4'",
        ),
        (lambda d: d["arm"]["links"].__setitem__("mass", "heavy"), "not 'heavy'"),
        (lambda d: d["arm"]["limits"]["torque_min"].__setitem__(0, 1.0), "contain zero"),
    ],
)
def test_nonsense_robot_files_are_refused(edit, message):
    """A robot description is checked for types and physical sense, never converted silently."""
    data = ets_marse().to_dict()
    edit(data)
    with pytest.raises(InputError, match=message):
        arm_from_dict(data, "robot.toml")
