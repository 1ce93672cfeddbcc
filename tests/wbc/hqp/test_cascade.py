"""wbc.hqp.cascade: every failure path forced, and what the command then says."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from tasks.contact import Contact
from tasks.limits import TorqueLimits
from tasks.motion import CoMTask, FrameTask, PostureTask
from tasks.stack import Stack
from wbc import bench_peers
from wbc.compare import CASES
from wbc.controller import Controller
from wbc.hqp import certificate
from wbc.hqp import cascade
from wbc.hqp.cascade import (
    HierarchicalQP,
    _nearest_minimiser_on,
    _nearest_start,
    _on_previous_active_set,
    _regularised_objective,
)
from wbc.hqp import qp as qp_module
from wbc.hqp.qp import QPResult


@pytest.fixture(scope="module")
def binding():
    """A double-support state whose CoP limits bind (QPs are needed on its levels)."""
    case = CASES["humanoid-cop-limit"](np.random.default_rng(1))
    return case, case.states[1]


def _failing(self, stage, H, g, C, l, u):
    return QPResult(np.zeros(H.shape[0]), None, False, "forced failure")


def _no_refinement(M, r, C, l, u, z):
    return z, certificate.certify(M, r, C, l, u, z), 0


def test_binding_task_levels_are_certified(binding):
    case, (q, v) = binding
    controller = Controller(case.robot, copy.deepcopy(case.stack))
    command = controller.tick(q, v)
    assert command.active and controller.hqp.counts["qp"] > 0
    tasks = command.levels[: len(case.stack.levels)]
    assert all(level.optimal for level in tasks)
    for level in command.levels:
        assert level.optimal or level.name in command.warning


def test_the_next_tick_starts_from_the_active_set_and_reaches_the_same_optimum(binding):
    """Ticked again at the same state, every stage is solved on the active set it had, with no
    QP, and the command is the same."""
    case, (q, v) = binding
    controller = Controller(case.robot, copy.deepcopy(case.stack))
    first = controller.tick(q, v)
    qps = controller.hqp.counts["qp"]
    second = controller.tick(q, v)
    assert controller.hqp.counts["qp"] == qps
    solved_on_a_set = [level for level in second.levels if level.detail.startswith("previous tick's active set")]
    assert len(solved_on_a_set) >= qps
    assert np.allclose(second.tau, first.tau, rtol=0.0, atol=1e-9 * np.abs(first.tau).max())


def test_levels_met_at_the_previous_tick_are_solved_in_one_stage(load_robot):
    """On the swaying trajectory the CoM and orientation levels are met: from the second tick
    they are one stage, which gives the command and residuals of solving them one by one."""
    robot = load_robot("humanoid")
    q0 = robot.configuration("stand")
    states = bench_peers.swaying_states(robot, q0, duration=0.02)
    controller = Controller(robot, bench_peers.make_stack(robot, q0))
    for q, v in states:
        command = controller.tick(q, v)
    assert controller.hqp.counts["met in one stage"] == len(states) - 1
    assert all(level.detail.endswith("met in one stage with levels 1–2") for level in command.levels[:2])
    one_by_one = Controller(robot, bench_peers.make_stack(robot, q0)).tick(*states[-1])
    assert not any("one stage" in level.detail for level in one_by_one.levels)
    np.testing.assert_allclose(command.tau, one_by_one.tau, rtol=0, atol=1e-9 * np.abs(one_by_one.tau).max())
    for merged, alone in zip(command.levels[:3], one_by_one.levels):
        assert merged.status == alone.status == "solved" and abs(merged.residual - alone.residual) <= 1e-9 * (1 + alone.residual)


def test_a_run_no_longer_met_is_put_back_and_solved_level_by_level(load_robot, monkeypatch):
    """At rest every level is met; the CoM target then moved 30 cm at once: the CoP limits keep
    the CoM level from being met, each one stage tried is undone, and the command is that of a
    controller solving the levels one by one."""
    robot = load_robot("humanoid")
    q0 = robot.configuration("stand")
    stack = bench_peers.make_stack(robot, q0)
    state = (q0, np.zeros(robot.nv))
    controller = Controller(robot, stack)
    controller.tick(*state)
    attempts = []
    one_stage = HierarchicalQP._met_in_one_stage
    monkeypatch.setattr(HierarchicalQP, "_met_in_one_stage", lambda self, *a: attempts.append(one_stage(self, *a)) or attempts[-1])
    stack.levels[0].tasks[0].target = stack.levels[0].tasks[0].target + np.array([0.3, 0.0, 0.0])
    command = controller.tick(*state)
    alone = Controller(robot, copy.deepcopy(stack)).tick(*state)
    assert attempts and not any(attempts) and controller.hqp.counts["met in one stage"] == 0
    assert controller.hqp.counts["one stage undone"] == len(attempts)
    assert command.levels[0].residual > 1.0 and command.warning == alone.warning == ""
    np.testing.assert_allclose(command.tau, alone.tau, rtol=0, atol=1e-9 * np.abs(alone.tau).max())
    for kept, fresh in zip(command.levels, alone.levels):
        assert kept.status == fresh.status and "one stage" not in kept.detail
        assert abs(kept.residual - fresh.residual) <= 1e-9 * (1 + fresh.residual) or np.isnan(fresh.residual)


@pytest.mark.parametrize("daqp_fails", [False, True])
def test_an_unbound_optimum_is_moved_to_its_feasible_point_nearest_the_start(daqp_fails, monkeypatch):
    """min (z₀ − 1)² s.t. z₁ ≥ 0.5: every (1, z₁ ≥ 0.5) is optimal with no multiplier, the
    least-norm minimiser (1, 0) breaks the row; from the solver's (1, 2), the point nearest the
    start is (1, 0.5), its row at the bound (what the next tick's stage starts from). DAQP solves
    its least-distance problem; where it does not, active-set iterations find the same point."""
    M, r = np.array([[1.0, 0.0]]), np.array([-1.0])
    C, l, u = np.array([[0.0, 1.0]]), np.array([0.5]), np.array([np.inf])
    z_ls, N = np.array([1.0, 0.0]), np.array([[0.0], [1.0]])
    solver_point = np.array([1.0, 2.0])
    found = certificate.certify(M, r, C, l, u, solver_point)
    assert found.ok and found.unconstrained and not found.active[1].any()
    if daqp_fails:
        failed = qp_module.QPResult(np.zeros(2), None, False, "forced failure")
        monkeypatch.setitem(qp_module.DIRECT, "daqp", lambda H, g, C, l, u: failed)
    z, nearest = _nearest_start(M, r, C, l, u, solver_point, found, z_ls, N)
    assert nearest.ok and np.allclose(z, [1.0, 0.5], atol=1e-14) and nearest.active[1].tolist() == [True]


def test_the_minimiser_nearest_the_start_on_the_previous_rows_is_found_over_the_minimisers():
    """The problem above: with the previous tick's row z₁ ≥ 0.5 at its bound, the minimisers
    (1, w) give (1, 0.5), the point solving the stage on that row from its start gives; rows no
    minimiser meets (z₀ ≥ 2) give a point the certificate rejects."""
    M, r = np.array([[1.0, 0.0]]), np.array([-1.0])
    z_ls, N = np.array([1.0, 0.0]), np.array([[0.0], [1.0]])
    C, l, u = np.array([[0.0, 1.0]]), np.array([0.5]), np.array([np.inf])
    held = (np.array([False]), np.array([True]))
    z = _nearest_minimiser_on(C, l, u, held, z_ls, N)
    on_the_rows, found = certificate.solve_on(M, r, C, l, u, held, np.zeros(2))
    assert found.ok and np.allclose(z, [1.0, 0.5], atol=1e-15) and np.allclose(z, on_the_rows, atol=1e-15)
    C, l = np.array([[1.0, 0.0]]), np.array([2.0])
    z = _nearest_minimiser_on(C, l, u, held, z_ls, N)
    assert not certificate.certify(M, r, C, l, u, z).ok


def test_stages_solved_over_their_minimisers_give_the_command_of_solving_on_their_rows(load_robot, monkeypatch):
    """On the swaying trajectory, stages whose previous rows carried no multiplier are solved over
    their minimisers; the commands are those of solving each on its rows from its start."""
    robot = load_robot("humanoid")
    q0 = robot.configuration("stand")
    states = bench_peers.swaying_states(robot, q0, duration=0.05)
    over_minimisers = []
    nearest = cascade._nearest_minimiser_on
    monkeypatch.setattr(cascade, "_nearest_minimiser_on", lambda *a: over_minimisers.append(nearest(*a)) or over_minimisers[-1])
    fast = [command.tau for command in bench_peers.our_ticks(robot, q0, states)]
    assert len(over_minimisers) >= len(states) // 2
    monkeypatch.setattr(cascade, "_nearest_minimiser_on", lambda C, l, u, held, z_ls, N: z_ls)  # never certifies
    on_rows = [command.tau for command in bench_peers.our_ticks(robot, q0, states)]
    np.testing.assert_allclose(fast, on_rows, rtol=0, atol=1e-9 * np.abs(on_rows).max())


def test_a_previous_active_set_whose_point_breaks_a_row_gets_it_added():
    """min ½‖z − (2, 2)‖² s.t. z₀ ≤ 1, z₁ ≤ 1. The previous tick's set {z₁ ≤ 1} gives (2, 1),
    which breaks z₀ ≤ 1; with that row added, (1, 1) certifies, both rows binding."""
    M, r = np.eye(2), np.array([-2.0, -2.0])
    C, l, u = np.eye(2), np.full(2, -np.inf), np.array([1.0, 1.0])
    previous = (np.array([False, True]), np.array([False, False]))
    z, found, detail = _on_previous_active_set(M, r, C, l, u, previous)
    assert found.ok and not found.unconstrained and np.allclose(z, [1.0, 1.0], atol=1e-14)
    assert found.active[0].tolist() == [True, True] and detail == "previous tick's active set with the rows it broke added"


def test_a_previous_active_set_with_a_row_that_no_longer_binds_gets_it_released():
    """min ½‖z − (−1, 2)‖² s.t. z₀ ≤ 1, z₁ ≤ 0: on both rows (1, 0) is feasible but z₀ ≤ 1 pulls
    the wrong way (multiplier −2); released, (−1, 0) certifies on z₁ ≤ 0 alone."""
    M, r = np.eye(2), np.array([1.0, -2.0])
    C, l, u = np.eye(2), np.full(2, -np.inf), np.array([1.0, 0.0])
    previous = (np.array([True, True]), np.array([False, False]))
    z, found, detail = _on_previous_active_set(M, r, C, l, u, previous)
    assert found.ok and np.allclose(z, [-1.0, 0.0], atol=1e-14) and found.active[0].tolist() == [False, True]
    assert detail == "previous tick's active set with a row released"


def test_a_previous_active_set_two_steps_away_is_left_to_the_qp():
    """Two rows to release: one step does not certify, and the stage says nothing was found."""
    M, r = np.eye(2), np.array([1.0, 1.0])
    C, l, u = np.eye(2), np.full(2, -np.inf), np.array([0.0, 0.0])
    previous = (np.array([True, True]), np.array([False, False]))
    _, found, detail = _on_previous_active_set(M, r, C, l, u, previous)
    assert not found.ok and detail == ""


def test_proxqp_alone_certifies_every_stage_of_the_swaying_trajectory(load_robot):
    """The trajectory of ``wbc bench --peers`` (CoP and yaw limits bind): no fallback, no failure."""
    robot = load_robot("humanoid")
    q0 = robot.configuration("stand")
    states = bench_peers.swaying_states(robot, q0, duration=0.15)
    controller = Controller(robot, bench_peers.make_stack(robot, q0))
    for i, (q, v) in enumerate(states):
        command = controller.tick(q, v, t=i * 1e-3)
        assert all(level.optimal for level in command.levels) and command.warning == "", i
    counts = controller.hqp.counts
    assert counts["qp"] + counts["warm"] > 100 and counts["certified"] == counts["qp"] and counts["fallback"] == 0


def test_a_level_proxqp_fails_is_refined_from_the_stage_start(binding, monkeypatch):
    """ProxQP fails: the primal active-set iterations from the stage's start still reach a
    certified optimum (the climb's ProxQP declared feasible stages infeasible)."""
    case, (q, v) = binding
    reference = Controller(case.robot, copy.deepcopy(case.stack)).tick(q, v)
    monkeypatch.setattr(qp_module.QPSolver, "_solve_proxqp", _failing)
    command = Controller(case.robot, copy.deepcopy(case.stack)).tick(q, v)
    assert all(level.optimal for level in command.levels[:3])
    assert any("forced failure; refined from the stage's start" in level.detail for level in command.levels)
    np.testing.assert_allclose(command.qdd, reference.qdd, atol=1e-6 * np.abs(reference.qdd).max())


def test_a_level_proxqp_fails_is_solved_by_the_fallback_and_says_so(binding, monkeypatch):
    case, (q, v) = binding
    reference = Controller(case.robot, copy.deepcopy(case.stack), solver="daqp").tick(q, v)
    monkeypatch.setattr(qp_module.QPSolver, "_solve_proxqp", _failing)
    monkeypatch.setattr("wbc.hqp.cascade.refine", _no_refinement)
    controller = Controller(case.robot, copy.deepcopy(case.stack))
    command = controller.tick(q, v)
    fallback = qp_module.fallback_solver("proxqp")
    assert f"solved:{fallback}" in [level.status for level in command.levels]
    assert f"{fallback}'s solution is certified" in command.warning
    assert "proxqp did not solve it" in command.warning and "forced failure" in command.warning
    assert controller.hqp.counts["fallback"] >= 1
    np.testing.assert_allclose(command.qdd, reference.qdd, atol=1e-6 * np.abs(reference.qdd).max())


def test_a_level_no_solver_solves_is_named_with_what_was_done(binding, monkeypatch):
    case, (q, v) = binding
    monkeypatch.setattr(qp_module.QPSolver, "_solve_proxqp", _failing)
    monkeypatch.setattr("wbc.hqp.cascade.refine", _no_refinement)
    monkeypatch.setitem(qp_module.DIRECT, qp_module.fallback_solver("proxqp"), lambda H, g, C, l, u: _failing(None, 0, H, g, C, l, u))
    command = Controller(case.robot, copy.deepcopy(case.stack)).tick(q, v)
    statuses = [level.status for level in command.levels]
    assert not all(level.optimal for level in command.levels)
    assert set(statuses) <= {"solved", "no freedom left", "suboptimal", "failed", "relaxed"}
    for level in command.levels:
        if not level.optimal:
            assert level.name in command.warning or "level 0 is infeasible" in command.warning
    assert np.all(np.isfinite(command.tau))


def test_a_level_with_no_freedom_still_meets_level_0(load_robot):
    """A task on a contact frame leaves the first level nothing to choose; level 0's contact
    conditions and torque limits must still hold (or be reported broken)."""
    robot = load_robot("humanoid")
    q = robot.configuration("stand")
    feet = [Contact(f, "plane", size=(0.25, 0.11), mu=0.8) for f in ("l_sole", "r_sole")]
    stack = Stack(FrameTask("l_sole") / CoMTask() / PostureTask(), contacts=feet, limits=[TorqueLimits()])
    command = Controller(robot, stack).tick(q, np.zeros(robot.nv))
    assert command.levels[0].status == "no freedom left"
    assert command.warning == ""
    for contact in feet:
        C, d, _ = contact.inequalities()
        assert np.all(C @ command.contact_forces[contact.name] <= d + 1e-7)
    assert np.all(np.abs(command.tau) <= robot.limits.tau_max + 1e-6)


def test_a_lower_level_the_levels_above_fix_takes_no_step(load_robot):
    """Below a posture of every joint nothing is left to move q̈: a chest orientation level there
    reports ``no freedom left`` and changes nothing (the command is that of the stack without it)."""
    robot = load_robot("humanoid")
    q = robot.configuration("stand")
    feet = [Contact(f, "plane", size=(0.25, 0.11), mu=0.8) for f in ("l_sole", "r_sole")]
    chest = FrameTask("torso", axes=("rx", "ry", "rz"), name="chest")
    state = (q, 0.1 * np.random.default_rng(5).normal(size=robot.nv))
    with_chest = Controller(robot, Stack(CoMTask() / PostureTask() / chest, contacts=feet)).tick(*state)
    without = Controller(robot, Stack(CoMTask() / PostureTask(), contacts=copy.deepcopy(feet))).tick(*state)
    assert with_chest.levels[2].status == "no freedom left" and with_chest.warning == ""
    np.testing.assert_allclose(with_chest.tau, without.tau, rtol=0, atol=1e-9)


def test_a_com_task_with_no_contact_reports_its_broken_torque_limits(load_robot):
    """Falling with a tight torque limit: the first level has no freedom to lift the CoM; any
    broken limit is named in the warning."""
    robot = load_robot("humanoid")
    q = robot.configuration("stand")
    command = Controller(robot, Stack(CoMTask() / PostureTask(), limits=[TorqueLimits(scale=1e-3)])).tick(q, np.ones(robot.nv))
    assert np.all(np.abs(command.tau) <= 1e-3 * robot.limits.tau_max + 1e-6) or "torque:" in command.warning
    assert np.all(np.isfinite(command.tau))


def test_a_solver_s_rounding_does_not_reach_the_command(binding, monkeypatch):
    """ProxQP's iterate is not bit-for-bit repeatable from process to process; the command must
    be: the same QPs answered with points 1e-9 apart give identical torques."""
    case, (q, v) = binding
    solve = qp_module.QPSolver.solve
    rng = np.random.default_rng(3)

    def noisy(self, stage, H, g, C, l, u):
        result = solve(self, stage, H, g, C, l, u)
        return QPResult(result.z + 1e-9 * rng.normal(size=result.z.shape), result.dual, result.ok, result.status)

    monkeypatch.setattr(qp_module.QPSolver, "solve", noisy)
    commands = [Controller(case.robot, copy.deepcopy(case.stack)).tick(q, v) for _ in range(3)]
    assert commands[0].active
    for command in commands[1:]:
        np.testing.assert_array_equal(command.tau, commands[0].tau)
        assert [lv.detail for lv in command.levels] == [lv.detail for lv in commands[0].levels]


def test_a_stage_whose_start_is_optimal_needs_no_qp():
    """A level-2 stage of the climb (26 free variables, 106 rows; recorded): ProxQP 0.8 declares
    it primal infeasible although its start, z = 0, meets every row. The rows at a bound there
    block every descent: the start is the optimum, certified by its KKT conditions, and no QP is
    solved (before that check, ProxQP's point's active sets, solved on from the start, certified
    it; the path ``test_a_level_proxqp_fails_is_refined_from_the_stage_start`` forces)."""
    data = np.load(Path(__file__).parent / "data" / "climb_stage_proxqp_infeasible.npz")
    hqp = HierarchicalQP()
    hqp._x, hqp._Z, hqp._C, hqp._l, hqp._u, hqp._first = data["x"], data["Z"], data["C"], data["l"], data["u"], bool(data["first"])
    hqp._warnings = []
    M, r, x, Z = data["M"], data["r"], data["x"], data["Z"]
    C, l, u, _, _ = hqp._reduced_inequalities(x, Z)
    assert np.all((l <= 0) & (u >= 0))  # the start is feasible
    scale = np.abs(M).max()
    H, g = _regularised_objective(M @ Z / scale, (M @ x + r) / scale)
    assert not qp_module.QPSolver("proxqp").solve(1, H, g, C, l, u).ok
    stage = hqp._stage(int(data["index"]), "level2", M, r)
    assert stage.status == "solved" and stage.detail == "optimal at its start"
    assert hqp.counts["optimal at its start"] == 1 and hqp.counts["qp"] == 0 and not hqp._warnings
    np.testing.assert_array_equal(hqp._x, x)
