"""Contact-force levels: realised in the internal-force space by the closed form, at their level by
the HQP; neither disturbs the motion (5.4.1), and the two back-ends agree where nothing binds."""

from __future__ import annotations

import numpy as np
import pytest

from tasks.internal_force import InternalForceTask
from tasks.motion import CoMTask, FrameTask, PostureTask
from tasks.stack import Stack
from wbc.analytic.internal_forces import ForceLevel, internal_force_tasks
from wbc.controller import Controller
from wbc.stacks import feet

UPPER = ("neck_yaw", "neck_pitch", "l_elbow", "r_elbow")


def _stacks(robot, with_internal: bool):
    q0 = robot.configuration("stand")
    robot.update(q0, np.zeros(robot.nv))
    soles = feet()
    com = CoMTask(robot.com + np.array([0.004, 0.003, -0.004]))
    chest = FrameTask("torso", axes=("rx", "ry", "rz"), name="chest")
    posture = PostureTask(joints=UPPER)
    levels = com / InternalForceTask(*soles) / chest / posture if with_internal else com / chest / posture
    return q0, Stack(levels, contacts=soles)


@pytest.mark.parametrize("backend", ["hqp", "analytic"])
def test_a_force_level_meets_the_moment_condition_without_changing_the_motion(load_robot, backend):
    robot = load_robot("humanoid")
    q0, plain = _stacks(robot, False)
    _, internal = _stacks(robot, True)
    v = np.zeros(robot.nv)
    reference = Controller(robot, plain, backend=backend).tick(q0, v)
    command = Controller(robot, internal, backend=backend).tick(q0, v)
    assert not command.warning
    np.testing.assert_allclose(command.qdd, reference.qdd, atol=1e-8)
    assert command.levels[1].residual < 1e-8
    for frame in ("l_sole", "r_sole"):
        f = command.contact_forces[f"contact:{frame}"]
        assert abs(f[3]) < 1e-6 and abs(f[5]) < 1e-6  # the feet are side by side: Mx and Mz zero
    left, right = command.contact_forces["contact:l_sole"], command.contact_forces["contact:r_sole"]
    assert abs(left[1] - right[1]) < 1e-6  # no tension: the lateral force shared
    assert np.max(np.abs(command.tau - reference.tau)) > 1.0  # the internal forces did change


def test_the_two_back_ends_agree_on_a_force_level_where_nothing_binds(load_robot):
    robot = load_robot("humanoid")
    q0, stack = _stacks(robot, True)
    v = np.zeros(robot.nv)
    hqp = Controller(robot, stack, backend="hqp").tick(q0, v)
    analytic = Controller(robot, stack, backend="analytic").tick(q0, v)
    assert not hqp.active
    assert np.max(np.abs(hqp.tau - analytic.tau)) < 1e-6 * np.max(np.abs(hqp.tau))


def test_a_task_on_a_contact_the_stack_does_not_hold_is_refused(load_robot):
    robot = load_robot("humanoid")
    q0 = robot.configuration("stand")
    left, right = feet()
    stack = Stack(CoMTask(np.zeros(3)) / InternalForceTask(left, right), contacts=[left])
    with pytest.raises(ValueError, match="does not hold"):
        Controller(robot, stack).tick(q0, np.zeros(robot.nv))


def test_force_levels_are_solved_lexicographically(rng):
    u2 = np.linalg.qr(rng.normal(size=(10, 4)))[0]
    G = rng.normal(size=(8, 10))
    f_c = rng.normal(size=8)
    first = ForceLevel(rng.normal(size=(2, 8)), np.zeros(2), rng.normal(size=2))
    second = ForceLevel(rng.normal(size=(5, 8)), np.zeros(5), rng.normal(size=5))
    torque, (r1, r2) = internal_force_tasks(u2, G, f_c, [first, second])
    assert np.linalg.norm(r1) < 1e-10  # two rows, four internal directions: met
    # The second level is the least squares over the two directions the first leaves.
    B = first.F @ G @ u2
    null = np.linalg.svd(B)[2][2:].T
    alpha = np.linalg.lstsq(B, first.desired - first.F @ f_c, rcond=None)[0]
    w = np.linalg.lstsq(second.F @ G @ u2 @ null, second.desired - second.F @ (f_c + G @ u2 @ alpha), rcond=None)[0]
    expected = second.F @ (f_c + G @ u2 @ (alpha + null @ w)) - second.desired
    np.testing.assert_allclose(r2, expected, atol=1e-9)
    np.testing.assert_allclose(u2.T @ torque, alpha + null @ w, atol=1e-9)
