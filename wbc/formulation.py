"""One tick of a stack as data: the dynamics, contact rows and task rows both back-ends consume.

Built once per tick from an updated robot and a stack; a back-end reads it and never goes back to
the robot. Contact forces follow the thesis's sign (5.2): A q̈ + b + g + J_cᵀ f_c = Sᵀ Γᵏ, f_c on the
environment. Measured forces of compliant contacts enter b + g as known terms.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from robots import Robot
from tasks.base import TaskRows
from tasks.contact import Contact
from tasks.contact_space import ContactSpaceForceTask
from tasks.force import ContactForceTask
from tasks.stack import Stack


@dataclass(frozen=True)
class TickProblem:
    """The stack at one state.

    ``A`` (nv, nv), ``b``, ``g`` (nv,) — ``b`` includes J_ccᵀ f_measured of compliant contacts;
    ``Jc`` (m_c, nv) and ``Jc_drift`` (m_c,) stack the rigid contacts, whose slices in f_c are
    ``contact_slices``; ``levels`` holds each level's task rows, highest first.
    """

    robot: Robot
    A: np.ndarray
    b: np.ndarray
    g: np.ndarray
    S: np.ndarray
    Jc: np.ndarray
    Jc_drift: np.ndarray
    contacts: list[Contact]
    contact_slices: dict[str, slice]
    levels: list[list[TaskRows]]
    weights: list[np.ndarray]

    @property
    def nv(self) -> int:
        return self.A.shape[0]

    @property
    def nf(self) -> int:
        return self.Jc.shape[0]

    def level_matrix(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Level i stacked: (J, drift, f*), rows scaled by √weight."""
        rows = self.levels[i]
        w = np.sqrt(self.weights[i])
        if len(rows) == 1:
            return rows[0].J * w[:, None], rows[0].drift * w, rows[0].desired * w
        J = np.vstack([r.J for r in rows]) * w[:, None]
        return J, np.concatenate([r.drift for r in rows]) * w, np.concatenate([r.desired for r in rows]) * w

    def level_force_matrix(self, i: int) -> np.ndarray | None:
        """Level i's rows on the rigid contacts' forces f_c (m, nf), scaled by √weight as in
        :meth:`level_matrix`; None if no task of the level acts on a force. ``ValueError`` if a
        task acts on a contact the stack does not hold."""
        rows = self.levels[i]
        if not any(r.force for r in rows):
            return None
        F = np.zeros((sum(r.dim for r in rows), self.nf))
        start = 0
        for r in rows:
            unheld = sorted(set(r.force) - set(self.contact_slices))
            if unheld:
                raise ValueError(
                    f"task {r.name!r} acts on the forces of {unheld}, which the stack does not hold as rigid contacts "
                    f"(held: {sorted(self.contact_slices)})"
                )
            for name, block in r.force.items():
                F[start : start + r.dim, self.contact_slices[name]] = block
            start += r.dim
        return F * np.sqrt(self.weights[i])[:, None]

    @cached_property
    def torque_map(self) -> np.ndarray:
        """S [A  J_cᵀ] (k, nv + m_c): Γᵏ = torque_map · (q̈, f_c) + torque_offset (5.2). S = [0 I]
        (``Robot.S``) selects the actuated rows."""
        actuated = self.nv - self.S.shape[0]
        return np.hstack([self.A[actuated:], self.Jc.T[actuated:]])

    @cached_property
    def torque_offset(self) -> np.ndarray:
        """S (b + g) (k,), N·m or N."""
        return (self.b + self.g)[self.nv - self.S.shape[0] :]

    def torque(self, qdd: np.ndarray, f_c: np.ndarray) -> np.ndarray:
        """Γᵏ = S (A q̈ + b + g + J_cᵀ f_c) (5.2), (k,)."""
        return self.torque_map @ np.concatenate([qdd, f_c]) + self.torque_offset


def build(
    robot: Robot, stack: Stack, sensed: Mapping[str, np.ndarray] | None = None, joint_damping: bool = False
) -> TickProblem:
    """The tick problem of ``stack`` at the robot's current (updated) state.

    ``joint_damping`` adds the description's viscous joint damping D q̇ (``model.damping``,
    N·m·s/rad) to b, so that the torques compensate it as a drive's friction compensation does.

    ``sensed`` maps a compliant contact's name to its measured force (its ``dim`` components in
    the contact frame, on the environment); a force task on that contact reads its normal
    component (a contact-space force task, those of its contacts), and the force enters the
    dynamics as known, ``b += J_ccᵀ f``, its normal component replaced by the force law's estimate
    where a contact-space force task says so (``compensate="estimate"``, the f̂_c of (4.14)). A
    compliant contact without a measurement counts as unloaded.
    """
    sensed = dict(sensed or {})
    unknown = sorted(set(sensed) - {c.name for c in stack.contacts})
    if unknown:
        raise KeyError(f"sensed forces for unknown contacts {unknown}; contacts: {[c.name for c in stack.contacts]}")
    b = robot.b + robot.model.damping * robot.v if joint_damping else robot.b.copy()
    forces = {}
    for contact in stack.contacts:
        if contact.rigid or contact.name not in sensed:
            continue
        force = np.array(sensed[contact.name], dtype=float)
        if force.shape != (contact.dim,):
            raise ValueError(f"sensed force of {contact.name!r} must have {contact.dim} components, got {force.shape}")
        forces[contact.name] = (contact, force)
    for level in stack.levels:
        for task in level.tasks:
            if isinstance(task, ContactForceTask):
                measured = sensed.get(task.contact.name)
                task.measure(float("nan") if measured is None else -float(measured[task.contact.normal_row()]))
            elif isinstance(task, ContactSpaceForceTask):
                task.read(sensed)
    levels = [[task.rows(robot) for task in level.tasks] for level in stack.levels]
    for level in stack.levels:
        for task in level.tasks:
            if isinstance(task, ContactSpaceForceTask):
                for name, estimate in task.compensated_forces().items():
                    if name in forces and np.isfinite(estimate):
                        contact, force = forces[name]
                        force[contact.normal_row()] = -estimate
    for contact, force in forces.values():
        if np.all(np.isfinite(force)):
            b += contact.jacobian(robot).T @ force
    rigid = stack.rigid_contacts
    slices, start = {}, 0
    for c in rigid:
        slices[c.name] = slice(start, start + c.dim)
        start += c.dim
    motion = [c.motion_rows(robot) for c in rigid]
    Jc = np.vstack([J for J, _ in motion]) if rigid else np.zeros((0, robot.nv))
    drift = np.concatenate([d for _, d in motion]) if rigid else np.zeros(0)
    weights = [_row_weights(tuple((t.weight, r.dim) for t, r in zip(level.tasks, rows))) for rows, level in zip(levels, stack.levels)]
    return TickProblem(robot, robot.A, b, robot.g, robot.S, Jc, drift, rigid, slices, levels, weights)


@lru_cache(maxsize=1024)
def _row_weights(tasks: tuple[tuple[float, int], ...]) -> np.ndarray:
    """Each row's weight (read-only) on a level of tasks with these (weight, rows)."""
    weights = np.repeat([w for w, _ in tasks], [m for _, m in tasks]).astype(float)
    weights.flags.writeable = False
    return weights
