"""The simulated operator of Ch. 3.4."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.teleop import MasterDevice, Press, ScriptedOperator, Travel


def test_operator_travels_then_presses_to_the_wanted_force() -> None:
    """Against a spring 'environment' of 1,000 N/m under z = −0.02 (slave side, felt through s_f)."""
    operator = ScriptedOperator([Travel((0.0, 0.1, 0.0), 0.1), Press("block", force=8.0, speed=0.05, hold=0.5)])
    master, dt, s_p, s_f = MasterDevice(), 1e-4, 2.0, 0.1
    felt, reached = np.zeros(3), []
    for _ in range(80_000):
        slave_z = s_p * master.position[2]
        contact = max(-0.02 - slave_z, 0.0) * 1000.0
        feedback = np.array([0.0, 0.0, s_f * contact]) - 0.5 * master.velocity * np.array([1, 1, 0])
        felt = master.step(dt, operator.force(dt, master.position, master.velocity, felt), feedback)
        if operator.phase == "hold":
            reached.append(contact)
        if operator.done:
            break
    assert operator.done and operator.pressing_reached == [True]
    assert master.position[1] * s_p == pytest.approx(0.1, abs=2e-3)
    assert np.mean(reached) == pytest.approx(8.0, rel=0.1)
    assert master.position[2] * s_p == pytest.approx(0.0, abs=2e-3)  # lifted back

def test_bad_scripts_are_named() -> None:
    with pytest.raises(ValueError, match="target"):
        Travel((0.0, 1.0))
    with pytest.raises(ValueError, match="force"):
        Press("x", force=0.0)
    with pytest.raises(ValueError, match="script"):
        ScriptedOperator([])
