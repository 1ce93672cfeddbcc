"""Contact spaces of several links (Ch. 4.1): the normal space, the stacked Jacobian, the force task."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tasks.aob import AOBController, AOBDesign
from tasks.contact import Contact
from tasks.contact_space import ContactSpace, ContactSpaceForceTask, LinkContacts, contact_normal_space
from tasks.force import ContactForceTask, DampedForceLaw
from tasks.motion import FrameTask
from tasks.stack import Stack
from wbc import formulation
from wbc.experiments.multicontact import CONTACTS

WALL = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
"""A vertical surface facing −x (contact frame z = −x, from the surface into the robot)."""


def test_normal_space_of_a_hand_computed_two_point_contact() -> None:
    """Fig. 4.1: a link touching a table (normal −z) at l₁ = (0.1, 0, 0.2) from the control point's
    view and a wall (normal +x) at l₂ = (0, 0.05, 0.3): columns (n; n × l), worked by hand."""
    normals = [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]
    arms = [[0.1, 0.0, 0.2], [0.0, 0.05, 0.3]]
    expected = np.array(
        [
            [0.0, 1.0],
            [0.0, 0.0],
            [-1.0, 0.0],
            # (0,0,−1) × (0.1,0,0.2) = (0·0.2 − (−1)·0, (−1)·0.1 − 0·0.2, 0) = (0, −0.1, 0)
            # (1,0,0) × (0,0.05,0.3) = (0·0.3 − 0·0.05, 0·0 − 1·0.3, 1·0.05 − 0) = (0, −0.3, 0.05)
            [0.0, 0.0],
            [-0.1, -0.3],
            [0.0, 0.05],
        ]
    )
    np.testing.assert_allclose(contact_normal_space(normals, arms), expected, atol=1e-15)


def _twobar(load_robot, seed: int = 0):
    robot = load_robot("puma560", "twobar")
    rng = np.random.default_rng(seed)
    q = robot.configuration("twobar_contact") + 0.05 * rng.standard_normal(robot.nq)
    v = rng.standard_normal(robot.nv)
    robot.update(q, v)
    contacts = {
        name: Contact(spec.site, "point", stiffness=5000.0, surface=spec.surface, name=name) for name, spec in CONTACTS.items()
    }
    space = ContactSpace(
        [
            LinkContacts("link3_contact", (contacts["link3"],)),
            LinkContacts("wrist_center", (contacts["table"], contacts["board"])),
        ]
    )
    return robot, space, contacts


def test_contact_space_jacobian_is_that_of_the_contact_points_along_their_normals(load_robot) -> None:
    """Ch. 4.1.1's alternative: the contact points' velocities along their normals give the same J_c,
    and its drift is the normal component of the points' classical acceleration at q̈ = 0."""
    robot, space, contacts = _twobar(load_robot)
    Jc, drift = space.jacobian(robot)
    model, data = robot.model, robot.model.createData()
    pin.forwardKinematics(model, data, robot.q, robot.v, np.zeros(robot.nv))
    pin.updateFramePlacements(model, data)
    frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for i, contact in enumerate(space.contacts):
        fid = model.getFrameId(contact.frame)
        n = -contact.surface[:, 2]
        J = pin.computeFrameJacobian(model, data, robot.q, fid, frame)[:3]
        np.testing.assert_allclose(Jc[i], n @ J, atol=1e-12)
        acc = pin.getFrameClassicalAcceleration(model, data, fid, frame).linear
        assert drift[i] == pytest.approx(n @ acc, abs=1e-10)
    assert space.velocity(robot) == pytest.approx(Jc @ robot.v)


def test_contact_space_rows_equal_one_force_task_per_contact(load_robot) -> None:
    """Stacking one :class:`ContactForceTask` per contact gives the same rows (J and drift)."""
    robot, space, contacts = _twobar(load_robot, seed=1)
    task = ContactSpaceForceTask(space, {name: _Constant(0.5 * i) for i, name in enumerate(contacts)})
    rows = task.rows(robot)
    for i, contact in enumerate(space.contacts):
        single = ContactForceTask(contact, _Constant(0.5 * i)).rows(robot)
        np.testing.assert_allclose(rows.J[i], -single.J[0], atol=1e-12)
        assert rows.drift[i] == pytest.approx(-single.drift[0], abs=1e-10)
        assert rows.desired[i] == pytest.approx(-single.desired[0])


