"""A trial's motion as the view needs it, decimated to the animation's frame rate (pure).

The trial runs at 1 kHz; the animation shows the sample nearest to each frame time k/fps. The
supervisor's cue per frame is the most severe state among the samples the frame stands for, so
that a short event between two frames is not lost.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["FPS", "TrialMotion", "frame_samples", "severity"]

#: Frames per second of the animation.
FPS = 30.0


@dataclass(frozen=True)
class TrialMotion:
    """What the view shows of a trial.

    Attributes
    ----------
    t
        Time, shape ``(n,)``, s, increasing.
    q, q_ref
        Joint angles and their reference, shape ``(n, 7)``, rad.
    mode
        Supervisor mode per sample (0 run, 1 protective stop, 2 hold), shape ``(n,)``; zeros
        for a trial without the supervisor.
    event_t
        Times of the supervisor's events, s.
    subject
        The simulated wearer's name, or ``None``.
    seed
        The trial's seed (draws a random wearer).
    title
        What the page says the trial is.
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    q_ref: NDArray[np.float64]
    mode: NDArray[np.float64]
    event_t: NDArray[np.float64]
    subject: str | None
    seed: int
    title: str


def frame_samples(t: NDArray[np.float64], fps: float = FPS) -> NDArray[np.int64]:
    """Index of the sample nearest to each frame time ``t[0] + k/fps`` up to ``t[-1]``."""
    times = t[0] + np.arange(int(np.floor((t[-1] - t[0]) * fps + 1e-9)) + 1) / fps
    right = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
    left = right - 1
    return np.where(times - t[left] <= t[right] - times, left, right).astype(np.int64)


def severity(motion: TrialMotion, samples: NDArray[np.int64]) -> NDArray[np.int64]:
    """The supervisor's cue per frame: 0 none, 1 an event, 2 a protective stop, 3 holding on the
    brakes; each frame covers the samples from its own up to the next frame's."""
    level = np.select([motion.mode == 1, motion.mode == 2], [2, 3], 0)
    if len(motion.event_t):
        hit = np.searchsorted(motion.t, motion.event_t).clip(0, len(motion.t) - 1)
        events = np.zeros(len(motion.t), bool)
        events[hit] = True
        level = np.maximum(level, events.astype(int))
    ends = np.append(samples[1:], len(motion.t))
    return np.array([level[a : max(b, a + 1)].max() for a, b in zip(samples, ends, strict=True)])
