"""Limits: actuated torques, and joint positions and velocities as bounds on q̈.

Joint limits become acceleration bounds over a look-ahead ``horizon`` h (s): the velocity bound
|q̇ + q̈ h| ≤ v_max and the position bound q_min ≤ q + q̇ h + ½ q̈ h² ≤ q_max give
lower ≤ q̈ ≤ upper on the actuated joints (the floating base has none).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from robots import Robot


EFFORTS = ("absolute", "relative")
"""What the HQP's least-torque stage weighs (see :class:`TorqueLimits`)."""


@dataclass(frozen=True)
class TorqueLimits:
    """|Γᵏ| ≤ scale · tau_max of the description (N·m or N); ``scale`` in (0, 1].

    ``effort`` is what the HQP's last stage, the least torque left free by every level, weighs:
    ``"absolute"`` minimises ‖Γᵏ‖ (the least-norm torque of the analytic back-end, (5.42));
    ``"relative"`` minimises ‖Γᵢ / (scale · tau_max,ᵢ)‖, each motor's share of its own
    capacity, so that a 20 N·m wrist is not spent like a 150 N·m hip. The analytic back-end has
    no such stage and refuses ``"relative"``."""

    scale: float = 1.0
    effort: str = "absolute"

    def __post_init__(self) -> None:
        if not 0 < self.scale <= 1:
            raise ValueError(f"torque limit scale must lie in (0, 1], got {self.scale}")
        if self.effort not in EFFORTS:
            raise ValueError(f"torque limit effort must be one of {EFFORTS}, got {self.effort!r}")

    def bounds(self, robot: Robot) -> np.ndarray:
        """tau_max (k,), N·m or N."""
        return self.scale * robot.limits.tau_max

    def effort_weights(self, robot: Robot) -> np.ndarray | None:
        """The weights (k,), 1/(N·m) or 1/N, the HQP's least-torque stage puts on the torques:
        None for ``"absolute"``, 1 / bounds for ``"relative"`` (``ValueError`` naming the joints
        whose limit is not positive and finite)."""
        if self.effort == "absolute":
            return None
        bounds = self.bounds(robot)
        unusable = {robot.actuated_joints[i]: float(bounds[i]) for i in np.flatnonzero(~(np.isfinite(bounds) & (bounds > 0)))}
        if unusable:
            raise ValueError(f"TorqueLimits(effort={self.effort!r}) divides by each joint's limit; not positive and finite: {unusable}")
        return 1.0 / bounds


@dataclass(frozen=True)
class JointLimits:
    """Position and velocity limits of the actuated joints as q̈ bounds over ``horizon`` s."""

    horizon: float = 0.05

    def __post_init__(self) -> None:
        if not self.horizon > 0:
            raise ValueError(f"joint-limit horizon must be > 0 s, got {self.horizon}")

    def acceleration_bounds(self, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) on the actuated q̈ (k,), rad/s² or m/s²; lower ≤ upper always."""
        h = self.horizon
        q = robot.q[robot.nq - robot.k :]
        v = robot.v[robot.n_virtual :]
        lim = robot.limits
        lower = np.maximum(2 * (lim.q_min - q - v * h) / h**2, (-lim.v_max - v) / h)
        upper = np.minimum(2 * (lim.q_max - q - v * h) / h**2, (lim.v_max - v) / h)
        # Outside a limit already: allow the motion back, never an empty interval.
        return np.minimum(lower, upper), np.maximum(lower, upper)
