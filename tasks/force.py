"""Contact-force tasks: control the normal force of a compliant contact through its acceleration.

On a contact of stiffness k_s the force follows the contact point, f = k_s δ, so the force's
second derivative is k_s times the acceleration along the normal (2.16–2.17): a force law that
produces a command u (the u of (2.24), in m/s²) is met by the motion task n̂ᵀ ẍ_c = u. The law is
pluggable (``ForceLaw``). Forces are magnitudes of the normal force the robot applies on the
environment, N (positive when pressing).
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from tasks.base import Task, TaskRows, check_weight
from tasks.contact import Contact

if TYPE_CHECKING:
    from robots import Robot


class ForceLaw(Protocol):
    """A force feedback law: ``step(f_desired, f_measured)`` returns the command along the normal
    (m/s², the u of (2.24)) or an output whose ``command`` it is — the Active Observer
    (:class:`tasks.aob.AOBController`) and the PI baseline (:class:`tasks.pid_force.PIDForceController`)."""

    def step(self, f_desired: float, f_measured: float) -> Any: ...


@dataclass(frozen=True)
class DampedOutput:
    """One step of :class:`DampedForceLaw`: ``command`` (with the damping, m/s²) and the law's own output."""

    command: float
    law: Any


class DampedForceLaw:
    """A force law plus the velocity damping of (2.19): ``f* = u − k_d ϑ``, ``damping`` k_d in 1/s.

    ``step`` takes ``velocity`` ϑ (the contact point's velocity into the surface, m/s; a
    :class:`ContactForceTask` passes it) and hands it on to a law whose own ``step`` takes it
    (the PI law's damping gain).
    """

    def __init__(self, law: ForceLaw, damping: float):
        self.law = law
        self.damping = float(damping)
        self._law_takes_velocity = "velocity" in inspect.signature(law.step).parameters

    def step(self, f_desired: float, f_measured: float, velocity: float = 0.0) -> DampedOutput:
        if self._law_takes_velocity:
            out = self.law.step(f_desired, f_measured, velocity=velocity)
        else:
            out = self.law.step(f_desired, f_measured)
        return DampedOutput(float(out.command) - self.damping * velocity, out)


class ContactForceTask(Task):
    """Normal force of a compliant ``contact``, driven by ``law`` towards ``desired`` (N).

    Call :meth:`measure` each tick with the sensed normal force before the rows are built (the
    controller does, from its ``sensed`` forces). Its row is the contact's normal direction:
    J = n̂ᵀ J_c, and it asks for ẍ_n = −u, since pressing harder (f grows) moves the contact point
    against the normal. A law whose ``step`` takes ``velocity`` (the PI law's damping, (2.19))
    receives the contact point's velocity into the surface, m/s. ``output`` keeps the law's last
    output (estimates, for the AOB).
    """

    def __init__(self, contact: Contact, law: ForceLaw, desired: float = 0.0, weight: float = 1.0, name: str | None = None):
        if contact.rigid:
            raise ValueError(f"force task on {contact.name!r}: the contact must be compliant (give it a stiffness)")
        self.contact, self.law = contact, law
        self.name = name or f"force:{contact.frame}"
        check_weight(self.name, weight)
        self.weight = weight
        self.desired = float(desired)
        self.measured = float("nan")
        self.output: Any = None
        self._takes_velocity = "velocity" in inspect.signature(law.step).parameters

    def measure(self, normal_force: float) -> None:
        """The sensed normal force on the environment, N (NaN if the sensor failed)."""
        self.measured = float(normal_force)

    def validate(self, robot: Robot) -> None:
        self.contact.validate(robot)

    def rows(self, robot: Robot) -> TaskRows:
        row = self.contact.normal_row()
        J = self.contact.jacobian(robot)[row : row + 1]
        if self._takes_velocity:  # the velocity damping of (2.19): ϑ, positive when pressing in
            self.output = self.law.step(self.desired, self.measured, velocity=-float(J[0] @ robot.v))
        else:
            self.output = self.law.step(self.desired, self.measured)
        u = float(getattr(self.output, "command", self.output))
        drift = self.contact.drift(robot)[row : row + 1]
        return TaskRows(self.name, J, drift, np.array([-u]))
