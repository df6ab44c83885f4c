"""The supervisor's first action, before the trial: the reference made safe."""

import numpy as np

from marsecli.control.base import Reference
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.safety.events import Event
from marsecli.safety.kernels import track_reference
from marsecli.safety.settings import SafetySettings

__all__ = ["safe_reference"]


def safe_reference(
    arm: Arm, reference: Reference, limits: str, settings: SafetySettings
) -> tuple[Reference, list[Event]]:
    """The reference clamped into the joint limits less the margin, with its velocity and
    acceleration limited (the reference shares of the velocity limit and
    ``reference_acceleration``), and the events of what changed (each episode's start, per
    joint and cause).

    A causal tracker of the given reference: each period it moves at the velocity that lands
    on the given position, held within the given velocity ± √(2 a |e|) for the error e still to
    close (so it catches up after a jump without overshooting), within the acceleration limit
    of the last velocity, within the velocity limit and, towards a bound of the safe set,
    within the speed that still stops there (√(2 a d)). A reference inside all limits comes
    back unchanged."""
    box = arm.limits(limits)
    margin = np.radians(settings.position_margin_deg)
    lo, hi = np.asarray(box.lower) + margin, np.asarray(box.upper) - margin
    vmax = settings.reference_velocity_share * np.asarray(arm.velocity_max, float)
    accel = settings.reference_acceleration
    dt = reference.dt
    q = np.empty_like(reference.q)
    q[0] = np.minimum(np.maximum(reference.q[0], lo), hi)
    v = np.minimum(np.maximum(reference.dq[0], -vmax), vmax)
    track_reference(reference.q, reference.dq, lo, hi, vmax, accel, dt, q, v)
    events = []
    clamped = (reference.q < lo) | (reference.q > hi)
    changed = np.abs(q - reference.q) > 1e-9
    for j in range(N_JOINTS):
        edges = np.flatnonzero(np.diff(np.concatenate([[0], changed[:, j], [0]]).astype(int)))
        for start, end in zip(edges[::2], edges[1::2], strict=True):
            beyond = np.flatnonzero(clamped[start:end, j])
            if len(beyond):
                k = start + beyond[0]
                events.append((k * dt, "reference-clamped", j, float(reference.q[k, j])))
            else:
                events.append(
                    (start * dt, "reference-rate-limited", j, float(reference.dq[start, j]))
                )
    if not changed.any():
        return reference, events
    dq = np.gradient(q, dt, axis=0)
    return Reference(q, dq, np.gradient(dq, dt, axis=0), dt), sorted(events)
