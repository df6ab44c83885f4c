"""The mirror loop's reference, computed as the armbands' samples arrive (§5.3, live).

:func:`~marsecli.sim.references.mirror_reference` computes the ``mirror`` trajectory from a
whole recording. :class:`MirrorStream` computes the same reference from samples pushed a few at
a time, stage by stage, with the pieces of the offline loop (:mod:`marsecli.sim.mirror`):

1. the armbands' orientations slerped onto the common 50 Hz clock from the latest start of the
   four streams (:func:`~marsecli.ingest.myo.common_orientations`), a clock point once every
   orientation stream has passed it and the forearm EMG has reached it;
2. the calibration on the clock's first second (:func:`~marsecli.human.armbands.calibrate`),
   then per point the human FK, the mirroring, the wrist δ of the latest EMG window done
   (:class:`~marsecli.wrist.stream.WristStream`, one per EMG clock segment, the admittance
   carried across) and the human-type IK;
3. the zero-phase Butterworth low-pass: its forward pass runs along the stream, carrying its
   state; the backward pass starts at the newest sample, so a sample is final once
   ``lookahead`` samples follow it — the offline filter starts its backward pass at the
   recording's end, and the difference decays with the distance (at 50 samples, 1 s, it is
   below 1e-5 rad, a fifth of the 18-bit encoder's step: measured in ``tests/live``);
4. the swivel projection into the limits (:func:`~marsecli.sim.mirror.project_mirrored`, sample by
   sample) and the cubic spline at 1 kHz, each piece through the final samples around it
   (``knots`` on either side; a not-a-knot spline's influence falls by 2 − √3 per knot), the
   Myo's latency ahead of the first sample held as offline.

Times are the streams' own stamps (s); with a recording's sample clock as stamps
(``marse replay``) every stage sees the numbers the offline loop sees.
"""

import bisect
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from marsecli.human.armbands import (
    CALIBRATION_S,
    arm_points,
    calibrate,
    front_frames,
    segment_orientations,
)
from marsecli.human.mirror import mirror_frame, mirror_point
from marsecli.ingest.myo import EMG_RATE, IMU_RATE
from marsecli.live.planner import NO_ROWS
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.sim.mirror import LATENCY_S, hand_frame, human_type_ik, project_mirrored
from marsecli.sim.references import _inset
from marsecli.wrist.cnn import WristCnn
from marsecli.wrist.stream import WristStream

__all__ = ["BANDS", "KNOTS", "LOOKAHEAD", "MirrorStream", "delay_s"]

BANDS = ("upperarm", "forearm")
#: Final filtered samples trail the newest by this many (1 s at 50 Hz; module docstring).
LOOKAHEAD = 50
#: Final samples on either side of a spline piece.
KNOTS = 12
#: A step between EMG stamps beyond this share of the sample period starts a clock segment.
_GAP = 1.5


def delay_s(lookahead: int = LOOKAHEAD, knots: int = KNOTS) -> float:
    """How far behind its newest samples the stream's reference is complete, s: the filter's
    lookahead and the spline's knots beyond the last final sample, less the latency the
    reference already lags by."""
    return (lookahead + knots + 1) / IMU_RATE - LATENCY_S


@dataclass
class _Band:
    """One armband's samples so far."""

    emg_t: list = field(default_factory=list)
    emg: list = field(default_factory=list)
    imu_t: list = field(default_factory=list)
    quat: list = field(default_factory=list)


