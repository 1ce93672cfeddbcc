"""tasks.contact: Jacobian rows and the contact conditions of Fig. 5.4."""

from __future__ import annotations

import numpy as np
import pytest

from tasks.contact import Contact, surface_rotation


def _allowed(contact: Contact, force: np.ndarray) -> bool:
    C, d, _ = contact.inequalities()
    return bool(np.all(C @ force <= d + 1e-12))


def test_rows_are_normalised_and_named():
    contact = Contact("l_sole", "plane", mu=0.7, size=(0.2, 0.1), facets=6)
    C, d, names = contact.inequalities()
    np.testing.assert_allclose(np.linalg.norm(C, axis=1), 1.0)
    assert len(names) == C.shape[0] == d.size == 2 + 6 + 6
    assert {"f_min", "f_max", "friction0", "cop_x+", "cop_y-", "yaw+"} <= set(names)


@pytest.mark.parametrize("facets", [4, 8])
def test_friction_pyramid_is_inscribed_in_the_cone(facets):
    contact = Contact("l_sole", "point", mu=0.5, facets=facets)
    fz = -100.0  # pressing: the force on the environment points down the normal
    inner = 0.5 * 100.0 * np.cos(np.pi / facets)
    for angle in np.linspace(0, 2 * np.pi, 37):
        direction = np.array([np.cos(angle), np.sin(angle)])
        assert _allowed(contact, np.array([*(0.999 * inner * direction), fz]))
        assert not _allowed(contact, np.array([*(1.001 * 50.0 * direction), fz]))


def test_unilateral_and_bounds():
    contact = Contact("l_sole", "point", f_min=5.0, f_max=200.0)
    assert _allowed(contact, np.array([0, 0, -100.0]))
    assert not _allowed(contact, np.array([0, 0, 10.0])), "pulling on the ground"
    assert not _allowed(contact, np.array([0, 0, -2.0])), "below f_min"
    assert not _allowed(contact, np.array([0, 0, -250.0])), "above f_max"
    contact.set_force_bounds(0.0, 0.0)
    assert not _allowed(contact, np.array([0, 0, -1.0]))


def test_centre_of_pressure_and_yaw_limits():
    contact = Contact("l_sole", "plane", mu=1.0, mu_moment=0.02, size=(0.2, 0.1))
    fz = -100.0
    ok = np.array([0, 0, fz, 0.99 * 100 * 0.05, 0.99 * 100 * 0.1, 0.99 * 2.0])
    assert _allowed(contact, ok)
    for axis, limit in ((3, 100 * 0.05), (4, 100 * 0.1), (5, 2.0)):
        bad = ok.copy()
        bad[axis] = 1.01 * limit
        assert not _allowed(contact, bad)
        bad[axis] = -1.01 * limit
        assert not _allowed(contact, bad)


def test_line_contact_leaves_the_moment_about_the_line_free():
    line = Contact("l_sole", "line", size=(0.0, 0.1))
    assert line.dim == 5
    assert _allowed(line, np.array([0, 0, -100.0, 4.9, 0.5]))
    assert not _allowed(line, np.array([0, 0, -100.0, 5.1, 0.5]))


def test_grasp_holds_in_every_direction():
    grasp = Contact("r_hand", "point", grasp=True, f_max=100.0)
    assert _allowed(grasp, np.array([30.0, -50.0, 80.0]))
    assert not _allowed(grasp, np.array([0.0, 0.0, 120.0]))


def test_jacobian_rows_are_the_contact_axes(load_robot, random_state):
    robot = load_robot("humanoid")
    q, v = random_state(robot)
    robot.update(q, v)
    flipped = Contact("r_hand", "point", rotation=np.diag([1.0, -1.0, -1.0]))
    R = robot.frame_placement("r_hand").rotation @ np.diag([1.0, -1.0, -1.0])
    np.testing.assert_allclose(flipped.jacobian(robot), R.T @ robot.frame_jacobian("r_hand")[:3], atol=1e-12)
    plane = Contact("l_sole", "plane", size=(0.25, 0.11))
    assert plane.jacobian(robot).shape == (6, robot.nv) and plane.drift(robot).shape == (6,)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"kind": "edge"}, "kind must be one of"),
        ({"kind": "plane"}, r"plane contact needs size \(l_x, l_y\) > 0"),
        ({"mu": -0.1}, "friction mu must be finite and ≥ 0"),
        ({"mu": float("nan")}, "friction mu must be finite and ≥ 0"),
        ({"facets": 2}, "needs ≥ 3 facets"),
        ({"f_min": 10.0, "f_max": 5.0}, "need 0 ≤ f_min ≤ f_max"),
        ({"stiffness": -3.0}, "stiffness must be > 0"),
        ({"rotation": np.diag([1.0, 1.0, -1.0])}, "rotation must be a 3×3 rotation"),
    ],
)
def test_bad_parameters_say_what_is_allowed(kwargs, message):
    args = {"kind": "point", **kwargs}
    with pytest.raises(ValueError, match=message):
        Contact("l_sole", **args)


