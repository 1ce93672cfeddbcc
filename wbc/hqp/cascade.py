"""The stack as a strict hierarchy of QPs (a cascade), solved by ProxQP each tick.

Decision variables x = (q̈, f_c): joint accelerations (nv) and the rigid contacts' forces on the
environment (m_c); a level's rows may act on both (a contact-force task, ``tasks.internal_force``).
Torques follow from (5.2): Γᵏ = S (A q̈ + b + g + J_cᵀ f_c). Level 0 is hard
(``wbc.hqp.constraints``); levels 1…N are the user's, level i solving

    min ½‖J_i q̈ + F_i f_c + J̇_i q̇ − f_i*‖²   s.t. level 0 and J_j q̈ + F_j f_c = (its value at
                                              the optimum of level j)  for every j < i,

(F_i = 0 but for contact-force tasks), so each level keeps the task accelerations the levels
above reached (their optimal residuals).
Then two regularisation levels make the solution unique as the analytic back-end does
(``wbc.analytic.pipeline``): the acceleration energy ½ (q̈ − q̈₀)ᵀ A (q̈ − q̈₀), q̈₀ the
contact-consistent motion under zero torque (5.34–5.37), then, with q̈ fixed, the torque norm
½‖Γᵏ‖² (App. A), which removes the internal forces — or, with ``TorqueLimits(effort="relative")``,
½‖Γᵢ / τ_max,ᵢ‖², each motor's share of its capacity.

Solved by null-space reduction: after each level, x = x̂ + Z z with Z a basis of the null space of
level 0's equalities and of every level's optimal value (a convex least-squares level's optimal
set is exactly its feasible points with the optimal J_i q̈, however many inequalities bind), so
the levels above hold exactly by construction. Forces are scaled by the robot's mass (accelerations
of the whole body), so that every variable has one scale. A stage is solved exactly on a guessed
active set and certified by its KKT conditions (``wbc.hqp.certificate``): first the active set it
had at the previous tick (in a closed loop it rarely changes; where it no longer certifies,
changed by one step: the rows its point breaks added, or one row released); where it had none,
or its rows carry no multiplier, the unconstrained least-squares step, and where that breaks a
row, the minimiser nearest the start with the previous tick's rows at their bound
(``_nearest_minimiser_on``); the stage's start itself
where it is the optimum (below the first stage the bounds contain it); then the chosen QP
solver's active sets, solved on from the stage's start (failing that: nearest the solver's
point, refined by primal active-set iterations — from the solver's point, or from the stage's
start where the solver failed: ProxQP declared feasible climbing stages infeasible — and
re-solved on the result's active set from the stage's start), so that the solver's rounding
never reaches the command (``_canonical``); an optimum that needs no multiplier is moved to the
feasible minimiser nearest the stage's start, whose rows at a bound the next tick starts from
(``_nearest_start``).
Consecutive levels all met at the previous tick are solved as one stage over their stacked rows,
kept only where every one of them is met again (their lexicographic optimum is then the set where
all are met), else undone and solved one by one (``_met_in_one_stage``).
A level reports ``solved`` only with such a certificate; otherwise the fallback solver is tried
(quadprog where installed, else DAQP) and, failing that, the level says what it is
(``suboptimal``, ``failed``) and ``Command.warning`` says which level, by how much and what was
done. After the last stage every hard row is checked at the command, and any row broken by more
than ``HARD_TOLERANCE`` is named in the warning.
"""

from __future__ import annotations

import functools
import math
import time
from collections import Counter
from collections.abc import Hashable
from dataclasses import dataclass, field

import numpy as np

from tasks.stack import Stack
from wbc.formulation import TickProblem
from wbc.hqp.certificate import (
    FEASIBILITY,
    ActiveSet,
    Certificate,
    active_set,
    certify,
    guesses,
    held_rows,
    met_floor,
    most_negative_multiplier,
    polish,
    refine,
    solve_on,
)
from wbc.hqp.constraints import hard_constraints
from wbc.hqp.linalg import least_squares, least_squares_and_null_space, null_space, psd_pseudo_inverse
from wbc.hqp.qp import DIRECT, QPSolver, fallback_solver

LEVEL_METRICS = ("euclidean", "task-inertia")
NEGLIGIBLE = 1e-12
"""A level whose reduced rows are below this fraction of their full size has no freedom left."""
MET = 1e-9
"""A level whose residual is below this (relative to 1 + ‖f*‖) counts as met."""
ACTIVE_TOLERANCE = 1e-7
"""An inequality whose slack is below this (normalised units) is reported active."""
TIKHONOV = 1e-6
"""Regularisation of a stage's unit-scaled Hessian for the QP solver (see ``_regularised_objective``)."""
REFINE_FROM = 1e-5
"""A solver point breaking no row by more than this is refined by active-set iterations."""
ACCEPTABLE = 1e-8
"""An uncertified stage's point is still taken (status ``suboptimal``) if it breaks no row by more."""
HARD_TOLERANCE = 1e-7
"""A hard row broken by more than this (normalised units) at the command is reported."""


