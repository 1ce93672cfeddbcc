"""wbc.hqp.constraints: level 0's rows, checked on unit rows in x and normalised for the solver."""

from __future__ import annotations

import numpy as np
import pytest

from tasks.limits import TorqueLimits
from tasks.motion import CoMTask
from tasks.stack import Stack
from wbc import formulation
from wbc.hqp.constraints import hard_constraints
from wbc.stacks import feet


def test_rows_are_checked_in_their_normalised_units_and_scaled_for_the_solver(load_robot):
    robot = load_robot("humanoid")
    q = robot.configuration("stand")
    robot.update(q, np.zeros(robot.nv))
    stack = Stack(CoMTask(), contacts=feet(), limits=[TorqueLimits()])
    p = formulation.build(robot, stack)
    hard = hard_constraints(p, stack)
    x = np.zeros(p.nv + p.nf)
    broken, active = hard.check(x, 1e-7, 1e-7)
    # Zero forces: every sole's normal-force and friction rows sit at their bounds, and the
    # floating base's dynamics rows are broken by gravity, in normalised units.
    assert any(name.startswith("contact:l_sole:friction") for name in active)
    residual = np.abs(hard.A[:6] @ x - hard.b[:6]) / np.linalg.norm(hard.A[:6], axis=1)
    assert residual.max() > 1.0
    for i, value in enumerate(residual):
        if value > 1e-7:
            assert broken[f"dynamics:virtual{i}"] == pytest.approx(value)
        else:
            assert f"dynamics:virtual{i}" not in broken
    d = np.concatenate([np.ones(p.nv), np.full(p.nf, robot.mass)])
    unit = hard.unit_rows(d)
    np.testing.assert_allclose(np.linalg.norm(unit.C, axis=1), 1.0)
    x_tilde = np.random.default_rng(0).normal(size=x.size)
    np.testing.assert_allclose(  # the same inequality, over x̃ = x / d
        (unit.C @ x_tilde - unit.u) * np.linalg.norm(hard.C * d, axis=1), hard.C @ (d * x_tilde) - hard.u, rtol=1e-12, atol=1e-9
    )
