"""Multi-contact, multi-link force control with motion in the null space (Ch. 4.1-4.2).

Joint-space model (4.6):  A q̈ + b + g + J_cᵀ f_c = Γ, where f_c stacks the
normal forces each contact applies ON the environment and J_c (4.4)-(4.5)
maps joint rates to the velocities along the contact normal spaces.

Twists and wrenches at a control point are ordered linear then angular, so
N_cᵀ T_t = 0 (4.1)-(4.2) is the reciprocity (zero power) condition. The normal space N_c^l
itself (4.3), and the task that controls forces in it, are in :mod:`tasks.contact_space`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from wbc.analytic.linalg import Array, pinv, resolve_rtol
from wbc.analytic.opspace import (
    OpSpaceDynamics,
    PostureDynamics,
    opspace_dynamics,
    posture_dynamics,
    posture_force,
    task_force,
)


@dataclass(frozen=True)
class MultiContactControl:
    """Result of :func:`multicontact_control` (4.7)-(4.26).

    Attributes:
        gamma: (n,) Γ = J_cᵀ F_c + N_cᵀ J_mᵀ F_{m|c} (4.26), N·m.
        F_c: (m_c,) contact-space force F_c (4.14), N / N·m.
        F_m: (m_m,) motion force F_{m|c} (4.24).
        contact: contact-space dynamics Λ_c, μ_c, p_c, J̄_c, N_c (4.8)-(4.13).
        motion: motion dynamics in the contact null space (4.19)-(4.23).
    """

    gamma: Array
    F_c: Array
    F_m: Array
    contact: OpSpaceDynamics
    motion: PostureDynamics


def free_motion_space(Nc: Array, rtol: float | None = None) -> Array:
    """Free-motion space T_t^l reciprocal to N_c^l (4.1), N_c^{lT} T_t^l = 0.

    Args:
        Nc: (6, r) contact normal space.
        rtol: rank threshold for N_c (``None`` -> module default).

    Returns:
        (6, 6 - rank(N_c)) orthonormal basis of the twists doing no work
        against the contact forces.
    """
    Nc = np.asarray(Nc, dtype=float)
    if Nc.shape[1] == 0:
        return np.eye(6)
    return scipy.linalg.null_space(Nc.T, rcond=resolve_rtol(rtol))


def selection_from_contact_space(
    Nc: Array, rtol: float | None = None
) -> tuple[Array, Array]:
    """Single-link selection matrices from the contact model (Ch. 4.1, text after (4.3)).

    Ω_f = N_c N_c⁺ projects onto the contact normal space and
    Ω_m = I - Ω_f onto the free-motion space T_t (its orthogonal complement).

    Args:
        Nc: (6, r) contact normal space of the link.
        rtol: pseudo-inverse threshold.

    Returns:
        ``(Ω_f, Ω_m)``, each (6, 6), for use in the hybrid command (2.9).
    """
    Nc = np.asarray(Nc, dtype=float)
    Nc_pinv, _ = pinv(Nc, rtol)
    Omega_f = Nc @ Nc_pinv
    return Omega_f, np.eye(6) - Omega_f


def contact_space_jacobian(
    Nc_list: Sequence[Array], J_list: Sequence[Array], Jdot_qdot_list: Sequence[Array]
) -> tuple[Array, Array]:
    """Contact-space Jacobian J_c = [N_c^{lT} J^l ; ...] (4.4)-(4.5) and its drift.

    The normal spaces are taken constant over the instant (normals fixed by
    a stationary environment), so the drift is N_c^{lT} J̇^l q̇.

    Args:
        Nc_list: per link, (6, r_l) contact normal space.
        J_list: per link, (6, n) Jacobian of the control point (linear rows
            first, same frame as N_c^l).
        Jdot_qdot_list: per link, (6,) drift J̇^l q̇ of the control point.

    Returns:
        ``(J_c, J̇_c q̇)`` of shapes (Σ r_l, n) and (Σ r_l,).
    """
    Jc = np.vstack([Nc.T @ J for Nc, J in zip(Nc_list, J_list, strict=True)])
    drift = np.concatenate(
        [Nc.T @ d for Nc, d in zip(Nc_list, Jdot_qdot_list, strict=True)]
    )
    return Jc, drift


def stiffness_command(fdd_star: Array, stiffness: Array) -> Array:
    """Unit-mass command from a desired force second derivative, spring model (4.17).

    With ḟ_{c,i} = k_{s,i} ϑ_{c,i} and ϑ̇_c = f_c*, f̈_{c,i} = k_{s,i} f*_{c,i};
    hence f*_{c,i} = f̈*_{c,i} / k_{s,i} ((2.16)-(2.17) for one contact).

    Args:
        fdd_star: (m_c,) desired second derivative of the contact forces (N/s²).
        stiffness: (m_c,) positive environment stiffnesses k_s (N/m).

    Returns:
        (m_c,) acceleration command f_c* (m/s²).
    """
    return np.asarray(fdd_star, dtype=float) / np.asarray(stiffness, dtype=float)


def multicontact_control(
    A_inv: Array,
    b: Array,
    g: Array,
    Jc: Array,
    Jcdot_qdot: Array,
    fc_star: Array,
    Jm: Array,
    Jmdot_qdot: Array,
    fm_star: Array,
    fc_hat: Array | None = None,
    *,
    rtol: float | None = None,
    damping: float = 0.0,
) -> MultiContactControl:
    """Contact-force control at several contacts with motion in its null space (4.7)-(4.26).

    F_c = Λ_c f_c* + μ_c + p_c + f̂_c (4.14), giving ϑ̇_c = f_c* (4.15);
    F_{m|c} = Λ_{m|c} f_m* + μ_{m|c} + p_{m|c} + J̄ᵀ_{m|c} J_cᵀ f̂_c
              - J̄ᵀ_{m|c} J_cᵀ F_c (4.24), giving ẍ_m = f_m* (4.25);
    Γ = J_cᵀ F_c + N_cᵀ J_mᵀ F_{m|c} (4.26).

    Args:
        A_inv: (n, n) inverse inertia.
        b: (n,) Coriolis/centrifugal torques.
        g: (n,) gravity torques.
        Jc: (m_c, n) contact-space Jacobian (4.5).
        Jcdot_qdot: (m_c,) its drift.
        fc_star: (m_c,) unit-mass command along the contact normals (m/s²),
            e.g. from :func:`stiffness_command`.
        Jm: (m_m, n) motion Jacobian.
        Jmdot_qdot: (m_m,) motion drift.
        fm_star: (m_m,) desired motion acceleration.
        fc_hat: (m_c,) estimated normal forces the robot applies ON the
            environment (sign of (4.6)), or None for zero.
        rtol: pseudo-inverse threshold for Λ_c and Λ_{m|c}.
        damping: optional damping of those inverses.

    Returns:
        :class:`MultiContactControl`.
    """
    contact = opspace_dynamics(A_inv, b, g, Jc, Jcdot_qdot, rtol=rtol, damping=damping)
    F_c = task_force(contact, fc_star, Jc, fc_hat)
    gamma_c = Jc.T @ F_c
    motion = posture_dynamics(
        A_inv, b, g, Jm, Jmdot_qdot, contact.N, rtol=rtol, damping=damping
    )
    F_m = posture_force(motion, fm_star, gamma_c, Jc, fc_hat)
    gamma = gamma_c + contact.N.T @ (Jm.T @ F_m)
    return MultiContactControl(gamma, F_c, F_m, contact, motion)
