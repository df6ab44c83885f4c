"""A trial as MeshCat commands: the scene and its animation (pure; no server, no file).

The commands are MeshCat's own (:mod:`meshcat.commands`, lowered to the dictionaries its viewer
decodes from msgpack). The scene, under ``/meshcat/marse`` (the robot's base frame; z₀ points
down the hanging arm, so the base is turned upside down into the viewer's z-up world):

- ``link0`` … ``link7``: one group per mDH frame carrying the bodies of
  :mod:`marsecli.view.scene`; each link's animation track is its transform ``0_iT`` (3.3) at
  the trial sample shown in each frame;
- ``paths/reference``, ``paths/actual``: the wrist's path w (3.9) under the reference and as
  the arm moved;
- ``target``: the reference wrist position, moving;
- ``swivel``: the swivel plane through shoulder, wrist and elbow (3.10)–(3.17), its x axis from
  the shoulder to the wrist (η) and its y axis towards the elbow;
- the robot's bars, cuffs and actuators change colour while the safety supervisor acts
  (:data:`marsecli.view.scene.ALARM_COLOURS`).

Animation keys are frame numbers at :data:`marsecli.view.motion.FPS` frames per second from
the trial's start, so the animation plays in the trial's time.
"""

import math
import uuid

import numpy as np
from meshcat import geometry as g
from meshcat.animation import Animation, AnimationClip, AnimationTrack, js_position, js_quaternion
from meshcat.commands import SetAnimation, SetObject, SetProperty, SetTransform
from meshcat.path import Path
from numpy.typing import NDArray

from marsecli.human.anthropometry import Subject
from marsecli.robot.arm import Arm
from marsecli.robot.hik import swivel_angle, swivel_circle
from marsecli.robot.kinematics import link_transforms, wrist_position
from marsecli.robot.mdh import rot_x
from marsecli.view.motion import FPS, TrialMotion, frame_samples, severity
from marsecli.view.scene import ALARM_COLOURS, Body, robot_bodies, wearer_bodies

__all__ = [
    "ROOT",
    "camera_direction",
    "link_path",
    "swivel_frames",
    "view_commands",
    "world_from_base",
]

ROOT = Path(("meshcat", "marse"))
_TARGET, _SWIVEL = ROOT.append("target"), ROOT.append("swivel")
REFERENCE_COLOUR = 0xFFD23F
ACTUAL_COLOUR = 0xFF4FA3
PLANE_COLOUR = 0x9FD3FF
#: three.js's InterpolateDiscrete: a colour holds until its next key.
_DISCRETE = 2300
#: The namespace of the scene elements' ids (the same trial gives the same page).
_IDS = uuid.UUID("6b1f2c58-3f0e-4d7e-9d7a-2f1e5c0b7a11")


def link_path(link: int) -> Path:
    """The scene path of mDH frame ``link`` (0 for the base)."""
    return ROOT.append(f"link{link}")


def world_from_base(arm: Arm, wrist: NDArray[np.float64]) -> NDArray[np.float64]:
    """The base frame in the viewer's z-up world: turned over (z₀ points down) and moved so that
    the middle of the shoulder and the wrist's path ``wrist`` (base frame, m) is the world's
    origin, at which the viewer's camera looks."""
    points = np.vstack([arm.shoulder, wrist])
    out = np.eye(4)
    out[:3, :3] = rot_x(math.pi)
    out[:3, 3] = -out[:3, :3] @ (points.min(0) + points.max(0)) / 2
    return out


def _named(element, name: str):
    """Give a scene element a deterministic id (MeshCat draws a random one)."""
    element.uuid = str(uuid.uuid5(_IDS, name))
    return element


def _geometry(body: Body, name: str) -> g.Geometry:
    if body.shape == "cylinder":
        radius, length = body.size
        return _named(g.Cylinder(length, radius), name)
    if body.shape == "sphere":
        return _named(g.Sphere(body.size[0]), name)
    return _named(g.Box(list(body.size)), name)


