"""A CoM trajectory that realises a ZMP reference: Kajita's preview control of the cart-table
model (Kajita et al. 2003, the thesis's ref. [29]).

The linear inverted pendulum of constant height z_c, with the CoM jerk as its input, is the
discrete system (sampling ``dt``)::

    x_{k+1} = A x_k + B u_k,   x = (c, ċ, c̈),   p_k = C x_k = c_k − (z_c / g) c̈_k   (the ZMP)

per horizontal axis. The preview controller minimises Σ Q_e (p_ref − p)² + R u² over an infinite
horizon with the reference known ``horizon`` s ahead (Katayama's integral form, the gains from
the discrete Riccati equation); run over a whole ZMP reference it yields a CoM trajectory whose
ZMP follows the reference, the CoM moving *before* the ZMP does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

GRAVITY = 9.81
"""m/s²."""


@dataclass(frozen=True)
class PreviewGains:
    """Gains of the preview law u_k = −G_i Σ_{i≤k} (p_i − p_ref,i) − G_x x_k − Σ_j G_d[j] p_ref,{k+j}."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    integral: float
    state: np.ndarray
    preview: np.ndarray


def preview_gains(dt: float, com_height: float, horizon: float = 1.6, q_e: float = 1.0, r: float = 1e-6) -> PreviewGains:
    """Preview-control gains of the cart-table model (Kajita 2003, eqs. 12–15), ``dt`` and
    ``horizon`` in s, ``com_height`` z_c in m; ``q_e`` weighs the ZMP error (1/m²), ``r`` the jerk."""
    if not (dt > 0 and com_height > 0 and horizon >= dt):
        raise ValueError(f"need dt > 0 s, com_height > 0 m and horizon ≥ dt, got {dt}, {com_height}, {horizon}")
    A = np.array([[1.0, dt, dt**2 / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([[dt**3 / 6], [dt**2 / 2], [dt]])
    C = np.array([[1.0, 0.0, -com_height / GRAVITY]])
    # The augmented system (ZMP error integral, state increment).
    At = np.block([[np.eye(1), C @ A], [np.zeros((3, 1)), A]])
    Bt = np.vstack([C @ B, B])
    Qt = np.zeros((4, 4))
    Qt[0, 0] = q_e
    P = scipy.linalg.solve_discrete_are(At, Bt, Qt, np.array([[r]]))
    inverse = 1.0 / (r + (Bt.T @ P @ Bt).item())
    K = inverse * (Bt.T @ P @ At)
    closed = At - Bt @ K
    X = -closed.T @ P @ np.array([[1.0], [0.0], [0.0], [0.0]])
    n = int(round(horizon / dt))
    preview = np.empty(n)
    preview[0] = -K[0, 0]
    for j in range(1, n):
        preview[j] = inverse * (Bt.T @ X).item()
        X = closed.T @ X
    return PreviewGains(A, B, C, float(K[0, 0]), K[0, 1:].copy(), preview)


@dataclass(frozen=True)
class CoMTrajectory:
    """CoM samples every ``dt`` s from t = 0: position (N, 2) m, velocity m/s, acceleration m/s²,
    jerk (N, 2) m/s³ held over each sample interval, and the ZMP (N, 2) m the model gives."""

    dt: float
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    zmp: np.ndarray

    @property
    def duration(self) -> float:
        return self.dt * (len(self.position) - 1)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(c, ċ, c̈) at time t s, exact between samples (the jerk is constant over each); t is
        clamped to [0, duration]."""
        k = int(np.clip(np.floor(t / self.dt), 0, len(self.position) - 1))
        s = float(np.clip(t - k * self.dt, 0.0, self.dt)) if k < len(self.position) - 1 else 0.0
        c, cd, cdd, u = self.position[k], self.velocity[k], self.acceleration[k], self.jerk[k]
        return c + cd * s + cdd * s**2 / 2 + u * s**3 / 6, cd + cdd * s + u * s**2 / 2, cdd + u * s


def com_from_zmp(zmp_reference: np.ndarray, dt: float, com_height: float, horizon: float = 1.6) -> CoMTrajectory:
    """The preview controller run over ``zmp_reference`` ((N, 2) m, one sample every ``dt`` s),
    from rest at its first sample; the reference is held at its last value beyond its end."""
    ref = np.asarray(zmp_reference, dtype=float)
    if ref.ndim != 2 or ref.shape[1] != 2 or len(ref) < 2 or not np.all(np.isfinite(ref)):
        raise ValueError(f"zmp_reference must be a finite (N ≥ 2, 2) array of m, got shape {ref.shape}")
    gains = preview_gains(dt, com_height, horizon)
    n, m = len(ref), len(gains.preview)
    padded = np.vstack([ref, np.repeat(ref[-1:], m, axis=0)])
    # Σ_j G_d[j] p_ref,{k+j}, j = 1..m, for every k at once.
    windows = np.lib.stride_tricks.sliding_window_view(padded[1:], m, axis=0)[:n]
    feedforward = np.einsum("kdj,j->kd", windows, gains.preview)
    x = np.zeros((3, 2))
    x[0] = ref[0]
    error = np.zeros(2)
    position, velocity, acceleration, jerk, zmp = (np.empty((n, 2)) for _ in range(5))
    for k in range(n):
        p = gains.C[0] @ x
        error += p - ref[k]
        u = -gains.integral * error - gains.state @ x - feedforward[k]
        position[k], velocity[k], acceleration[k], jerk[k], zmp[k] = x[0], x[1], x[2], u, p
        x = gains.A @ x + gains.B @ u[None, :]
    return CoMTrajectory(dt, position, velocity, acceleration, jerk, zmp)
