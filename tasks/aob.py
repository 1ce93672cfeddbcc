"""Active Observer (AOB) contact-force control law (J. Park 2006, Ch. 2.2).

A closed-form law, no QP. The decoupled force-control direction (2.12, 2.17)
with the inner velocity damping of (2.19)-(2.21) is the plant (2.24)

    y'' + k_d y' = k_s u(t - T_d),

with ``y`` the contact force [N], ``u`` the acceleration command f* in the
force direction [m/s^2 = (N/s^2)/(N/m)], ``k_s`` the environment stiffness
[N/m], ``k_d`` the velocity damping [1/s] and ``T_d`` the input dead time [s].
The inner damping term ``-k_d * velocity`` of (2.19) belongs to the plant: the
caller adds it to the command (the AOB command is the ``u`` of (2.24)).

Pipeline (thesis equations):

* continuous state space (2.25)-(2.27): :func:`continuous_plant`;
* exact discretisation with a fractional dead time ``T_d = (d-1)h + tau'``,
  ``0 < tau' <= h`` (2.28)-(2.38): :func:`discretize_plant`;
* the AOB model with the active state ``p_k`` (2.39)-(2.41):
  :func:`augment_active_state`;
* full-state feedback by Ackermann's formula, ``L = [L_r 1]`` (2.42)-(2.43):
  :func:`ackermann`, :func:`first_order_poles`, :func:`reference_gain`;
* the Kalman estimator with the gain recomputed every step (2.44)-(2.50):
  :class:`AOBController`; its steady-state limit for the loop analysis:
  :func:`steady_state_kalman_gain`.

State ordering of the AOB model (2.31), (2.40):
``[force (N), force rate (N/s), u_{k-d}, ..., u_{k-1} (m/s^2), p_k (m/s^2)]``.

Designed closed loop: the dominant pole is ``exp(-h/tau)`` (``tau`` the
designed time constant, ``tau = 1/bandwidth``) and all other poles of
``Phi_r - Gamma_r L_r`` are at the origin (dead-beat on the force rate and the
delay states), so the nominal force response is a first-order lag of time
constant ``tau`` behind the transport delay. Explicit poles may be given
instead.

Process noise ``Q`` (2.49): the thesis (Ch. 4.4.1) uses ``Q_k = 1e-3 I`` over
*all* states of the AOB model (force, force rate, each delay state and the
active state) and ``P_0 = 1e-3 I``; a scalar ``q`` here means ``q I`` in that
sense, a vector its diagonal in the ordering above, a matrix the full ``Q``.

Invalid measurements: a NaN/inf force measurement, or one beyond the
plausibility bound ``force_limit`` (default 1e6 N), is not used. The
controller then *holds*: it propagates the model prediction (2.45) and the
covariance (2.49) without the measurement update (2.44), (2.50), and flags
``measurement_used=False`` in the output. With measurements and the desired force bounded by ``force_limit``
(a desired force beyond it raises ValueError) the estimate and the command
stay finite.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Protocol

import numpy as np
import scipy.linalg

from tasks.base import require, require_positive

__all__ = [
    "AOBController",
    "AOBDesign",
    "AOBModel",
    "AOBOutput",
    "DiscretePlant",
    "MeasurementNoiseModel",
    "ackermann",
    "augment_active_state",
    "continuous_plant",
    "discretize_plant",
    "first_order_poles",
    "reference_gain",
    "split_dead_time",
    "steady_state_kalman_gain",
    "transition_matrix",
]

_ROUNDING = 1e-9
"""Relative tolerance when splitting ``T_d`` into whole samples (2.29)."""


def continuous_plant(stiffness: float, damping: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous state space of the plant (2.24)-(2.27).

    ``x = [y, y']`` (force [N], force rate [N/s]); ``x' = A x + B u(t - T_d)``,
    ``y = C x``.

    Args:
        stiffness: environment stiffness ``k_s`` [N/m].
        damping: velocity damping ``k_d`` [1/s].

    Returns:
        ``(A, B, C)`` with ``A = [[0, 1], [0, -k_d]]`` [1/s], ``B = [0, k_s]^T``
        [N/m], ``C = [1, 0]``.
    """
    a = np.array([[0.0, 1.0], [0.0, -float(damping)]])
    b = np.array([[0.0], [float(stiffness)]])
    c = np.array([[1.0, 0.0]])
    return a, b, c


