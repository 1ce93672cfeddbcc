"""wbc.bench_lexicographic: DAQP's one-call hierarchy is the cascade's problem, and the report's shape
(its figures are a benchmark, not a test)."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

import robots
from wbc import formulation
from wbc.bench_lexicographic import (
    EQUALITY,
    bench_lexicographic,
    level_residuals,
    lexicographic_problem,
    solve_lexicographic,
)
from wbc.bench_peers import make_stack
from wbc.controller import Controller


@pytest.fixture(scope="module")
def standing():
    """The peer stack on the humanoid at rest with its CoM target 1 cm forward: the CoM and the
    orientations can be met, the posture cannot (it would hold the CoM back), no contact row binds."""
    robot = robots.load("humanoid")
    q0 = robot.configuration("stand")
    stack = make_stack(robot, q0)
    stack.levels[0].tasks[0].target = stack.levels[0].tasks[0].target + np.array([0.01, 0.0, 0.0])
    robot.update(q0, np.zeros(robot.nv))
    return robot, q0, stack, formulation.build(robot, stack)


def test_level_0_is_hard_and_each_level_a_block_of_equalities(standing):
    robot, _, stack, p = standing
    problem = lexicographic_problem(p, stack)
    hard = problem.hard
    m0 = hard.A.shape[0] + hard.C.shape[0]
    assert problem.break_points.tolist() == np.cumsum([m0] + [sum(r.dim for r in level) for level in p.levels]).tolist()
    assert problem.A.shape == (problem.break_points[-1], robot.nv + p.nf)
    assert (problem.sense[: hard.A.shape[0]] == EQUALITY).all() and (problem.sense[hard.A.shape[0] : m0] == 0).all()
    assert (problem.sense[m0:] == EQUALITY).all() and np.array_equal(problem.bu[m0:], problem.bl[m0:])
    # each level's rows are its task rows, scaled by one factor
    J, drift, desired = p.level_matrix(2)
    rows = problem.A[problem.break_points[2] : problem.break_points[3], : robot.nv]
    scale = rows[0, np.flatnonzero(J[0])[0]] / J[0, np.flatnonzero(J[0])[0]]
    assert np.allclose(rows, scale * J, atol=1e-15)
    assert np.allclose(problem.bu[problem.break_points[2] :], scale * (desired - drift), atol=1e-12)


def test_where_no_row_binds_daqp_reaches_every_level_the_cascade_reaches(standing):
    robot, q0, stack, p = standing
    ours = Controller(robots.load("humanoid"), copy.deepcopy(stack), backend="hqp").tick(q0, np.zeros(robot.nv))
    x, flag, seconds = solve_lexicographic(lexicographic_problem(p, stack))
    assert flag == 2 and seconds > 0
    residuals = level_residuals(p, x)
    assert residuals[0] < 1e-6 and residuals[1] < 1e-6  # CoM and orientations met
    assert ours.levels[2].residual > 0.1  # the posture is not
    for level, r in zip(ours.levels, residuals):
        assert abs(r - level.residual) <= 1e-5 * (1.0 + level.residual), (level.name, r, level.residual)
    assert np.linalg.norm(x[: robot.nv] - ours.qdd) <= 1e-5 * np.linalg.norm(ours.qdd)
    broken, _ = lexicographic_problem(p, stack).hard.check(x, 1e-7, 0.0)
    assert not broken


def test_the_report_counts_every_tick_and_is_strict_json():
    report = bench_lexicographic(ticks=15, rho_soft=(1e-6,))
    run = report["daqp"]["1e-06"]
    assert sum(run["exitflags"].values()) == 15
    assert run["tick"]["n"] == run["call"]["n"] == report["ours"]["n"] == 15
    assert run["call"]["median_ms"] < run["tick"]["median_ms"]
    assert set(run["levels"]) == {"level1: com", "level2: chest + hip", "level3: posture"}
    json.dumps(report, allow_nan=False)


@pytest.mark.parametrize("ticks, rho", [(5, (1e-6,)), (20, ()), (20, (0.0,)), (20, (float("nan"),))])
def test_bad_arguments_are_named(ticks, rho):
    with pytest.raises(ValueError, match="ticks|rho_soft"):
        bench_lexicographic(ticks=ticks, rho_soft=rho)
