"""robots.Robot: per-tick quantities against Pinocchio and finite differences; bad input."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots

EPS = 1e-6


def _frame_velocity_world(robot, q, v, frame):
    """World-aligned velocity of a frame by Pinocchio's forward kinematics, on a separate data."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q, v)
    pin.updateFramePlacements(robot.model, data)
    return pin.getFrameVelocity(robot.model, data, robot.frame_id(frame), pin.LOCAL_WORLD_ALIGNED).vector


@pytest.mark.parametrize("frame", ["l_sole", "r_hand", "torso"])
def test_humanoid_frame_jacobian_and_drift_match_finite_differences(load_robot, random_state, frame):
    robot = load_robot("humanoid")
    q, v = random_state(robot)
    robot.update(q, v)
    J, drift = robot.frame_jacobian(frame).copy(), robot.frame_drift(frame).copy()
    p0 = robot.frame_placement(frame).copy()
    q_next = pin.integrate(robot.model, q, v * EPS)
    robot.update(q_next, v)
    p1 = robot.frame_placement(frame)
    velocity_fd = np.concatenate(
        [(p1.translation - p0.translation) / EPS, pin.log3(p1.rotation @ p0.rotation.T) / EPS]
    )
    np.testing.assert_allclose(J @ v, velocity_fd, atol=1e-4)
    drift_fd = (robot.frame_jacobian(frame) @ v - J @ v) / EPS
    np.testing.assert_allclose(drift, drift_fd, atol=2e-4 * max(1.0, np.abs(drift).max()))
    np.testing.assert_allclose(J @ v, _frame_velocity_world(robot, q, v, frame), atol=1e-12)
    robot.update(q, v)
    np.testing.assert_allclose(robot.frame_velocity(frame), J @ v, atol=1e-12)


def test_com_jacobian_and_drift_match_finite_differences(load_robot, random_state):
    robot = load_robot("humanoid")
    q, v = random_state(robot)
    robot.update(q, v)
    com0, Jcom, drift = robot.com.copy(), robot.com_jacobian.copy(), robot.com_drift.copy()
    robot.update(pin.integrate(robot.model, q, v * EPS), v)
    np.testing.assert_allclose(Jcom @ v, (robot.com - com0) / EPS, atol=1e-4)
    np.testing.assert_allclose(drift, (robot.com_jacobian @ v - Jcom @ v) / EPS, atol=1e-3)


def test_dynamics_match_pinocchio_algorithms(load_robot, random_state):
    robot = load_robot("humanoid")
    q, v = random_state(robot)
    robot.update(q, v)
    data = robot.model.createData()
    a = np.random.default_rng(1).normal(size=robot.nv)
    tau = pin.rnea(robot.model, data, q, v, a)
    np.testing.assert_allclose(robot.A @ a + robot.b + robot.g, tau, atol=1e-9)
    np.testing.assert_allclose(robot.g, pin.computeGeneralizedGravity(robot.model, data, q), atol=1e-12)
    np.testing.assert_allclose(robot.A_inv @ robot.A, np.eye(robot.nv), atol=1e-9)
    Minv = pin.computeMinverse(robot.model, data, q)  # by the articulated-body algorithm, upper triangle
    Minv = np.triu(Minv) + np.triu(Minv, 1).T
    np.testing.assert_allclose(robot.A_inv, Minv, rtol=0, atol=1e-10 * np.abs(Minv).max())
    np.testing.assert_array_equal(robot.A_inv, robot.A_inv.T)
    np.testing.assert_allclose(robot.A, robot.A.T, atol=0)


def test_an_inertia_that_is_not_positive_definite_is_named(load_robot):
    robot = load_robot("puma560")
    robot.update(np.zeros(robot.nq), np.zeros(robot.nv))
    robot.data.M[:] = -np.eye(robot.nv)  # what no model gives: the failure path forced
    try:
        with pytest.raises(ValueError, match="not positive definite"):
            robot.A_inv
    finally:
        robot.update(np.zeros(robot.nq), np.zeros(robot.nv))  # the cached robot's own inertia again


def test_virtual_joints_and_selection_matrix(load_robot):
    humanoid, puma = load_robot("humanoid"), load_robot("puma560", "probe")
    assert humanoid.floating and humanoid.n_virtual == 6 and humanoid.k == humanoid.nv - 6
    assert humanoid.S.shape == (humanoid.k, humanoid.nv)
    np.testing.assert_array_equal(humanoid.S[:, :6], 0)
    np.testing.assert_array_equal(humanoid.S[:, 6:], np.eye(humanoid.k))
    tau = np.arange(humanoid.k, dtype=float)
    full = humanoid.full_torque(tau)
    np.testing.assert_array_equal(full[:6], 0)
    np.testing.assert_array_equal(humanoid.S @ full, tau)
    assert not puma.floating and puma.k == puma.nv == 6
    np.testing.assert_array_equal(puma.S, np.eye(6))


def test_limits_are_read_from_the_description(load_robot):
    puma = load_robot("puma560", "probe")
    assert np.all(puma.limits.q_min < puma.limits.q_max)
    assert np.all(np.isfinite(puma.limits.v_max)) and np.all(puma.limits.v_max > 0)
    assert np.all(np.isfinite(puma.limits.tau_max)) and np.all(puma.limits.tau_max > 0)


@pytest.mark.parametrize(
    ("q_size", "v_size", "message"),
    [(1, None, r"q must have shape \(38,\), got \(1,\)"), (None, 3, r"v must have shape \(37,\), got \(3,\)")],
)
def test_wrong_sizes_raise_naming_the_argument(load_robot, q_size, v_size, message):
    robot = load_robot("humanoid")
    q = robot.neutral() if q_size is None else np.zeros(q_size)
    v = np.zeros(robot.nv) if v_size is None else np.zeros(v_size)
    with pytest.raises(ValueError, match=message):
        robot.update(q, v)


def test_non_finite_state_raises_naming_the_entries(load_robot):
    robot = load_robot("humanoid")
    v = np.zeros(robot.nv)
    v[7] = np.nan
    with pytest.raises(ValueError, match=r"v has non-finite entries at indices \[7\]"):
        robot.update(robot.neutral(), v)
    q = robot.neutral()
    q[10] = np.inf
    with pytest.raises(ValueError, match=r"q has non-finite entries at indices \[10\]"):
        robot.update(q, np.zeros(robot.nv))


def test_unknown_frame_lists_the_closest_names(load_robot):
    robot = load_robot("humanoid")
    with pytest.raises(KeyError, match=r"no frame 'l_sol'.*closest: \['l_sole'"):
        robot.frame_id("l_sol")


def test_reading_before_update_is_an_error():
    robot = robots.load("puma560")
    with pytest.raises(RuntimeError, match="call Robot.update"):
        _ = robot.A


def test_unknown_robot_and_tool_list_the_available_ones():
    with pytest.raises(KeyError, match=r"unknown robot 'humanoi'.*'humanoid'"):
        robots.load("humanoi")
    with pytest.raises(KeyError, match=r"unknown tool 'hammer'.*'probe', 'twobar'"):
        robots.load("puma560", tool="hammer")
