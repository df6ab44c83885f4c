"""Kinect v2 skeletons → swivel-angle training data in the robot base frame (§3.4.1).

Reads both layouts of FORMATS.md (wide LSL-Kinect CSV with or without its configuration line;
long DumpKinectSkeleton CSV), keeps the four joints of the chosen arm, and per frame:

1. drops the frame if one of them is NotTracked (or Inferred, unless accepted), counting it;
2. maps camera space to the base frame with the default rotation of SPEC §6 (x₀ = −z_cam,
   y₀ = x_cam, z₀ = −y_cam) or a calibration, translating the measured shoulder onto the robot's
   shoulder point s = (0, 0, d_s); a left arm is mirrored across the sagittal plane (y₀ → −y₀) so
   that it looks like the right arm the robot is built for;
3. measures the swivel angle ψ (3.31)–(3.34) from shoulder, elbow and wrist — a property of the
   posture, independent of the person's segment lengths — and the elbow flexion angle;
4. builds the robot's wrist target that keeps the person's posture: along the person's
   shoulder→wrist direction, at the distance the robot's d_e and d_w give for the person's elbow
   flexion, so that HIK(w, o, ψ) on the robot reproduces arm plane, elbow angle and hand direction;
5. takes o from (3.35) with the measured wrist and hand, and h = [w, o];
6. discards frames whose HIK posture (joints 1–4) leaves the joint limits (Fig. 3.1: the chapter-3
   exercise limits by default), counting them. Joints 5–7 are not checked: (3.35) gives an input
   feature built from the hand direction, not a frame the robot's wrist should reach.

"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError, MarseError
from marsecli.io.csvstream import iter_numeric_chunks, open_text
from marsecli.kinect import ARM_JOINTS, CAMERA_FROM_BODY, INFERRED, JOINT_NAMES, NOT_TRACKED
from marsecli.robot.arm import Arm
from marsecli.robot.hik import hik, kinect_orientation, limit_excess, swivel_angle
from marsecli.robot.kinematics import euler_to_rotation

__all__ = ["KinectFrames", "KinectSet", "process_frames", "read_kinect"]

_LONG_MARK = "jointtype"


@dataclass
class KinectFrames:
    """Raw frames of one arm as read: times ``(F,)`` s, camera positions ``(F, 4, 3)`` m of
    Shoulder, Elbow, Wrist, Hand, and tracking states ``(F, 4)``; ``meta`` from the file header."""

    t: NDArray[np.float64]
    positions: NDArray[np.float64]
    state: NDArray[np.int64]
    layout: str
    meta: dict[str, str] = field(default_factory=dict)


def _parse_meta(line: str) -> dict[str, str]:
    meta = {}
    for part in line.split(","):
        if ":" in part:
            key, _, value = part.partition(":")
            meta[key.strip()] = value.strip()
    return meta


def read_kinect(path: Path, arm: str = "right") -> KinectFrames:
    """Read a Kinect v2 skeleton CSV (either layout), keeping the four joints of ``arm``."""
    path = Path(path)
    if arm not in ("right", "left"):
        raise InputError(f"--arm must be right or left, not '{arm}'")
    with open_text(path) as handle:
        line_no, first = 0, ""
        while not first.strip():
            first = handle.readline()
            line_no += 1
            if not first:
                raise InputError(f"{path}:1: empty file")
        if first.lstrip().startswith("#") and _LONG_MARK in first.lower().replace(" ", ""):
            return _read_long(handle, path, arm, line_no)
        meta: dict[str, str] = {}
        header_line = first
        if not first.lower().startswith(("timestamp", "time")):
            meta = _parse_meta(first)
            if not meta:
                raise InputError(
                    f"{path}:1: unknown layout: expected an LSL-Kinect configuration line, a "
                    "'Timestamp,…' header, or a DumpKinectSkeleton '# timestamp, jointType, …' line"
                )
            header_line = ""
            while not header_line.strip():
                header_line = handle.readline()
                line_no += 1
                if not header_line:
                    raise InputError(f"{path}:{line_no}: no header line after the configuration")
        return _read_wide(handle, path, arm, line_no, header_line, meta)


def _read_wide(
    handle, path: Path, arm: str, header_no: int, header_line: str, meta
) -> KinectFrames:
    header = [name.strip() for name in header_line.strip().split(",")]
    lower = [name.lower() for name in header]
    columns, conf_kind = [], None
    for joint in ARM_JOINTS:
        name = f"{joint}{arm.capitalize()}".lower()
        try:
            xyz = [lower.index(f"{name}_{axis}") for axis in "xyz"]
        except ValueError:
            raise InputError(
                f"{path}:{header_no}: no column {joint}{arm.capitalize()}_X/_Y/_Z"
            ) from None
        for suffix, kind in (("_conf", "conf"), ("_trackingstate", "state"), ("_state", "state")):
            if f"{name}{suffix}" in lower:
                columns.append([*xyz, lower.index(f"{name}{suffix}")])
                conf_kind = kind
                break
        else:
            raise InputError(
                f"{path}:{header_no}: no tracking column {joint}{arm.capitalize()}_Conf"
            )
    times, pos, states = [], [], []
    cols = np.array(columns)
    for chunk in iter_numeric_chunks(handle, path, len(header), header_no + 1):
        block = chunk.values[:, cols]  # (n, 4, 4)
        raw = block[..., 3]
        state = np.rint(raw * 2).astype(int) if conf_kind == "conf" else np.rint(raw).astype(int)
        valid = np.isin(raw * (2 if conf_kind == "conf" else 1), (0, 1, 2))
        if not valid.all():
            row = int(np.argwhere(~valid)[0][0])
            raise InputError(
                f"{path}:{chunk.lines[row]}: tracking value {raw[~valid][0]:g} is not one of "
                + ("0, 0.5, 1" if conf_kind == "conf" else "0, 1, 2")
            )
        times.append(chunk.values[:, 0])
        pos.append(block[..., :3])
        states.append(state)
        _check_time(path, times, chunk.lines)
    return _frames(path, times, pos, states, "wide", meta, header_no)


def _check_time(path: Path, times: list, lines) -> None:
    t = times[-1]
    prev = times[-2][-1:] if len(times) > 1 else t[:0]
    both = np.concatenate([prev, t])
    bad = np.flatnonzero(np.diff(both) <= 0)
    if len(bad):
        raise InputError(f"{path}:{lines[bad[0] + 1 - len(prev)]}: time does not increase")


def _frames(path, times, pos, states, layout, meta, header_no) -> KinectFrames:
    if not times or sum(len(t) for t in times) == 0:
        raise InputError(f"{path}:{header_no + 1}: no frames after the header")
    return KinectFrames(
        np.concatenate(times), np.concatenate(pos), np.concatenate(states), layout, meta
    )


def _read_long(handle, path: Path, arm: str, first_no: int) -> KinectFrames:
    wanted = np.array([JOINT_NAMES.index(f"{j}{arm.capitalize()}") for j in ARM_JOINTS])
    meta: dict[str, str] = {}
    line_no = first_no
    # Comment lines after the header (e.g. the synthetic generator's) carry key : value pairs.
    position = handle.tell()
    line = handle.readline()
    while line.lstrip().startswith("#"):
        meta.update(_parse_meta(line.lstrip("# ").removeprefix("synthetic:")))
        line_no += 1
        position = handle.tell()
        line = handle.readline()
    handle.seek(position)
    rows, lines = [], []
    for chunk in iter_numeric_chunks(handle, path, 10, line_no + 1):
        keep = np.isin(chunk.values[:, 1], wanted)
        rows.append(chunk.values[keep])
        lines.append(chunk.lines[keep])
    if not rows or sum(len(r) for r in rows) == 0:
        raise InputError(f"{path}:{line_no + 1}: no rows of the {arm} arm's joints")
    data, line_of = np.concatenate(rows), np.concatenate(lines)
    bad = ~np.isin(data[:, 9], (0, 1, 2))
    if bad.any():
        raise InputError(f"{path}:{line_of[bad][0]}: state {data[bad][0, 9]:g} is not 0, 1 or 2")
    stamps, frame = np.unique(data[:, 0], return_inverse=True)
    back = np.flatnonzero(np.diff(data[:, 0]) < 0)
    if len(back):
        raise InputError(f"{path}:{line_of[back[0] + 1]}: time goes backwards")
    slot = np.searchsorted(wanted, data[:, 1].astype(int))  # the SDK lists each arm in order
    positions = np.zeros((len(stamps), len(wanted), 3))
    state = np.full((len(stamps), len(wanted)), NOT_TRACKED)
    positions[frame, slot] = data[:, 2:5]
    state[frame, slot] = data[:, 9].astype(int)
    return KinectFrames(stamps / 1000.0, positions, state, "long", meta)


@dataclass(frozen=True)
class KinectSet:
    """Ingested swivel data in the robot base frame (see module docstring); arrays per kept frame.

    ``counts`` holds frames read, dropped as NotTracked or Inferred, discarded outside the joint
    limits, and kept; ``split`` maps ``train``/``val``/``test`` to frame indices.
    """

    t: NDArray[np.float64]
    shoulder: NDArray[np.float64]
    elbow: NDArray[np.float64]
    wrist: NDArray[np.float64]
    hand: NDArray[np.float64]
    psi: NDArray[np.float64]
    flexion: NDArray[np.float64]
    target: NDArray[np.float64]
    o: NDArray[np.float64]
    q: NDArray[np.float64]
    counts: dict[str, int]


def process_frames(
    frames: KinectFrames,
    robot: Arm,
    *,
    arm: str = "right",
    accept_inferred: bool = False,
    camera_rotation: NDArray[np.float64] | None = None,
    limits: str = "exercise",
) -> KinectSet:
    """Steps 1–6 of the module docstring on raw frames."""
    state = frames.state
    untracked = np.any(state == NOT_TRACKED, axis=1)
    inferred = ~untracked & np.any(state == INFERRED, axis=1)
    keep = ~untracked & (~inferred if not accept_inferred else np.ones_like(inferred))
    counts = {
        "frames_read": len(frames.t),
        "dropped_not_tracked": int(untracked.sum()),
        "dropped_inferred": int(0 if accept_inferred else inferred.sum()),
        "kept_inferred": int(inferred.sum() if accept_inferred else 0),
    }
    rotation = CAMERA_FROM_BODY.T if camera_rotation is None else np.asarray(camera_rotation, float)
    cam = frames.positions[keep]
    base = (cam - cam[:, :1]) @ rotation.T + robot.shoulder
    if arm == "left":
        base[..., 1] = 2 * robot.shoulder[1] - base[..., 1]
    s, e, w, m = (base[:, k] for k in range(4))
    t = frames.t[keep]
    try:
        psi = swivel_angle(s, e, w)
    except MarseError as exc:
        raise type(exc)(f"frame at t = {t[exc.index]:.3f} s: {exc}") from None
    upper, fore = e - s, w - e
    cos_flex = np.sum(upper * fore, -1) / (
        np.linalg.norm(upper, axis=-1) * np.linalg.norm(fore, axis=-1)
    )
    flexion = np.arccos(np.clip(cos_flex, -1.0, 1.0))
    reach = np.sqrt(robot.d_e**2 + robot.d_w**2 + 2 * robot.d_e * robot.d_w * np.cos(flexion))
    direction = (w - s) / np.linalg.norm(w - s, axis=-1)[:, None]
    target = robot.shoulder + reach[:, None] * direction
    o = kinect_orientation(w, m)
    q = hik(robot, target, euler_to_rotation(*o.T), psi)
    inside = limit_excess(q, robot.limits(limits))[:, :4].max(-1) <= 1e-12
    counts["discarded_outside_limits"] = int((~inside).sum())
    counts["kept"] = int(inside.sum())
    pick = inside
    return KinectSet(
        t=t[pick],
        shoulder=s[pick],
        elbow=e[pick],
        wrist=w[pick],
        hand=m[pick],
        psi=psi[pick],
        flexion=flexion[pick],
        target=target[pick],
        o=o[pick],
        q=q[pick],
        counts=counts,
    )