@dataclass(frozen=True)
class LevelReport:
    """How one level was solved: residual ‖J q̈ + J̇q̇ − f*‖, status, wall time (s), details.

    Levels met in one stage (``HierarchicalQP._met_in_one_stage``) share its time equally and
    say so in ``detail``.

    ``status`` is ``solved`` (certified optimal given the levels above), ``solved:quadprog`` or
    ``solved:daqp`` (the chosen solver failed, the fallback's solution is certified; see
    ``wbc.hqp.qp.fallback_solver``), ``no freedom left`` (the levels above
    fix it), ``closed-form`` (analytic back-end), ``relaxed`` (level 0 infeasible, see the
    command's warning), ``suboptimal`` (feasible, not certified) or ``failed`` (no step taken).
    """

    name: str
    residual: float
    status: str
    time: float
    detail: str = ""

    @property
    def optimal(self) -> bool:
        """Whether the level is certified at the optimum it can reach."""
        return self.status in ("solved", "solved:quadprog", "solved:daqp", "no freedom left", "closed-form")


@dataclass
class QPSolution:
    """x = (q̈, f_c), per-level reports, the active inequalities, and what went wrong if anything."""

    qdd: np.ndarray
    f_c: np.ndarray
    levels: list[LevelReport]
    active: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


@dataclass
class _Stage:
    status: str
    detail: str = ""


