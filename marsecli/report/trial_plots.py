"""One trial's figures, for ``marse plot`` and the report alike: the joints against their
reference, the commanded torque, its spectrum, the swivel angle and the supervisor's work. Each
takes the artifact's datasets and attributes (a simulated trial, ``contracts.TRIAL``, or a live
session's log, ``contracts.LIVE``) and draws on matplotlib axes; nothing here reads a file."""

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.report.figures import figure
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.hik import swivel_angle
from marsecli.robot.kinematics import elbow_position, wrist_position
from marsecli.sim.metrics import HF_CUTOFF_HZ, spectrum_shares, torque_spectrum

__all__ = ["PLOTS", "plot_trial"]

#: The supervisor's modes as the trial records them (``supervisor_mode``).
_MODES = ("run", "protective stop", "hold")


def _time(data: Mapping[str, NDArray]) -> NDArray:
    return np.asarray(data["t"], float)


def _joints(arm: Arm, data: Mapping[str, NDArray], page: dict) -> None:
    """Per joint the position (the plant's and the measured one) against the reference, deg."""
    t = _time(data)
    with figure(page["path"], 4, 2, size=(10.0, 8.0)) as axes:
        for j, ax in enumerate(axes.flat[:N_JOINTS]):
            ax.plot(t, np.degrees(data["q_ref"][:, j]), "k:", lw=1, label="reference")
            ax.plot(t, np.degrees(data["q"][:, j]), "C0", lw=1, label="joint")
            if "q_meas" in data:
                ax.plot(t, np.degrees(data["q_meas"][:, j]), "C1", lw=0.6, alpha=0.6,
                        label="measured")  # fmt: skip
            for edge in (page["box"].lower[j], page["box"].upper[j]):
                ax.axhline(np.degrees(edge), color="0.6", lw=0.6, ls="--")
            ax.set_ylabel(f"q{j + 1} (deg)")
        axes.flat[0].legend(fontsize=7, loc="best")
        _last_row(axes, page["text"])


def _torque(arm: Arm, data: Mapping[str, NDArray], page: dict) -> None:
    """Per joint the commanded torque (and the delivered one where recorded) within its limits."""
    t = _time(data)
    with figure(page["path"], 4, 2, size=(10.0, 8.0)) as axes:
        for j, ax in enumerate(axes.flat[:N_JOINTS]):
            ax.plot(t, data["tau_cmd"][:, j], "C3", lw=0.8, label="commanded")
            if "tau" in data:
                ax.plot(t, data["tau"][:, j], "C0", lw=0.6, alpha=0.7, label="delivered")
            for edge in (arm.torque_min[j], arm.torque_max[j]):
                ax.axhline(edge, color="0.6", lw=0.6, ls="--")
            ax.set_ylabel(f"τ{j + 1} (N m)")
        axes.flat[0].legend(fontsize=7, loc="best")
        _last_row(axes, page["text"])


def _spectrum(arm: Arm, data: Mapping[str, NDArray], page: dict) -> None:
    """The Welch spectrum of the commanded torque per joint and summed, the cut-off marked."""
    t = _time(data)
    dt = float(np.median(np.diff(t)))
    tau = np.asarray(data["tau_cmd"], float)
    freq, power = torque_spectrum(tau, dt)
    _, share = spectrum_shares(freq, power)
    with figure(page["path"], size=(8.0, 4.5)) as axes:
        ax = axes[0, 0]
        for j in range(N_JOINTS):
            ax.semilogy(freq, np.maximum(power[:, j], 1e-300), lw=0.6, alpha=0.6,
                        label=f"joint {j + 1}")  # fmt: skip
        ax.semilogy(freq, power.sum(1), "k", lw=1.2,
                    label=f"sum: {100 * share:.1f} % above {HF_CUTOFF_HZ:g} Hz")  # fmt: skip
        ax.axvline(HF_CUTOFF_HZ, color="k", lw=0.6, ls=":")
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("commanded torque PSD (N² m²/Hz)")
        ax.set_title(page["text"], fontsize=9)
        ax.legend(fontsize=7, ncols=2)


