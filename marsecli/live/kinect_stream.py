"""The Kinect loop's reference, computed as the skeleton's frames arrive (§3, live).

Each LSL-Kinect sample (:data:`~marsecli.live.lsl.LSL_KINECT`: a Unix-time channel, then
``<Joint>_X/_Y/_Z/_Conf`` of the 25 joints) becomes a frame of the chosen arm
(:func:`skeleton_frames`), and frames go through the offline chain, a few at a time:

1. ``ingest kinect``'s steps on the frames (:func:`~marsecli.ingest.kinect.process_frames`):
   shoulder, elbow, wrist and hand in the robot's base frame, the measured swivel angle, the
   robot's wrist target and orientation (3.35); frames not tracked or outside the limits
   dropped, as offline;
2. ``ik --swivel gp:MODEL``'s steps on the targets
   (:func:`~marsecli.trajectories.solve_task`): the swivel GP's estimate (3.49) from the wrist
   pose h, then the human-like IK (3.17)–(3.30) with that angle projected onto the feasible
   swivel interval (its nearest feasible angle, as ``ik --on-infeasible project`` does;
   counted as ``projected``); a frame that admits no feasible
   swivel angle is skipped (left out, as ``ik --on-infeasible skip`` leaves it) and counted
   (``skipped_unreachable``). Such frames are many, by design of the chain, not of the live
   path: the orientation o of (3.35) has its roll fixed at π and only the hand's direction
   measured, and ``ingest kinect`` keeps it as the GP's input feature, checking joints 1–4 only
   (:mod:`marsecli.ingest.kinect`); as HIK's wrist target it asks joint 6 (the wrist's
   flexion) for more than its exercise range in most frames of a reaching motion (80 % of the
   synthetic ``reaching`` frames at their measured swivel angle, no feasible angle at all in
   63 %; the offline chain on the same frames skips the same ones, ``tests/live``);
   every frame with a body that gives no joints (skipped, or dropped in step 1) holds the last
   solved frame's joints (the exoskeleton stays where it cannot follow, inside the exercise
   limits), counted as ``held_last_solved``, so the reference keeps the stream's pace; only a
   stream without a body or without samples runs it dry;
3. the 1 kHz rows between consecutive frames by linear interpolation of the joints (q̇ the
   segment's slope, q̈ zero), from the first solved frame; a row is final once the frame after
   it has come.

Every step works frame by frame, so frames pushed one at a time give what the offline chain
gives on the whole recording (measured in ``tests/live``).
"""

import bisect

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.ingest.kinect import process_frames
from marsecli.ingest.kinect_read import KinectFrames
from marsecli.ingest.kinect_sdk import ARM_JOINTS, JOINT_NAMES
from marsecli.ingest.kinect_states import states_from_numbers
from marsecli.live.planner import NO_ROWS
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.swivel.gp import SwivelGP
from marsecli.swivel.store import STD_MAX
from marsecli.trajectories import TaskTrajectory, solve_task

__all__ = ["KinectStream", "arm_channels", "skeleton_frames", "skeleton_labels"]

#: The channel suffixes of a joint, in LSL-Kinect's order.
_SUFFIXES = ("_X", "_Y", "_Z", "_Conf")


def skeleton_labels() -> list[str]:
    """LSL-Kinect's channel labels: ``Timestamp``, then each joint's X, Y, Z and Conf in the
    SDK's ``JointType`` order."""
    return ["Timestamp"] + [name + s for name in JOINT_NAMES for s in _SUFFIXES]


def arm_channels(labels: list[str] | None, side: str) -> NDArray[np.int64]:
    """Channels ``(4, 4)`` of the arm's shoulder, elbow, wrist and hand (X, Y, Z, Conf each),
    found by the stream's labels (LSL-Kinect's when it gives none); refused in one line when a
    label is missing."""
    labels = labels or skeleton_labels()
    index = {label: k for k, label in enumerate(labels)}
    names = [joint + side.capitalize() + s for joint in ARM_JOINTS for s in _SUFFIXES]
    missing = [name for name in names if name not in index]
    if missing:
        raise InputError(
            f"the skeleton stream has no channel {missing[0]}; LSL-Kinect labels its channels "
            "<Joint>_X, _Y, _Z, _Conf"
        )
    return np.array([index[name] for name in names]).reshape(4, 4)


def skeleton_frames(t: NDArray, samples: NDArray, channels: NDArray) -> KinectFrames:
    """Frames of one arm from skeleton samples ``(n, C)`` stamped ``t`` (s); samples whose arm
    fields are all zero (LSL-Kinect's rows with no body selected) dropped."""
    samples = np.asarray(samples, float)
    arm = samples[:, channels]  # (n, 4 joints, X Y Z Conf)
    body = np.any(arm != 0, axis=(1, 2))
    state = states_from_numbers(arm[body, :, 3], "conf")
    return KinectFrames(
        t=np.asarray(t, float)[body],
        positions=arm[body, :, :3],
        state=state,
        layout="lsl-kinect",
        lines=np.flatnonzero(body),
        counts={"dropped_no_body": int((~body).sum())},
    )


