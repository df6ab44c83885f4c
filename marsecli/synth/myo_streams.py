"""One armband's synthetic streams and their host stamps (:mod:`marsecli.synth.myo`).

Orientation: each armband reports ``R_W ⋅ R_seg ⋅ R_mount`` as a unit quaternion (x, y, z, w)
at 50 Hz, where R_seg is the left segment's frame (x along the segment: the mirror of
:func:`~marsecli.human.motion.segment_frames`, whose forearm frame pronation does not turn), R_mount
the armband's mounting (a roll about the segment drawn per armband, plus a 3° tilt) and R_W the
armband's world frame: z up against gravity, heading drawn per session. Orientation noise is
0.3° per axis. Accelerometer (g) and gyroscope (deg/s) follow from the same orientations (gravity
only, no linear acceleration). EMG: :class:`~marsecli.synth.emg.EmgModel`.

Stamps are host receipt times (µs), never before the sample (causal):

* ``regular`` — each EMG packet of two samples stamped 1 ms (+|N(0, 0.3 ms)|) after its second
  sample, every 10 ms; IMU samples 0.5 ms (+|N(0, 0.3 ms)|) after theirs;
* ``real`` — as the Myo SDK delivers them (layouts.md §2): packets collected by connection
  events 8–40 ms apart, stamped ~0.98 ms apart within an event, 3 % of them in the same µs as
  the previous packet (stamps holding four rows); :data:`LOST_PACKETS` packets lost at 40 % of
  the stream (a real gap), one duplicate IMU stamp and :data:`LOST_IMU` IMU samples lost.
"""

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from marsecli.synth.emg import EMG_RATE, EmgModel

__all__ = ["IMU_RATE", "LOST_IMU", "LOST_PACKETS", "band_streams", "emg_stamps", "imu_stamps"]

#: The lost stretch of ``--stamps real``: 23 EMG packets (0.23 s) and 5 IMU samples (0.1 s).
LOST_PACKETS, LOST_IMU = 23, 5
IMU_RATE = 50.0


def emg_stamps(n: int, start_us: int, rng: np.random.Generator, real: bool):
    """Receipt stamps (µs) of ``n`` EMG samples and the mask of those written (module
    docstring)."""
    packets = (n + 1) // 2
    ready = start_us + (2 * np.arange(packets) + 1) * 5000  # the packet's second sample
    keep = np.ones(packets, bool)
    if not real:
        stamp = ready + 1000 + np.rint(np.abs(rng.normal(0, 300, packets))).astype(np.int64)
    else:
        spacing = np.where(
            rng.random(packets) < 0.4,
            rng.uniform(8e3, 14e3, packets),
            np.where(
                rng.random(packets) < 0.75,
                rng.uniform(18e3, 24e3, packets),
                rng.uniform(28e3, 40e3, packets),
            ),
        )
        events = start_us + np.cumsum(spacing)
        event = np.searchsorted(events, ready + 500)
        first = np.r_[True, event[1:] != event[:-1]]
        rank = np.arange(packets) - np.maximum.accumulate(np.where(first, np.arange(packets), 0))
        stamp = np.rint(events[np.minimum(event, len(events) - 1)] + 980 * rank).astype(np.int64)
        same = (rng.random(packets) < 0.03) & ~first
        stamp = np.where(same, np.r_[stamp[:1], stamp[:-1]], stamp)
        lost = int(0.4 * packets)
        keep[lost : lost + LOST_PACKETS] = False
    stamp = np.maximum.accumulate(stamp)
    return np.repeat(stamp, 2)[:n], np.repeat(keep, 2)[:n]


def imu_stamps(t: NDArray, start_us: int, rng: np.random.Generator, real: bool):
    """Receipt stamps (µs) of the IMU samples at ``t`` and the mask of those written (module
    docstring)."""
    n = len(t)
    stamp = start_us + np.rint(t * 1e6 + 500 + np.abs(rng.normal(0, 300, n))).astype(np.int64)
    keep = np.ones(n, bool)
    if real:
        stamp = start_us + np.rint(t * 1e6 + rng.uniform(500, 3000, n)).astype(np.int64)
        stamp[n // 3] = stamp[n // 3 - 1]  # a duplicate stamp, different values
        keep[int(0.6 * n) : int(0.6 * n) + LOST_IMU] = False
    return np.maximum.accumulate(stamp), keep


def band_streams(
    segment: NDArray,
    muscles: dict[str, tuple[float, dict[str, float]]],
    sample_labels: NDArray,
    imu_t: NDArray,
    world: NDArray,
    rng: np.random.Generator,
) -> dict[str, NDArray]:
    """One armband's true streams: orientation, gravity, turn rate at ``imu_t``, raw EMG."""
    roll = rng.uniform(-np.pi, np.pi)
    mount = Rotation.from_euler("xy", [roll, np.radians(3.0) * rng.standard_normal()]).as_matrix()
    index = np.clip(np.rint(imu_t * EMG_RATE).astype(int), 0, len(segment) - 1)
    sensor = world @ segment[index] @ mount
    noisy = Rotation.from_rotvec(
        rng.normal(0, np.radians(0.3), (len(imu_t), 3))
    ) * Rotation.from_matrix(sensor)
    gravity = np.einsum("nji,j->ni", sensor, [0.0, 0.0, 1.0])
    rotvec = (
        Rotation.from_matrix(sensor[:-1]).inv() * Rotation.from_matrix(sensor[1:])
    ).as_rotvec()
    gyro = np.degrees(np.vstack([rotvec * IMU_RATE, rotvec[-1:] * IMU_RATE]))
    emg = EmgModel(muscles, float(rng.uniform(-10.0, 10.0))).raw(sample_labels, rng)
    return {
        "quat": noisy.as_quat(),  # x, y, z, w
        "euler": noisy.as_euler("ZYX")[:, ::-1],  # roll, pitch, yaw (rad), as the Myo SDK
        "accel": gravity,
        "gyro": gyro,
        "emg": emg,
        "segment": segment[index],
        "mount": mount,
    }
