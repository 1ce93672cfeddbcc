"""Our certified cascade against DAQP's hierarchical mode: the whole stack in one compiled call.

DAQP solves a lexicographic problem in one call (``daqp.solve(..., break_points=...)``): the
rows up to the first break point are hard, and each later level's rows are made soft and their
violation minimised in turn, then held (DAQP's ``hierarchical.c``). A level's violation is
penalised against ½‖u‖² of its least-distance form with the weight 1/ρ_soft (``rho_soft``), so a
level is met only to about ρ_soft‖u‖, and where a level's solve fails, DAQP returns the point
of the level above it with exitflag 3 (2: every level solved).

The problem is the peer comparison's (``wbc.bench_peers``: the humanoid on both soles, CoM /
chest + hip / posture, the swaying states): level 0's rows over x̃ = x / d (the cascade's unit
rows, equalities as bl = bu) are hard, each of the stack's levels is a block of soft equalities
J x̃ = f* − J̇q̇ (scaled by one factor per level), and what the levels leave free is fixed by
min ½‖x̃‖² (H = I), DAQP's least-distance form. DAQP normalises every row before it measures the
row's slack, so an unmet level's least squares weigh its rows by their norms; the only level
left unmet here, the posture, has rows of unit norm, so its minimisers are the cascade's. The
cascade's regularisation (acceleration energy, then least torque) has no counterpart there, so
torques are not compared; each level's residual, q̈ and level 0's rows are.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass

import daqp
import numpy as np

import robots
from tasks.stack import Stack
from wbc import formulation
from wbc.bench_peers import make_stack, stats_ms, swaying_states
from wbc.controller import Controller
from wbc.formulation import TickProblem
from wbc.hqp.cascade import HARD_TOLERANCE, stack_level_name, variable_scales
from wbc.hqp.constraints import HardConstraints, hard_constraints

RHO_SOFT = (1e-6, 1e-8)
"""DAQP's soft-constraint weights timed (1e-6 is its default)."""
EQUALITY = 5
"""DAQP's ``sense`` of an equality row."""
MET = 1e-6
"""A level's residual more than this (relative to 1 + ‖f*‖) above the cascade's counts as missed."""


@dataclass(frozen=True)
class LexicographicProblem:
    """min ½‖x̃‖² with level 0's rows hard and each level's rows soft, lexicographically:
    bl ≤ A x̃ ≤ bu (``sense`` per row), level i ending at row ``break_points[i]``; x = d x̃;
    ``hard`` is level 0 in x, to check a solution on."""

    A: np.ndarray
    bu: np.ndarray
    bl: np.ndarray
    sense: np.ndarray
    break_points: np.ndarray
    d: np.ndarray
    hard: HardConstraints


def lexicographic_problem(p: TickProblem, stack: Stack, cache: dict | None = None) -> LexicographicProblem:
    """The tick ``p`` of ``stack`` as one DAQP hierarchy (module docstring); ``cache`` as for
    :func:`wbc.hqp.constraints.hard_constraints`."""
    nv, nf = p.nv, p.nf
    d = variable_scales(nv, nf, p.robot.mass)
    hard = hard_constraints(p, stack, cache)
    unit = hard.unit_rows(d)
    rows, upper, lower = [unit.A, unit.C], [unit.b, unit.u], [unit.b, unit.l]
    sense = [np.full(unit.b.size, EQUALITY, np.intc), np.zeros(unit.u.size, np.intc)]
    ends = [unit.b.size + unit.u.size]
    for i in range(len(p.levels)):
        J, drift, desired = p.level_matrix(i)
        F = p.level_force_matrix(i)
        level = np.zeros((J.shape[0], nv + nf))
        level[:, :nv] = J
        if F is not None:
            level[:, nv:] = F * d[nv:]
        scale = 1.0 / max(float(np.abs(level).max(initial=0.0)), 1e-12)
        target = (desired - drift) * scale
        rows.append(level * scale)
        upper.append(target)
        lower.append(target)
        sense.append(np.full(target.size, EQUALITY, np.intc))
        ends.append(ends[-1] + target.size)
    return LexicographicProblem(
        np.vstack(rows), np.concatenate(upper), np.concatenate(lower), np.concatenate(sense), np.array(ends, np.intc), d, hard
    )


def solve_lexicographic(problem: LexicographicProblem, rho_soft: float = RHO_SOFT[0]) -> tuple[np.ndarray, int, float]:
    """x = (q̈, f_c) from one DAQP call, its exitflag and the call's wall time (s)."""
    n = problem.A.shape[1]
    start = time.perf_counter()
    x, _, exitflag, _ = daqp.solve(
        np.eye(n), np.zeros(n), problem.A, problem.bu, problem.bl, problem.sense,
        break_points=problem.break_points, eps_prox=0.0, rho_soft=rho_soft,
    )
    elapsed = time.perf_counter() - start
    return np.asarray(x) * problem.d, int(exitflag), elapsed


