"""``marse model show``'s result (:func:`marsecli.stages.model.describe`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact, quantity


@dataclass(frozen=True, kw_only=True)
class MdhRow(Result):
    """One joint's row of the modified Denavit-Hartenberg table."""

    joint: int = fact()
    alpha_rad: float = quantity("rad", "alpha")
    a_m: float = quantity("m", "a")
    d_m: float = quantity("m", "d")
    theta_offset_rad: float = quantity("rad", "theta offset")


@dataclass(frozen=True, kw_only=True)
class ModelCheck(Result):
    """The model checked over random configurations: forward kinematics against Pinocchio,
    the URDF round trip, the mass matrix, gravity against the torque limits."""

    samples: int = fact()
    limits: str = fact()
    fk_closed_form_vs_pinocchio: float = fact("FK closed form vs Pinocchio")
    urdf_mass_matrix_diff: float = quantity("kg m²", "URDF mass matrix diff")
    urdf_gravity_diff_nm: float = quantity("N m", "URDF gravity diff")
    min_mass_matrix_eigenvalue: float = quantity("kg m²")
    gravity_torque_range_nm: list[list[float]] = quantity("N m", "gravity torque range")
    gravity_within_torque_limits: bool = fact()


@dataclass(frozen=True, kw_only=True)
class ModelDescription(Result):
    """The robot model: its mDH table, masses, limits, and a numerical check."""

    name: str = fact()
    mdh: list[MdhRow] = fact("mDH")
    mass_kg: list[float] = quantity("kg")
    com_m: list[list[float]] = quantity("m", "COM")
    joint_limits_deg: dict[str, dict[str, list[float]]] = quantity("deg")
    velocity_max_deg_s: list[float] = quantity("deg/s")
    torque_min_nm: list[float] = quantity("N m")
    torque_max_nm: list[float] = quantity("N m")
    check: ModelCheck = fact()