class KinectStream:
    """Push each chunk of frames (:meth:`push`) for the new reference rows at 1 kHz (``dt``)
    from the first solved frame; per kept frame the measured swivel angle, the GP's estimate
    and its standard deviation, whether it was solved, the angle used and the joints
    (:meth:`frames`)."""

    def __init__(self, arm: Arm, gp: SwivelGP, side: str, limits: str, dt: float = 1e-3):
        self.arm, self.gp, self.side, self.limits, self.dt = arm, gp, side, limits, dt
        self.rows = 0
        self.projected = 0  # frames whose GP angle was moved into the feasible interval
        self.counts: dict[str, int] = {"skipped_unreachable": 0, "held_last_solved": 0}
        self._frames: dict[str, list] = {k: [] for k in _FRAME_FIELDS}
        self._t: list[float] = []  # the solved frames' stamps and joints
        self._q: list = []

    def push(self, frames: KinectFrames) -> tuple[NDArray, NDArray, NDArray]:
        """The new frames through steps 1–2; the rows they make final (q, q̇, q̈), each
        (k, N_JOINTS)."""
        for key, value in frames.counts.items():
            self.counts[key] = self.counts.get(key, 0) + value
        if not len(frames.t):
            return NO_ROWS
        kept = process_frames(frames, self.arm, arm=self.side, limits=self.limits)
        for key, value in kept.counts.items():
            if key != "frames_read":
                self.counts[key] = self.counts.get(key, 0) + value
        if not len(kept.t):
            return self._hold(frames.t, [None] * len(frames.t))
        h = np.column_stack([kept.target, kept.o])
        psi, std = self.gp.predict(h, return_std=True)
        task = TaskTrajectory(kept.t, kept.target, kept.o, psi)
        solution = solve_task(  # step 2: projected where it must be, left out where it cannot
            self.arm, task, None, self.limits, uncertain=std > STD_MAX, skip_unreachable=True
        )
        solved = solution.kept
        self.projected += int(np.count_nonzero(np.abs(solution.shift[solved]) > 0))
        self.counts["skipped_unreachable"] += int((~solved).sum())
        new = (kept.t, kept.psi, psi, std, solved, solution.psi, solution.q)
        for key, value in zip(_FRAME_FIELDS, new, strict=True):
            self._frames[key].extend(value)
        joints = dict(zip(kept.line[solved].tolist(), solution.q[solved], strict=True))
        return self._hold(frames.t, [joints.get(line) for line in frames.lines.tolist()])

    def _hold(self, t: NDArray, q: list) -> tuple[NDArray, NDArray, NDArray]:
        """Each frame's joints (None: the last solved ones) onto the path; its new rows."""
        for stamp, joints in zip(t, q, strict=True):
            if joints is not None or self._q:
                self._t.append(float(stamp))
                self._q.append(self._q[-1] if joints is None else joints)
                self.counts["held_last_solved"] += joints is None
        return self._rows() if self._t else NO_ROWS

    def joints(self) -> tuple[NDArray, NDArray]:
        """The frames the reference goes through: stamps (s) and joints (rad, held where a
        frame was skipped)."""
        return np.asarray(self._t, float), np.asarray(self._q, float).reshape(-1, N_JOINTS)

    def frames(self) -> dict[str, NDArray]:
        """Per kept frame: ``t`` (s from the first solved frame), ``psi_measured``, ``psi_gp``,
        ``psi_std``, ``solved`` (1, or 0 where skipped), ``psi`` and ``q`` (rad; NaN where
        skipped)."""
        out = {key: np.asarray(value, float) for key, value in self._frames.items()}
        out["q"] = out["q"].reshape(-1, N_JOINTS)
        out["solved"] = out["solved"].astype(np.int8)
        if self._t:
            out["t"] = out["t"] - self._t[0]
        return out

    def _rows(self) -> tuple[NDArray, NDArray, NDArray]:
        """Step 3: the rows up to the newest kept frame."""
        stamps, origin = self._t, self._t[0]
        rows = int(np.floor((stamps[-1] - origin) / self.dt + 1e-9)) + 1
        if rows <= self.rows:
            return NO_ROWS
        grid = np.arange(self.rows, rows) * self.dt
        self.rows = rows
        first = max(bisect.bisect_right(stamps, origin + grid[0]) - 1, 0)
        t = np.asarray(stamps[first:], float) - origin
        q = np.asarray(self._q[first:], float)
        rows_q = np.column_stack([np.interp(grid, t, q[:, j]) for j in range(N_JOINTS)])
        if len(t) < 2:
            return rows_q, np.zeros_like(rows_q), np.zeros_like(rows_q)
        segment = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, len(t) - 2)
        slope = np.diff(q, axis=0) / np.diff(t)[:, None]
        return rows_q, slope[segment], np.zeros_like(rows_q)


_FRAME_FIELDS = ("t", "psi_measured", "psi_gp", "psi_std", "solved", "psi", "q")