class HierarchicalQP:
    """A strict cascade of QPs over x = (q̈, f_c); see the module docstring.

    ``counts`` tallies, over the controller's life, the stages solved on the previous tick's
    active set (``warm``), those that needed a QP (``qp``), those the chosen solver's active set
    certified (``certified``), those the fallback rescued (``fallback``), those left
    uncertified (``uncertified``), those whose start was their optimum (``optimal at its start``,
    no QP needed), the runs of met levels solved as one stage (``met in one stage``) and those
    tried so but undone (``one stage undone``, the stage's own tallies then dropped).
    """

    def __init__(self, solver: str = "proxqp", level_metric: str = "euclidean"):
        """``level_metric`` weighs the residual of a level that cannot be met: "task-inertia"
        minimises ‖Λ_j r_j‖, the least squares in task-force space of App. A (Λ_j of (5.24)),
        which is what the analytic back-end realises; "euclidean" (the default) minimises ‖r_j‖.
        A level is always solved first in the Euclidean metric (well conditioned); only if it
        is not met, and the metric is "task-inertia", is it solved again in that metric (a level
        with contact-force rows, which have no task inertia, stays Euclidean)."""
        if level_metric not in LEVEL_METRICS:
            raise ValueError(f"level_metric must be one of {LEVEL_METRICS}, got {level_metric!r}")
        self.level_metric = level_metric
        self.qp = QPSolver(solver)
        self.solver = solver
        self.fallback = fallback_solver(solver)
        self.counts: Counter[str] = Counter()
        self._memory: dict[Hashable, tuple[np.ndarray, np.ndarray, bool]] = {}
        self._met: tuple[bool, ...] = ()
        self._rows_cache: dict = {}

    def forget(self) -> None:
        """Drop the previous tick's active sets (call when the stack's structure changes)."""
        self._memory.clear()
        self._met = ()

    def solve(self, p: TickProblem, stack: Stack) -> QPSolution:
        """Solve the cascade at the tick ``p``; every level reported, every failure named."""
        nv, nf = p.nv, p.nf
        hard = hard_constraints(p, stack, self._rows_cache)
        # Forces as accelerations of the whole mass: the variables x̃ = x / d share one scale.
        d = variable_scales(nv, nf, p.robot.mass)
        scaled = hard.unit_rows(d)
        self._x, self._Z = least_squares_and_null_space(scaled.A, -scaled.b)
        self._C, self._l, self._u = scaled.C, scaled.l, scaled.u
        self._first = True
        self._warnings: list[str] = []
        metric = _TaskInertia(p) if self.level_metric == "task-inertia" else None
        reports: list[LevelReport] = []
        levels = [_level_rows(p, i, d) for i in range(len(p.levels))]
        met: list[bool] = []
        i = 0
        while i < len(levels):
            end = self._met_before_until(i, len(levels))
            if end > i + 1 and self._met_in_one_stage(stack, levels, i, end, reports, met):
                i = end
                continue
            start = time.perf_counter()
            name = stack_level_name(stack, i)
            level = levels[i]
            x, Z = self._x, self._Z
            stage = self._stage(i, name, level.M, level.r)
            residual = level.residual(self._x)
            met_here = residual <= self._floor
            if metric is not None and not level.forces and residual > MET * (1.0 + np.linalg.norm(level.desired)):
                # The level cannot be met: redo it as least squares in task-force space (App. A).
                self._x, self._Z = x, Z
                Lambda = metric.inertia(level.J)
                stage = self._stage(i, name, Lambda @ level.M, Lambda @ level.r)
                residual = level.residual(self._x)
                self._null = null_space(level.M @ Z, Z.shape[1])  # Λ may be singular: hold all of J
            self._hold()
            met.append(met_here)
            reports.append(LevelReport(name, residual, stage.status, time.perf_counter() - start, stage.detail))
            i += 1
        self._met = tuple(met)
        q_free = np.abs(self._Z[:nv]).max(initial=0.0) >= NEGLIGIBLE  # else A's factorisation is not needed
        for name, objective, last in (  # nothing holds the last stage's quantity
            ("regularisation:acceleration-energy", (lambda: _energy_objective(p)) if q_free else None, False),
            ("regularisation:torque", lambda: _effort_objective(p, stack, d), True),
        ):
            start = time.perf_counter()
            stage = _Stage("no freedom left")
            if objective is not None:
                stage = self._stage(len(reports), name, *objective(), last=last)
                if not last:
                    self._hold()
            reports.append(LevelReport(name, float("nan"), stage.status, time.perf_counter() - start, stage.detail))
        x = self._x * d
        broken, active = hard.check(x, HARD_TOLERANCE, ACTIVE_TOLERANCE)
        if broken:
            worst = sorted(broken.items(), key=lambda item: -item[1])
            listed = ", ".join(f"{name} by {v:.3g}" for name, v in worst[:8])
            more = f" and {len(worst) - 8} more" if len(worst) > 8 else ""
            self._warnings.append(f"hard constraints broken by the command (normalised rows): {listed}{more}")
        return QPSolution(x[:nv], x[nv:], reports, active, self._warnings)

    def _met_before_until(self, i: int, n_levels: int) -> int:
        """The end of the run of levels from i that were all met at the previous tick (i + 1 if
        level i was not, or the stack has changed since)."""
        end = i + 1
        if len(self._met) == n_levels and self._met[i]:
            while end < n_levels and self._met[end]:
                end += 1
        return end

    def _met_in_one_stage(self, stack: Stack, levels: list[_LevelRows], i: int, end: int, reports, met) -> bool:
        """Levels i … end − 1 solved as one stage over their stacked rows, kept if that stage is
        solved with every one of them met: where each level reaches zero, the run's lexicographic
        optimum is the set where all are met, which is what the one stage finds (on the swaying
        states of ``wbc bench --peers``, the CoM and the orientations: a tenth of the tick). Else
        everything is put back as it was and the levels are solved one by one."""
        start = time.perf_counter()
        saved = (self._x, self._Z, self._C, self._l, self._u, self._first, len(self._warnings), self.counts.copy())
        x = self._x
        run = levels[i:end]
        if (i, end) not in self._memory:
            self._seed_memory((i, end), range(i, end))
        name = f"levels {i + 1}–{end} in one stage"
        stage = self._stage((i, end), name, np.vstack([level.M for level in run]), np.concatenate([level.r for level in run]))
        residuals = [level.residual(self._x) for level in run]
        if stage.status == "solved" and all(residual <= level.floor(x) for level, residual in zip(run, residuals)):
            self._hold()
            self.counts["met in one stage"] += 1
            elapsed = (time.perf_counter() - start) / len(run)
            detail = f"{stage.detail}; met in one stage with levels {i + 1}–{end}"
            for j, residual in enumerate(residuals, start=i):
                reports.append(LevelReport(stack_level_name(stack, j), residual, stage.status, elapsed, detail))
                met.append(True)
            return True
        self._x, self._Z, self._C, self._l, self._u, self._first, n_warnings, self.counts = saved
        del self._warnings[n_warnings:]
        self.counts["one stage undone"] += 1
        return False

    def _seed_memory(self, key: Hashable, stages: range) -> None:
        """Start the stage ``key`` from the union of the active sets the ``stages`` had at the
        previous tick (where each had one, over the same rows)."""
        remembered = [self._memory.get(j) for j in stages]
        if any(m is None or m[0].shape != remembered[0][0].shape for m in remembered):
            return
        upper = np.logical_or.reduce([m[0] for m in remembered])
        lower = np.logical_or.reduce([m[1] for m in remembered]) & ~upper
        self._memory[key] = (upper, lower, any(m[2] for m in remembered))

    # ---- one stage ------------------------------------------------------------------------------

    def _stage(self, index: Hashable, name: str, M: np.ndarray, r: np.ndarray, last: bool = False) -> _Stage:
        """min ½‖M x + r‖² over x = x̂ + Z z under the inequalities; updates x̂ and sets the null
        space the next stages keep (``self._null``; none may be set after the ``last`` stage) and
        the residual ‖M x + r‖ below which the level counts as met (``self._floor``, as
        :func:`~wbc.hqp.certificate.met_floor` at the stage's scale).

        In turn, until one certifies: the stage solved on the active set this stage had at the
        previous tick, or on it changed by one step (``_on_previous_active_set``), if its rows
        bound the solution then; the unconstrained least-squares step; where its previous rows
        carried no multiplier, the minimiser nearest the start with them at their bound; the
        stage on the previous tick's active set, if not tried yet; the start itself; the chosen
        QP solver's active sets, solved on from the stage's start, else nearest its point and
        refined by primal active-set iterations
        (from the stage's start if the solver failed and the start is feasible); the fallback
        solver's. A level below the first that the levels above fix returns at once.
        """
        x, Z = self._x, self._Z
        k = Z.shape[1]
        scale = _scale(M)
        Mz = (M @ Z) / scale
        fixed = k == 0 or np.abs(Mz).max(initial=0.0) < NEGLIGIBLE
        self._floor = -1.0  # below it the level counts as met (never where the levels above fix it)
        if fixed and not self._first:
            # The levels above fix this one, and x meets level 0's rows: it did at the stage
            # above, whose bounds contained it (the final check would name any row broken).
            self._null = None
            return _Stage("no freedom left")
        rz = (M @ x + r) / scale
        self._floor = scale * met_floor(math.sqrt(rz @ rz))
        C, l, u, movable, fixed_ok = self._reduced_inequalities(x, Z)
        first, self._first = self._first, False
        remembered, binding = self._remembered(index, movable)
        if fixed:
            self._null = np.eye(k)
            if fixed_ok and _feasible(C, l, u, np.zeros(k)):
                return _Stage("no freedom left")
            # Only the first stage can start infeasible: find the nearest feasible point.
            Mz, rz = np.zeros((0, k)), np.zeros(0)
            z_ls = np.zeros(k)
        else:
            if fixed_ok and binding:
                # Rows bound this stage at the previous tick: they most likely still do, and the
                # unconstrained step would break them. Only the null space is needed once it
                # certifies, and none after the last stage (the least-squares step as well cost
                # 0.18 M more instructions a tick on the swaying states).
                z, certificate, detail = _on_previous_active_set(Mz, rz, C, l, u, remembered)
                if certificate.ok and not certificate.unconstrained:
                    self.counts["warm"] += 1
                    self._null = None if last else null_space(Mz, k)
                    return self._take_certified(index, movable, z, certificate, "solved", detail)
                # Not certified, or certified without a multiplier (the rows no longer bind): the
                # least-squares step, nearest the stage's start, where it is feasible.
                remembered = None
            z_ls, self._null = least_squares_and_null_space(Mz, rz)
        if fixed_ok and _feasible(C, l, u, z_ls):
            return self._take(index, movable, z_ls, active_set(C, l, u, z_ls), "solved", "least-squares step", False)
        if not fixed_ok:
            return self._relax(name, Mz, rz, "level 0's fixed rows are broken") if first else self._fail(name, "fixed rows broken")
        M_qp, r_qp = (Mz, rz) if Mz.shape[0] else (np.eye(k), np.zeros(k))
        if remembered is not None:
            # A stage with rows gets here only where its previous rows carried no multiplier (else
            # they were tried above): its point is most likely the minimiser nearest the start
            # with them at their bound again.
            minimisers = (z_ls, self._null) if Mz.shape[0] and self._null.shape[1] else None
            z, certificate, detail = _on_previous_active_set(M_qp, r_qp, C, l, u, remembered, minimisers)
            if certificate.ok:
                self.counts["warm"] += 1
                return self._take_certified(index, movable, z, certificate, "solved", detail)
        # Below the first stage the bounds contain the start (at the first, certify finds it
        # infeasible where it is): where the rows at a bound there block every descent, the start
        # is the optimum (and the one nearest itself). Such stages,
        # dozens of rows at a bound in 20 free directions, cost ProxQP 400–1,000 iterations
        # (7–17 ms) in the jump, and DAQP called them infeasible.
        origin = np.zeros(k)
        certificate = certify(M_qp, r_qp, C, l, u, origin)
        if certificate.ok:
            self.counts["optimal at its start"] += 1
            return self._take_certified(index, movable, origin, certificate, "solved", "optimal at its start")
        self.counts["qp"] += 1
        H, g = _regularised_objective(M_qp, r_qp)
        tried, best = [], None
        for solver in (self.qp.name, self.fallback) if self.fallback != self.qp.name else (self.qp.name,):
            result = self.qp.solve(index, H, g, C, l, u) if solver == self.qp.name else DIRECT[solver](H, g, C, l, u)
            # Solved on the solver's active sets from the stage's start: a point that certifies is
            # then the canonical one already.
            sets = guesses(C, l, u, result.z, result.dual)
            z, certificate = polish(M_qp, r_qp, C, l, u, np.zeros(k), sets)
            canonical = certificate.ok
            if not canonical:  # nearest the solver's point instead, the most likely to be feasible
                z, certificate = polish(M_qp, r_qp, C, l, u, result.z, sets)
            words = result.status
            from_start = not result.ok and solver == self.qp.name and _feasible(C, l, u, np.zeros(k))
            if not certificate.ok and from_start:
                # The solver failed (ProxQP declared infeasible a stage its start meets, or
                # stopped at its cap): the active-set iterations from the start instead.
                z, certificate, iterations = refine(M_qp, r_qp, C, l, u, np.zeros(k))
                words += f"; refined from the stage's start in {iterations} active-set iterations"
            elif not certificate.ok and certificate.violation <= REFINE_FROM:
                z, certificate, iterations = refine(M_qp, r_qp, C, l, u, z)
                words += f", refined in {iterations} active-set iterations"
            if not canonical:
                z, certificate = _canonical(M_qp, r_qp, C, l, u, z, certificate)
            if certificate.ok and certificate.unconstrained and Mz.shape[0]:
                z, certificate = _nearest_start(Mz, rz, C, l, u, z, certificate, z_ls, self._null)
            tried.append(f"{words}: KKT violation {certificate.violation:.1e}, stationarity {certificate.stationarity:.1e}")
            if certificate.ok:
                if solver == self.qp.name:
                    self.counts["certified"] += 1
                    return self._take_certified(index, movable, z, certificate, "solved", tried[-1])
                self.counts["fallback"] += 1
                self._warnings.append(f"{name}: {self.qp.name} did not solve it ({tried[0]}); {solver}'s solution is certified")
                return self._take_certified(index, movable, z, certificate, f"solved:{solver}", "; then ".join(tried))
            if best is None or _better(certificate, best[1]):
                best = (z, certificate)
        detail = "; then ".join(tried)
        self.counts["uncertified"] += 1
        z, certificate = best
        if certificate.violation <= ACCEPTABLE:
            self._warnings.append(f"{name}: not certified optimal ({detail}); the best feasible point found is used")
            return self._take_certified(index, movable, z, certificate, "suboptimal", detail)
        if first:
            return self._relax(name, Mz, rz, detail)
        return self._fail(name, detail)

    def _take(self, index, movable, z, active: ActiveSet, status: str, detail: str, binding: bool) -> _Stage:
        """Step to z and remember its active set (``binding``: whether its rows carry multipliers)."""
        self._x = self._x + self._Z @ z
        self._remember(index, movable, active, binding)
        return _Stage(status, detail)

    def _take_certified(self, index, movable, z, certificate: Certificate, status: str, detail: str) -> _Stage:
        """:meth:`_take` with the active set of z's certificate, binding where it needs a multiplier."""
        return self._take(index, movable, z, certificate.active, status, detail, not certificate.unconstrained)

    def _fail(self, name: str, detail: str) -> _Stage:
        self._warnings.append(f"{name}: no feasible step found ({detail}); the level took no step")
        return _Stage("failed", detail)

    def _remembered(self, index: Hashable, movable: np.ndarray) -> tuple[ActiveSet | None, bool]:
        """The active set this stage had at the previous tick, over the rows z can move now
        (None if it had none, or level 0's rows have changed since), and whether its rows bound
        the stage's solution (carried multipliers)."""
        remembered = self._memory.get(index)
        if remembered is None or remembered[0].shape != movable.shape:
            return None, False
        upper, lower, binding = remembered
        rows = (upper, lower) if movable.all() else (upper[movable], lower[movable])
        return rows, binding and bool(rows[0].any() or rows[1].any())

    def _remember(self, index: Hashable, movable: np.ndarray, active: ActiveSet, binding: bool) -> None:
        """Keep the stage's active set (as masks over level 0's inequality rows) for the next
        tick, and whether it bound the solution."""
        at_upper, at_lower = active
        if not movable.all():
            at_upper, at_lower = _spread(at_upper, movable), _spread(at_lower, movable)
        self._memory[index] = (at_upper, at_lower, binding)

    def _relax(self, name: str, Mz: np.ndarray, rz: np.ndarray, detail: str) -> _Stage:
        """Level 0 has no feasible point: drop its inequalities for this tick (the command's
        broken rows are then named by the final check)."""
        n = self._C.shape[1]
        self._C, self._l, self._u = np.zeros((0, n)), np.zeros(0), np.zeros(0)
        z, self._null = least_squares_and_null_space(Mz, rz) if Mz.shape[0] else (np.zeros(self._Z.shape[1]), self._null)
        self._x = self._x + self._Z @ z
        self._warnings.append(
            f"level 0 is infeasible ({detail}): the inequalities (contact conditions, limits) were dropped for this "
            f"tick, from {name} on"
        )
        return _Stage("relaxed", detail)

    def _reduced_inequalities(self, x: np.ndarray, Z: np.ndarray):
        """l ≤ C (x + Z z) ≤ u as unit rows in z, the mask of level 0's rows z can move, and
        whether x meets the rows it cannot.

        After the first stage, x met every row to the stages' tolerance; the bounds are widened to
        contain z = 0, so that a level is never made infeasible by the rounding of the one above
        it, and no further: widened by ``FEASIBILITY`` too, every stage moved its active rows out
        by as much (a stage is solved exactly on its active set): after four stages the CoP and
        friction rows of a 15 cm state of ``test_optimality`` were broken by 2.5e-8 N, and its
        reference, allowed that much, reached 0.25 % lower on the posture level.
        """
        C, l, u = self._C, self._l, self._u
        Cx = C @ x
        Cz = C @ Z
        norms = np.sqrt(np.einsum("ij,ij->i", Cz, Cz))
        movable = norms > 1e-9
        lower, upper = l - Cx, u - Cx
        fixed_ok = True
        if not movable.all():
            fixed = ~movable
            fixed_ok = bool(np.all((lower[fixed] <= HARD_TOLERANCE) & (upper[fixed] >= -HARD_TOLERANCE)))
            Cz, norms, lower, upper = Cz[movable], norms[movable], lower[movable], upper[movable]
        scale = 1.0 / norms
        if not self._first:
            lower = np.minimum(lower, 0.0)
            upper = np.maximum(upper, 0.0)
        return Cz * scale[:, None], lower * scale, upper * scale, movable, fixed_ok

    def _hold(self) -> None:
        """Keep the last stage's quantity fixed from now on: restrict Z to its null space (None:
        the stage could not move it)."""
        if self._null is not None:
            self._Z = self._Z @ self._null


