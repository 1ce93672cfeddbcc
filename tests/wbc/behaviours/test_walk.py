"""Walking in MuJoCo under the HQP (Ch. 5.4.2), with the 5.3 contact transitions and without."""

from __future__ import annotations

import pytest

import robots
import numpy as np

from wbc.behaviours import Push, Walk, run, sideways, straight, turn


@pytest.fixture(scope="module")
def robot():
    return robots.load("humanoid")


@pytest.fixture(scope="module")
def ramped_and_abrupt(robot):
    moves = straight(0.9, 0.3)
    return run(Walk(robot, moves)), run(Walk(robot, moves), abrupt=True)


def test_four_steps_forward_without_falling_on_the_plan(ramped_and_abrupt):
    walk = ramped_and_abrupt[0]
    assert walk["fell"] is False and walk["steps"] == 4
    assert walk["distance_m"] == pytest.approx(0.9, abs=0.03)
    assert walk["com_rms_m"] <= 0.02 and walk["swing_rms_m"] <= 0.01
    assert walk["cone_violation_fraction"] <= 0.001
    assert walk["saturation_ticks"] == 0 and walk["warnings_total"] <= 3
    assert abs(walk["turned_deg"]) < 2.0


def test_the_force_ramps_keep_the_torques_from_jumping(ramped_and_abrupt):
    ramped, abrupt = ramped_and_abrupt
    assert ramped["transitions"] == "ramped (5.3)" and abrupt["transitions"] == "abrupt"
    assert abrupt["torque_jump_max"] >= 5 * ramped["torque_jump_max"]
    assert ramped["torque_jump_max"] < 10.0  # N·m a tick


def test_sideways_to_the_right_and_turning_on_the_spot(robot):
    side = run(Walk(robot, sideways(-0.2, 0.1)))
    assert side["fell"] is False and side["steps"] == 4 and side["distance_m"] == pytest.approx(0.2, abs=0.02)
    spin = run(Walk(robot, turn(np.radians(-45.0), np.radians(15.0))))
    assert spin["fell"] is False and spin["steps"] == 6 and spin["turned_deg"] == pytest.approx(-45.0, abs=2.0)
    for result in (side, spin):
        assert result["cone_violation_fraction"] <= 0.001 and result["torque_jump_max"] < 10.0


@pytest.mark.slow
def test_the_demo_walk_goes_straight_turns_and_takes_a_side_push(robot):
    walk = Walk(robot)
    result = run(walk, pushes=[Push(4.0, (0.0, 50.0, 0.0), 0.1)])
    assert result["fell"] is False and result["steps"] >= 12
    assert result["distance_m"] >= 3.0 and result["average_speed_mps"] >= 0.3
    assert result["turned_deg"] == pytest.approx(90.0, abs=3.0)
    assert result["com_rms_m"] <= 0.02 and result["cone_violation_fraction"] <= 0.001
