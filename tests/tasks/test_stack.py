"""tasks.stack: the a + b / c operators and validation."""

from __future__ import annotations

import pytest

from tasks.contact import Contact
from tasks.limits import JointLimits, TorqueLimits
from tasks.motion import CoMTask, FrameTask, PostureTask
from tasks.stack import Stack


def test_operators_build_levels_in_priority_order():
    com, chest, hip, posture = CoMTask(), FrameTask("torso", name="chest"), FrameTask("pelvis", name="hip"), PostureTask()
    stack = Stack(com / (chest + hip) / posture, contacts=[Contact("l_sole", "point")], limits=[TorqueLimits(), JointLimits()])
    assert [[t.name for t in level.tasks] for level in stack.levels] == [["com"], ["chest", "hip"], ["posture"]]
    assert stack.torque_limits is not None and stack.joint_limits is not None
    assert "(com) / (chest + hip) / (posture)" in repr(stack)


def test_validation_names_what_to_fix(load_robot):
    robot = load_robot("humanoid")
    with pytest.raises(KeyError, match="no frame 'l_foot_sole'"):
        Stack(CoMTask(), contacts=[Contact("l_foot_sole", "point")]).validate(robot)
    with pytest.raises(ValueError, match=r"names must be unique, repeated: \['com'\]"):
        Stack(CoMTask() / CoMTask())
    with pytest.raises(TypeError, match="tasks must be a Task, a Level"):
        Stack("com")
    with pytest.raises(TypeError, match="unknown limit"):
        Stack(CoMTask(), limits=["torque"])


def test_limits_validate_and_bound(load_robot):
    robot = load_robot("puma560", "probe")
    with pytest.raises(ValueError, match="scale must lie in"):
        TorqueLimits(scale=2.0)
    with pytest.raises(ValueError, match=r"effort must be one of \('absolute', 'relative'\), got 'least'"):
        TorqueLimits(effort="least")
    assert TorqueLimits().effort_weights(robot) is None
    assert TorqueLimits(scale=0.5, effort="relative").effort_weights(robot) == pytest.approx(2.0 / robot.limits.tau_max)
    with pytest.raises(ValueError, match="horizon must be > 0"):
        JointLimits(horizon=0.0)
    q = robot.neutral()
    q[0] = robot.limits.q_max[0]
    import numpy as np

    robot.update(q, np.zeros(robot.nv))
    lower, upper = JointLimits(horizon=0.05).acceleration_bounds(robot)
    assert upper[0] == pytest.approx(0.0) and lower[0] < 0
    assert np.all(lower <= upper)