def level_residuals(p: TickProblem, x: np.ndarray) -> list[float]:
    """‖J_i q̈ + F_i f_c + J̇_i q̇ − f_i*‖ of every level at x = (q̈, f_c)."""
    out = []
    for i in range(len(p.levels)):
        J, drift, desired = p.level_matrix(i)
        F = p.level_force_matrix(i)
        value = J @ x[: p.nv] + drift - desired
        if F is not None:
            value = value + F @ x[p.nv :]
        out.append(float(np.linalg.norm(value)))
    return out


def bench_lexicographic(ticks: int = 300, rho_soft: tuple[float, ...] = RHO_SOFT) -> dict:
    """Both on the same ``ticks`` swaying states, tick by tick: our ``Controller.tick`` (ProxQP,
    certified), and for each ρ_soft the same robot update and rows, level 0, the stacking and
    the DAQP call (``tick``) and the call alone (``call``); DAQP's exitflags; each level's
    residual above ours (relative to 1 + ‖f*‖: worst, 99th percentile, ticks above ``MET``);
    the hard rows DAQP breaks; q̈'s distance to ours (relative to ‖q̈‖). A tick where DAQP
    returns a non-finite point is counted and left out of the accuracy figures."""
    if ticks < 10:
        raise ValueError(f"ticks must be ≥ 10, got {ticks}")
    if not rho_soft or any(not (np.isfinite(rho) and rho > 0) for rho in rho_soft):
        raise ValueError(f"rho_soft must be finite weights > 0, got {rho_soft}")
    robot, timed = robots.load("humanoid"), robots.load("humanoid")
    q0 = robot.configuration("stand")
    states = swaying_states(robot, q0, duration=ticks * 1e-3)
    ours = Controller(robot, make_stack(robot, q0), backend="hqp")
    stack = make_stack(timed, q0)
    names = [stack_level_name(stack, i) for i in range(len(stack.levels))]
    cache: dict = {}
    our_ticks: list[float] = []
    runs = {rho: {"tick": [], "call": [], "flags": Counter(), "excess": [], "broken": [], "qdd": [], "non-finite": 0} for rho in rho_soft}
    for q, v in states:
        command = ours.tick(q, v)
        our_ticks.append(command.timings["total"])
        our_residuals = [level.residual for level in command.levels[: len(names)]]
        for rho, run in runs.items():
            start = time.perf_counter()
            timed.update(q, v)
            p = formulation.build(timed, stack)
            problem = lexicographic_problem(p, stack, cache)
            x, flag, call = solve_lexicographic(problem, rho)
            run["tick"].append(time.perf_counter() - start)
            run["call"].append(call)
            run["flags"][flag] += 1
            if not np.all(np.isfinite(x)):
                run["non-finite"] += 1
                continue
            desired = [np.linalg.norm(p.level_matrix(i)[2]) for i in range(len(names))]
            run["excess"].append(
                [(r - ref) / (1.0 + f) for r, ref, f in zip(level_residuals(p, x), our_residuals, desired)]
            )
            broken, _ = problem.hard.check(x, 0.0, 0.0)
            run["broken"].append(max(broken.values(), default=0.0))
            run["qdd"].append(float(np.linalg.norm(x[: p.nv] - command.qdd) / max(np.linalg.norm(command.qdd), 1e-12)))
    ours_stats = stats_ms(our_ticks)
    result = {"benchmark": "lexicographic", "ticks": ticks, "ours": ours_stats, "daqp": {}}
    for rho, run in runs.items():
        excess = np.array(run["excess"]).reshape(-1, len(names))
        if not excess.size:
            raise RuntimeError(f"DAQP returned a non-finite point on every tick at rho_soft {rho:g}")
        tick = stats_ms(run["tick"])
        result["daqp"][f"{rho:g}"] = {
            "rho_soft": rho,
            "tick": tick,
            "call": stats_ms(run["call"]),
            "tick_over_ours": tick["median_ms"] / ours_stats["median_ms"],
            "exitflags": {str(flag): count for flag, count in sorted(run["flags"].items())},
            "non_finite_points": run["non-finite"],
            "levels": {
                name: {
                    "worst_excess": float(excess[:, i].max()),
                    "p99_excess": float(np.percentile(excess[:, i], 99)),
                    "ticks_missed": int(np.count_nonzero(excess[:, i] > MET)),
                }
                for i, name in enumerate(names)
            },
            "ticks_breaking_hard_rows": int(np.count_nonzero(np.array(run["broken"]) > HARD_TOLERANCE)),
            "worst_hard_violation": float(max(run["broken"])),
            "qdd_relative_distance": {"median": float(np.median(run["qdd"])), "max": float(max(run["qdd"]))},
        }
    result["daqp_version"] = _daqp_version()
    return result


def _daqp_version() -> str:
    from importlib.metadata import version

    return version("daqp")
