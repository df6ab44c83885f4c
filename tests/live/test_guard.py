"""The planner's reference guard (marsecli/live/planner.py): a first block of one row (a
Kinect's first frame alone in a poll) that the guard must change waits for the next rows, which
the guard then limits with it (it differentiates what it changed: one row alone crashed the
planner)."""

import numpy as np

from marsecli.live.planner import SharedReference, _Guard
from marsecli.robot.arm import N_JOINTS
from marsecli.safety.supervisor import SafetySettings


def test_a_lone_first_row_beyond_the_limits_waits_for_the_next_ones(arm):
    shared = SharedReference(10, 1e-3)
    try:
        guard = _Guard(shared, arm, "exercise", SafetySettings())
        box = arm.limits("exercise")
        rows = np.tile(0.5 * (np.asarray(box.lower) + np.asarray(box.upper)), (4, 1))
        rows[:, 0] = box.upper[0] + 0.1  # beyond joint 1's limit: the guard clamps it
        dq, ddq = np.zeros((4, N_JOINTS)), np.zeros((4, N_JOINTS))
        guard.append(rows[:1], dq[:1], ddq[:1])
        assert shared.ready == 0
        guard.append(rows[1:], dq[1:], ddq[1:])
        assert shared.ready == 4
        assert np.all(shared.reference.q[:4, 0] < box.upper[0])
        assert [name for _, name, *_ in guard.events] == ["reference-clamped"]
    finally:
        shared.close(unlink=True)