def transition_matrix(damping: float, t: float) -> np.ndarray:
    """Continuous state transition ``phi(t) = e^{A t}`` in closed form (2.38).

    Args:
        damping: ``k_d`` [1/s].
        t: time [s].
    """
    return np.array([[1.0, _first_order_integral(damping, t)], [0.0, np.exp(-damping * t)]])


def _first_order_integral(damping: float, t: float) -> float:
    """``(1 - e^{-k_d t}) / k_d`` [s] (2.38), equal to ``t`` at ``k_d = 0``."""
    x = damping * t
    if x < 1e-3:
        return t * (1.0 - x / 2.0 + x**2 / 6.0 - x**3 / 24.0 + x**4 / 120.0)
    return -np.expm1(-x) / damping


def _second_order_integral(damping: float, t: float) -> float:
    """``(k_d t - 1 + e^{-k_d t}) / k_d^2`` [s^2], equal to ``t^2/2`` at ``k_d = 0``."""
    x = damping * t
    if x < 1e-3:
        return t**2 * (0.5 - x / 6.0 + x**2 / 24.0 - x**3 / 120.0 + x**4 / 720.0)
    return (x + np.expm1(-x)) / damping**2


def _input_integral(stiffness: float, damping: float, t: float) -> np.ndarray:
    """``int_0^t phi(lambda) d lambda B`` [N/m * s, N/m] (2.36)-(2.38), shape (2, 1)."""
    return stiffness * np.array([[_second_order_integral(damping, t)], [_first_order_integral(damping, t)]])


def split_dead_time(dead_time: float, sample_time: float) -> tuple[int, float]:
    """Split ``T_d = (d - 1) h + tau'`` with ``0 < tau' <= h`` (2.29)-(2.30).

    ``T_d = 0`` gives ``d = 0, tau' = h`` (no delay state). A ``T_d`` within a
    relative ``1e-9`` of a whole number of samples is taken as that number.

    Args:
        dead_time: ``T_d`` [s], ``>= 0``.
        sample_time: ``h`` [s], ``> 0``.

    Returns:
        ``(d, tau')``: number of delay states and the fractional part [s].
    """
    samples = dead_time / sample_time
    whole = round(samples)
    if abs(samples - whole) <= _ROUNDING * max(1.0, samples):
        return int(whole), float(sample_time)
    d = int(np.ceil(samples))
    return d, float(dead_time - (d - 1) * sample_time)


@dataclass(frozen=True, eq=False)
class DiscretePlant:
    """Exact discretisation of (2.27) with dead time (2.28)-(2.38).

    Attributes:
        phi1: ``Phi_1 = e^{A h}`` (2.35), (2, 2).
        gamma0: ``Gamma_0`` (2.36) [N/m*s, N/m], (2, 1): weight of ``u_{k-d}``.
        gamma1: ``Gamma_1`` (2.37) [N/m*s, N/m], (2, 1): weight of ``u_{k-d-1}``.
        phi_r: ``Phi_r`` (2.32), (2+d, 2+d).
        gamma_r: ``Gamma_r`` (2.33), (2+d, 1).
        c_r: ``C_r`` (2.34), (1, 2+d).
        delay_samples: ``d`` of (2.29).
        tau_prime: ``tau'`` of (2.29)-(2.30) [s].
    """

    phi1: np.ndarray
    gamma0: np.ndarray
    gamma1: np.ndarray
    phi_r: np.ndarray
    gamma_r: np.ndarray
    c_r: np.ndarray
    delay_samples: int
    tau_prime: float

    @property
    def order(self) -> int:
        """Number of states ``2 + d`` of ``x_r`` (2.31)."""
        return self.phi_r.shape[0]


