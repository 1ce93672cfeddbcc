"""Named configurations solved by placo's IK (robots.configurations)."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from robots.configurations import Window, humanoid_window


@pytest.fixture(scope="module")
def robot():
    return robots.load("humanoid")


def _elbow(robot, q):
    return q[robot.nq - robot.k + robot.actuated_joints.index("r_elbow")]


def test_the_window_pose_puts_the_palm_on_the_glass_and_a_preferred_arm_keeps_to_its_branch(robot):
    window = Window(distance=0.265, touch=(-0.45, 1.05))
    default = humanoid_window(robot, window=window)
    preferred = humanoid_window(robot, window=window, arm={"r_shoulder_roll": -0.3, "r_elbow": -1.3})
    for q in (default, preferred):
        robot.update(q, np.zeros(robot.nv))
        np.testing.assert_allclose(robot.frame_placement("r_hand").translation, [0.265, -0.45, 1.05], atol=1e-4)
        assert robot.frame_placement("r_hand").rotation[0, 2] > np.cos(np.radians(20))  # the palm faces the glass
    assert _elbow(robot, preferred) < _elbow(robot, default) - 0.3  # bent as asked
