"""Force-sensor noise that grows when a contact slides (Park 2006, Ch. 4.3, Fig. 4.8).

The thesis measured the contact-force variance at about 0.6 N² with the PUMA holding still and
about 100 N² once it moved in contact, mainly from friction. This model draws white Gaussian
noise of variance

    σ²(v) = σ²_static + (σ²_moving − σ²_static) (1 − exp(−v / v_scale)),

``v`` the contact point's speed along the surface (m/s): the static variance at rest, the moving
one once the contact slides well above ``v_scale``. The two levels are the thesis's; ``v_scale``
(how fast the noise rises with speed) it does not give, and is this model's choice.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tasks.base import require_positive

__all__ = ["SlidingNoise"]


@dataclass(frozen=True)
class SlidingNoise:
    """Speed-dependent force noise: variances in N², ``speed_scale`` in m/s."""

    static_variance: float = 0.6
    moving_variance: float = 100.0
    speed_scale: float = 0.02

    def __post_init__(self) -> None:
        require_positive("static_variance", self.static_variance, "N^2", allow_zero=True)
        require_positive("moving_variance", self.moving_variance, "N^2", allow_zero=True)
        require_positive("speed_scale", self.speed_scale, "m/s")

    def variance(self, slide_speed: float) -> float:
        """σ² (N²) at the contact's sliding speed (m/s, ≥ 0)."""
        require_positive("slide_speed", slide_speed, "m/s", allow_zero=True)
        rise = 1.0 - np.exp(-slide_speed / self.speed_scale)
        return float(self.static_variance + (self.moving_variance - self.static_variance) * rise)

    def sample(self, rng: np.random.Generator, slide_speed: float) -> float:
        """One noise sample (N) at the contact's sliding speed (m/s)."""
        return float(rng.normal(0.0, np.sqrt(self.variance(slide_speed))))
