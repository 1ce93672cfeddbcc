"""tasks.force: the contact-force task's row, its law's inputs, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from tasks.contact import Contact
from tasks.force import ContactForceTask, DampedForceLaw

FLIP = np.diag([1.0, -1.0, -1.0])


class Recorder:
    """A law that records what it is given and returns a fixed command."""

    def __init__(self, command: float, with_velocity: bool):
        self.command, self.calls = command, []
        if with_velocity:
            self.step = self._step_with_velocity

    def step(self, f_desired, f_measured):
        self.calls.append((f_desired, f_measured, None))
        return self.command

    def _step_with_velocity(self, f_desired, f_measured, velocity=None):
        self.calls.append((f_desired, f_measured, velocity))
        return self.command


@pytest.mark.parametrize("with_velocity", [False, True])
def test_row_is_the_contact_normal_and_asks_for_minus_u(load_robot, random_state, with_velocity):
    robot = load_robot("puma560", "probe")
    q, v = random_state(robot)
    robot.update(q, v)
    contact = Contact("probe_tip", "point", stiffness=2000.0, rotation=FLIP)
    law = Recorder(3.0, with_velocity)
    task = ContactForceTask(contact, law, desired=12.0)
    task.measure(8.0)
    rows = task.rows(robot)
    np.testing.assert_allclose(rows.J, contact.jacobian(robot)[2:3])
    np.testing.assert_allclose(rows.desired, [-3.0])
    f_desired, f_measured, velocity = law.calls[-1]
    assert (f_desired, f_measured) == (12.0, 8.0)
    if with_velocity:
        assert velocity == pytest.approx(-(contact.jacobian(robot)[2] @ v))
    else:
        assert velocity is None


def test_force_task_needs_a_compliant_contact():
    with pytest.raises(ValueError, match="the contact must be compliant"):
        ContactForceTask(Contact("probe_tip", "point"), Recorder(0.0, False))


class _Output:
    def __init__(self, command):
        self.command = command


@pytest.mark.parametrize("with_velocity", [False, True])
def test_the_damped_law_subtracts_kd_times_the_velocity_and_passes_it_on(load_robot, random_state, with_velocity):
    """(2.19): f* = u − k_d ϑ, ϑ the velocity into the surface the force task measures."""
    robot = load_robot("puma560", "probe")
    q, v = random_state(robot)
    robot.update(q, v)
    contact = Contact("probe_tip", "point", stiffness=2000.0, rotation=FLIP)
    inner = Recorder(_Output(3.0), with_velocity)
    task = ContactForceTask(contact, DampedForceLaw(inner, damping=60.0), desired=12.0)
    task.measure(8.0)
    rows = task.rows(robot)
    velocity = -(contact.jacobian(robot)[2] @ v)
    assert task.output.command == pytest.approx(3.0 - 60.0 * velocity)
    np.testing.assert_allclose(rows.desired, [-(3.0 - 60.0 * velocity)])
    assert task.output.law.command == 3.0
    assert inner.calls[-1][2] == (pytest.approx(velocity) if with_velocity else None)
