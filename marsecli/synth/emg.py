"""A surface-EMG model of the forearm (and upper arm) under an 8-electrode Myo armband.

Each muscle sits at an angle around the limb's circumference; an electrode at angle φ picks a
muscle's signal up with a Gaussian spatial weight of 35° (volume conduction), so each wrist
movement — a set of active muscles — gives its own spatial pattern over the 8 channels. Angles are
measured around the forearm from its dorsal midline towards the radial side (0° dorsal, 90°
radial, 180° volar, 270° ulnar); channel 1 sits at 0° plus the armband's electrode shift.

Forearm muscles and their activation (0–1) per movement (after Kendall's muscle testing and
Khushaba et al. 2016's wrist protocol):

========================  =====  =====================================================
muscle                    angle  active in
========================  =====  =====================================================
extensor digitorum        0°     extension 0.7, supination 0.2
extensor carpi radialis   55°    extension 0.7, radial deviation 0.8
supinator/brachioradialis 95°    supination 0.8, radial deviation 0.4, pronation 0.3
flexor carpi radialis     135°   flexion 0.8, radial deviation 0.6, pronation 0.3
pronator teres            160°   pronation 0.9
flexor digitorum sup.     185°   flexion 0.6
flexor carpi ulnaris      230°   flexion 0.8, ulnar deviation 0.7
extensor carpi ulnaris    300°   extension 0.6, ulnar deviation 0.8
========================  =====  =====================================================

Every muscle keeps a tonic 3 % activation at rest. Variability, all seeded: each hold of a
movement scales each muscle by a log-normal factor (σ = 0.2); the armband's electrode shift is a
rotation drawn once per session (±10°); fatigue (the strongest muscle's cumulative activation,
full after 5 minutes at full effort) raises the gain by up to 30 % and lowers the signal's
spectrum. The raw signal of a channel is its amplitude times
band-limited Gaussian noise (Butterworth 10–90 Hz at 200 Hz sampling, low edge falling to 5 Hz with
fatigue), plus 1.5-count sensor noise, scaled so that full activation has a standard deviation of
about 60 counts, rounded and saturated to int8 like the Myo's raw stream.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.wrist.emg import MOVEMENTS

__all__ = ["FOREARM_MUSCLES", "UPPER_ARM_MUSCLES", "EmgModel", "activations"]

EMG_RATE = 200.0
#: name: (angle in deg, {movement: activation}).
FOREARM_MUSCLES: dict[str, tuple[float, dict[str, float]]] = {
    "extensor_digitorum": (0.0, {"wrist_extension": 0.7, "supination": 0.2}),
    "extensor_carpi_radialis": (55.0, {"wrist_extension": 0.7, "radial_deviation": 0.8}),
    "supinator_brachioradialis": (
        95.0,
        {"supination": 0.8, "radial_deviation": 0.4, "pronation": 0.3},
    ),
    "flexor_carpi_radialis": (
        135.0,
        {"wrist_flexion": 0.8, "radial_deviation": 0.6, "pronation": 0.3},
    ),
    "pronator_teres": (160.0, {"pronation": 0.9}),
    "flexor_digitorum_superficialis": (185.0, {"wrist_flexion": 0.6}),
    "flexor_carpi_ulnaris": (230.0, {"wrist_flexion": 0.8, "ulnar_deviation": 0.7}),
    "extensor_carpi_ulnaris": (300.0, {"wrist_extension": 0.6, "ulnar_deviation": 0.8}),
}
#: Upper arm: biceps (anterior) supinates and holds the forearm; triceps (posterior) is quiet.
UPPER_ARM_MUSCLES: dict[str, tuple[float, dict[str, float]]] = {
    "biceps_brachii": (180.0, {"supination": 0.5, "rest": 0.12}),
    "brachialis": (140.0, {"rest": 0.1}),
    "triceps_brachii": (0.0, {"rest": 0.03}),
}
_TONIC, _WIDTH, _GAIN, _NOISE = 0.03, 35.0, 60.0, 1.5


def activations(
    muscles: dict[str, tuple[float, dict[str, float]]],
    labels: NDArray[np.int64],
    rng: np.random.Generator,
    smoothing: float = 0.05,
) -> NDArray[np.float64]:
    """Muscle activations ``(T, M)`` for per-sample movement labels ``(T,)`` (indices into
    :data:`~marsecli.wrist.emg.MOVEMENTS`), with a log-normal factor per hold and first-order onset
    and offset (time constant ``smoothing`` s)."""
    table = np.array([[spec.get(m, 0.0) for m in MOVEMENTS] for _, spec in muscles.values()]).T
    target = np.maximum(table[labels], _TONIC)
    change = np.flatnonzero(np.diff(labels)) + 1
    for start, stop in zip(np.r_[0, change], np.r_[change, len(labels)], strict=True):
        target[start:stop] *= np.exp(rng.normal(0.0, 0.2, target.shape[1]))
    from scipy.signal import lfilter  # here: a second of start-up

    alpha = 1.0 - np.exp(-1.0 / (EMG_RATE * smoothing))
    return lfilter([alpha], [1.0, alpha - 1.0], target, axis=0, zi=target[:1] * (1 - alpha))[0]


@dataclass(frozen=True)
class EmgModel:
    """One armband on one limb: its muscles and the session's electrode shift (deg)."""

    muscles: dict[str, tuple[float, dict[str, float]]]
    shift_deg: float

    def spatial_weights(self) -> NDArray[np.float64]:
        """Pick-up weight of each muscle on each of the 8 channels, ``(M, 8)``."""
        electrodes = self.shift_deg + 45.0 * np.arange(8)
        angles = np.array([angle for angle, _ in self.muscles.values()])
        diff = (electrodes[None, :] - angles[:, None] + 180.0) % 360.0 - 180.0
        return np.exp(-0.5 * (diff / _WIDTH) ** 2)

    def raw(self, labels: NDArray[np.int64], rng: np.random.Generator) -> NDArray[np.int8]:
        """Raw 8-channel EMG, int8, at 200 Hz for per-sample movement labels."""
        from scipy.signal import butter, sosfilt  # here: a second of start-up

        act = activations(self.muscles, labels, rng)
        # Fatigue grows with the strongest muscle's work: 1 after 5 minutes at full activation.
        fatigue = np.clip(np.cumsum(act.max(1)) / EMG_RATE / 300.0, 0.0, 1.0)
        amplitude = _GAIN * (act @ self.spatial_weights()) * (1.0 + 0.3 * fatigue[:, None])
        white = rng.normal(0.0, 1.0, amplitude.shape)
        fresh = sosfilt(
            butter(4, [10.0, 90.0], "bandpass", fs=EMG_RATE, output="sos"), white, axis=0
        )
        tired = sosfilt(
            butter(4, [5.0, 60.0], "bandpass", fs=EMG_RATE, output="sos"), white, axis=0
        )
        carrier = (1 - fatigue[:, None]) * fresh / fresh.std() + fatigue[
            :, None
        ] * tired / tired.std()
        signal = amplitude * carrier + rng.normal(0.0, _NOISE, amplitude.shape)
        return np.clip(np.rint(signal), -128, 127).astype(np.int8)
