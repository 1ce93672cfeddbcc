"""The task protocol: a task reads a robot and returns its rows (J, J̇q̇, f*).

A task of dimension m asks for the operational-space acceleration ẍ = J q̈ + J̇q̇ to equal its
desired acceleration f* (the thesis's unit-mass command, (2.4) with Λ factored out), which its
own feedback law computes from the robot's state and the task's references. References are
plain attributes, settable every tick.

Tasks compose into a priority stack with two operators (OpenSoT's "math of tasks"):
``a + b`` puts tasks on one level (their rows stacked, each weighted by its ``weight``), and
``a / b`` puts ``a`` strictly above ``b``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from robots import Robot
    from tasks.stack import Hierarchy, Level


@dataclass(frozen=True)
class TaskRows:
    """One task's rows at this tick: ``J`` (m, nv), ``drift`` J̇q̇ (m,), ``desired`` f* (m,).

    ``force`` maps a rigid contact's name to the rows' matrix (m, contact.dim) on that contact's
    force f_c (contact frame, on the environment, (5.2)): the task then asks for
    J q̈ + J̇q̇ + Σ F_c f_c = f*. Motion tasks have none; a contact-force task
    (``tasks.internal_force``) has J = 0.
    """

    name: str
    J: np.ndarray
    drift: np.ndarray
    desired: np.ndarray
    force: Mapping[str, np.ndarray] = field(default_factory=dict)

    @property
    def dim(self) -> int:
        return self.J.shape[0]

    def residual(self, qdd: np.ndarray, forces: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        """J q̈ + J̇q̇ + Σ F_c f_c − f* (m,): zero when the task is met (``forces`` by contact name,
        needed when the task has force rows)."""
        value = self.J @ qdd + self.drift - self.desired
        if self.force:
            if forces is None or set(self.force) - set(forces):
                raise ValueError(f"task {self.name!r} acts on the forces of {sorted(self.force)}: give them in forces")
            value = value + sum(F @ forces[name] for name, F in self.force.items())
        return value


class Task:
    """Base class of tasks. Subclasses implement :meth:`rows` and :meth:`validate`."""

    name: str
    weight: float = 1.0

    def rows(self, robot: Robot) -> TaskRows:
        """The rows at the robot's current (updated) state."""
        raise NotImplementedError

    def validate(self, robot: Robot) -> None:
        """Raise a clear error if the task cannot apply to ``robot`` (unknown frame, joint...)."""
        raise NotImplementedError

    def __add__(self, other: Task | Level) -> Level:
        from tasks.stack import Level

        return Level([self]) + other

    def __truediv__(self, other: Task | Level | Hierarchy) -> Hierarchy:
        from tasks.stack import Level

        return Level([self]) / other


def rotate_rows(R: np.ndarray, rows: tuple[int, ...] | list[int]) -> np.ndarray:
    """Σ blockdiag(Rᵀ, Rᵀ): the selected ``rows`` (of x, y, z, rx, ry, rz) of a 6D quantity
    expressed in the frame of rotation ``R`` (3×3), as a (len(rows), 6) matrix."""
    blocks = np.zeros((6, 6))
    blocks[:3, :3] = blocks[3:, 3:] = R.T
    return blocks[np.asarray(rows, dtype=np.intp)]


def require(condition: bool, name: str, value: object, allowed: str) -> None:
    """Raise ``ValueError`` naming ``name``, its ``value`` and what is ``allowed`` unless ``condition``."""
    if not condition:
        raise ValueError(f"{name} = {value!r} is invalid: {allowed}")


def require_positive(name: str, value: float, unit: str, allow_zero: bool = False) -> None:
    """Require a finite ``value`` > 0 (≥ 0 with ``allow_zero``), in ``unit``."""
    bound = "≥ 0" if allow_zero else "> 0"
    ok = np.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    require(bool(ok), name, value, f"must be finite and {bound} {unit}".rstrip())


def check_gains(name: str, kp: float, kd: float) -> None:
    """Feedback gains must be finite and ≥ 0 (kp in 1/s², kd in 1/s)."""
    if not (np.isfinite(kp) and np.isfinite(kd) and kp >= 0 and kd >= 0):
        raise ValueError(f"task {name!r}: gains must be finite and ≥ 0, got kp={kp}, kd={kd}")


def check_weight(name: str, weight: float) -> None:
    """A weight within a level must be finite and > 0."""
    if not (np.isfinite(weight) and weight > 0):
        raise ValueError(f"task {name!r}: weight must be finite and > 0, got {weight}")
