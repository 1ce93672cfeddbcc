"""wbc.behaviours.gait: footsteps from moves, the contact timeline, the ZMP and swing trajectories."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.behaviours.gait import Move, WalkPlan, footsteps, sideways, smooth, straight, turn

HALF_WIDTH = 0.1


def _lateral(step, frame_yaw: float) -> float:
    """Signed distance of a footstep from the walking line, along the frame's left axis."""
    return -np.sin(frame_yaw) * step.x + np.cos(frame_yaw) * step.y


def test_straight_steps_alternate_and_cover_the_distance():
    steps = footsteps(straight(1.0, 0.3), HALF_WIDTH)
    assert [s.side for s in steps[:2]] == ["left", "right"]
    sides = [s.side for s in steps[2:]]
    assert all(a != b for a, b in zip(sides, sides[1:]))
    assert len(steps) == 2 + 4 + 1  # 4 steps of 0.25 m, then the trailing foot comes beside
    assert steps[-1].x == pytest.approx(1.0) and steps[-2].x == pytest.approx(1.0)
    assert max(abs(b.x - a.x) for a, b in zip(steps[1:], steps[2:])) == pytest.approx(0.25)


def test_a_left_turn_is_led_by_the_left_foot_and_turns_by_the_angle():
    steps = footsteps([Move(dx=0.2), *turn(np.pi / 2, np.radians(18.0))], HALF_WIDTH)
    yaws = [s.yaw for s in steps]
    assert yaws[-1] == pytest.approx(np.pi / 2)
    first_turning = next(s for s in steps if s.yaw > 0)
    assert first_turning.side == "left"
    # The feet never cross: every left sole lies left of the walking line, every right one right.
    for step in steps:
        frame_x = step.x + np.sin(step.yaw) * (HALF_WIDTH if step.side == "left" else -HALF_WIDTH)
        frame_y = step.y - np.cos(step.yaw) * (HALF_WIDTH if step.side == "left" else -HALF_WIDTH)
        offset = _lateral(type(step)(step.side, step.x - frame_x, step.y - frame_y, step.yaw), step.yaw)
        assert offset == pytest.approx(HALF_WIDTH if step.side == "left" else -HALF_WIDTH)


def test_sideways_to_the_right_is_led_by_the_right_foot():
    steps = footsteps(sideways(-0.2, 0.1), HALF_WIDTH)
    assert steps[2].side == "right" and steps[2].y == pytest.approx(-HALF_WIDTH - 0.1)
    assert steps[-1].y == pytest.approx(HALF_WIDTH - 0.2) and steps[-2].y == pytest.approx(-HALF_WIDTH - 0.2)


def test_the_timeline_is_contiguous_and_the_zmp_sits_on_the_support_foot():
    plan = WalkPlan(footsteps(straight(0.6, 0.3), HALF_WIDTH), com_height=0.9)
    for a, b in zip(plan.strides, plan.strides[1:]):
        assert b.start == pytest.approx(a.end)
    swings = [s for s in plan.strides if s.swing]
    assert len(swings) == 3
    stride = swings[1]
    k = int(round((stride.start + stride.duration / 2) / 0.005))
    reference = plan._zmp_reference()
    support = plan.feet_at(stride.start)[stride.support[0]]
    np.testing.assert_allclose(reference[k], support.position, atol=1e-12)
    # The CoM plan's ZMP stays within 2 cm of the reference in single support.
    middle = [int(round(t / 0.005)) for s in swings for t in np.linspace(s.start + 0.1, s.end - 0.1, 5)]
    assert np.abs(plan.com.zmp[middle] - reference[middle]).max() < 0.02


def test_the_swing_foot_leaves_and_lands_at_rest_on_its_footsteps():
    plan = WalkPlan(footsteps(turn(np.radians(30.0), np.radians(30.0), forward=0.2), HALF_WIDTH), com_height=0.9)
    stride = next(s for s in plan.strides if s.swing)
    for t, step in ((stride.start, stride.lift), (stride.end, stride.land)):
        position, yaw, velocity, acceleration = plan.swing_at(stride, t)
        np.testing.assert_allclose(position, [step.x, step.y, 0.0], atol=1e-12)
        assert yaw == pytest.approx(step.yaw)
        np.testing.assert_allclose(velocity, 0.0, atol=1e-12)
        np.testing.assert_allclose(acceleration, 0.0, atol=1e-9)
    top = plan.swing_at(stride, stride.start + stride.duration / 2)[0]
    assert top[2] == pytest.approx(plan.step_height)
    # Velocity is the derivative of position (finite differences).
    t, h = stride.start + 0.13, 1e-6
    dp = (plan.swing_at(stride, t + h)[0] - plan.swing_at(stride, t - h)[0]) / (2 * h)
    np.testing.assert_allclose(dp, plan.swing_at(stride, t)[2][:3], atol=1e-6)


def test_minimum_jerk_blend():
    assert smooth(0.0) == (0.0, 0.0, 0.0) and smooth(1.0)[0] == 1.0 and smooth(1.0)[1:] == (0.0, 0.0)
    assert smooth(0.5)[0] == pytest.approx(0.5)


def test_bad_timing_is_refused():
    with pytest.raises(ValueError, match="single"):
        WalkPlan(footsteps(straight(0.3), HALF_WIDTH), 0.9, single=0.0)
