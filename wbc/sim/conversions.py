"""State conversion between Pinocchio's and MuJoCo's conventions for the same MJCF model.

The joint order is the same in both (the MJCF tree, depth first); only the floating base differs:

============  =====================================  =====================================
quantity      Pinocchio free-flyer                   MuJoCo free joint
============  =====================================  =====================================
q[0:3]        base position, world (m)               same
orientation   quaternion (x, y, z, w)                quaternion (w, x, y, z)
v[0:3]        linear velocity, **base frame** (m/s)  linear velocity, **world frame** (m/s)
v[3:6]        angular velocity, base frame (rad/s)   same
============  =====================================  =====================================

With R the base orientation, ``v_pin = T v_mj`` with ``T = diag(Rᵀ, I, I…)``. Generalized forces
transform with ``T⁻ᵀ = diag(Rᵀ, I…)``, and the mass matrix as ``A_pin = T⁻ᵀ A_mj T⁻¹``.
For a fixed-base robot every conversion is the identity.
"""

from __future__ import annotations

import numpy as np

from robots.robot import q_from_mujoco, qpos_from_pin

__all__ = [
    "acceleration_from_mujoco", "base_rotation", "generalized_force_from_mujoco", "mass_matrix_from_mujoco",
    "nonlinear_effects_from_mujoco", "q_from_mujoco", "qpos_from_pin", "qvel_from_pin", "v_from_mujoco",
]
"""The configuration's two conversions live with the robot model (``robots.robot``), which reads
MuJoCo's keyframes with them; the rest are the simulation's."""


def _rotation_from_xyzw(quat: np.ndarray) -> np.ndarray:
    x, y, z, w = quat / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def base_rotation(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of the floating base from a Pinocchio configuration."""
    return _rotation_from_xyzw(np.asarray(q[3:7], dtype=float))


def qvel_from_pin(q: np.ndarray, v: np.ndarray, floating: bool) -> np.ndarray:
    """MuJoCo ``qvel`` from a Pinocchio velocity at configuration ``q``: v_mj = T⁻¹ v_pin."""
    qvel = np.array(v, dtype=float)
    if floating:
        qvel[0:3] = base_rotation(q) @ v[0:3]
    return qvel


def v_from_mujoco(q: np.ndarray, qvel: np.ndarray, floating: bool) -> np.ndarray:
    """Pinocchio velocity from a MuJoCo ``qvel`` at (Pinocchio) configuration ``q``: v_pin = T v_mj."""
    v = np.array(qvel, dtype=float)
    if floating:
        v[0:3] = base_rotation(q).T @ qvel[0:3]
    return v


def generalized_force_from_mujoco(q: np.ndarray, force: np.ndarray, floating: bool) -> np.ndarray:
    """A generalized force (e.g. ``qfrc_bias``) in Pinocchio's coordinates: τ_pin = T⁻ᵀ τ_mj."""
    tau = np.array(force, dtype=float)
    if floating:
        tau[0:3] = base_rotation(q).T @ force[0:3]
    return tau


def mass_matrix_from_mujoco(q: np.ndarray, mass_matrix: np.ndarray, floating: bool) -> np.ndarray:
    """MuJoCo's joint-space inertia in Pinocchio's coordinates: A_pin = T⁻ᵀ A_mj T⁻¹."""
    A = np.array(mass_matrix, dtype=float)
    if floating:
        T_inv = np.eye(A.shape[0])
        T_inv[0:3, 0:3] = base_rotation(q)
        A = T_inv.T @ A @ T_inv
    return A


def acceleration_from_mujoco(q: np.ndarray, v: np.ndarray, qacc: np.ndarray, floating: bool) -> np.ndarray:
    """Pinocchio acceleration from MuJoCo's ``qacc``: v̇_pin = T q̈_mj + Ṫ q̇_mj.

    The base's linear part picks up the term of the rotating base frame, −ω × v (base frame).
    """
    a = np.array(qacc, dtype=float)
    if floating:
        a[0:3] = base_rotation(q).T @ qacc[0:3] - np.cross(v[3:6], v[0:3])
    return a


def nonlinear_effects_from_mujoco(
    q: np.ndarray, v: np.ndarray, qfrc_bias: np.ndarray, mass_matrix_pin: np.ndarray, floating: bool
) -> np.ndarray:
    """Pinocchio's b + g from MuJoCo's ``qfrc_bias``: T⁻ᵀ c_mj + A_pin (ω × v, 0…).

    Follows from the two equations of motion and the acceleration map of
    :func:`acceleration_from_mujoco`; ``mass_matrix_pin`` is A in Pinocchio's coordinates.
    """
    nle = generalized_force_from_mujoco(q, qfrc_bias, floating)
    if floating:
        nle += mass_matrix_pin[:, 0:3] @ np.cross(v[3:6], v[0:3])
    return nle