def test_a_level_reference_turns_the_contact_flat_on_its_tilt_rows_only(load_robot, random_state):
    import pinocchio as pin

    robot = load_robot("humanoid")
    q, v = random_state(robot)
    robot.update(q, v)
    plane = Contact("l_sole", "plane", size=(0.25, 0.11))
    np.testing.assert_array_equal(plane.stabilisation(robot), np.zeros(6))
    R = robot.frame_placement("l_sole").rotation
    plane.level = R  # already there: only the damping of the tilt rate acts
    omega = R.T @ robot.frame_velocity("l_sole")[3:]
    kp, kd = plane.level_gains
    np.testing.assert_allclose(plane.stabilisation(robot), [0, 0, 0, -kd * omega[0], -kd * omega[1], 0], atol=1e-12)
    plane.level = R @ pin.exp3(np.array([0.02, -0.01, 0.3]))  # tilted and turned, in the contact axes
    expected = R.T @ pin.log3(plane.level @ R.T)
    got = plane.stabilisation(robot)
    np.testing.assert_allclose(got[3:5], kp * expected[:2] - kd * omega[:2], atol=1e-12)
    assert got[5] == 0.0 and np.all(got[:3] == 0.0)  # yaw and translation rows untouched
    line = Contact("l_sole", "line", size=(0.0, 0.11), level=plane.level)
    assert line.stabilisation(robot).shape == (5,) and line.stabilisation(robot)[4] == 0.0  # ry is free on a line
    for contact in (plane, line, Contact("r_sole", "plane", size=(0.25, 0.11))):  # the rows a controller holds, at once
        J, drift = contact.motion_rows(robot)
        np.testing.assert_array_equal(J, contact.jacobian(robot))
        np.testing.assert_array_equal(drift, contact.drift(robot) - contact.stabilisation(robot))


def test_a_contact_on_a_surface_keeps_the_surface_frame_however_the_robot_frame_turns(load_robot):
    robot = load_robot("humanoid")
    wall = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # normal −x, towards the robot
    on_wall = Contact("r_hand", "point", stiffness=1000.0, surface=wall)
    turning = Contact("r_hand", "point", stiffness=1000.0)
    for q in (robot.configuration("stand"), robot.configuration("window")):
        robot.update(q, np.zeros(robot.nv))
        np.testing.assert_allclose(on_wall.orientation(robot), wall)
        np.testing.assert_allclose(on_wall.jacobian(robot)[:3], wall.T @ robot.frame_jacobian("r_hand")[:3])
    assert not np.allclose(turning.orientation(robot), wall)
    with pytest.raises(ValueError, match="not both"):
        Contact("r_hand", "point", rotation=np.eye(3), surface=wall)
    with pytest.raises(ValueError, match="surface must be a 3×3 rotation"):
        Contact("r_hand", "point", surface=2 * np.eye(3))


def test_surface_rotation_puts_z_on_the_normal_and_x_on_the_tangent():
    wall = surface_rotation((-1.0, 0.0, 0.0))
    np.testing.assert_allclose(wall.T @ wall, np.eye(3), atol=1e-15)
    assert np.linalg.det(wall) == pytest.approx(1.0)
    np.testing.assert_allclose(wall[:, 2], [-1.0, 0.0, 0.0])
    np.testing.assert_allclose(wall[:, 0], [0.0, 0.0, 1.0])  # the default tangent: up the wall
    np.testing.assert_allclose(surface_rotation((0.0, 0.0, 2.0))[:, 0], [1.0, 0.0, 0.0])  # a floor: world x
    tilted = surface_rotation((0.0, 0.0, 1.0), (1.0, 0.0, 0.3))  # the tangent is made orthogonal to the normal
    np.testing.assert_allclose(tilted[:, 0], [1.0, 0.0, 0.0], atol=1e-15)