def discretize_plant(stiffness: float, damping: float, sample_time: float, dead_time: float) -> DiscretePlant:
    """Exact zero-order-hold discretisation with fractional dead time (2.28)-(2.38).

    ``x_{r,k} = Phi_r x_{r,k-1} + Gamma_r u_{k-1}``, ``y_k = C_r x_{r,k}`` with
    ``x_{r,k} = [x_k, u_{k-d}, ..., u_{k-1}]`` (2.31) and
    ``x_k = Phi_1 x_{k-1} + Gamma_1 u_{k-1-d} + Gamma_0 u_{k-d}``.
    For ``d = 1`` the term ``Gamma_0 u_{k-1}`` enters through ``Gamma_r``;
    for ``d = 0`` (no dead time) ``Phi_r = Phi_1``, ``Gamma_r = Gamma_1``.

    Args:
        stiffness: ``k_s`` [N/m].
        damping: ``k_d`` [1/s].
        sample_time: ``h`` [s].
        dead_time: ``T_d`` [s].
    """
    d, tau = split_dead_time(dead_time, sample_time)
    h = float(sample_time)
    phi1 = transition_matrix(damping, h)
    gamma0 = _input_integral(stiffness, damping, h - tau)
    gamma1 = transition_matrix(damping, h - tau) @ _input_integral(stiffness, damping, tau)
    n = 2 + d
    phi_r = np.zeros((n, n))
    gamma_r = np.zeros((n, 1))
    phi_r[:2, :2] = phi1
    if d == 0:
        gamma_r[:2] = gamma1  # tau' = h, so Gamma_0 = 0
    else:
        phi_r[:2, 2:3] = gamma1
        if d == 1:
            gamma_r[:2] = gamma0
        else:
            phi_r[:2, 3:4] = gamma0
        phi_r[2:-1, 3:] = np.eye(d - 1)
        gamma_r[-1, 0] = 1.0
    c_r = np.zeros((1, n))
    c_r[0, 0] = 1.0
    return DiscretePlant(phi1, gamma0, gamma1, phi_r, gamma_r, c_r, d, tau)


@dataclass(frozen=True, eq=False)
class AOBModel:
    """AOB model with the active state (2.39)-(2.41): ``Phi``, ``Gamma``, ``C``."""

    phi: np.ndarray
    gamma: np.ndarray
    c: np.ndarray


def augment_active_state(phi_r: np.ndarray, gamma_r: np.ndarray, c_r: np.ndarray) -> AOBModel:
    """Append the active state ``p_k`` (an input disturbance) (2.39)-(2.41).

    ``Phi = [[Phi_r, Gamma_r], [0, 1]]``, ``Gamma = [Gamma_r; 0]``,
    ``C = [C_r, 0]``.
    """
    n = phi_r.shape[0]
    phi = np.block([[phi_r, gamma_r], [np.zeros((1, n)), np.ones((1, 1))]])
    gamma = np.vstack([gamma_r, np.zeros((1, 1))])
    c = np.hstack([c_r, np.zeros((1, 1))])
    return AOBModel(phi, gamma, c)


def first_order_poles(order: int, sample_time: float, time_constant: float) -> np.ndarray:
    """Designed closed-loop poles: ``exp(-h/tau)`` and ``order - 1`` at the origin.

    Used with Ackermann's formula for ``L_r`` (2.42)-(2.43).

    Args:
        order: number of states of ``x_r`` (``2 + d``).
        sample_time: ``h`` [s].
        time_constant: designed closed-loop time constant ``tau`` [s].
    """
    poles = np.zeros(order)
    poles[0] = np.exp(-sample_time / time_constant)
    return poles


