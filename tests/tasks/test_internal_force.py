"""InternalForceTask: its rows against the moments and tension computed from forces directly, and
its bad input."""

from __future__ import annotations

import numpy as np
import pytest

from tasks.contact import Contact
from tasks.internal_force import InternalForceTask, LineMomentTask
from wbc.stacks import feet


def _world_wrench(robot, contact, f):
    """Force and moment (world axes) of a contact's force vector f (contact frame, its rows)."""
    full = np.zeros(6)
    full[[0, 1, 2, 3, 5] if contact.kind == "line" else slice(None)] = f
    R = contact.orientation(robot)
    return R @ full[:3], R @ full[3:]


@pytest.mark.parametrize("kind", ["plane", "line"])
def test_rows_are_the_moments_about_the_stance_axes_and_the_tension(load_robot, rng, kind):
    robot = load_robot("humanoid")
    q = robot.configuration("stand").copy()
    q[7:] += rng.normal(0.0, 0.05, robot.nq - 7)  # feet neither level nor parallel
    robot.update(q, np.zeros(robot.nv))
    size = (0.2, 0.09) if kind == "plane" else (0.0, 0.09)
    a, b = (Contact(f, kind, size=size) for f in ("l_sole", "r_sole"))
    task = InternalForceTask(a, b)
    rows = task.rows(robot)
    fa, fb = rng.normal(0.0, 50.0, a.dim), rng.normal(0.0, 50.0, b.dim)
    (Fa, Ma), (Fb, Mb) = _world_wrench(robot, a, fa), _world_wrench(robot, b, fb)
    across, normal, joining = task.axes(robot)
    pa, pb = (robot.frame_placement(c.frame).translation for c in (a, b))
    assert abs(joining @ (pb - pa) - np.linalg.norm(pb - pa)) < 1e-12
    assert abs(across @ (pb - pa)) < 1e-12 and abs(across @ normal) < 1e-12
    expected = [Ma @ across, Ma @ normal, Mb @ across, Mb @ normal, 0.5 * (Fa - Fb) @ joining]
    value = rows.residual(np.zeros(robot.nv), {a.name: fa, b.name: fb})
    np.testing.assert_allclose(value, expected, atol=1e-10)
    np.testing.assert_array_equal(rows.J, 0.0)


def test_bad_input_is_refused(load_robot):
    left, right = feet()
    with pytest.raises(ValueError, match="rigid line or plane"):
        InternalForceTask(Contact("l_sole", "point"), right)
    with pytest.raises(ValueError, match="rigid line or plane"):
        InternalForceTask(left, Contact("r_sole", "plane", size=(0.2, 0.1), stiffness=1e4))
    with pytest.raises(ValueError, match="twice"):
        InternalForceTask(left, left)
    with pytest.raises(ValueError, match="5 finite"):
        InternalForceTask(left, right, target=np.zeros(4))
    with pytest.raises(ValueError, match="weight"):
        InternalForceTask(left, right, weight=0.0)
    task = InternalForceTask(left, right)
    with pytest.raises(ValueError, match="give them in forces"):
        task.rows(load_robot("humanoid")).residual(np.zeros(load_robot("humanoid").nv))


def test_line_moment_rows_are_the_line_contact_moments(load_robot):
    robot = load_robot("humanoid")
    sole = Contact("l_sole", "line", size=(0.0, 0.04))
    rows = LineMomentTask(sole).rows(robot)
    f = np.array([10.0, 20.0, -300.0, 4.0, -3.0])  # F_x, F_y, F_z, M_x, M_z on the line
    np.testing.assert_allclose(rows.force[sole.name] @ f, [4.0, -3.0])
    assert rows.J.shape == (2, robot.nv) and not rows.J.any() and not rows.desired.any()


@pytest.mark.parametrize(
    "contact, weight, match",
    [
        (Contact("l_sole", "plane", size=(0.2, 0.1)), 1.0, "rigid line contact, got a plane"),
        (Contact("l_sole", "line", size=(0.0, 0.04), stiffness=1e4), 1.0, "got a compliant line"),
        (Contact("l_sole", "line", size=(0.0, 0.04)), 0.0, "weight must be finite and > 0"),
    ],
)
def test_line_moment_bad_input_is_refused(contact, weight, match):
    with pytest.raises(ValueError, match=match):
        LineMomentTask(contact, weight=weight)