@dataclass(frozen=True)
class _LevelRows:
    """A level's rows over x̃: residual M x̃ + r (M = [J  F·d], r = J̇q̇ − f*), J and f* alone,
    and whether it acts on the contact forces."""

    M: np.ndarray
    r: np.ndarray
    J: np.ndarray
    desired: np.ndarray
    forces: bool

    def residual(self, x: np.ndarray) -> float:
        """‖J q̈ + F f_c + J̇q̇ − f*‖ at x̃."""
        return float(np.linalg.norm(self.M @ x + self.r))

    def floor(self, start: np.ndarray) -> float:
        """The residual below which its own stage from x̃ = ``start`` counts it met (``_stage``'s
        ``_floor``)."""
        scale = _scale(self.M)
        return scale * met_floor(self.residual(start) / scale)


def _scale(M: np.ndarray) -> float:
    """A stage's unit: its rows' largest entry."""
    return max(float(np.abs(M).max(initial=0.0)), 1e-12)


def _level_rows(p: TickProblem, i: int, d: np.ndarray) -> _LevelRows:
    J, drift, desired = p.level_matrix(i)
    F = p.level_force_matrix(i)
    M = np.zeros((J.shape[0], p.nv + p.nf))
    M[:, : p.nv] = J
    if F is not None:
        M[:, p.nv :] = F * d[p.nv :]
    return _LevelRows(M, drift - desired, J, desired, F is not None)


