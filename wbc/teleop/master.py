"""The haptic master: a light mass–damper, 1/(m_m s² + c_m s) per axis (Ch. 3.3.1, Fig. 3.5).

The thesis's PHANTOM 1.0A is back-drivable and nearly frictionless, gives force feedback in
translation only and ran at about 10 kHz. Defaults here: 75 g apparent mass at the tip, 0.2 N·s/m
of damping, 8.5 N peak force (the PHANTOM 1.0A's datasheet figures for mass and force; the
damping is this model's choice). Each axis is integrated exactly for a force held over a step.
"""

from __future__ import annotations

import numpy as np

from tasks.base import require_positive


class MasterDevice:
    """Three translational axes of mass ``mass`` (kg) and damping ``damping`` (N·s/m).

    ``step(dt, hand_force, feedback_force)``: the operator's force and the force the device's
    motors apply (N, world axes, each 3-vector) act for ``dt`` s. The motors saturate at
    ``force_limit`` (N, per axis); ``saturated_steps`` counts the steps where they did.
    """

    def __init__(self, mass: float = 0.075, damping: float = 0.2, force_limit: float = 8.5):
        require_positive("mass", mass, "kg")
        require_positive("damping", damping, "N s/m")
        require_positive("force_limit", force_limit, "N")
        self.mass, self.damping, self.force_limit = float(mass), float(damping), float(force_limit)
        self.position = np.zeros(3)
        self.velocity = np.zeros(3)
        self.saturated_steps = 0

    def step(self, dt: float, hand_force: np.ndarray, feedback_force: np.ndarray) -> np.ndarray:
        """Advance ``dt`` s; returns the motors' force actually applied (N, after saturation)."""
        applied = np.clip(np.asarray(feedback_force, dtype=float), -self.force_limit, self.force_limit)
        self.saturated_steps += bool(np.any(applied != feedback_force))
        force = np.asarray(hand_force, dtype=float) + applied
        decay = np.exp(-self.damping / self.mass * dt)
        terminal = force / self.damping
        v0 = self.velocity
        self.position = self.position + terminal * dt + (v0 - terminal) * (1.0 - decay) * self.mass / self.damping
        self.velocity = terminal + (v0 - terminal) * decay
        return applied
