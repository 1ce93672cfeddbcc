"""The felt compliance of (3.27)–(3.28) and (3.33)–(3.35)."""

from __future__ import annotations

import numpy as np
import pytest

from tasks.aob import AOBDesign
from wbc.analysis.telepresence import delay_damping, felt_compliance, slave_force_response


def _design(k: float) -> AOBDesign:
    return AOBDesign(stiffness=k, sample_time=0.002, dead_time=0.006, damping=60.0, bandwidth=20.0)


def test_the_slave_loop_has_unit_gain_and_the_designed_bandwidth() -> None:
    g = slave_force_response(_design(300.0), np.array([1e-3, 20.0]))
    assert abs(g[0]) == pytest.approx(1.0, abs=1e-6)
    assert abs(g[1]) == pytest.approx(1 / np.sqrt(2), abs=0.02)  # a 20 rad/s first-order loop


def test_felt_compliance_tends_to_the_scaled_environment_and_to_the_master() -> None:
    k_s, k_vir = 6000.0, 3000.0
    low = felt_compliance(np.array([1e-3]), np.array([1.0]), k_s, k_vir)[0]
    assert low.real == pytest.approx((k_vir + k_s) / (k_vir * 0.2 * k_s), rel=1e-6)  # (3.27) at s → 0
    stiff_spring = felt_compliance(np.array([1e-3]), np.array([1.0]), k_s, 1e9)[0]
    assert stiff_spring.real == pytest.approx(1 / (0.2 * k_s), rel=1e-5)  # k_vir ≫ k_s: 1/(s_p s_f k_s)
    w = np.array([1e4])
    high = felt_compliance(w, np.array([1e-6]), k_s, k_vir)[0]
    assert abs(high) == pytest.approx(1 / abs(0.075 * (1j * w[0]) ** 2 + 0.2j * w[0]), rel=0.01)


def test_the_delay_adds_the_damping_of_3_35_at_low_frequency() -> None:
    k_s, k_vir, delay, w = 100.0, 1000.0, 0.026, np.array([0.05])
    g = np.array([1.0 + 0j])
    without = 1 / felt_compliance(w, g, k_s, k_vir)[0]
    with_delay = 1 / felt_compliance(w, g, k_s, k_vir, delay=delay)[0]
    added = (with_delay - without) / (1j * w[0])  # an impedance c s: its damping c
    exact = k_vir**2 * 0.2 * 2 * delay / (k_vir + k_s)  # (3.35) at s → 0
    assert added.real == pytest.approx(exact, rel=1e-3)
    assert delay_damping(delay, k_vir) == pytest.approx(2 * delay * k_vir * 0.2)
    assert exact == pytest.approx(delay_damping(delay, k_vir), rel=0.1)  # k_vir ≫ k_s
