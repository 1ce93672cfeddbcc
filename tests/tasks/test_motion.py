"""tasks.motion: task Jacobians and drifts against finite differences, and the PD laws."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tasks.motion import AXES, AngularMomentumTask, CoMTask, FrameTask, PostureTask

EPS = 1e-6


def _check_rows_against_fd(task, robot, q, v, rotation):
    """J v and J̇ v against finite differences of the world-aligned frame motion, mapped by R."""
    robot.update(q, v)
    rows = task.rows(robot)
    J6, drift6 = robot.frame_jacobian(task.frame).copy(), robot.frame_drift(task.frame).copy()
    omega = np.eye(6)[[AXES.index(a) for a in task.axes]] @ np.kron(np.eye(2), rotation.T)
    np.testing.assert_allclose(rows.J, omega @ J6, atol=1e-12)
    np.testing.assert_allclose(rows.drift, omega @ drift6, atol=1e-12)
    robot.update(pin.integrate(robot.model, q, v * EPS), v)
    np.testing.assert_allclose((robot.frame_jacobian(task.frame) @ v - J6 @ v) / EPS, drift6, atol=5e-4 * max(1, abs(drift6).max()))


@pytest.mark.parametrize("expressed_in", ["world", "local"])
def test_frame_task_rows(load_robot, random_state, expressed_in):
    robot = load_robot("humanoid")
    q, v = random_state(robot)
    task = FrameTask("r_hand", axes=("x", "z", "ry"), expressed_in=expressed_in)
    robot.update(q, v)
    rotation = np.eye(3) if expressed_in == "world" else robot.frame_placement("r_hand").rotation.copy()
    _check_rows_against_fd(task, robot, q, v, rotation)


def test_frame_task_pd_law_points_at_the_target(load_robot):
    robot = load_robot("puma560", "probe")
    q = robot.configuration("probe_above")
    robot.update(q, np.zeros(robot.nv))
    target = robot.frame_placement("probe_tip").copy()
    target.translation += np.array([0.01, 0.0, 0.0])
    task = FrameTask("probe_tip", target, kp=100.0, kd=20.0)
    rows = task.rows(robot)
    np.testing.assert_allclose(rows.desired, [1.0, 0, 0, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(rows.residual(np.zeros(robot.nv)), rows.drift - rows.desired)


def test_com_task_rows_and_law(load_robot, random_state):
    robot = load_robot("humanoid")
    q, v = random_state(robot)
    robot.update(q, v)
    task = CoMTask(robot.com + np.array([0.1, 0.0, 0.0]), axes=("x", "y"), kp=10.0, kd=0.0)
    rows = task.rows(robot)
    np.testing.assert_allclose(rows.J, robot.com_jacobian[:2])
    np.testing.assert_allclose(rows.desired, [1.0, 0.0], atol=1e-12)
    com0, J = robot.com.copy(), robot.com_jacobian.copy()
    robot.update(pin.integrate(robot.model, q, v * EPS), v)
    np.testing.assert_allclose((robot.com_jacobian @ v - J @ v)[:2] / EPS, rows.drift, atol=1e-3)
    np.testing.assert_allclose((robot.com - com0)[:2] / EPS, rows.J @ v, atol=1e-4)


def test_posture_task_on_a_joint_subset(load_robot, random_state):
    robot = load_robot("humanoid")
    q, v = random_state(robot)
    robot.update(q, v)
    task = PostureTask({"l_knee": 1.0}, joints=["l_knee", "r_knee"], kp=4.0, kd=0.0)
    task.validate(robot)
    rows = task.rows(robot)
    knee = robot.actuated_joints.index("l_knee")
    assert rows.J.shape == (2, robot.nv) and rows.J[0, 6 + knee] == 1.0
    assert rows.desired[0] == pytest.approx(4.0 * (1.0 - q[7 + knee]))
    assert rows.desired[1] == pytest.approx(0.0)


def test_posture_task_feeds_its_trajectory_forward(load_robot, random_state):
    robot = load_robot("humanoid")
    q, v = random_state(robot)
    robot.update(q, v)
    task = PostureTask(joints=["l_knee"], kp=4.0, kd=3.0)
    task.validate(robot)
    task.target = np.array([q[7 + robot.actuated_joints.index("l_knee")]])
    task.velocity, task.acceleration = np.array([0.5]), np.array([2.0])
    knee_rate = v[6 + robot.actuated_joints.index("l_knee")]
    assert task.rows(robot).desired[0] == pytest.approx(2.0 + 3.0 * (0.5 - knee_rate))


def test_bad_task_parameters_say_what_is_allowed(load_robot):
    robot = load_robot("humanoid")
    with pytest.raises(ValueError, match="axes must be distinct names from"):
        FrameTask("r_hand", axes=("x", "w"))
    with pytest.raises(ValueError, match="gains must be finite and ≥ 0"):
        CoMTask(kp=-1.0)
    with pytest.raises(ValueError, match="expressed_in must be 'world', 'local' or a 3×3 rotation"):
        FrameTask("r_hand", expressed_in="base")
    with pytest.raises(KeyError, match="unknown joints \\['elbow'\\]"):
        PostureTask(joints=["elbow"]).validate(robot)
    with pytest.raises(KeyError, match="no frame 'r_hnd'"):
        FrameTask("r_hnd").validate(robot)


def test_angular_momentum_task_rows_against_finite_differences_and_pinocchio(load_robot, random_state):
    robot = load_robot("humanoid")
    q, v = random_state(robot)
    robot.update(q, v)
    task = AngularMomentumTask(kd=5.0)
    rows = task.rows(robot)
    data = robot.model.createData()
    momentum = pin.computeCentroidalMomentum(robot.model, data, q, v)
    m = robot.mass
    np.testing.assert_allclose(rows.J @ v * m, momentum.angular, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(rows.desired * m, -5.0 * momentum.angular, rtol=1e-10, atol=1e-10)
    J = rows.J.copy()
    robot.update(pin.integrate(robot.model, q, v * EPS), v)
    np.testing.assert_allclose((robot.centroidal_momentum_map[3:] / m @ v - J @ v) / EPS, rows.drift, atol=1e-3 * max(1, abs(rows.drift).max()))
    with pytest.raises(ValueError, match="gains must be finite"):
        AngularMomentumTask(kd=-1.0)
