"""Level 0 of the cascade: the hard rows in x = (q̈, f_c).

Equalities A x = b: the unactuated rows of (5.2) (a floating base's 6 virtual joints carry no
torque, (5.29)) and J_c q̈ + J̇_c q̇ = 0 for the rigid contacts. Inequalities l ≤ C x ≤ u: every
contact's conditions (Fig. 5.4, ``tasks.contact``), the torque limits and the joint limits as q̈
bounds. The rows are built in their own units (N, N·m, rad/s²); the solver works on them
normalised over its scaled variables (:meth:`HardConstraints.unit_rows`), and a command is
checked on them normalised over x (:meth:`HardConstraints.check`), so that every tolerance means
the same thing on every row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tasks.stack import Stack
from wbc.formulation import TickProblem


@dataclass(frozen=True)
class HardConstraints:
    """A x = b (rows named ``eq_names``) and l ≤ C x ≤ u (rows named ``names``)."""

    A: np.ndarray
    b: np.ndarray
    eq_names: list[str]
    C: np.ndarray
    l: np.ndarray
    u: np.ndarray
    names: list[str]

    def unit_rows(self, d: np.ndarray) -> HardConstraints:
        """The same rows over x̃ = x / d (columns scaled by d), each of unit norm."""
        A, b = _unit_rows(self.A * d, self.b)
        C, l, u = _unit_rows(self.C * d, self.l, self.u)
        return HardConstraints(A, b, self.eq_names, C, l, u, self.names)

    def check(self, x: np.ndarray, broken: float, active: float) -> tuple[dict[str, float], list[str]]:
        """At x, on rows of unit norm: the rows broken by more than ``broken`` with the amount,
        and the inequalities within ``active`` of a bound."""
        eq = np.abs(self.A @ x - self.b) / _row_norms(self.A)
        Cx = self.C @ x
        excess = np.maximum(Cx - self.u, self.l - Cx) / _row_norms(self.C)
        out = {self.eq_names[i]: float(eq[i]) for i in np.flatnonzero(eq > broken)}
        out.update({self.names[i]: float(excess[i]) for i in np.flatnonzero(excess > broken)})
        return out, [self.names[i] for i in np.flatnonzero(excess > -active)]


def _row_norms(M: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row (1 for a zero row, which is kept as it is)."""
    norms = np.sqrt(np.einsum("ij,ij->i", M, M))
    return np.where(norms > 1e-12, norms, 1.0)


def _unit_rows(M: np.ndarray, *vectors: np.ndarray) -> tuple[np.ndarray, ...]:
    """Rows scaled to unit norm (a zero row is kept as it is)."""
    scale = 1.0 / _row_norms(M)
    return (M * scale[:, None], *(v * scale for v in vectors))


def hard_constraints(p: TickProblem, stack: Stack, cache: dict | None = None) -> HardConstraints:
    """Level 0 of ``stack`` at the tick ``p`` (see the module docstring).

    The contact and joint-limit rows' pattern (not their bounds' values for joint limits) is kept
    in ``cache`` while the contacts' parameters and the stack's limits do not change.
    """
    nv, nf = p.nv, p.nf
    n = nv + nf
    n_virtual = p.robot.n_virtual
    A, b = np.zeros((n_virtual + nf, n)), np.empty(n_virtual + nf)
    A[:n_virtual, :nv], A[:n_virtual, nv:] = p.A[:n_virtual], p.Jc.T[:n_virtual]
    A[n_virtual:, :nv] = p.Jc
    b[:n_virtual], b[n_virtual:] = -(p.b[:n_virtual] + p.g[:n_virtual]), -p.Jc_drift
    static = _static_rows(p, stack, cache if cache is not None else {})
    C_rows, lower, upper = [static.C_contacts], [static.l_contacts], [static.u_contacts]
    if stack.torque_limits is not None:
        tau_max = stack.torque_limits.bounds(p.robot)
        C_rows.append(p.torque_map)
        lower.append(-tau_max - p.torque_offset)
        upper.append(tau_max - p.torque_offset)
    if stack.joint_limits is not None:
        qdd_min, qdd_max = stack.joint_limits.acceleration_bounds(p.robot)
        C_rows.append(static.C_joints)
        lower.append(qdd_min)
        upper.append(qdd_max)
    C, l, u = (np.vstack(C_rows), np.concatenate(lower), np.concatenate(upper)) if len(C_rows) > 1 else (C_rows[0], lower[0], upper[0])
    return HardConstraints(A, b, static.eq_names, C, l, u, static.names)


@dataclass(frozen=True)
class _StaticRows:
    C_contacts: np.ndarray
    l_contacts: np.ndarray
    u_contacts: np.ndarray
    C_joints: np.ndarray
    eq_names: list[str]
    names: list[str]


def _static_rows(p: TickProblem, stack: Stack, cache: dict) -> _StaticRows:
    """The rows of level 0 that do not change from tick to tick while the parameters do not."""
    nv, nf = p.nv, p.nf
    n = nv + nf
    inequalities = [contact.inequalities() for contact in p.contacts]  # each checks its parameters
    key = (
        n,
        tuple((c.name, c.condition_key) for c in p.contacts),
        stack.torque_limits is not None,
        stack.joint_limits is not None,
    )
    if cache.get("key") == key:
        return cache["rows"]
    n_virtual = p.robot.n_virtual
    eq_names = [f"dynamics:virtual{i}" for i in range(n_virtual)]
    for contact, rows in p.contact_slices.items():
        eq_names += [f"{contact}:held{i}" for i in range(rows.stop - rows.start)]
    blocks, bounds, names = [np.zeros((0, n))], [np.zeros(0)], []
    for contact, (Cc, dc, labels) in zip(p.contacts, inequalities):
        rows = np.zeros((Cc.shape[0], n))
        where = p.contact_slices[contact.name]
        rows[:, nv + where.start : nv + where.stop] = Cc
        blocks.append(rows)
        bounds.append(dc)
        names += [f"{contact.name}:{label}" for label in labels]
    if stack.torque_limits is not None:
        names += [f"torque:{j}" for j in p.robot.actuated_joints]
    C_joints = np.zeros((p.robot.k, n))
    C_joints[:, n_virtual : n_virtual + p.robot.k] = np.eye(p.robot.k)
    if stack.joint_limits is not None:
        names += [f"joint:{j}" for j in p.robot.actuated_joints]
    u = np.concatenate(bounds)
    rows = _StaticRows(np.vstack(blocks), np.full(len(u), -np.inf), u, C_joints, eq_names, names)
    cache.update(key=key, rows=rows)
    return rows
