"""The view's scene and animation: every frame's link transforms are the forward kinematics
(3.3) of the trial sample it shows, the swivel plane holds shoulder, elbow and wrist (3.31)-
(3.34), the robot changes colour only while the supervisor acts, and the page loads nothing."""

import re

import numpy as np
import pytest

from marsecli.human.anthropometry import subject_by_name
from marsecli.io.artifacts import read_artifact
from marsecli.robot.arm import ets_marse
from marsecli.robot.kinematics import forward_kinematics, link_transforms
from marsecli.view.animation import camera_direction, view_commands
from marsecli.view.motion import TrialMotion, frame_samples, severity
from marsecli.view.page import page_html
from marsecli.view.scene import ALARM_COLOURS, ROBOT_COLOUR, robot_bodies, wearer_bodies
from tests.view.conftest import decode_commands

FPS = 30.0


def _quaternion_matrix(position, quaternion) -> np.ndarray:
    """The transform of a three.js position and (x, y, z, w) quaternion."""
    x, y, z, w = quaternion
    out = np.eye(4)
    out[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    out[:3, 3] = position
    return out


def _clips(page: str) -> dict[str, dict]:
    (animation,) = [c for c in decode_commands(page) if c["type"] == "set_animation"]
    return {a["path"]: a["clip"] for a in animation["animations"]}


def _pose(clip: dict, frame: int) -> np.ndarray:
    tracks = {t["name"]: t["keys"] for t in clip["tracks"]}
    position, quaternion = tracks[".position"][frame], tracks[".quaternion"][frame]
    assert position["time"] == quaternion["time"] == frame
    return _quaternion_matrix(position["value"], quaternion["value"])


@pytest.fixture(scope="module")
def recorded(trial):
    return read_artifact(trial, "marse.trial/1")


def test_frames_are_the_forward_kinematics_of_the_trial_samples(page, recorded):
    arm = ets_marse()
    t, q, q_ref = (recorded.data[k] for k in ("t", "q", "q_ref"))
    clips = _clips(page)
    frames = len(clips["/meshcat/marse/link1"]["tracks"][0]["keys"])
    assert frames == round((t[-1] - t[0]) * FPS) + 1
    for frame in (0, 7, 31, 45, frames - 1):
        sample = int(np.argmin(np.abs(t - t[0] - frame / FPS)))
        expected = link_transforms(arm, q[sample])
        for link in range(1, 8):
            clip = clips[f"/meshcat/marse/link{link}"]
            assert clip["fps"] == FPS
            np.testing.assert_allclose(_pose(clip, frame), expected[link - 1], atol=1e-9)
        pose = forward_kinematics(arm, q[sample])
        plane = _pose(clips["/meshcat/marse/swivel"], frame)
        np.testing.assert_allclose(plane[:3, 3], pose.shoulder, atol=1e-9)
        axis = (pose.wrist - pose.shoulder) / np.linalg.norm(pose.wrist - pose.shoulder)
        np.testing.assert_allclose(plane[:3, 0], axis, atol=1e-9)
        assert abs(plane[:3, 2] @ (pose.elbow - pose.shoulder)) < 1e-9  # the elbow in the plane
        assert plane[:3, 1] @ (pose.elbow - pose.shoulder) > 0  # y points to the elbow
        target = _pose(clips["/meshcat/marse/target"], frame)
        np.testing.assert_allclose(target[:3, 3], forward_kinematics(arm, q_ref[sample]).wrist)


def _colour_at(keys: list[dict], frame: int) -> list[float]:
    """The colour a discrete track shows at ``frame``."""
    return [k for k in keys if k["time"] <= frame][-1]["value"]


def _rgb(colour: int) -> list[float]:
    return [((colour >> s) & 0xFF) / 255 for s in (16, 8, 0)]


def test_the_robot_turns_red_in_the_protective_stop_only(page, recorded):
    stop = recorded.attrs["protective_stop_s"]
    events = recorded.data["events/t"]
    assert events.min() == 0.0  # a torque slew cut at the start, then nothing until the spasm
    first_event = events[events > 0].min()
    assert 1.0 <= first_event <= stop < 1.3
    clip = _clips(page)["/meshcat/marse/link3"]
    colours = [t for t in clip["tracks"] if t["type"] == "color"]
    assert len(colours) == 3  # bar, cuff, actuator of the upper arm
    for track in colours:
        assert track["name"].endswith(".material.color") and track["interpolation"] == 2300
        keys = track["keys"]
        assert keys[0]["time"] == 0 and keys[0]["value"] == _rgb(ALARM_COLOURS[1])
        base = _colour_at(keys, 1)
        assert base != keys[0]["value"]
        before = int(np.floor(first_event * FPS)) - 1
        assert all(_colour_at(keys, f) == base for f in range(1, before + 1))
        assert _colour_at(keys, before + 2) in [_rgb(c) for c in ALARM_COLOURS.values()]
        late = _colour_at(keys, round(1.9 * FPS))
        assert late in (_rgb(ALARM_COLOURS[2]), _rgb(ALARM_COLOURS[3]))
    assert sum(_colour_at(t["keys"], 1) == _rgb(ROBOT_COLOUR) for t in colours) == 2


def test_severity_keeps_an_event_between_two_frames():
    t = np.arange(0, 1.0001, 1e-3)
    mode = np.zeros(len(t))
    mode[700:] = 1
    mode[900:] = 2
    motion = TrialMotion(
        t, np.zeros((len(t), 7)), np.zeros((len(t), 7)), mode, np.array([0.31]), None, 0, ""
    )
    samples = frame_samples(t, 30.0)
    levels = severity(motion, samples)
    assert levels[9] == 1 and levels[8] == 0 and levels[10] == 0  # 0.31 s lies in frame 9
    assert levels[21] == 2 and levels[20] == 0 and levels[-1] == 3
    assert 0.31 not in t[samples]  # no frame shows that sample itself


@pytest.mark.parametrize("fps", [1.0, 24.0, 30.0, 60.0, 120.0])
def test_each_frame_shows_the_nearest_sample(fps):
    rng = np.random.default_rng(int(fps))
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 3000))
    samples = frame_samples(t, fps)
    times = t[0] + np.arange(len(samples)) / fps
    assert times[-1] <= t[-1] < times[-1] + 1 / fps
    best = np.abs(t[None, :] - times[:, None]).argmin(1)
    np.testing.assert_array_equal(np.abs(t[samples] - times), np.abs(t[best] - times))