def _mesh(body: Body, name: str) -> g.Mesh:
    material = g.MeshLambertMaterial(color=body.colour, opacity=body.opacity)
    mesh = g.Mesh(_geometry(body, f"{name}/geometry"), _named(material, f"{name}/material"))
    return _named(mesh, name)


def _line(points: NDArray[np.float64], colour: int, name: str) -> g.Line:
    geometry = _named(g.PointsGeometry(np.ascontiguousarray(points.T)), f"{name}/geometry")
    material = _named(g.LineBasicMaterial(color=colour, linewidth=2), f"{name}/material")
    return _named(g.Line(geometry, material), name)


class _ColourTrack(AnimationTrack):
    """A colour track of one mesh inside the animated group, held between keys: the track
    names the mesh by its id (three.js finds it among the group's descendants)."""

    __slots__ = ()

    def lower(self) -> dict:
        lowered = super().lower()
        return {**lowered, "name": lowered["name"].lstrip("."), "interpolation": _DISCRETE}


def _rgb(colour: int) -> list[float]:
    return [((colour >> shift) & 0xFF) / 255.0 for shift in (16, 8, 0)]


def _colour_keys(base: int, levels: NDArray[np.int64]) -> tuple[list[int], list[list[float]]]:
    """Keys where the robot's colour changes (and the first frame)."""
    colours = [base if level == 0 else ALARM_COLOURS[int(level)] for level in levels]
    frames = [k for k in range(len(colours)) if k == 0 or colours[k] != colours[k - 1]]
    return frames, [_rgb(colours[k]) for k in frames]


def _pose_clip(poses: NDArray[np.float64], fps: float) -> AnimationClip:
    """Position and orientation tracks of one group, a key per frame."""
    frames = list(range(len(poses)))
    positions = [[float(x) for x in js_position(p)] for p in poses]
    quaternions = [[float(x) for x in js_quaternion(p)] for p in poses]
    tracks = {
        "position": AnimationTrack("position", "vector3", frames, positions),
        "quaternion": AnimationTrack("quaternion", "quaternion", frames, quaternions),
    }
    return AnimationClip(tracks=tracks, fps=fps)