def _swivel(arm: Arm, data: Mapping[str, NDArray], page: dict) -> None:
    """The arm's swivel angle (3.31)–(3.34) from the joints against the reference's; a live
    Kinect log adds the skeleton's measured angle and the GP's estimate per frame."""
    t = _time(data)
    with figure(page["path"], size=(8.0, 4.5)) as axes:
        ax = axes[0, 0]
        for name, style, label in (("q_ref", "k:", "reference"), ("q", "C0", "joint")):
            q = np.asarray(data[name], float)
            psi = swivel_angle(arm.shoulder, elbow_position(arm, q), wrist_position(arm, q),
                               undefined=np.nan)  # fmt: skip
            ax.plot(t, np.degrees(psi), style, lw=1, label=label)
        if "frames/t" in data:
            ft = np.asarray(data["frames/t"], float)
            ax.plot(ft, np.degrees(data["frames/psi_measured"]), "C2.", ms=2,
                    label="skeleton (measured)")  # fmt: skip
            ax.plot(ft, np.degrees(data["frames/psi_gp"]), "C1", lw=0.8, label="GP estimate")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("swivel angle ψ (deg)")
        ax.set_title(page["text"], fontsize=9)
        ax.legend(fontsize=7)


def _supervisor(arm: Arm, data: Mapping[str, NDArray], page: dict) -> None:
    """The supervisor's mode over time, the controller's request against the command it let
    through (summed over the joints' absolute torque) and its events."""
    if "supervisor_mode" not in data:
        raise InputError(
            "this trial ran without the safety supervisor: nothing to plot for --what "
            "supervisor (simulate it with --supervisor)"
        )
    t = _time(data)
    mode = np.asarray(data["supervisor_mode"], float)
    mode = mode[:, 0] if mode.ndim == 2 else mode
    with figure(page["path"], 2, 1, size=(8.0, 5.5)) as axes:
        top, bottom = axes[0, 0], axes[1, 0]
        top.step(t, mode, "C3", where="post", lw=1)
        top.set_yticks(range(len(_MODES)), _MODES)
        top.set_ylim(-0.3, len(_MODES) - 0.7)
        events = page["events"]
        for i, name in enumerate(dict.fromkeys(n for _, n in events)):
            when = [w for w, n in events if n == name]
            top.plot(when, np.full(len(when), -0.15 + 0.04 * (i % 4)), "|", ms=8,
                     color=f"C{i % 10}", label=f"{name} ({len(when)})")  # fmt: skip
        top.set_title(f"{page['text']}: {len(events)} events", fontsize=9)
        if events:
            top.legend(fontsize=7, loc="upper right")
        if "tau_request" in data:
            bottom.plot(t, np.nansum(np.abs(data["tau_request"]), 1), "C1", lw=0.8,
                        label="controller's request")  # fmt: skip
        bottom.plot(t, np.abs(data["tau_cmd"]).sum(1), "C0", lw=0.8, label="command let through")
        bottom.set_xlabel("time (s)")
        bottom.set_ylabel("Σ |τ| over the joints (N m)")
        bottom.legend(fontsize=7)


def _last_row(axes, text: str) -> None:
    """A 4 × 2 grid of the seven joints: the eighth cell hidden, time on the last row."""
    axes.flat[-1].set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes.flat[0].figure.suptitle(text, fontsize=10)


#: The figures of ``marse plot --what``; each draws ``page`` (path, text, events, box) to its PNG.
PLOTS: dict[str, Callable[[Arm, Mapping[str, NDArray], dict], None]] = {
    "joints": _joints,
    "torque": _torque,
    "spectrum": _spectrum,
    "swivel": _swivel,
    "supervisor": _supervisor,
}


def plot_trial(
    arm: Arm,
    data: Mapping[str, NDArray],
    attrs: Mapping[str, Any],
    what: str,
    path: Path,
    events: list[tuple[float, str]],
    kind: str,
) -> Path:
    """Draw the figure ``what`` (:data:`PLOTS`) of a trial or live log (its ``data`` and
    ``attrs``; ``events``: its supervisor's events as (time, name); ``kind``: what it is, for
    the title) to the PNG ``path``."""
    if what not in PLOTS:
        raise InputError(f"--what {what!r}: choose one of {', '.join(PLOTS)}")
    parts = [attrs.get("controller"), attrs.get("trajectory"), attrs.get("subject")]
    text = f"{what}: {kind} ({', '.join(str(p) for p in parts if p)})"
    box = arm.limits(str(attrs.get("limits", "exercise")))
    PLOTS[what](arm, data, {"path": Path(path), "text": text, "events": events, "box": box})
    return Path(path)
