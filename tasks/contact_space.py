"""Contact spaces of several contacted links, and force control in them (Park 2006, Ch. 4.1–4.2).

Each contacted link ``l`` has a control point and ``r`` point contacts on it. Its contact normal
space N_c^l (6 × r, (4.2)–(4.3)) maps the contact forces f_c^l to the wrench they make at the
control point; the operational-space coordinates of Ch. 4.1.1 are the displacements along all
contact normals, with the Jacobian J_c = [N_c^{lT} J^l ; …] (4.4)–(4.5) and the velocity ϑ_c.

Sign conventions (those of (4.6) and (4.17)): a contact's normal n_i points *into* the
environment, the direction in which the robot presses, so ϑ_{c,i} > 0 is pressing, f_{c,i} > 0
is the force the robot applies ON the environment, ḟ_{c,i} = k_{s,i} ϑ_{c,i}, and
A q̈ + b + g + J_cᵀ f_c = Γ. A :class:`~tasks.contact.Contact` gives each point (its ``frame``'s
origin) and its normal (minus its contact frame's z, which points from the environment into the
robot).

:class:`ContactSpaceForceTask` is a task whose rows are J_c: one force law per contact drives
ϑ̇_{c,i} = f*_{c,i} (4.16), the unit-mass command of (4.14) — put it on a level above the motion
tasks and the back-ends control motion in its null space, (4.18)–(4.26).
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from tasks.base import Task, TaskRows, check_weight
from tasks.contact import Contact

if TYPE_CHECKING:
    from robots import Robot
    from tasks.force import ForceLaw

__all__ = ["ContactSpace", "ContactSpaceForceTask", "LinkContacts", "contact_normal_space"]


def contact_normal_space(normals: np.ndarray, lever_arms: np.ndarray) -> np.ndarray:
    """Contact normal space N_c^l of one link (4.2)–(4.3).

    Column i is (n_i ; n_i × l_i): the wrench at the control point of a unit normal force at
    contact i. (4.3) prints ``n_1 × l_2`` in the second column; the consistent ``n_2 × l_2`` is
    used (the columns are then the wrenches (4.2) says they are).

    Args:
        normals: (r, 3) unit contact normals n_i.
        lever_arms: (r, 3) vectors l_i from contact point i to the control point (m), in the
            same frame as the normals.

    Returns:
        (6, r) N_c^l (dimensionless linear rows, metres in the angular rows).
    """
    normals = np.atleast_2d(np.asarray(normals, dtype=float))
    lever_arms = np.atleast_2d(np.asarray(lever_arms, dtype=float))
    return np.vstack([normals.T, np.cross(normals, lever_arms).T])


@dataclass(frozen=True)
class LinkContacts:
    """The point contacts of one link and its control point (a frame on the same link)."""

    control_frame: str
    contacts: tuple[Contact, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "contacts", tuple(self.contacts))
        if not self.contacts:
            raise ValueError(f"link with control point {self.control_frame!r}: give at least one contact")
        for contact in self.contacts:
            if contact.kind != "point":
                raise ValueError(f"contact {contact.name!r}: a contact space takes point contacts, got {contact.kind!r}")


class ContactSpace:
    """The contact normal spaces of several links and their stacked Jacobian (4.1)–(4.5)."""

    def __init__(self, links: Sequence[LinkContacts]):
        self.links = list(links)
        if not self.links:
            raise ValueError("a contact space needs at least one contacted link")
        self.contacts = [c for link in self.links for c in link.contacts]
        names = [c.name for c in self.contacts]
        if len(set(names)) != len(names):
            raise ValueError(f"contact space: contact names must be unique, got {names}")

    @property
    def dim(self) -> int:
        """Σ r_l, the number of contact-force coordinates."""
        return len(self.contacts)

    def validate(self, robot: Robot) -> None:
        for link in self.links:
            robot.frame_id(link.control_frame)
            for contact in link.contacts:
                contact.validate(robot)
                if robot.model.frames[robot.frame_id(contact.frame)].parentJoint != (
                    robot.model.frames[robot.frame_id(link.control_frame)].parentJoint
                ):
                    raise ValueError(
                        f"contact {contact.name!r}: its frame {contact.frame!r} is not on the link of the "
                        f"control point {link.control_frame!r}"
                    )

    @staticmethod
    def normal(robot: Robot, contact: Contact) -> np.ndarray:
        """n_i (3,), world: the direction the robot presses in (minus the contact frame's z)."""
        return -contact.orientation(robot)[:, 2]

    def normal_spaces(self, robot: Robot) -> list[np.ndarray]:
        """N_c^l (6, r_l) of each link, world-aligned at its control point (4.3)."""
        spaces = []
        for link in self.links:
            origin = robot.frame_placement(link.control_frame).translation
            normals = np.array([self.normal(robot, c) for c in link.contacts])
            arms = np.array([origin - robot.frame_placement(c.frame).translation for c in link.contacts])
            spaces.append(contact_normal_space(normals, arms))
        return spaces

    def jacobian(self, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
        """``(J_c, J̇_c q̇)`` (4.4)–(4.5) at the robot's current state, (Σ r_l, nv) and (Σ r_l,).

        The drift is that of the contact points as points of their link, the normals held: with
        ω the link's angular velocity and l_i the lever arm, n_iᵀ (a_cp + ω × (ω × (−l_i))) plus
        the angular drift's moment; the spring law (4.17) needs exactly this, ϑ̇_{c,i} = n_iᵀ p̈_i.
        """
        spaces = self.normal_spaces(robot)
        J_list, drifts = [], []
        for link, Nc in zip(self.links, spaces):
            J_list.append(robot.frame_jacobian(link.control_frame))
            drift = robot.frame_drift(link.control_frame)
            omega = robot.frame_velocity(link.control_frame)[3:]
            origin = robot.frame_placement(link.control_frame).translation
            centripetal = []
            for contact in link.contacts:
                offset = robot.frame_placement(contact.frame).translation - origin
                centripetal.append(self.normal(robot, contact) @ np.cross(omega, np.cross(omega, offset)))
            drifts.append(Nc.T @ drift + np.array(centripetal))
        return np.vstack([Nc.T @ J for Nc, J in zip(spaces, J_list)]), np.concatenate(drifts)

    def velocity(self, robot: Robot) -> np.ndarray:
        """ϑ_c = J_c q̇ (Σ r_l,), m/s, positive when pressing."""
        return self.jacobian(robot)[0] @ robot.v


class ContactSpaceForceTask(Task):
    """The contact forces of a :class:`ContactSpace`, each driven by its own law (4.14)–(4.17).

    ``laws`` maps each contact's name to a force law (``step(f_desired, f_measured)``, returning
    the command u in m/s² or an output carrying it; a law whose ``step`` takes ``velocity`` gets
    ϑ_{c,i}, m/s). ``desired`` maps contact names to desired forces (N, pressing positive), set
    every tick as needed. The controller calls :meth:`read` with its sensed forces before the rows
    are built. The rows ask for ϑ̇_{c,i} = u_i: a decoupled unit mass per contact (4.16).

    ``compensate`` says which normal force the dynamics take as known, the f̂_c of (4.14):
    ``"measured"`` (the sensed one) or ``"estimate"`` (the law's own estimate, its output's
    ``force``, e.g. the AOB's Kalman estimate: a noisy sensor then stays out of the torques).
    """

    def __init__(
        self,
        space: ContactSpace,
        laws: Mapping[str, ForceLaw],
        desired: Mapping[str, float] | None = None,
        weight: float = 1.0,
        name: str = "contact-space-force",
        compensate: str = "measured",
    ):
        if compensate not in ("measured", "estimate"):
            raise ValueError(f"{name}: compensate = {compensate!r} is invalid: use 'measured' or 'estimate'")
        self.compensate = compensate
        names = [c.name for c in space.contacts]
        if sorted(laws) != sorted(names):
            raise ValueError(f"{name}: give one force law per contact {names}, got {sorted(laws)}")
        for contact in space.contacts:
            if contact.rigid:
                raise ValueError(f"{name}: contact {contact.name!r} must be compliant (give it a stiffness)")
        check_weight(name, weight)
        self.space, self.name, self.weight = space, name, weight
        self.laws = dict(laws)
        self.desired = {n: 0.0 for n in names} | dict(desired or {})
        self.measured = {n: float("nan") for n in names}
        self.outputs: dict[str, Any] = {}
        self._takes_velocity = {n: "velocity" in inspect.signature(law.step).parameters for n, law in self.laws.items()}

    def read(self, sensed: Mapping[str, np.ndarray]) -> None:
        """Take each contact's measured normal force from ``sensed`` (contact name → force on the
        environment in the contact frame, as the controller's ``sensed``); NaN when missing."""
        for contact in self.space.contacts:
            force = sensed.get(contact.name)
            self.measured[contact.name] = float("nan") if force is None else -float(force[contact.normal_row()])

    def validate(self, robot: Robot) -> None:
        self.space.validate(robot)

    def rows(self, robot: Robot) -> TaskRows:
        J, drift = self.space.jacobian(robot)
        velocity = J @ robot.v
        command = np.empty(self.space.dim)
        for i, contact in enumerate(self.space.contacts):
            name = contact.name
            law = self.laws[name]
            if self._takes_velocity[name]:
                out = law.step(self.desired[name], self.measured[name], velocity=float(velocity[i]))
            else:
                out = law.step(self.desired[name], self.measured[name])
            self.outputs[name] = out
            command[i] = float(getattr(out, "command", out))
        return TaskRows(self.name, J, drift, command)

    def compensated_forces(self) -> dict[str, float]:
        """Normal forces (N, pressing positive) the dynamics should take instead of the measured
        ones: the laws' estimates from the last :meth:`rows` with ``compensate="estimate"``, else none."""
        if self.compensate == "measured" or not self.outputs:
            return {}
        estimates = {}
        for name, out in self.outputs.items():
            estimate = getattr(out, "force", getattr(getattr(out, "law", None), "force", None))
            if estimate is None:
                raise ValueError(f"{self.name}: the law of {name!r} gives no force estimate; use compensate='measured'")
            estimates[name] = float(estimate)
        return estimates
