"""Contact-force tasks in the closed form: the internal forces set without disturbing the motion.

Where the robot has more contact constraints than virtual joints (two plane contacts: 12 against
6), the torques u₂ of the null space of the acceleration-energy weight W (5.50)-(5.51) produce no
acceleration at all and change the contact forces only. Ch. 5.4.1 composes the desired contact
forces in that space (the 4-DOF moment condition of standing, ``tasks.internal_force``). This
module does it after the motion levels: for each force level in priority order,

    min ‖F_j (f_c + G α) + r_j‖   over α, G = J̄_cᵀ Sᵀ u₂ (the force change per u₂ torque, (5.14)),

keeping the values the levels above reached (each level solved in the null space of those
above), then the least ‖α‖; Γᵏ += u₂ α. q̈ is unchanged by construction.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wbc.analytic.linalg import Array, resolve_rtol


@dataclass(frozen=True)
class ForceLevel:
    """A level acting on the contact forces: F f_c + drift = desired (F (m, m_c))."""

    F: Array
    drift: Array
    desired: Array


def internal_force_tasks(
    u2: Array, force_per_torque: Array, f_c: Array, levels: Sequence[ForceLevel], rtol: float | None = None
) -> tuple[Array, list[Array]]:
    """The internal-force torque u₂ α (k,) realising ``levels`` in priority order (see the
    module docstring), and each level's residual F f_c' + drift − desired at the new forces.

    ``u2`` (k, d) spans the internal-force torques, ``force_per_torque`` (m_c, k) is ∂f_c/∂Γᵏ
    (J̄_cᵀ Sᵀ, (5.14)), ``f_c`` (m_c,) the forces before, N and N·m.
    """
    G = force_per_torque @ u2
    alpha = np.zeros(u2.shape[1])
    basis = np.eye(u2.shape[1])
    threshold = resolve_rtol(rtol)
    for level in levels:
        if basis.shape[1] == 0:
            break
        M = level.F @ G @ basis
        r = level.F @ (f_c + G @ alpha) + level.drift - level.desired
        U, s, Vt = np.linalg.svd(M, full_matrices=True)  # one SVD: the least-norm step and the null space
        rank = int(np.sum(s > threshold * max(1.0, float(s[0]) if s.size else 0.0)))
        alpha = alpha - basis @ (Vt[:rank].T @ ((U[:, :rank].T @ r) / s[:rank]))
        basis = basis @ Vt[rank:].T
    f_new = f_c + G @ alpha
    residuals = [level.F @ f_new + level.drift - level.desired for level in levels]
    return u2 @ alpha, residuals
