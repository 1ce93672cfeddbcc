"""Online stiffness estimation (3.18)–(3.22) and the virtual spring's update (3.29)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tasks.stiffness_estimator import StiffnessEstimator, StiffnessParameters, sigmoid, virtual_spring_stiffness


def test_sigmoid_and_virtual_spring() -> None:
    assert sigmoid(5.0, 0.0) == 0.5
    assert sigmoid(1.0, -800.0) == pytest.approx(0.0) and sigmoid(1.0, 800.0) == 1.0  # no overflow
    assert virtual_spring_stiffness(1000.0) == pytest.approx(2000.0)
    assert virtual_spring_stiffness(100.0) == pytest.approx(2000.0 / (1.0 + math.exp(6.3)) + 1000.0)
    assert virtual_spring_stiffness(1e6) == pytest.approx(3000.0)


def test_increment_is_the_adaptation_law() -> None:
    """(3.20) worked by hand with the thesis's parameters."""
    est = StiffnessEstimator(0.002)
    f_d, f_m, f_e = 10.0, 16.0, 11.0
    rise = 10.0 * 5.0 / (1.0 + math.exp(-5.0 * (5.0 / 12.0 - 1.5)))
    fall = 10.0 * 1.0 / (1.0 + math.exp(-5.0 * (1.0 / 11.1 - 1.0)))
    assert est.increment(f_d, f_m, f_e) == pytest.approx(rise - fall)


def test_oscillation_raises_and_sluggishness_lowers_the_estimate() -> None:
    rng = np.random.default_rng(0)
    stiff = StiffnessEstimator(0.002, initial=1000.0)
    for i in range(200):  # the measurement swings around an estimate that sits on the desired force
        stiff.update(10.0, 10.0 + 20.0 * (-1) ** i, 10.0)
    assert stiff.estimate > 10_000.0
    soft = StiffnessEstimator(0.002, initial=5000.0)
    for _ in range(200):  # measured = estimated, both far below the desired force
        soft.update(10.0, 4.0 + 0.1 * rng.standard_normal(), 4.0)
    assert soft.estimate < 1000.0
    assert soft.raw[0] >= 0.0


def test_the_force_dependent_part_and_its_floor() -> None:
    p = StiffnessParameters()
    est = StiffnessEstimator(0.002, initial=0.0)
    est.update(0.0, 0.0, 0.0)
    assert est.raw == [0.0, pytest.approx(p.k_min + p.k3 * sigmoid(p.c0, -p.f0))]
    for _ in range(500):
        est.update(40.0, 40.0, 40.0)
    assert est.raw[1] == pytest.approx(p.k_min + p.k3 * sigmoid(p.c0, 20.0))
    assert est.estimate == pytest.approx(sum(est.raw), rel=1e-6)  # the filters have converged


def test_the_filter_sets_how_fast_the_estimate_follows() -> None:
    fast, slow = StiffnessEstimator(0.002, filter_hz=50.0), StiffnessEstimator(0.002, filter_hz=2.0)
    for est in (fast, slow):
        est.update(0.0, 0.0, 0.0)
        for _ in range(25):  # 50 ms of a large jump in k̂_{s,2}
            est.update(40.0, 40.0, 40.0)
    target = sum(fast.raw)
    assert abs(fast.estimate - target) < 0.05 * target < abs(slow.estimate - target)


def test_a_failed_sample_leaves_the_estimate_and_bad_parameters_are_named() -> None:
    est = StiffnessEstimator(0.002, initial=500.0)
    est.update(1.0, 1.0, 1.0)
    before = est.estimate
    assert est.update(1.0, float("nan"), 1.0) == before
    with pytest.raises(ValueError, match="k3"):
        StiffnessParameters(k3=-1.0)
    with pytest.raises(ValueError, match="filter_hz"):
        StiffnessEstimator(0.002, filter_hz=0.0)
    with pytest.raises(ValueError, match="initial"):
        StiffnessEstimator(0.002, initial=-5.0)
