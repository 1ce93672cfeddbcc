"""Tasks on the rigid contacts' forces: the internal forces of a two-contact stance (Ch. 5.4.1).

Standing on two plane contacts constrains 12 directions against the free-flyer's 6, so 6 of the
12 contact-force components can be set without disturbing the motion (5.4.1). The thesis uses
that space for a 4-DOF condition resembling natural bipedal standing: on each foot the moments
are zero except the one about the axis joining the two feet's centres (each foot's centre of
pressure on that axis, neither foot twisting; balance forward and backward keeps the moment about
the axis). :class:`InternalForceTask` is that condition, plus a fifth row, no tension along the
joining axis (the feet neither squeeze nor spread the ground), as a task of a stack.

Its rows act on the contact forces only (J = 0). Where it sits in the hierarchy decides what it
yields to: below the CoM it takes no balance authority from it; above the orientations and the
posture it keeps them from spending the stance's internal forces, which they would otherwise
drive to the vertices of the friction and CoP polytope (measured: ``wbc demo stand --push 100``
without it stepped the commanded torques by 312 N·m between two ticks, the feet's lateral forces
jumping between ±196 N, the friction limits). The sixth internal direction, how the moment about
the axis is shared between the feet, is left to the levels below.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from tasks.base import Task, TaskRows, check_weight
from tasks.contact import ROWS, Contact

if TYPE_CHECKING:
    from robots import Robot

DIM = 5
"""Rows of :class:`InternalForceTask`."""


class InternalForceTask(Task):
    """The internal forces of the stance on contacts ``a`` and ``b`` driven to ``target`` (5,):
    a's moment about the horizontal axis perpendicular to the line joining the contacts' origins
    and about their mean normal, the same two of b (N·m), and the tension ½ (f_a − f_b) · ê along
    the unit vector ê from a to b (N), in that order; default all zero (5.4.1).

    Forces and moments are those the robot applies on the environment at each contact frame's
    origin (the sign of (5.2)). Both contacts must be rigid line or plane contacts (a point
    contact carries no moment) and held by the stack whenever the task is in it.
    """

    def __init__(self, a: Contact, b: Contact, target: np.ndarray | None = None, weight: float = 1.0, name: str = "internal forces"):
        for contact in (a, b):
            if contact.kind == "point" or not contact.rigid:
                kind = "compliant" if not contact.rigid else contact.kind
                raise ValueError(f"task {name!r}: contact {contact.name!r} must be a rigid line or plane contact, got a {kind} one")
        if a.name == b.name:
            raise ValueError(f"task {name!r}: needs two different contacts, got {a.name!r} twice")
        self.a, self.b = a, b
        self.target = np.zeros(DIM) if target is None else np.asarray(target, dtype=float)
        if self.target.shape != (DIM,) or not np.all(np.isfinite(self.target)):
            raise ValueError(f"task {name!r}: target must be {DIM} finite values (N·m, N), got {target!r}")
        check_weight(name, weight)
        self.weight = weight
        self.name = name

    def validate(self, robot: Robot) -> None:
        self.a.validate(robot)
        self.b.validate(robot)

    def axes(self, robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World unit vectors (3,): the horizontal perpendicular to the line joining the contacts,
        their mean normal, and the joining direction ê from a to b."""
        return self._axes(robot, self.a.orientation(robot), self.b.orientation(robot))

    def _axes(self, robot: Robot, Ra: np.ndarray, Rb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        normal = Ra[:, 2] + Rb[:, 2]
        joining = robot.frame_placement(self.b.frame).translation - robot.frame_placement(self.a.frame).translation
        across = np.cross(normal, joining)
        if np.linalg.norm(normal) < 1e-6 or np.linalg.norm(across) < 1e-6 * np.linalg.norm(normal):
            raise ValueError(
                f"task {self.name!r}: at this q the contacts {self.a.name!r} and {self.b.name!r} have opposite normals "
                "or lie on one normal line; the stance has no axis"
            )
        normal /= np.linalg.norm(normal)
        return across / np.linalg.norm(across), normal, joining / np.linalg.norm(joining)

    def rows(self, robot: Robot) -> TaskRows:
        rotations = (self.a.orientation(robot), self.b.orientation(robot))
        across, normal, joining = self._axes(robot, *rotations)
        force = {}
        for k, (contact, R, half) in enumerate(((self.a, rotations[0], 0.5), (self.b, rotations[1], -0.5))):
            Rt = R.T  # a world vector v's component along e is (Rᵀe)·v_local
            block = np.zeros((DIM, 6))
            block[2 * k, 3:] = Rt @ across
            block[2 * k + 1, 3:] = Rt @ normal
            block[4, :3] = half * (Rt @ joining)
            force[contact.name] = block[:, list(ROWS[contact.kind])]
        return TaskRows(self.name, np.zeros((DIM, robot.nv)), np.zeros(DIM), self.target.copy(), force)


class LineMomentTask(Task):
    """A line contact's two moments driven to zero (Ch. 5.4.1's moment condition on a line): M_x,
    about the axis across the line (its centre of pressure in the middle of the line), and M_z,
    about its normal (no twist). Its rows act on the contact's force only (J = 0): below the
    motion levels that keep the contact's own balance it spends only internal forces. A foot
    across a ladder's rung is such a contact (``wbc.behaviours.climb``)."""

    def __init__(self, contact: Contact, weight: float = 1.0, name: str | None = None):
        if contact.kind != "line" or not contact.rigid:
            kind = contact.kind if contact.rigid else f"compliant {contact.kind}"
            raise ValueError(f"LineMomentTask: contact {contact.name!r} must be a rigid line contact, got a {kind} contact")
        self.name = name or f"{contact.name} moments"
        check_weight(self.name, weight)
        self.contact, self.weight = contact, float(weight)
        axes = ROWS["line"]
        self._force = np.zeros((2, contact.dim))
        self._force[0, axes.index(3)] = self._force[1, axes.index(5)] = 1.0  # M_x, M_z among the line's rows

    def validate(self, robot: Robot) -> None:
        self.contact.validate(robot)

    def rows(self, robot: Robot) -> TaskRows:
        """Rows 0 · q̈ + [M_x, M_z] of f_c = 0 (N·m)."""
        return TaskRows(self.name, np.zeros((2, robot.nv)), np.zeros(2), np.zeros(2), {self.contact.name: self._force.copy()})
