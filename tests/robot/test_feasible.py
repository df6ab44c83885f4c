"""Feasible swivel sets (closed form per joint) against dense sampling, and their projection."""

import math

import numpy as np
import pytest

from marsecli.robot.arm import JointLimits
from marsecli.robot.feasible import (
    MARGIN,
    REASONS,
    SwivelIntervals,
    feasible_swivel,
    forms_joints,
    project_path,
    project_swivel,
    swivel_forms,
)
from marsecli.robot.hik import hik, limit_excess
from marsecli.robot.kinematics import forward_kinematics

#: Dense sampling of ψ: 10⁴ intervals of the circle.
GRID = np.linspace(-np.pi, np.pi, 10_001)
#: A sample is judged only when every joint is this far from its limits (rad).
TOL = 1e-9


def _wrap(a):
    return np.angle(np.exp(1j * np.asarray(a)))


def _poses(arm, limits, n, seed, widen=0.0):
    """Wrist poses of random postures in ``limits`` widened by ``widen`` rad (q2 ≥ 0 and
    0 < q4 < π, the HIK's branches), so that with ``widen`` > 0 many leave the limits."""
    lo, hi = np.asarray(limits.lower) - widen, np.asarray(limits.upper) + widen
    q = np.random.default_rng(seed).uniform(lo, hi, (n, 7))
    q[:, 1] = np.abs(q[:, 1])
    q[:, 3] = np.clip(np.abs(q[:, 3]), 1e-3, np.pi - 1e-3)
    pose = forward_kinematics(arm, q)
    return pose.wrist, pose.rotation


def _margins(q, limits):
    """Smallest distance of any joint inside its range (< 0: outside), rad."""
    lo, hi = np.asarray(limits.lower), np.asarray(limits.upper)
    return np.min(np.minimum(q - lo, hi - q), -1)


def _contained(sets, grid):
    """Whether each ψ of ``grid`` (K,) lies in each target's set: (N, K)."""
    width = sets.upper - sets.lower
    x = np.mod(np.asarray(grid)[None, :, None] - sets.lower[:, None, :], 2 * np.pi)
    with np.errstate(invalid="ignore"):
        return np.any(x <= width[:, None, :], -1)


def test_joint_forms_are_the_hik(arm, q_inside):
    """Each joint as atan2 / acos / asin of a sin ψ + b cos ψ + c equals hik() (3.17)-(3.30)."""
    pose = forward_kinematics(arm, q_inside[:2000])
    forms = swivel_forms(arm, pose.wrist, pose.rotation)
    psi = np.random.default_rng(3).uniform(-np.pi, np.pi, (2000, 16))
    q = hik(
        arm, np.repeat(pose.wrist[:, None], 16, 1), np.repeat(pose.rotation[:, None], 16, 1), psi
    )
    assert np.abs(_wrap(forms_joints(forms, psi) - q)).max() < 1e-9


