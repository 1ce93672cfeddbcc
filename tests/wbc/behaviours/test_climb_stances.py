"""wbc.behaviours.climb_stances: the humanoid's stances on the climbing ladder, placed to the
millimetre and clear of the rungs and of itself (by MuJoCo's own contacts)."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from wbc.behaviours.climb_stances import PLACEMENT_TOLERANCE, Stance, StanceSolver, places
from wbc.sim import Simulation, scene


@pytest.fixture(scope="module")
def solver():
    return StanceSolver(robots.load("humanoid"))


@pytest.mark.parametrize("stance", [Stance((0, 0), (3, 3)), Stance((1, 0), (3, 3))], ids=str)
def test_a_stance_is_placed_and_touches_nothing_but_its_rungs(solver, stance):
    robot = solver.robot
    q = solver.solve(stance)
    robot.update(q, np.zeros(robot.nv))
    for frame, position in places(stance).items():
        assert np.linalg.norm(robot.frame_placement(frame).translation - position) < PLACEMENT_TOLERANCE, frame
    for sole in ("l_sole", "r_sole"):
        np.testing.assert_allclose(robot.frame_placement(sole).rotation, np.eye(3), atol=0.05)  # flat on its rung
    assert np.all(q[7:] >= robot.limits.q_min) and np.all(q[7:] <= robot.limits.q_max)
    touching = Simulation(robot, scene("climb"), q0=q).penetrations()
    assert not [t for t in touching if not t.startswith(("l_hand–rung", "r_hand–rung"))]  # a grip may touch its rung


def test_a_stance_higher_up_is_the_same_shifted(solver):
    low, high = places(Stance((0, 0), (3, 3))), places(Stance((0, 0), (3, 3)).shifted(2))
    rise = solver.ladder.rung(2) - solver.ladder.rung(0)
    for frame in low:
        np.testing.assert_allclose(high[frame] - low[frame], rise)
