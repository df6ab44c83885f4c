"""``marse identify``'s result (:func:`marsecli.stages.identify.identify`)."""

from dataclasses import dataclass

from marsecli.results import FRACTION, Result, fact, quantity


@dataclass(frozen=True, kw_only=True)
class IdentifyResult(Result):
    """The wearer's fitted inertial and friction parameters: the fit's data and conditioning,
    its residual, what is not identified; on a held-out trial its torque prediction; against
    a simulated wearer's truth its worst identified error."""

    out: str = fact()
    trials: list[str] = fact()
    rows: int = fact()
    rank: int = fact()
    condition_number: float = fact()
    residual_rms_nm: list[float] = quantity("N m", "residual RMS")
    coulomb_nm: list[float] = quantity("N m", "Coulomb")
    viscous_nms: list[float] = quantity("N m s/rad", "viscous")
    min_pseudo_inertia_eigenvalue: list[float] = quantity("kg m²")
    unidentified: list[str] = fact()
    weakly_identified: list[str] = fact()
    validation: str | None = fact(optional=True)
    validation_rms_nm: list[float] | None = quantity("N m", "validation RMS", optional=True)
    validation_share_per_joint: list[float] | None = quantity(FRACTION, optional=True)
    validation_share: float | None = quantity(FRACTION, optional=True)
    worst_identified_error_share: float | None = quantity(FRACTION, optional=True)