class MirrorStream:
    """Push each stream's new samples (:meth:`push_emg`, :meth:`push_orientation`), then
    :meth:`update` for the new reference rows at 1 kHz (``dt``) from the recording's start
    (:attr:`rows` so far)."""

    def __init__(
        self,
        arm: Arm,
        cnn: WristCnn,
        pair: str,
        window: int,
        step: int,
        limits: str,
        dt: float = 1e-3,
        lookahead: int = LOOKAHEAD,
        knots: int = KNOTS,
    ) -> None:
        self.arm, self.cnn, self.pair = arm, cnn, pair
        self.window, self.step, self.dt = window, step, dt
        self.limits = _inset(arm.limits(limits))
        self.lookahead, self.knots = lookahead, knots
        self.bands = {band: _Band() for band in BANDS}
        self.start: float | None = None  # the common clock's first point (a stamp)
        self.rows = 0
        self.projected = 0  # samples whose swivel angle was projected into the limits
        self._points = 0  # common clock points slerped
        self._calibration = None
        self._quat: dict[str, list] = {band: [] for band in BANDS}  # per clock point
        self._x = np.zeros((0, N_JOINTS))  # unwrapped mirrored joints per clock point
        self._forward = np.zeros((0, N_JOINTS))  # the filter's forward pass over them
        self._smooth = np.zeros((0, N_JOINTS))  # final filtered and projected samples
        self._filter: dict | None = None
        self._emg_done = 0  # forearm EMG samples pushed to the wrist stream
        self._wrist: WristStream | None = None
        self._segment = 0  # the first sample of the wrist stream's clock segment
        self._windows = 0  # windows the wrist stream returned in its segment
        self._window_ends: list[float] = []
        self._deltas: list[NDArray] = []

    def push_emg(self, band: str, t: NDArray, emg: NDArray) -> None:
        """New EMG samples of ``band``: stamps (n,) s and values (n, 8)."""
        b = self.bands[band]
        b.emg_t.extend(np.asarray(t, float).tolist())
        b.emg.extend(np.asarray(emg, float).reshape(-1, 8))

    def push_orientation(self, band: str, t: NDArray, quat: NDArray) -> None:
        """New orientation samples of ``band``: stamps (n,) s and unit quaternions (n, 4) in
        (x, y, z, w) order."""
        b = self.bands[band]
        b.imu_t.extend(np.asarray(t, float).tolist())
        b.quat.extend(np.asarray(quat, float).reshape(-1, 4))

    def update(self) -> tuple[NDArray, NDArray, NDArray]:
        """Advance every stage as far as the samples allow: the new final rows (q, q̇, q̈),
        each (k, N_JOINTS)."""
        if self.start is None:
            if not all(b.emg_t and b.imu_t for b in self.bands.values()):
                return NO_ROWS
            self.start = max(max(b.emg_t[0], b.imu_t[0]) for b in self.bands.values())
        self._wrist_windows()
        if self._new_points():
            self._joints()
        return self._finalise()

    def _clock(self, n: int) -> NDArray:
        """The common clock's first ``n`` points from the recording's start, s: as offline,
        the stamps less the first."""
        clock = self.start + np.arange(n) / IMU_RATE
        return clock - clock[0]

    def _new_points(self) -> bool:
        """Slerp both armbands onto the clock points that every orientation stream has
        passed and the forearm EMG has reached; whether there were any."""
        fore = self.bands["forearm"]
        if any(len(b.imu_t) < 2 for b in self.bands.values()):
            return False  # a slerp needs two samples
        last = min(min(b.imu_t[-1] for b in self.bands.values()), fore.emg_t[-1])
        n = int(np.floor((last - self.start) * IMU_RATE)) + 1
        grid = self.start + np.arange(self._points, max(n, self._points)) / IMU_RATE
        grid = grid[grid <= last]
        if not len(grid):
            return False
        for band, b in self.bands.items():
            first = max(bisect.bisect_right(b.imu_t, grid[0]) - 2, 0)
            slerp = Slerp(b.imu_t[first:], Rotation.from_quat(np.asarray(b.quat[first:])))
            self._quat[band].extend(slerp(grid).as_quat())
        self._points += len(grid)
        return True

    def _wrist_windows(self) -> None:
        """The forearm EMG through the wrist stream, one per clock segment: each window done,
        with its last sample's stamp."""
        fore = self.bands["forearm"]
        n = len(fore.emg_t)
        while self._emg_done < n:
            a = self._emg_done
            t = np.asarray(fore.emg_t[max(a - 1, 0) :])
            steps = np.diff(t)
            gaps = np.flatnonzero(steps > _GAP / EMG_RATE)
            if self._wrist is None or (a and len(gaps) and gaps[0] == 0):
                wrist = WristStream(self.cnn, self.pair, self.window, self.step, EMG_RATE)
                if self._wrist is not None:
                    wrist.filter = self._wrist.filter
                self._wrist, self._segment, self._windows = wrist, a, 0
                gaps = gaps[1:] if a else gaps
            offset = max(a - 1, 0)
            b = offset + 1 + int(gaps[0]) if len(gaps) else n
            _, delta = self._wrist.push(np.asarray(fore.emg[a:b]))
            for k in range(len(delta)):
                end = self._segment + self.window - 1 + self.step * (1 + self._windows + k)
                self._window_ends.append(fore.emg_t[end])
            self._deltas.extend(delta)
            self._windows += len(delta)
            self._emg_done = b

    def _joints(self) -> None:
        """The mirrored joints at the new clock points, once calibrated, appended unwrapped."""
        clock = self._clock(self._points)
        if self._calibration is None:
            if not clock[-1] >= CALIBRATION_S:
                return
            still = clock < CALIBRATION_S
            quats = {band: np.asarray(q)[still] for band, q in self._quat.items()}
            self._calibration = calibrate(quats, front_frames(self.arm, "left"))
        index = np.arange(len(self._x), self._points)
        arm = self.arm
        quat = {band: np.asarray(q[index[0] :]) for band, q in self._quat.items()}
        frames = segment_orientations(self._calibration, quat)
        elbow, wrist = arm_points(frames["upperarm"], frames["forearm"], arm.d_e, arm.d_w)
        shoulder = np.asarray(arm.shoulder, float)
        elbow, wrist = shoulder + mirror_point(elbow), shoulder + mirror_point(wrist)
        upper, forearm = mirror_frame(frames["upperarm"]), mirror_frame(frames["forearm"])
        ends = np.asarray(self._window_ends) - self.start
        held = np.searchsorted(ends, clock[index], side="right") - 1
        at = np.where(held >= 0, held, 0)
        deltas = np.asarray(self._deltas).reshape(-1, 3)
        d = np.where((held >= 0)[:, None], deltas[at] if len(deltas) else 0.0, 0.0)
        q = human_type_ik(arm, elbow, wrist, hand_frame(arm, forearm, d), upper)
        joined = np.vstack([self._x[-1:], q])
        self._x = np.vstack([self._x, np.unwrap(joined, axis=0)[len(self._x[-1:]) :]])

    def _finalise(self) -> tuple[NDArray, NDArray, NDArray]:
        """Filter and project the samples that are final now; spline the rows they settle."""
        from scipy.signal import butter, sosfilt, sosfilt_zi  # here: a second of start-up

        n = len(self._x)
        if self._filter is None:
            if n < 2 * self.lookahead:
                return NO_ROWS
            rate = 1.0 / float(np.median(np.diff(self._clock(n))))
            sos = butter(4, 3.0, fs=rate, output="sos")
            pad = 3 * (2 * len(sos) + 1 - min((sos[:, 2] == 0).sum(), (sos[:, 5] == 0).sum()))
            zi = sosfilt_zi(sos)[:, :, None]
            left = 2 * self._x[0] - self._x[pad:0:-1]  # scipy's odd extension
            _, state = sosfilt(sos, left, axis=0, zi=zi * left[0])
            self._filter = {"sos": sos, "pad": pad, "zi": zi, "state": state, "rate": rate}
        f = self._filter
        done = len(self._forward)
        if n > done:
            y, f["state"] = sosfilt(f["sos"], self._x[done:], axis=0, zi=f["state"])
            self._forward = np.vstack([self._forward, y])
        final, have = n - self.lookahead, len(self._smooth)
        if final <= have:
            return NO_ROWS
        x, pad = self._x, f["pad"]
        right = 2 * x[-1] - x[-2 : -pad - 2 : -1]
        tail, _ = sosfilt(f["sos"], right, axis=0, zi=f["state"])
        seq = np.vstack([self._forward[have:], tail])
        back, _ = sosfilt(f["sos"], seq[::-1], axis=0, zi=f["zi"] * seq[-1])
        smooth = back[::-1][: final - have]
        t = self._clock(final)[have:]
        projected, swivel = project_mirrored(self.arm, smooth, t, self.limits)
        self.projected += int(swivel.projected.sum())
        self._smooth = np.vstack([self._smooth, projected])
        return self._spline()

    def _spline(self) -> tuple[NDArray, NDArray, NDArray]:
        """The 1 kHz rows before the final sample ``knots`` from the newest final one."""
        lag = np.arange(0.0, LATENCY_S, 1.0 / self._filter["rate"])
        m = len(self._smooth)
        t = np.concatenate([lag, self._clock(m) + LATENCY_S])
        last = len(t) - 1 - self.knots
        rows = int(np.floor(t[last] / self.dt + 1e-9)) if last >= 1 else 0
        if rows <= self.rows:
            return NO_ROWS
        grid = np.arange(self.rows, rows) * self.dt
        first = max(int(np.searchsorted(t, grid[0], side="right")) - 1 - self.knots, 0)
        q = np.concatenate([np.repeat(self._smooth[:1], len(lag), 0), self._smooth])
        spline = CubicSpline(t[first:], q[first:], axis=0, bc_type="not-a-knot")
        self.rows = rows
        return spline(grid), spline(grid, 1), spline(grid, 2)