class _Constant:
    """A force law commanding a constant ``u`` (m/s²), recording what it was given."""

    def __init__(self, u: float):
        self.u, self.calls = u, []

    def step(self, f_desired: float, f_measured: float, velocity: float = 0.0) -> float:
        self.calls.append((f_desired, f_measured, velocity))
        return self.u


def test_force_task_reads_the_sensed_forces_and_feeds_its_laws(load_robot) -> None:
    robot, space, contacts = _twobar(load_robot, seed=2)
    laws = {name: _Constant(1.0) for name in contacts}
    task = ContactSpaceForceTask(space, laws, desired={"table": 12.0})
    task.read({"table": np.array([0.3, 0.1, -9.0]), "board": np.array([0.0, 0.0, -4.0])})
    assert task.measured["table"] == 9.0 and task.measured["board"] == 4.0 and np.isnan(task.measured["link3"])
    rows = task.rows(robot)
    velocity = space.velocity(robot)
    for i, contact in enumerate(space.contacts):
        f_desired, f_measured, v = laws[contact.name].calls[-1]
        assert f_desired == (12.0 if contact.name == "table" else 0.0)
        assert v == pytest.approx(velocity[i])
    np.testing.assert_array_equal(rows.desired, np.ones(3))


def test_estimated_compensation_puts_the_aob_estimate_in_the_dynamics(load_robot) -> None:
    """``compensate="estimate"``: b takes J_cᵀ f̂_c with the AOB's estimate, not the noisy reading."""
    robot, space, contacts = _twobar(load_robot, seed=3)
    design = AOBDesign(stiffness=5000.0, damping=60.0, time_constant=0.02)
    motion = FrameTask("wrist_center", axes=("y",))
    sensed = {name: np.array([0.0, 0.0, -30.0]) for name in contacts}
    b = {}
    for mode in ("measured", "estimate"):
        laws = {name: DampedForceLaw(AOBController(design, f0=10.0), 60.0) for name in contacts}
        task = ContactSpaceForceTask(space, laws, desired=dict.fromkeys(contacts, 10.0), compensate=mode)
        stack = Stack(task / motion, contacts=list(contacts.values()))
        b[mode] = formulation.build(robot, stack, sensed).b
        estimates = task.compensated_forces()
    assert set(estimates) == set(contacts) and all(10.0 < f < 30.0 for f in estimates.values())
    Jc, _ = space.jacobian(robot)
    f_hat = np.array([estimates[c.name] for c in space.contacts])
    np.testing.assert_allclose(b["estimate"] - b["measured"], Jc.T @ (f_hat - 30.0), atol=1e-9)


def test_bad_contact_spaces_and_tasks_are_named(load_robot) -> None:
    robot, space, contacts = _twobar(load_robot)
    with pytest.raises(ValueError, match="point contacts"):
        LinkContacts("wrist_center", (Contact("bar_table_centre", "plane", size=(0.1, 0.1), stiffness=1.0),))
    with pytest.raises(ValueError, match="at least one contact"):
        LinkContacts("wrist_center", ())
    with pytest.raises(ValueError, match="not on the link"):
        ContactSpace([LinkContacts("link3_contact", (contacts["table"],))]).validate(robot)
    with pytest.raises(ValueError, match="one force law per contact"):
        ContactSpaceForceTask(space, {"table": _Constant(0.0)})
    with pytest.raises(ValueError, match="compliant"):
        rigid = ContactSpace([LinkContacts("wrist_center", (Contact("bar_table_centre", "point", surface=WALL),))])
        ContactSpaceForceTask(rigid, {"contact:bar_table_centre": _Constant(0.0)})
    with pytest.raises(ValueError, match="compensate"):
        ContactSpaceForceTask(space, {name: _Constant(0.0) for name in contacts}, compensate="filtered")
    task = ContactSpaceForceTask(space, {name: _Constant(0.0) for name in contacts}, compensate="estimate")
    task.rows(robot)
    with pytest.raises(ValueError, match="no force estimate"):
        task.compensated_forces()