@pytest.mark.parametrize(
    ("name", "widen", "poses"),
    [
        ("workspace", 0.0, 2000),
        ("exercise", 0.0, 500),
        ("workspace", 0.5, 500),
        ("exercise", 0.5, 500),
    ],
)
def test_intervals_match_dense_sampling(arm, name, widen, poses):
    """Thousands of poses x 10^4 swivel angles: no feasible ψ missed, none wrongly admitted (to
    1e-9 rad of a joint limit), judged by the closed-form joints (themselves checked against
    hik() above and below); with ``widen`` many poses are unreachable."""
    limits = arm.limits(name)
    wrist, rotation = _poses(arm, limits, poses, seed=5, widen=widen)
    sets = feasible_swivel(arm, wrist, rotation, limits)
    ok = np.flatnonzero(~sets.empty)
    forms = swivel_forms(arm, wrist[ok], rotation[ok])
    for part in np.array_split(np.arange(len(ok)), max(len(ok) // 100, 1)):
        margin = _margins(_grid_for(forms, part), limits)
        inside = _contained(sets.take(ok[part]), GRID)
        assert not np.any(~inside & (margin > TOL)), "a feasible swivel angle was missed"
        assert not np.any(inside & (margin < -TOL)), "an infeasible swivel angle was admitted"
    if widen:
        assert np.any(sets.empty) and np.any(~sets.empty)


def _grid_for(forms, part):
    """Joints on the dense grid for the targets ``part`` of ``forms``."""
    sub = type(forms)(forms.coef[part], forms.q4[part])
    return forms_joints(sub, np.broadcast_to(GRID, (len(part), len(GRID))))


@pytest.mark.parametrize("widen", [0.0, 0.5])
def test_intervals_match_dense_sampling_of_the_hik_itself(arm, widen):
    """The same, judged by hik() on 10^4 swivel angles of 40 poses, and empty sets included."""
    limits = arm.limits("workspace")
    wrist, rotation = _poses(arm, limits, 40, seed=9, widen=widen)
    sets = feasible_swivel(arm, wrist, rotation, limits)
    ok = np.flatnonzero(~sets.empty)
    for i in ok:
        q = hik(
            arm,
            np.broadcast_to(wrist[i], (len(GRID), 3)),
            np.broadcast_to(rotation[i], (len(GRID), 3, 3)),
            GRID,
        )
        margin = _margins(q, limits)
        inside = _contained(sets.take([i]), GRID)[0]
        assert not np.any(~inside & (margin > TOL))
        assert not np.any(inside & (margin < -TOL))


def test_projection_is_idempotent_and_nearest(arm):
    limits = arm.limits("workspace")
    wrist, rotation = _poses(arm, limits, 3000, seed=2, widen=0.3)
    sets = feasible_swivel(arm, wrist, rotation, limits)
    rng = np.random.default_rng(4)
    psi = rng.uniform(-np.pi, np.pi, len(wrist))
    once, arc = project_swivel(sets, psi)
    twice, _ = project_swivel(sets, once)
    live = ~sets.empty
    np.testing.assert_array_equal(once[live], twice[live])  # exactly: idempotent
    assert np.all(np.isnan(once[~live])) and np.all(arc[~live] == -1)
    feasible = live & sets.contains(psi)
    np.testing.assert_array_equal(once[feasible], psi[feasible])  # feasible ψ untouched
    # Nearest: no sampled feasible ψ is closer to the preference than the projection.
    q = hik(arm, wrist[live], rotation[live], once[live])
    assert limit_excess(q, limits).max() == 0.0  # inside, not on, the limits
    idx = np.flatnonzero(live)[:300]
    for i in idx:
        inside = _contained(sets.take([i]), GRID)[0]
        best = np.abs(_wrap(GRID[inside] - psi[i])).min()
        assert abs(_wrap(once[i] - psi[i])) <= best + MARGIN + 1e-12


def test_unreachable_poses_name_their_reason(arm):
    limits = arm.limits("workspace")
    ok_pose = forward_kinematics(arm, np.radians([40, 60, 0, 90, 0, 0, 0]))
    rot = np.broadcast_to(ok_pose.rotation, (5, 3, 3))
    far = arm.shoulder + [0.9, 0.0, 0.0]
    vertical = arm.shoulder + [0.0, 0.0, 0.4]
    # The wrist 0.13 m from the shoulder needs the elbow beyond 120 deg.
    close = arm.shoulder + [0.13, 0.0, 0.0]
    # The wrist frame of a posture with q6 = 85 deg, far outside [-30, 20] deg: no ψ rescues it.
    twisted = forward_kinematics(arm, np.radians([40, 60, 0, 90, 0, 85, 0]))
    wrist = np.stack([ok_pose.wrist, far, vertical, close, twisted.wrist])
    rotation = np.concatenate([rot[:4], twisted.rotation[None]])
    sets = feasible_swivel(arm, wrist, rotation, limits)
    names = [REASONS[int(code)] for code in sets.reason]
    assert names == ["reachable", "out-of-reach", "singular", "out-of-reach", "wrist-orientation"]
    assert "but the arm reaches 0.5170 m" in sets.why(1)
    assert "vertical axis through the shoulder" in sets.why(2)
    assert "q4 = " in sets.why(3) and "'workspace'" in sets.why(3)
    assert "joints 5-7" in sets.why(4)
    assert sets.why(0) == ""


def _bands(arcs_per_step):
    """SwivelIntervals made by hand: one list of (lower, upper) arcs per step."""
    m = max(len(a) for a in arcs_per_step)
    lower = np.full((len(arcs_per_step), m), np.nan)
    upper = np.full_like(lower, np.nan)
    for k, arcs in enumerate(arcs_per_step):
        for j, (a, b) in enumerate(arcs):
            lower[k, j], upper[k, j] = a, b
    n = len(arcs_per_step)
    box = JointLimits("test", (-1.0,) * 7, (1.0,) * 7)
    return SwivelIntervals(
        lower,
        upper,
        np.zeros(n, np.int8),
        box,
        np.zeros(n),
        np.zeros(n),
        (0.0, 1.0),
    )


def test_a_jump_across_a_gap_is_flagged_with_its_size():
    """Two bands, [-1, 0.5] and [1, 2]; the preference moves from 0 to 1.5 through the gap."""
    steps = 21
    sets = _bands([[(-1.0, 0.5), (1.0, 2.0)]] * steps)
    t = np.linspace(0.0, 2.0, steps)
    psi = np.linspace(0.0, 1.5, steps)
    path = project_path(sets, psi)
    k = int(np.flatnonzero(path.jump)[0])
    assert np.count_nonzero(path.jump) == 1
    assert psi[k - 1] <= 0.75 < psi[k]  # the nearest arc changes at the gap's middle
    assert path.jump[k] == pytest.approx(1.0 - 0.5 + 2 * MARGIN)
    assert np.all(path.arc[:k] == 0) and np.all(path.arc[k:] == 1)
    # With a swivel-rate bound the angle stays in its band: no jump, ψ held at its edge.
    slow = project_path(sets, psi, t, rate_max=1.0)
    assert not np.any(slow.jump) and np.all(slow.arc == 0)
    assert slow.psi[-1] == pytest.approx(0.5 - MARGIN)
    assert np.all(np.abs(np.diff(slow.psi)) <= 1.0 * np.diff(t) + 1e-12)


def test_a_band_that_ends_forces_a_flagged_jump():
    """The band the trajectory is in ends; the nearest other one is taken and flagged."""
    sets = _bands([[(-1.0, 0.5), (2.0, 3.0)]] * 3 + [[(2.0, 3.0)]] * 3)
    t = np.arange(6.0)
    psi = np.zeros(6)
    for path in (project_path(sets, psi), project_path(sets, psi, t, rate_max=0.1)):
        assert np.flatnonzero(path.jump).tolist() == [3]
        assert path.jump[3] == pytest.approx(2.0 + MARGIN)
        assert path.psi[3] == pytest.approx(2.0 + MARGIN)


def test_arcs_across_pi_and_the_whole_circle():
    """An arc over ψ = ±π projects both ways round; a full circle keeps every ψ."""
    sets = _bands([[(3.0, 3.5)], [(-math.pi, math.pi)]])
    psi, _ = project_swivel(sets, np.array([-2.9, 1.0]))
    assert psi[0] == -2.9  # -2.9 = 3.383 - 2π lies inside [3.0, 3.5]
    assert psi[1] == 1.0
    psi, _ = project_swivel(sets, np.array([-2.0, 1.0]))
    assert _wrap(psi[0]) == pytest.approx(3.5 - MARGIN - 2 * math.pi)