@functools.lru_cache(maxsize=64)
def variable_scales(nv: int, nf: int, mass: float) -> np.ndarray:
    """d, read-only: x = d x̃, each contact force a mass (kg) times an acceleration."""
    d = np.concatenate([np.ones(nv), np.full(nf, mass)])
    d.flags.writeable = False
    return d


def _regularised_objective(Mz: np.ndarray, rz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The stage's QP objective at unit scale, made positive definite by ``TIKHONOV`` · I.

    A stage's Hessian MᵀM is singular wherever the level leaves freedom. The QP solvers only have
    to find the active set; the stage is then solved exactly on it (``polish``), so the small
    bias the regularisation gives the solver's point does not remain.
    """
    k = Mz.shape[1]
    H = Mz.T @ Mz
    size = float(np.linalg.norm(H))
    return H / size + TIKHONOV * np.eye(k), Mz.T @ rz / size


def _on_previous_active_set(
    M, r, C, l, u, remembered: ActiveSet, minimisers: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[np.ndarray, Certificate, str]:
    """The stage solved on the active set it had at the previous tick, from its start; if that
    does not certify, once more on that set changed by one step: where the point breaks rows,
    with them added at the bound each breaks (in a closed loop the active set mostly grows or
    shrinks by a row from one tick to the next), and where it is feasible, without the row whose
    multiplier has the wrong sign. Returns the point, its certificate and what was done ("" if
    neither certified).

    ``minimisers`` (z_ls, N), given where the stage's least-norm minimiser and its null space are
    known and that space is not empty: the point is first sought among the minimisers
    (``_nearest_minimiser_on``), one small least squares where the set's rows carry no multiplier
    (on the swaying states, the CoM and orientation stage of half the ticks) instead of the
    equality-constrained one."""
    if minimisers is not None:
        z = _nearest_minimiser_on(C, l, u, remembered, *minimisers)
        certificate = certify(M, r, C, l, u, z)
        if certificate.ok:
            return z, certificate, "previous tick's active set"
    start = np.zeros(C.shape[1])
    z, certificate = solve_on(M, r, C, l, u, remembered, start)
    if certificate.ok:
        return z, certificate, "previous tick's active set"
    upper, lower = remembered
    if certificate.violation > FEASIBILITY:
        Cz = C @ z
        at_upper = upper | (Cz - u > FEASIBILITY)
        changed, change = (at_upper, (lower | (l - Cz > FEASIBILITY)) & ~at_upper), "with the rows it broke added"
    else:
        worst = most_negative_multiplier(M, r, C, remembered, z)
        if worst is None:
            return z, certificate, ""
        changed, change = (upper.copy(), lower.copy()), "with a row released"
        changed[0][worst] = changed[1][worst] = False
    repaired, found = solve_on(M, r, C, l, u, changed, start)
    return (repaired, found, f"previous tick's active set {change}") if found.ok else (z, certificate, "")


def _nearest_minimiser_on(C, l, u, active: ActiveSet, z_ls: np.ndarray, N: np.ndarray) -> np.ndarray:
    """The minimiser z_ls + N w of a stage (N an orthonormal basis of its rows' null space,
    orthogonal to the least-norm minimiser z_ls) nearest its start with the rows of ``active`` at
    their bound: the least-norm w with C_a (z_ls + N w) = b_a (in the least-squares sense where
    no minimiser meets them all; the certificate then says so)."""
    E, e = held_rows(C, l, u, active)
    return z_ls + N @ least_squares(E @ N, E @ z_ls - e)


def _canonical(M, r, C, l, u, z: np.ndarray, certificate: Certificate) -> tuple[np.ndarray, Certificate]:
    """The optimum on z's active set (its ``certificate``'s) nearest the stage's start (z = 0), with its certificate, if
    it certifies, or if z did not and it is feasible and about as stationary; else z.

    Where the stage's optimum is not unique, the point the solver and the refinement reach
    depends on the solver's iterate, which is not repeatable: ProxQP's rounding depends on where
    its arrays lie in memory (measured: one stage QP solved 20 times in one process, fresh
    workspaces, gave points up to 1.8e-7 apart; two runs of the same push demo fell 1 ms apart).
    Its active set is repeatable, and so is this point."""
    candidate, found = polish(M, r, C, l, u, np.zeros(z.shape[0]), [certificate.active])
    if found.ok:
        return candidate, found
    if not certificate.ok and found.violation <= FEASIBILITY and found.stationarity <= 10.0 * certificate.stationarity:
        return candidate, found
    return z, certificate


def _nearest_start(
    M, r, C, l, u, z: np.ndarray, certificate: Certificate, z_ls: np.ndarray, N: np.ndarray
) -> tuple[np.ndarray, Certificate]:
    """For a stage whose optimum needs no multiplier but whose least-norm minimiser z_ls breaks a
    row: its feasible minimiser nearest the stage's start, from z (a feasible minimiser), with
    its certificate; z itself if that does not certify.

    The minimisers are z_ls + N w (N an orthonormal basis of M's null space, orthogonal to z_ls),
    so the point is min ½‖w‖² s.t. l ≤ C (z_ls + N w) ≤ u: a least-distance problem, strictly
    convex, which DAQP solves in one compiled call; it is solved exactly on DAQP's active sets
    and certified, else by active-set iterations from z's w (those alone took up to 3 ms on the
    wiping demo's stages). Its rows at a bound are the active set the next tick starts from: the
    solver's point z touches none (measured on the walk: a fifth of one level's stages went to
    the QP solver, tick after tick, for that reason), and it is not repeatable."""
    if N.shape[1] == 0:
        return z, certificate
    n = N.shape[1]
    CN, Cz_ls = C @ N, C @ z_ls
    identity, origin, lower, upper = np.eye(n), np.zeros(n), l - Cz_ls, u - Cz_ls
    nearest = DIRECT["daqp"](identity, origin, CN, lower, upper)
    projection = None
    if nearest.ok:
        w, projection = polish(identity, origin, CN, lower, upper, origin, guesses(CN, lower, upper, nearest.z, nearest.dual))
    if projection is None or not projection.ok:
        w, projection, _ = refine(identity, origin, CN, lower, upper, N.T @ (z - z_ls))
    if not projection.ok:
        return z, certificate
    candidate = z_ls + N @ w
    found = certify(M, r, C, l, u, candidate)
    return (candidate, found) if found.ok else (z, certificate)


def _spread(mask: np.ndarray, where: np.ndarray) -> np.ndarray:
    """A mask over the rows ``where`` selects, as a mask over all rows (False elsewhere)."""
    out = np.zeros(where.shape, bool)
    out[where] = mask
    return out


def _feasible(C: np.ndarray, l: np.ndarray, u: np.ndarray, z: np.ndarray) -> bool:
    """Whether z breaks no row by more than ``FEASIBILITY`` (a certified point's allowance)."""
    Cz = C @ z
    return bool(((Cz <= u + FEASIBILITY) & (Cz >= l - FEASIBILITY)).all())


def _better(a: Certificate, b: Certificate) -> bool:
    """Whether certificate a is of a better point than b: feasible first, then more stationary."""
    if (a.violation <= FEASIBILITY) != (b.violation <= FEASIBILITY):
        return a.violation <= FEASIBILITY
    return a.stationarity < b.stationarity if a.violation <= FEASIBILITY else a.violation < b.violation


def stack_level_name(stack: Stack, i: int) -> str:
    """``level<i>: task + task`` for reports."""
    return f"level{i + 1}: {stack.levels[i]!r}"


def _energy_objective(p: TickProblem) -> tuple[np.ndarray, np.ndarray]:
    """½ (q̈ − q̈₀)ᵀ A (q̈ − q̈₀) = ½‖Lᵀ (q̈ − q̈₀)‖², A = L Lᵀ, q̈₀ the motion under zero torque
    with the contacts held (5.34–5.37), as (M, r) over x."""
    qdd0 = _zero_torque_acceleration(p)
    Lt = np.linalg.cholesky(p.A).T
    return np.hstack([Lt, np.zeros((p.nv, p.nf))]), -Lt @ qdd0


def _effort_objective(p: TickProblem, stack: Stack, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The torques Γᵏ = torque_map · x + torque_offset as (M, r) over x̃ = x / d, each row divided
    by its joint's limit where the stack's ``TorqueLimits(effort="relative")`` asks it."""
    M, r = p.torque_map * d, p.torque_offset
    weights = None if stack.torque_limits is None else stack.torque_limits.effort_weights(p.robot)
    return (M, r) if weights is None else (M * weights[:, None], r * weights)


def _zero_torque_acceleration(p: TickProblem) -> np.ndarray:
    """q̈₀: the motion under Γᵏ = 0 with the rigid contacts held (5.15 with Γ = 0)."""
    nv, nf = p.nv, p.nf
    K = np.block([[p.A, p.Jc.T], [p.Jc, np.zeros((nf, nf))]])
    rhs = np.concatenate([-(p.b + p.g), -p.Jc_drift])
    try:
        return np.linalg.solve(K, rhs)[:nv]
    except np.linalg.LinAlgError:  # redundant contact rows: the KKT matrix is singular
        return np.linalg.lstsq(K, rhs, rcond=None)[0][:nv]


class _TaskInertia:
    """Λ_j = (J_j A⁻¹ N_cᵀ J_jᵀ)⁺ (5.24) of each level at one tick (A⁻¹ N_cᵀ computed once)."""

    def __init__(self, p: TickProblem):
        A_inv = p.robot.A_inv
        self.A_inv = A_inv
        if p.nf:
            Upsilon_c = p.Jc @ A_inv @ p.Jc.T
            Lambda_c = psd_pseudo_inverse(Upsilon_c, float(np.linalg.norm(Upsilon_c, 2)))
            AJ = A_inv @ p.Jc.T
            self.A_inv_Nc_T = A_inv - AJ @ Lambda_c @ AJ.T
        else:
            self.A_inv_Nc_T = A_inv

    def inertia(self, J: np.ndarray) -> np.ndarray:
        """Λ_j (m, m) for the level Jacobian J (m, nv)."""
        reference = float(np.linalg.norm(J @ self.A_inv @ J.T, 2))
        return psd_pseudo_inverse(J @ self.A_inv_Nc_T @ J.T, reference)