def ackermann(phi: np.ndarray, gamma: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """State feedback by Ackermann's formula (2.42), single input.

    ``L = [0 ... 0 1] W_c^{-1} alpha_c(Phi)`` with ``W_c`` the controllability
    matrix and ``alpha_c`` the characteristic polynomial of the poles, so that
    ``eig(Phi - Gamma L) = poles``.

    Returns:
        ``L``, shape (1, n) [(m/s^2)/unit of each state].
    """
    n = phi.shape[0]
    wc = np.hstack([np.linalg.matrix_power(phi, i) @ gamma for i in range(n)])
    coefficients = np.real(np.poly(poles))
    alpha = sum(c * np.linalg.matrix_power(phi, n - i) for i, c in enumerate(coefficients))
    e_last = np.zeros((1, n))
    e_last[0, -1] = 1.0
    return e_last @ np.linalg.solve(wc, alpha)


def reference_gain(phi_r: np.ndarray, gamma_r: np.ndarray, c_r: np.ndarray, l_r: np.ndarray) -> float:
    """Reference scaling ``L_1`` (Fig. 2.4): unit steady-state gain of ``r = L_1 f_d``.

    ``L_1 = 1 / (C_r (I - Phi_r + Gamma_r L_r)^{-1} Gamma_r)`` [(m/s^2)/N].
    """
    n = phi_r.shape[0]
    dc = c_r @ np.linalg.solve(np.eye(n) - phi_r + gamma_r @ l_r, gamma_r)
    return float(1.0 / dc[0, 0])


def steady_state_kalman_gain(model: AOBModel, q: np.ndarray, r: float) -> np.ndarray:
    """Limit of the Kalman recursion (2.48)-(2.50) for constant ``Q``, ``R``.

    Solves the discrete algebraic Riccati equation for the a-priori covariance
    ``P_1`` of (2.49) and returns ``K = P_1 C^T (C P_1 C^T + R)^{-1}`` (2.48).

    Args:
        model: AOB model (2.39)-(2.41).
        q: process noise ``Q`` (n, n).
        r: measurement noise variance ``R`` [N^2].

    Returns:
        ``K``, shape (n, 1).
    """
    p1 = scipy.linalg.solve_discrete_are(model.phi.T, model.c.T, q, np.array([[r]]))
    return p1 @ model.c.T / (model.c @ p1 @ model.c.T + r)


def _as_covariance(value: float | np.ndarray, n: int, name: str) -> np.ndarray:
    """Scalar -> ``value I``, vector -> diagonal, matrix -> itself; validated symmetric PSD."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        mat = float(arr) * np.eye(n)
    elif arr.ndim == 1 and arr.shape == (n,):
        mat = np.diag(arr)
    elif arr.shape == (n, n):
        mat = arr.copy()
    else:
        raise ValueError(f"{name} must be a scalar, a length-{n} diagonal or an {n}x{n} matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(mat)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if not np.allclose(mat, mat.T, rtol=1e-12, atol=1e-15):
        raise ValueError(f"{name} must be symmetric, got {value!r}")
    eig_min = float(np.min(np.linalg.eigvalsh(mat)))
    tol = 1e-12 * max(1.0, float(np.max(np.abs(mat))))
    if eig_min < -tol:
        raise ValueError(f"{name} must be positive semi-definite, got smallest eigenvalue {eig_min!r}")
    return mat


@dataclass(frozen=True, eq=False)
class AOBDesign:
    """Validated AOB design for one force-control direction (Ch. 2.2).

    Attributes:
        stiffness: nominal environment stiffness ``k_s`` [N/m], ``> 0``.
        sample_time: servo period ``h`` [s], ``> 0`` (thesis: 0.002 s, 500 Hz).
        dead_time: input dead time ``T_d`` [s], ``>= 0`` (thesis: 3 samples).
        damping: inner velocity damping ``k_d`` [1/s], ``>= 0`` (2.19).
        time_constant: designed closed-loop time constant ``tau`` [s], ``> 0``
            (thesis Ch. 4.4.1: 0.02 s).
        bandwidth: alternatively the designed bandwidth ``1/tau`` [rad/s]
            (thesis Ch. 2.4.2: 20 rad/s). Give exactly one of the two, or
            ``poles``.
        poles: explicit closed-loop poles of ``Phi_r - Gamma_r L_r`` (``2 + d``
            of them, inside the unit circle, conjugate-symmetric).
        process_noise: ``Q`` of (2.49): scalar (``q I``), diagonal or matrix
            over the AOB states ``[f, f', u_{k-d}..u_{k-1}, p]``, symmetric PSD.
        measurement_noise: ``R`` of (2.48) [N^2], ``> 0`` (used when no online
            noise estimator is attached).
        initial_covariance: ``P_0`` (scalar, diagonal or matrix), symmetric PSD.
        force_limit: plausibility bound [N], > 0: a measurement with
            ``|f| > force_limit`` is rejected like NaN (sensor glitch), a
            desired force beyond it is an error.
    """

    stiffness: float
    sample_time: float = 0.002
    dead_time: float = 0.006
    damping: float = 0.0
    time_constant: float | None = None
    bandwidth: float | None = None
    poles: tuple[complex, ...] | None = None
    process_noise: float | np.ndarray = 1e-3
    measurement_noise: float = 0.6
    initial_covariance: float | np.ndarray = 1e-3
    force_limit: float = 1e6
    plant: DiscretePlant = field(init=False, repr=False)
    model: AOBModel = field(init=False, repr=False)
    closed_loop_poles: np.ndarray = field(init=False, repr=False)
    feedback_gain: np.ndarray = field(init=False, repr=False)
    reference_scale: float = field(init=False, repr=False)
    q: np.ndarray = field(init=False, repr=False)
    p0: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        require_positive("stiffness", self.stiffness, "N/m")
        require_positive("sample_time", self.sample_time, "s")
        require_positive("dead_time", self.dead_time, "s", allow_zero=True)
        require(
            np.isfinite(self.damping) and self.damping >= 0, "damping", self.damping, "must be finite and >= 0 1/s"
        )
        require_positive("force_limit", self.force_limit, "N")
        require_positive("measurement_noise", self.measurement_noise, "N^2")
        plant = discretize_plant(self.stiffness, self.damping, self.sample_time, self.dead_time)
        poles = self._designed_poles(plant.order)
        model = augment_active_state(plant.phi_r, plant.gamma_r, plant.c_r)
        l_r = ackermann(plant.phi_r, plant.gamma_r, poles)
        n = model.phi.shape[0]
        object.__setattr__(self, "plant", plant)
        object.__setattr__(self, "model", model)
        object.__setattr__(self, "closed_loop_poles", poles)
        object.__setattr__(self, "feedback_gain", np.hstack([l_r, np.ones((1, 1))]))
        object.__setattr__(self, "reference_scale", reference_gain(plant.phi_r, plant.gamma_r, plant.c_r, l_r))
        object.__setattr__(self, "q", _as_covariance(self.process_noise, n, "process_noise"))
        object.__setattr__(self, "p0", _as_covariance(self.initial_covariance, n, "initial_covariance"))

    def _designed_poles(self, order: int) -> np.ndarray:
        given = [v is not None for v in (self.time_constant, self.bandwidth, self.poles)]
        require(
            sum(given) == 1,
            "time_constant/bandwidth/poles",
            (self.time_constant, self.bandwidth, self.poles),
            "give exactly one of them",
        )
        if self.poles is not None:
            poles = np.asarray(self.poles, dtype=complex)
            require(poles.shape == (order,), "poles", self.poles, f"need {order} poles (2 + delay states)")
            require(bool(np.all(np.isfinite(poles))), "poles", self.poles, "must be finite")
            require(bool(np.all(np.abs(poles) < 1.0)), "poles", self.poles, "must lie strictly inside the unit circle")
            require(
                np.allclose(np.sort_complex(poles), np.sort_complex(poles.conj())),
                "poles",
                self.poles,
                "complex poles must come in conjugate pairs",
            )
            return poles
        if self.time_constant is not None:
            require_positive("time_constant", self.time_constant, "s")
            tau = float(self.time_constant)
        else:
            require_positive("bandwidth", self.bandwidth, "rad/s")
            tau = 1.0 / float(self.bandwidth)
        poles = first_order_poles(order, self.sample_time, tau)
        require(bool(np.all(np.abs(poles) < 1.0)), "poles", tuple(poles), "must lie strictly inside the unit circle")
        return poles

    @property
    def design_time_constant(self) -> float:
        """Time constant of the slowest designed pole, ``-h / ln|z_max|`` [s] (0 if all poles at 0)."""
        slowest = float(np.max(np.abs(self.closed_loop_poles)))
        return -self.sample_time / np.log(slowest) if slowest > 0 else 0.0

    @property
    def state_feedback(self) -> np.ndarray:
        """``L_r`` of (2.42), shape (1, 2 + d)."""
        return self.feedback_gain[:, :-1]

    @cached_property
    def steady_state_gain(self) -> np.ndarray:
        """Steady-state Kalman gain for ``Q`` and ``R = measurement_noise`` (limit of 2.48-2.50), (n, 1)."""
        return steady_state_kalman_gain(self.model, self.q, self.measurement_noise)


class MeasurementNoiseModel(Protocol):
    """Supplies ``R_k`` each step (online noise estimation, Ch. 4.3)."""

    def update(self, measurement: float) -> float:
        """Take the new force measurement [N] and return ``R_k`` [N^2]."""

    def reset(self) -> None:
        """Forget all past measurements."""


@dataclass(frozen=True)
class AOBOutput:
    """One AOB step.

    Attributes:
        command: acceleration command ``u`` of (2.24), f* in the force
            direction [m/s^2 = (N/s^2)/(N/m)]; always finite.
        force: estimated contact force [N].
        force_rate: estimated force rate [N/s].
        active_state: estimated input disturbance ``p_k`` [m/s^2].
        measurement_used: False when the measurement was rejected (NaN/inf
            or beyond ``force_limit``) and the estimate was held on the
            model prediction.
        noise_variance: ``R_k`` used this step [N^2].
    """

    command: float
    force: float
    force_rate: float
    active_state: float
    measurement_used: bool
    noise_variance: float


class AOBController:
    """Stateful AOB force controller: Kalman active observer + state feedback.

    Each :meth:`step` performs (2.45)/(2.49) prediction, (2.47)/(2.48)/(2.44)/
    (2.50) update with the gain recomputed from the current ``R_k``, then the
    command ``u_k = L_1 f_d - L x_hat_k`` (2.42)-(2.43).
    """

    def __init__(self, design: AOBDesign, noise_model: MeasurementNoiseModel | None = None, f0: float = 0.0) -> None:
        """Create the controller at rest.

        Args:
            design: validated design.
            noise_model: optional online ``R_k`` source (Ch. 4.3); else ``design.measurement_noise``.
            f0: initial contact force [N] (see :meth:`reset`).
        """
        self._design = design
        self._noise_model = noise_model
        self.reset(f0)

    @property
    def design(self) -> AOBDesign:
        """The design in use."""
        return self._design

    @property
    def state_estimate(self) -> np.ndarray:
        """Copy of ``x_hat_k`` (ordering of (2.40))."""
        return self._x.copy()

    @property
    def error_covariance(self) -> np.ndarray:
        """Copy of ``P_k`` (2.50)."""
        return self._p.copy()

    def redesign(self, design: AOBDesign) -> None:
        """Continue with ``design`` (e.g. the same loop for a new stiffness estimate, Ch. 3.2.1),
        keeping the state estimate, its covariance and the last command: the states (force [N],
        force rate [N/s], delayed commands and active state [m/s²]) mean the same in both designs.

        Raises:
            ValueError: if ``design`` has another number of states (another dead time).
        """
        n = self._design.model.phi.shape[0]
        require(design.model.phi.shape[0] == n, "design", design, f"must have {n} states, as the current one")
        self._design = design

    def reset(self, f0: float = 0.0) -> None:
        """Restart at rest at contact force ``f0`` [N].

        ``x_hat = [f0, 0, 0..0, 0]``, ``P = P_0``, last command 0 (at rest the
        plant (2.24) needs ``u = 0``).
        """
        require(bool(np.isfinite(f0)), "f0", f0, "must be a finite force in N")
        n = self._design.model.phi.shape[0]
        self._x = np.zeros(n)
        self._x[0] = float(f0)
        self._p = self._design.p0.copy()
        self._u = 0.0
        self._r = self._design.measurement_noise
        if self._noise_model is not None:
            self._noise_model.reset()

    def step(self, f_desired: float, f_measured: float) -> AOBOutput:
        """Advance one sample.

        Args:
            f_desired: desired contact force [N]; finite, within ``+-force_limit``.
            f_measured: measured contact force [N]; NaN/inf or beyond
                ``+-force_limit`` is held (not used).

        Returns:
            :class:`AOBOutput` with the command ``u_k`` [m/s^2] to apply now.

        Raises:
            ValueError: if ``f_desired`` is not finite or beyond ``force_limit``.
        """
        limit = self._design.force_limit
        require(
            bool(np.isfinite(f_desired)) and abs(f_desired) <= limit,
            "f_desired",
            f_desired,
            f"must be a finite force within +-force_limit = {limit:g} N",
        )
        model = self._design.model
        x_pred = model.phi @ self._x + model.gamma[:, 0] * self._u
        p_pred = model.phi @ self._p @ model.phi.T + self._design.q
        used = bool(np.isfinite(f_measured)) and abs(f_measured) <= limit
        if used:
            if self._noise_model is not None:
                self._r = self._valid_variance(self._noise_model.update(float(f_measured)))
            self._x, self._p = self._correct(x_pred, p_pred, float(f_measured))
        else:
            self._x, self._p = x_pred, p_pred
        self._u = self._design.reference_scale * float(f_desired) - float(self._design.feedback_gain[0] @ self._x)
        return AOBOutput(
            command=self._u,
            force=float(self._x[0]),
            force_rate=float(self._x[1]),
            active_state=float(self._x[-1]),
            measurement_used=used,
            noise_variance=float(self._r),
        )

    def _valid_variance(self, r: float) -> float:
        """The noise model's ``R_k`` if finite and > 0, else the previous one."""
        return float(r) if np.isfinite(r) and r > 0 else self._r

    def _correct(self, x_pred: np.ndarray, p_pred: np.ndarray, y: float) -> tuple[np.ndarray, np.ndarray]:
        """Measurement update (2.44), (2.47)-(2.50): returns ``(x_hat_k, P_k)``."""
        c = self._design.model.c[0]
        innovation_var = float(c @ p_pred @ c) + self._r
        gain = p_pred @ c / innovation_var
        x_new = x_pred + gain * (y - float(c @ x_pred))
        p_new = p_pred - np.outer(gain, c @ p_pred)
        return x_new, 0.5 * (p_new + p_new.T)
