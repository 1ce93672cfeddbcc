"""What the operator feels through the virtual spring (Park 2006, Ch. 3.3.1–3.3.3).

With the master 1/(m_m s² + c_m s), the slave's force loop G_s(s) = F_c/F_d and the environment's
stiffness k_s, the slave's compliance is G_se = G_s/k_s (3.26) and the operator feels the
compliance X_m/F_h of (3.27)–(3.28); with a one-way delay T_d, of (3.33)–(3.34). At low frequency
and k_vir ≫ k_s it is the environment's, scaled, 1/(s_p s_f k_s); the delay adds, at low
frequency, the damping 2 T_d k_vir s_p s_f (3.35) that the operator feels in free space.

G_s here is the AOB's designed loop on its nominal plant: the reference-to-force transfer of
state feedback on the exactly discretised plant, L₁ C_r (zI − Φ_r + Γ_r L_r)⁻¹ Γ_r at
z = e^{jωh} (the observer does not enter it when the model is exact).
"""

from __future__ import annotations

import numpy as np

from tasks.aob import AOBDesign

__all__ = ["delay_damping", "felt_compliance", "slave_force_response"]


def slave_force_response(design: AOBDesign, omega: np.ndarray) -> np.ndarray:
    """G_s(jω) = F_c/F_d of the AOB's designed loop at the frequencies ``omega`` (rad/s)."""
    plant = design.plant
    l_r = design.feedback_gain[:, :-1]
    closed = plant.phi_r - plant.gamma_r @ l_r
    n = closed.shape[0]
    out = np.empty(len(omega), dtype=complex)
    for i, w in enumerate(np.asarray(omega, dtype=float)):
        z = np.exp(1j * w * design.sample_time)
        out[i] = design.reference_scale * (plant.c_r @ np.linalg.solve(z * np.eye(n) - closed, plant.gamma_r))[0, 0]
    return out


def felt_compliance(
    omega: np.ndarray,
    slave_response: np.ndarray,
    stiffness: float,
    k_vir: float,
    position_scale: float = 2.0,
    force_scale: float = 0.1,
    master_mass: float = 0.075,
    master_damping: float = 0.2,
    delay: float = 0.0,
) -> np.ndarray:
    """X_m/F_h (jω), m/N: (3.27)–(3.28), or (3.33)–(3.34) with the one-way ``delay`` (s).

    Args:
        omega: frequencies (rad/s).
        slave_response: G_s(jω) at those frequencies (e.g. :func:`slave_force_response`).
        stiffness: the environment's k_s (N/m); k_vir the virtual spring's (N/m).
    """
    s = 1j * np.asarray(omega, dtype=float)
    inverse_slave = stiffness / np.asarray(slave_response)  # G_se⁻¹ = k_s / G_s
    master = master_mass * s**2 + master_damping * s
    coupling = k_vir * position_scale * force_scale
    delta = (master + coupling) * (k_vir + inverse_slave) - k_vir * coupling * np.exp(-2.0 * delay * s)
    return (k_vir + inverse_slave) / delta


def delay_damping(delay: float, k_vir: float, position_scale: float = 2.0, force_scale: float = 0.1) -> float:
    """The damping the delay adds at low frequency, 2 T_d k_vir s_p s_f (N·s/m, master side) (3.35)."""
    return 2.0 * delay * k_vir * position_scale * force_scale
