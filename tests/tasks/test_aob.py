"""Tests of the AOB force-control law (tasks/aob.py), Park 2006 Ch. 2.2."""

from __future__ import annotations

import warnings
from collections import deque

import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from tasks.aob import (
    AOBController,
    AOBDesign,
    ackermann,
    continuous_plant,
    discretize_plant,
    first_order_poles,
    split_dead_time,
    steady_state_kalman_gain,
)

CASES = [
    # stiffness [N/m], damping [1/s], h [s], dead time [s]
    (100.0, 0.0, 0.002, 0.006),
    (9000.0, 20.0, 0.002, 0.0065),
    (2000.0, 5.0, 0.001, 0.0013),
    (500.0, 30.0, 0.002, 0.0),
    (6000.0, 10.0, 0.002, 0.0007),
]


def _zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    ad, bd, *_ = scipy.signal.cont2discrete((a, b, np.eye(2), np.zeros((2, 1))), dt, method="zoh")
    return ad, bd


@pytest.mark.parametrize(("k_s", "k_d", "h", "t_d"), CASES)
def test_aob_discretisation_matches_scipy_zoh_split_at_the_delay(k_s, k_d, h, t_d):
    """Phi_1, Gamma_0, Gamma_1 (2.35)-(2.37) equal zoh sub-steps of lengths tau' and h - tau'."""
    plant = discretize_plant(k_s, k_d, h, t_d)
    a, b, _ = continuous_plant(k_s, k_d)
    tau = plant.tau_prime
    phi_h, gamma_h = _zoh(a, b, h)
    phi_late, gamma_late = _zoh(a, b, h - tau) if h - tau > 0 else (np.eye(2), np.zeros((2, 1)))
    _, gamma_early = _zoh(a, b, tau)
    scale = np.max(np.abs(gamma_h))
    np.testing.assert_allclose(plant.phi1, phi_h, rtol=0, atol=1e-12)
    np.testing.assert_allclose(plant.gamma0, gamma_late, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(plant.gamma1, phi_late @ gamma_early, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(plant.gamma0 + plant.gamma1, gamma_h, rtol=0, atol=1e-9 * scale)
    assert (plant.delay_samples - 1) * h + tau == pytest.approx(t_d, abs=1e-15)


def _simulate_delayed_ode(k_s, k_d, h, t_d, inputs):
    """Integrate y'' + k_d y' = k_s u(t - T_d) with piecewise-constant u, sampled at k h."""
    a, b, _ = continuous_plant(k_s, k_d)
    switches = np.arange(len(inputs)) * h + t_d
    x = np.zeros(2)
    samples = [x[0]]
    for k in range(1, len(inputs) + 1):
        t0, t1 = (k - 1) * h, k * h
        cuts = [t0, *[s for s in switches if t0 < s < t1], t1]
        for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
            active = np.nonzero(switches <= lo + 1e-15)[0]
            u = inputs[active[-1]] if active.size else 0.0
            sol = scipy.integrate.solve_ivp(
                lambda _t, s, u=u: a @ s + b[:, 0] * u, (lo, hi), x, method="DOP853", rtol=1e-13, atol=1e-14
            )
            x = sol.y[:, -1]
        samples.append(x[0])
    return np.array(samples)


@pytest.mark.parametrize(("k_s", "k_d", "h", "t_d"), CASES)
def test_aob_discretisation_matches_fine_integration_of_the_delayed_ode(k_s, k_d, h, t_d):
    """The augmented delay model (2.28)-(2.34) reproduces the continuous delayed plant to 1e-9."""
    rng = np.random.default_rng(3)
    inputs = rng.normal(size=12)
    plant = discretize_plant(k_s, k_d, h, t_d)
    x = np.zeros(plant.order)
    y = [0.0]
    for u in inputs:
        x = plant.phi_r @ x + plant.gamma_r[:, 0] * u
        y.append(float((plant.c_r @ x)[0]))
    reference = _simulate_delayed_ode(k_s, k_d, h, t_d, inputs)
    np.testing.assert_allclose(y, reference, rtol=0, atol=1e-9 * np.max(np.abs(reference)))


def test_aob_dead_time_split_follows_thesis_convention():
    """T_d = (d-1) h + tau', 0 < tau' <= h (2.29)-(2.30); 3 samples -> d = 3, tau' = h (Ch. 4.4.1)."""
    assert split_dead_time(0.006, 0.002) == (3, 0.002)
    assert split_dead_time(0.0, 0.002) == (0, 0.002)
    d, tau = split_dead_time(0.0065, 0.002)
    assert d == 4 and tau == pytest.approx(0.0005)
    design = AOBDesign(stiffness=6000.0, time_constant=0.02)
    assert design.model.phi.shape == (6, 6)  # thesis: 6 states with T_d = 3 samples


def test_aob_ackermann_places_designed_poles():
    design = AOBDesign(stiffness=2000.0, damping=10.0, dead_time=0.005, time_constant=0.05)
    plant = design.plant
    closed = plant.phi_r - plant.gamma_r @ design.state_feedback
    expected = first_order_poles(plant.order, design.sample_time, 0.05)
    np.testing.assert_allclose(np.poly(closed), np.poly(expected), atol=1e-9)
    assert design.design_time_constant == pytest.approx(0.05, rel=1e-9)
    np.testing.assert_allclose(design.feedback_gain[0, -1], 1.0)  # L = [L_r 1] (2.43)


def test_aob_ackermann_agrees_with_python_control_acker():
    control = pytest.importorskip("control")
    plant = discretize_plant(800.0, 5.0, 0.002, 0.0045)
    poles = np.array([0.9, 0.5 + 0.2j, 0.5 - 0.2j, 0.1, -0.1])
    np.testing.assert_allclose(
        ackermann(plant.phi_r, plant.gamma_r, poles),
        np.atleast_2d(control.acker(plant.phi_r, plant.gamma_r, poles)),
        rtol=1e-8,
    )


def _exact_plant(k_s, k_d, h, t_d):
    """Discrete plant with the delay realised as a command buffer (independent of Phi_r)."""
    plant = discretize_plant(k_s, k_d, h, t_d)
    d = plant.delay_samples
    history = deque([0.0] * (d + 1), maxlen=d + 1)  # u_{k-1-d} .. u_{k-1}
    x = np.zeros(2)

    def advance(u_prev: float) -> float:
        nonlocal x
        history.append(u_prev)
        late = history[0]
        early = history[1] if d >= 1 else 0.0  # u_{k-d}; Gamma_0 = 0 when d = 0
        x = plant.phi1 @ x + plant.gamma1[:, 0] * late + plant.gamma0[:, 0] * early
        return float(x[0])

    return advance


def _step_response(design, true_stiffness, steps, disturbance=0.0, f_desired=10.0):
    ctrl = AOBController(design)
    advance = _exact_plant(true_stiffness, design.damping, design.sample_time, design.dead_time)
    y, u, forces, active = 0.0, 0.0, [], []
    for _ in range(steps):
        y = advance(u + disturbance)
        out = ctrl.step(f_desired, y)
        u = out.command
        forces.append(y)
        active.append(out.active_state)
    return np.array(forces), np.array(active)


def test_aob_closed_loop_follows_designed_time_constant():
    """Step response at the design stiffness has the designed time constant (within 10 %)."""
    tau = 0.02
    design = AOBDesign(stiffness=6000.0, damping=10.0, time_constant=tau)
    forces, _ = _step_response(design, 6000.0, 400)
    t = np.arange(1, forces.size + 1) * design.sample_time
    remaining = 1.0 - forces / 10.0
    window = (remaining < 0.95) & (remaining > 0.05)
    slope = np.polyfit(t[window], np.log(remaining[window]), 1)[0]
    assert -1.0 / slope == pytest.approx(tau, rel=0.10)
    target = 10.0 * (1 - np.exp(-1))
    i = int(np.argmax(forces >= target))
    t63 = t[i - 1] + (target - forces[i - 1]) / (forces[i] - forces[i - 1]) * design.sample_time
    transport = design.dead_time + design.sample_time  # T_d plus the hold's one-sample latency
    assert t63 - transport == pytest.approx(tau, rel=0.10)
    assert forces[-1] == pytest.approx(10.0, abs=1e-6)


def test_aob_active_state_cancels_input_disturbance_and_stiffness_mismatch():
    """Model-reference behaviour: zero steady-state error with a 0.05 m/s^2 input disturbance at 2x stiffness."""
    design = AOBDesign(stiffness=1000.0, damping=10.0, time_constant=0.02)
    forces, active = _step_response(design, 2000.0, 3000, disturbance=0.05)
    assert forces[-1] == pytest.approx(10.0, abs=1e-4)
    assert active[-1] == pytest.approx(0.05, rel=0.05)


def test_aob_kalman_recursion_converges_to_steady_state_gain():
    design = AOBDesign(stiffness=9000.0, time_constant=0.02, process_noise=1e-3, measurement_noise=0.6)
    ctrl = AOBController(design)
    for _ in range(3000):
        ctrl.step(0.0, 0.0)
    m = design.model
    p1 = m.phi @ ctrl.error_covariance @ m.phi.T + design.q
    gain = p1 @ m.c.T / (m.c @ p1 @ m.c.T + design.measurement_noise)
    np.testing.assert_allclose(gain, design.steady_state_gain, rtol=1e-6)
    np.testing.assert_allclose(gain, steady_state_kalman_gain(m, design.q, 0.6), rtol=1e-6)


def test_aob_reset_starts_at_rest():
    ctrl = AOBController(AOBDesign(stiffness=500.0, time_constant=0.02), f0=7.0)
    for _ in range(50):
        out = ctrl.step(7.0, 7.0)
    assert out.command == pytest.approx(0.0, abs=1e-12)
    assert out.force == pytest.approx(7.0)
    ctrl.reset(3.0)
    assert ctrl.state_estimate[0] == 3.0
    assert np.all(ctrl.state_estimate[1:] == 0.0)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"stiffness": 0.0}, "stiffness"),
        ({"stiffness": -100.0}, "stiffness"),
        ({"stiffness": float("nan")}, "stiffness"),
        ({"sample_time": 0.0}, "sample_time"),
        ({"dead_time": -0.001}, "dead_time"),
        ({"damping": -1.0}, "damping"),
        ({"time_constant": -0.02}, "time_constant"),
        ({"time_constant": None, "bandwidth": 0.0}, "bandwidth"),
        ({"bandwidth": 20.0}, "exactly one"),
        ({"time_constant": None, "poles": (1.1, 0.0, 0.0, 0.0, 0.0)}, "unit circle"),
        ({"time_constant": None, "poles": (0.5, 0.0)}, "poles"),
        ({"process_noise": -1e-3}, "process_noise"),
        ({"process_noise": np.diag([1, 1, 1, 1, 1, -1.0])}, "process_noise"),
        ({"process_noise": np.triu(np.ones((6, 6)))}, "symmetric"),
        ({"initial_covariance": -1.0}, "initial_covariance"),
        ({"measurement_noise": 0.0}, "measurement_noise"),
        ({"measurement_noise": -0.6}, "measurement_noise"),
        ({"force_limit": 0.0}, "force_limit"),
    ],
)
def test_aob_design_rejects_invalid_parameters(kwargs, name):
    params = {"stiffness": 1000.0, "time_constant": 0.02, **kwargs}
    with pytest.raises(ValueError, match=name):
        AOBDesign(**params)


