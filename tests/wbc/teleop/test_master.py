"""The haptic master of Ch. 3.3.1."""

from __future__ import annotations

import numpy as np

from wbc.teleop import MasterDevice


def test_master_is_an_exact_mass_damper_and_saturates() -> None:
    master = MasterDevice(mass=0.1, damping=0.5, force_limit=2.0)
    force = np.array([0.3, 0.0, -0.1])
    for _ in range(10_000):  # 1 s at 10 kHz
        master.step(1e-4, force, np.zeros(3))
    tau = 0.1 / 0.5
    expected_v = force / 0.5 * (1 - np.exp(-1.0 / tau))
    expected_x = force / 0.5 * (1.0 - tau * (1 - np.exp(-1.0 / tau)))
    np.testing.assert_allclose(master.velocity, expected_v, rtol=1e-9)
    np.testing.assert_allclose(master.position, expected_x, rtol=1e-9)
    applied = master.step(1e-4, np.zeros(3), np.array([5.0, -3.0, 1.0]))
    np.testing.assert_array_equal(applied, [2.0, -2.0, 1.0])
    assert master.saturated_steps == 1
