"""Online environment-stiffness estimation for haptic teleoperation (Park 2006, Ch. 3.2.1, 3.3.1).

The estimate k̂_s (3.18) is the sum of two low-pass-filtered parts:

* k̂_{s,1} (3.19)–(3.21) integrates how the desired, measured and estimated forces (f_d, f_m,
  f_e: the AOB's Kalman estimate) differ. A measured force far from the estimate (the
  oscillation of an under-estimated stiffness) raises it; an estimate far from the desired force
  (the sluggishness of an over-estimated one) lowers it; each increment weighted by the sigmoid
  σ_d(c, x) = 1/(1 + e^{−cx}) of the relative difference, and k̂_{s,1} ≥ 0:

      Δk̂_{s,1} = k₁|f_m − f_e| σ_d(c, |f_m − f_e|/(|f_e| + a₁) − b₁)
               − k₂|f_d − f_e| σ_d(c, |f_d − f_e|/(|f_e| + a₂) − b₂);

* k̂_{s,2} = k_min + k₃ σ_d(c₀, |f_m| − f₀) (3.22): an environment stiffens as it is pressed harder.

The parameters default to the thesis's (a₁ 1.0, a₂ 0.1, b₁ 1.5, b₂ 1.0, c 5.0, c₀ 0.2, f₀ 20 N,
k₁ = k₂ = 10 m⁻¹, k₃ 3,000 N/m, k_min 100 N/m). The thesis low-pass filters both parts without
saying how; here each is a first-order filter of cut-off ``filter_hz`` (default 10 Hz: a step of
the estimate settles to 2 % in 62 ms, within the 0.1 s the thesis reports).

:func:`virtual_spring_stiffness` is the virtual spring's update (3.29),
k_vir = 2000 σ_d(0.007 (k̂_s − 1000)) + 1000 N/m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tasks.base import require, require_positive

__all__ = ["StiffnessEstimator", "StiffnessParameters", "sigmoid", "virtual_spring_stiffness"]


def sigmoid(c: float, x: float) -> float:
    """σ_d(c, x) = 1/(1 + e^{−cx}) (3.21), computed without overflow."""
    z = c * x
    if z >= 0:
        return 1.0 / (1.0 + math.exp(-z))
    e = math.exp(z)
    return e / (1.0 + e)


def virtual_spring_stiffness(stiffness_estimate: float) -> float:
    """k_vir (N/m) for an estimated environment stiffness k̂_s (N/m) (3.29)."""
    return 2000.0 * sigmoid(0.007, stiffness_estimate - 1000.0) + 1000.0


@dataclass(frozen=True)
class StiffnessParameters:
    """The adaptation law's constants (3.19)–(3.22); forces in N, stiffnesses in N/m."""

    a1: float = 1.0
    a2: float = 0.1
    b1: float = 1.5
    b2: float = 1.0
    c: float = 5.0
    c0: float = 0.2
    f0: float = 20.0
    k1: float = 10.0
    k2: float = 10.0
    k3: float = 3000.0
    k_min: float = 100.0

    def __post_init__(self) -> None:
        for name in ("a1", "a2", "b1", "b2", "c", "c0", "f0", "k1", "k2", "k3", "k_min"):
            require_positive(name, getattr(self, name), "")


class StiffnessEstimator:
    """k̂_s (3.18): ``update(f_d, f_m, f_e)`` once per control period returns the estimate (N/m).

    Args:
        sample_time: the control period h (s).
        parameters: the law's constants (the thesis's by default).
        filter_hz: cut-off of the first-order low-pass filters on both parts (Hz).
        initial: k̂_s at the start (N/m, ≥ 0): k̂_{s,1} starts at what it takes with k̂_{s,2} at
            no force (or at 0); the filters start at their inputs' first values.
    """

    def __init__(
        self,
        sample_time: float,
        parameters: StiffnessParameters | None = None,
        filter_hz: float = 10.0,
        initial: float = 0.0,
    ):
        require_positive("sample_time", sample_time, "s")
        require_positive("filter_hz", filter_hz, "Hz")
        require(math.isfinite(initial) and initial >= 0, "initial", initial, "must be finite and >= 0 N/m")
        self.parameters = parameters or StiffnessParameters()
        self.sample_time = float(sample_time)
        self._alpha = 1.0 - math.exp(-2.0 * math.pi * filter_hz * sample_time)
        self._initial = float(initial)
        self.reset()

    def reset(self) -> None:
        """Back to the start (see ``initial``), the filters empty."""
        p = self.parameters
        unloaded = p.k_min + p.k3 * sigmoid(p.c0, -p.f0)
        self.raw = [max(self._initial - unloaded, 0.0), unloaded]
        self._filtered: list[float] | None = None

    @property
    def estimate(self) -> float:
        """The current k̂_s (N/m): the filtered parts' sum (before any update, their raw sum)."""
        return sum(self._filtered if self._filtered is not None else self.raw)

    def increment(self, f_desired: float, f_measured: float, f_estimated: float) -> float:
        """Δk̂_{s,1} (3.20), N/m."""
        p = self.parameters
        e_me = abs(f_measured - f_estimated)
        e_de = abs(f_desired - f_estimated)
        rise = p.k1 * e_me * sigmoid(p.c, e_me / (abs(f_estimated) + p.a1) - p.b1)
        fall = p.k2 * e_de * sigmoid(p.c, e_de / (abs(f_estimated) + p.a2) - p.b2)
        return rise - fall

    def update(self, f_desired: float, f_measured: float, f_estimated: float) -> float:
        """One step of (3.18)–(3.22) with the forces of this period (N); returns k̂_s (N/m).

        A non-finite force (a failed sensor sample) leaves the estimate where it is."""
        if not all(math.isfinite(f) for f in (f_desired, f_measured, f_estimated)):
            return self.estimate
        p = self.parameters
        self.raw[0] = max(self.raw[0] + self.increment(f_desired, f_measured, f_estimated), 0.0)
        self.raw[1] = p.k_min + p.k3 * sigmoid(p.c0, abs(f_measured) - p.f0)
        if self._filtered is None:
            self._filtered = list(self.raw)
        else:
            self._filtered = [f + self._alpha * (r - f) for f, r in zip(self._filtered, self.raw)]
        return self.estimate