def test_aob_error_message_names_value_and_allowed_range():
    with pytest.raises(ValueError) as info:
        AOBDesign(stiffness=-5.0, time_constant=0.02)
    assert "stiffness" in str(info.value) and "-5.0" in str(info.value) and "> 0" in str(info.value)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_aob_holds_on_invalid_measurement(bad):
    design = AOBDesign(stiffness=2000.0, time_constant=0.02)
    held = AOBController(design)
    for _ in range(20):
        last = held.step(5.0, 1.0)
    m = design.model
    predicted = m.phi @ held.state_estimate + m.gamma[:, 0] * last.command
    covariance = m.phi @ held.error_covariance @ m.phi.T + design.q
    out = held.step(5.0, bad)
    assert not out.measurement_used
    np.testing.assert_allclose(held.state_estimate, predicted)
    np.testing.assert_allclose(held.error_covariance, covariance)  # (2.49) without (2.50)
    for _ in range(500):
        out = held.step(5.0, bad)
        assert np.isfinite(out.command) and np.isfinite(out.force) and np.isfinite(out.active_state)
    out = held.step(5.0, 1.0)
    assert out.measurement_used and np.isfinite(out.command)


def test_aob_output_is_finite_for_extreme_inputs():
    """Implausible measurements (|f| > force_limit) are held like NaN; nothing overflows."""
    ctrl = AOBController(AOBDesign(stiffness=2000.0, time_constant=0.02, force_limit=1e4))
    rng = np.random.default_rng(7)
    junk = [1e308, -1e308, 1e5, float("nan"), float("inf")]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for k in range(400):
            y = junk[k % len(junk)] if k % 3 else rng.normal(scale=1e4)
            out = ctrl.step(1e4 * np.sin(k / 10), y)
            assert all(np.isfinite([out.command, out.force, out.force_rate, out.active_state]))
            assert out.measurement_used == (abs(y) <= 1e4)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), 2e6])
def test_aob_rejects_invalid_desired_force(bad):
    ctrl = AOBController(AOBDesign(stiffness=2000.0, time_constant=0.02))
    with pytest.raises(ValueError, match="f_desired"):
        ctrl.step(bad, 0.0)


def test_redesign_keeps_the_state_and_refuses_another_dead_time():
    from tasks.aob import AOBController, AOBDesign

    law = AOBController(AOBDesign(stiffness=300.0, damping=60.0, bandwidth=20.0), f0=5.0)
    for _ in range(20):
        law.step(8.0, 6.0)
    state, covariance = law.state_estimate, law.error_covariance
    stiffer = AOBDesign(stiffness=6000.0, damping=60.0, bandwidth=20.0)
    law.redesign(stiffer)
    assert law.design is stiffer
    np.testing.assert_array_equal(law.state_estimate, state)
    np.testing.assert_array_equal(law.error_covariance, covariance)
    with pytest.raises(ValueError, match="states"):
        law.redesign(AOBDesign(stiffness=6000.0, dead_time=0.010, damping=60.0, bandwidth=20.0))
