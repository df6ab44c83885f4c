"""The report's section on the wearer's identification (``marse identify --summary``): the
identified segment parameters against the simulated wearer's true ones, the base parameters
against theirs, and what the excitation leaves unidentified."""

import numpy as np

from marsecli.io.identification import Identification, SegmentParameters
from marsecli.report.document import Section, Table

__all__ = ["identification_section"]

_COM = ("com x", "com y", "com z")
_INERTIA = ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")


def _values(segment: SegmentParameters) -> list[tuple[str, float, str, float]]:
    """(parameter, value, unit, its size) of one segment: what its relative error is taken
    against is the mass, the centre of mass's distance and the largest moment of inertia."""
    com = [
        (name, v, "m", float(np.linalg.norm(segment.com)))
        for name, v in zip(_COM, segment.com, strict=True)
    ]
    size = float(np.max(np.abs(segment.inertia[:3])))
    inertia = [(name, v, "kg m^2", size) for name, v in zip(_INERTIA, segment.inertia, strict=True)]
    return [("mass", segment.mass, "kg", abs(segment.mass)), *com, *inertia]


def _error(estimate: float, truth: float | None, size: float | None) -> str:
    if truth is None or not size:
        return "-"
    return f"{100 * abs(estimate - truth) / size:.1f} %"


def _segment_table(result: Identification) -> Table:
    rows = []
    for name, segment in result.segments.items():
        truth = None if result.truth is None else _values(result.truth[name])
        for k, (parameter, value, unit, _) in enumerate(_values(segment)):
            true, size = (None, None) if truth is None else (truth[k][1], truth[k][3])
            shown = "-" if true is None else f"{true:.4g}"
            error = _error(value, true, size)
            rows.append([name, f"{parameter} ({unit})", f"{value:.4g}", shown, error])
    return Table(
        ["segment", "parameter", "identified", "true", "relative error"],
        rows,
        "segment parameters (link frames); the error relative to the true mass, the true centre "
        "of mass's distance from its joint, and the largest true moment of inertia",
    )


def _base_table(result: Identification) -> Table:
    base = result.base
    rows = []
    for k, name in enumerate(base.names):
        truth = None if base.truth is None else base.truth[k]
        rows.append(
            [
                name,
                f"{base.estimate[k]:.4g}",
                "-" if truth is None else f"{truth:.4g}",
                _error(base.estimate[k], truth, base.scale[k]),
                "yes" if base.identified[k] else "weakly",
            ]
        )
    return Table(
        ["base parameter", "identified", "true", "error (share of its scale)", "identified"],
        rows,
        "base parameters: the combinations of the segments' parameters the torque reveals",
    )


def identification_section(result: Identification) -> Section:
    """The section of a ``marse identify --summary`` result (module docstring)."""
    validation = (
        "no validation trial"
        if result.validation_share is None
        else f"torque predicted on the validation trial within {100 * result.validation_share:.2f} "
        "% of its RMS"
    )
    wearer = result.wearer or "a wearer whose true parameters are not known"
    unseen = ", ".join(result.unidentified) or "none"
    weak = ", ".join(result.weakly_identified) or "none"
    return Section(
        "Wearer identification (simulated)",
        [
            f"Identified from {', '.join(result.trials)} (simulated trials of {wearer}): "
            f"regressor rank {result.rank}, condition number {result.condition_number:.2f}, "
            f"{validation}.",
            _segment_table(result),
            _base_table(result),
            f"Left unidentified by the excitation (no joint torque reveals them): {unseen}. "
            f"Weakly identified (three standard deviations of the estimate beyond 5 % of its "
            f"scale): {weak}.",
        ],
    )