def test_the_wearer_is_drawn_only_when_simulated():
    arm = ets_marse()
    t = np.linspace(0, 1, 1001)
    q = np.tile(np.radians([10, 30, 0, 40, 0, 0, 0]), (len(t), 1))
    motion = TrialMotion(t, q, q, np.zeros(len(t)), np.zeros(0), None, 0, "rest")
    alone = view_commands(arm, motion, None)
    subject = subject_by_name("subject-2")
    worn = view_commands(arm, motion, subject)
    skin = {f"/meshcat/marse/link{b.link}/{b.name}" for b in wearer_bodies(arm, subject)}
    objects = {c["path"] for c in worn if c["type"] == "set_object"}
    assert skin <= objects and not skin & {c["path"] for c in alone}
    assert len(objects) == len(robot_bodies(arm)) + len(skin) + 4  # 2 paths, target, plane


def test_the_page_is_self_contained_and_reproducible(page, trial):
    assert page == page_html(decode_commands(page), *_title_and_legend(page))
    assert not re.search(r"<(script|link|img|iframe)[^>]*(src|href)=", page, re.I)
    assert page.count("<script>") == 2 and "<link" not in page
    assert "MeshCat.Viewer" in page and trial.name in page


def _title_and_legend(page: str) -> tuple[str, str]:
    import html

    title = re.search(r"<title>(.*?)</title>", page).group(1)
    legend = re.search(r'<div id="marse-legend">(.*?)</div>', page).group(1)
    return html.unescape(title), html.unescape(legend)


def test_the_camera_faces_the_plane_the_wrist_moves_in():
    world = np.eye(4)
    angle = np.linspace(0, 2 * np.pi, 200)
    normal = np.array([0.0, -0.6, 0.8])
    u = np.array([1.0, 0.0, 0.0])
    circle = 0.1 * (np.outer(np.cos(angle), u) + np.outer(np.sin(angle), np.cross(normal, u)))
    for side in (normal, -normal):
        direction = camera_direction(world, circle + side * 0.0)
        assert abs(np.linalg.norm(direction) - 1) < 1e-12
        assert direction @ normal > 0.5  # across the circle's plane, on the front side
    line = np.outer(np.linspace(0, 0.2, 50), u)
    front = camera_direction(world, line)
    np.testing.assert_allclose(front, camera_direction(world, line[:2]))
    assert front @ normal < direction @ normal