def swivel_frames(arm: Arm, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """The swivel plane's frame per configuration, shape ``(n, 4, 4)``: origin at the shoulder
    s, x along η (shoulder to wrist, (3.10)), y towards the elbow, ``cos ψ û + sin ψ v̂`` with ψ
    of (3.31)–(3.34) (ψ = 0 where the elbow lies on η)."""
    frames = link_transforms(arm, q)
    shoulder, elbow, wrist = frames[:, 0, :3, 3], frames[:, 2, :3, 3], frames[:, 4, :3, 3]
    circle = swivel_circle(arm, wrist)
    psi = swivel_angle(shoulder, elbow, wrist, undefined=0.0)[:, None]
    toward = np.cos(psi) * circle.u + np.sin(psi) * circle.v
    out = np.tile(np.eye(4), (len(q), 1, 1))
    out[:, :3, 0], out[:, :3, 1] = circle.eta, toward
    out[:, :3, 2] = np.cross(circle.eta, toward)
    out[:, :3, 3] = shoulder
    return out


#: Where the camera looks from when the wrist's path spans no plane: front, right, above.
_FRONT = np.array([1.15, -0.75, 0.5])


def camera_direction(world: NDArray[np.float64], wrist: NDArray[np.float64]) -> NDArray:
    """Unit vector from the world's origin to the camera: across the plane in which the wrist
    moves most (its path's least principal axis, on the side of :data:`_FRONT`, tilted towards
    it), so that the exercise's shape faces the viewer; :data:`_FRONT` for a path along a line."""
    front = _FRONT / np.linalg.norm(_FRONT)
    points = wrist @ world[:3, :3].T
    spread = np.linalg.svd(points - points.mean(0), full_matrices=False)
    if len(points) < 3 or spread.S[1] < 1e-2 * max(spread.S[0], 1e-12):
        return front
    normal = spread.Vh[2] * np.sign(spread.Vh[2] @ front or 1.0)
    direction = 0.45 * normal + 0.55 * front
    return direction / np.linalg.norm(direction)


def _stage(arm: Arm, direction: NDArray[np.float64]) -> list[dict]:
    """The camera along ``direction``, looking at the world's origin; the viewer's floor grid
    and world axes hidden (the arm is not standing on that floor)."""
    x, y, z = 1.45 * (arm.d_e + arm.d_w) * direction
    # MeshCat's camera sits in a y-up frame: (x, y, z) here is (x, z, -y) there.
    camera = [float(x), float(z), float(-y)]
    lens = Path(("Cameras", "default", "rotated", "<object>"))
    return [
        SetProperty("visible", False, Path(("Grid",))).lower(),
        SetProperty("visible", False, Path(("Axes",))).lower(),
        SetProperty("position", camera, lens).lower(),
    ]


def _objects(arm: Arm, bodies: list[Body], wrist_paths: dict) -> tuple[list[dict], dict]:
    """The scene's objects with their fixed placements; the ids and colours of the robot's
    meshes per link (the supervisor's cue recolours them)."""
    commands, robot = [], {}
    for body in bodies:
        path = link_path(body.link).append(body.name)
        mesh = _mesh(body, path.lower())
        commands += [SetObject(mesh, path=path).lower(), SetTransform(body.placement, path).lower()]
        if body.robot:
            robot.setdefault(body.link, []).append((mesh.uuid, body.colour))
    for label, (points, colour) in wrist_paths.items():
        path = ROOT.append(f"paths/{label}")
        commands.append(SetObject(_line(points, colour, path.lower()), path=path).lower())
    marker = Body("marker", 0, "sphere", (0.018,), np.eye(4), REFERENCE_COLOUR, robot=False)
    commands.append(SetObject(_mesh(marker, _TARGET.lower()), path=_TARGET).lower())
    plane = _SWIVEL.append("plane")
    reach, width = arm.d_e + arm.d_w, arm.d_e
    placement = np.eye(4)
    placement[:3, 3] = [reach / 2, width / 2, 0.0]
    sheet = Body("plane", 0, "box", (reach, width, 0.002), placement, PLANE_COLOUR, 0.3, False)
    commands.append(SetObject(_mesh(sheet, plane.lower()), path=plane).lower())
    commands.append(SetTransform(placement, plane).lower())
    return commands, robot


def view_commands(
    arm: Arm, motion: TrialMotion, subject: Subject | None, fps: float = FPS
) -> list[dict]:
    """Every MeshCat command of the trial's view, in order: the scene (objects and fixed
    transforms), the camera, then one animation of all moving groups, a key per frame."""
    samples = frame_samples(motion.t, fps)
    q, q_ref = motion.q[samples], motion.q_ref[samples]
    reference, actual = wrist_position(arm, q_ref), wrist_position(arm, q)
    world = world_from_base(arm, np.vstack([reference, actual]))
    bodies = robot_bodies(arm, subject) + ([] if subject is None else wearer_bodies(arm, subject))
    paths = {"reference": (reference, REFERENCE_COLOUR), "actual": (actual, ACTUAL_COLOUR)}
    objects, robot = _objects(arm, bodies, paths)
    animation = Animation(default_framerate=fps)
    levels = severity(motion, samples)
    frames = link_transforms(arm, q)
    for link in range(1, 8):
        clip = _pose_clip(frames[:, link - 1], fps)
        for mesh, colour in robot.get(link, []):
            keys, values = _colour_keys(colour, levels)
            clip.tracks[mesh] = _ColourTrack(f"{mesh}.material.color", "color", keys, values)
        animation.clips[link_path(link)] = clip
    moving = np.tile(np.eye(4), (len(samples), 1, 1))
    moving[:, :3, 3] = reference
    animation.clips[_TARGET] = _pose_clip(moving, fps)
    animation.clips[_SWIVEL] = _pose_clip(swivel_frames(arm, q), fps)
    return [
        SetTransform(world, ROOT).lower(),
        *_stage(arm, camera_direction(world, actual)),
        *objects,
        SetAnimation(animation, play=True, repetitions=math.inf).lower(),
    ]
