"""The controller: a stack and a robot in, a torque command out, every tick.

``Controller(robot, stack, backend="hqp" | "analytic").tick(q, v, t, sensed=...)`` updates the
robot (Pinocchio, once), builds every task's and contact's rows, solves with the chosen back-end
and returns a :class:`Command`. A command is always finite: if a back-end produces a non-finite
torque the controller returns the previous command (or, before any, zero) and says so.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import threadpoolctl

from robots import Robot
from tasks.stack import Stack
from wbc import formulation
from wbc.analytic.constrained import contact_force
from wbc.analytic.internal_forces import ForceLevel, internal_force_tasks
from wbc.analytic.pipeline import whole_body_control
from wbc.analytic.priorities import TaskLevel
from wbc.hqp import HierarchicalQP, LevelReport, stack_level_name

LEVEL_MET = 1e-6
"""A level whose residual (the norm of its task-space error, m/s² or rad/s²) is below this is met."""

UNMET_FRACTION = 0.01
"""The analytic back-end names a rank-deficient level that misses its command by more than this
fraction of the command's norm (at least of 1 m/s²): smaller misses are a redundancy's rounding."""

BACKENDS = ("hqp", "analytic")
_THREADS = threadpoolctl.ThreadpoolController()
"""The BLAS and OpenMP pools of the loaded libraries (numpy, scipy, Pinocchio, ProxQP)."""


@dataclass
class Command:
    """One tick's output.

    ``tau`` (k,) actuated torques Γᵏ, N·m or N; ``qdd`` (nv,) the joint accelerations the back-end
    expects; ``contact_forces`` maps each rigid contact to its force on the environment (contact
    frame, N and N·m, (5.2)); ``levels`` the per-level reports; ``active`` the inequalities at
    their bound (HQP); ``timings`` in s (update, rows, solve, total); ``warning`` says what went
    wrong if anything did.
    """

    tau: np.ndarray
    qdd: np.ndarray
    contact_forces: dict[str, np.ndarray]
    levels: list[LevelReport]
    active: list[str] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    warning: str = ""


class Controller:
    """Turns ``stack`` into torques for ``robot`` with the ``backend`` of choice."""

    def __init__(
        self,
        robot: Robot,
        stack: Stack,
        backend: str = "hqp",
        solver: str = "proxqp",
        level_metric: str = "euclidean",
        joint_damping: bool = False,
    ):
        """``solver`` and ``level_metric`` configure the HQP back-end (see ``wbc.hqp.HierarchicalQP``);
        ``joint_damping`` compensates the description's viscous joint damping (see
        ``wbc.formulation.build``)."""
        if backend not in BACKENDS:
            raise ValueError(f"unknown backend {backend!r}; choose from {BACKENDS}")
        self.robot, self.backend = robot, backend
        self._validate(stack)
        self.stack = stack
        self.hqp = HierarchicalQP(solver, level_metric) if backend == "hqp" else None
        self.joint_damping = joint_damping
        self._last_tau = np.zeros(robot.k)

    def use(self, stack: Stack) -> None:
        """Switch to ``stack`` from the next tick (a new contact set or task set: a behaviour's
        phase change). It is validated first; the HQP forgets its previous active sets."""
        if stack is self.stack:
            return
        self._validate(stack)
        self.stack = stack
        if self.hqp is not None:
            self.hqp.forget()

    def _validate(self, stack: Stack) -> None:
        stack.validate(self.robot)
        limits = stack.torque_limits
        if limits is None or limits.effort == "absolute":
            return
        if self.backend == "analytic":
            raise ValueError(
                f"TorqueLimits(effort={limits.effort!r}) weighs the HQP's least-torque stage; the analytic back-end's "
                "torque is the least-norm one (5.42): use effort='absolute' or backend='hqp'"
            )
        limits.effort_weights(self.robot)  # its limits must allow the weights

    def tick(
        self,
        q: np.ndarray,
        v: np.ndarray,
        t: float = 0.0,
        sensed: Mapping[str, np.ndarray] | None = None,
        prepare: Callable[[Robot], None] | None = None,
    ) -> Command:
        """The command at state (q, v) and time t (s); ``sensed`` maps compliant contacts to forces.

        ``prepare(robot)`` runs once the robot is updated and before any row is built: a
        behaviour steps there (its schedule, its stack by :meth:`use`, its references), reading
        this tick's kinematics without a second update. Its time is ``timings["prepare"]``, not
        part of ``timings["total"]`` (the controller's own)."""
        start = time.perf_counter()
        # Small dense algebra is fastest on one thread; BLAS's default threading made a 0.9 ms
        # tick 15 ms on a loaded 2-core machine and runs non-repeatable. Limiting the pools costs
        # 14 µs, reading their sizes 1.4 µs: they are limited only where they are not one thread.
        if any(pool.num_threads != 1 for pool in _THREADS.lib_controllers):
            with _THREADS.limit(limits=1):
                return self._tick(q, v, sensed, prepare, start)
        return self._tick(q, v, sensed, prepare, start)

    def _tick(
        self, q, v, sensed: Mapping[str, np.ndarray] | None, prepare: Callable[[Robot], None] | None, start: float
    ) -> Command:
        """The tick; ``start`` is when :meth:`tick` was called (``timings["total"]`` counts from it)."""
        begun = time.perf_counter()
        self.robot.update(q, v)
        updated = time.perf_counter()
        if prepare is not None:
            prepare(self.robot)
        prepared = time.perf_counter()
        problem = formulation.build(self.robot, self.stack, sensed, self.joint_damping)
        built = time.perf_counter()
        command = self._solve(problem)
        done = time.perf_counter()
        own = done - start - (prepared - updated)
        command.timings = {"update": updated - begun, "prepare": prepared - updated, "rows": built - prepared, "solve": done - built, "total": own}
        if not np.all(np.isfinite(command.tau)):
            command.warning = f"{self.backend} returned a non-finite torque; holding the previous command. {command.warning}"
            command.tau = self._last_tau.copy()
        self._last_tau = command.tau.copy()
        return command

    def _solve(self, p: formulation.TickProblem) -> Command:
        if self.backend == "hqp":
            solution = self.hqp.solve(p, self.stack)
            tau = p.torque(solution.qdd, solution.f_c)
            forces = {c.name: solution.f_c[s] for c, s in zip(p.contacts, p.contact_slices.values())}
            return Command(tau, solution.qdd, forces, solution.levels, solution.active, warning="; ".join(solution.warnings))
        return self._analytic(p)

    def _analytic(self, p: formulation.TickProblem) -> Command:
        """The closed form of ``wbc.analytic.pipeline`` (Ch. 5, App. A–B); levels acting on the
        contact forces are realised after the motion levels in the internal-force space, which
        leaves q̈ as it is (``wbc.analytic.internal_forces``, 5.4.1)."""
        start = time.perf_counter()
        force_rows = [p.level_force_matrix(i) for i in range(len(p.levels))]
        motion = [i for i, F in enumerate(force_rows) if F is None]
        levels = [TaskLevel(*p.level_matrix(i)) for i in motion]
        solution = whole_body_control(p.A, p.b, p.g, p.Jc, p.Jc_drift, p.S, levels, A_inv=self.robot.A_inv)
        gamma, f_c = solution.gamma_k, solution.f_c
        residuals = {i: float(np.linalg.norm(r)) for i, r in zip(motion, solution.task_residuals)}
        forced = [i for i, F in enumerate(force_rows) if F is not None]
        if forced:
            force_levels = [ForceLevel(force_rows[i], *p.level_matrix(i)[1:]) for i in forced]
            extra, force_residuals = internal_force_tasks(
                solution.internal.u2, solution.contact.Jbar_c.T @ p.S.T, f_c, force_levels
            )
            gamma = gamma + extra
            f_c = contact_force(solution.contact, p.S.T @ gamma)
            residuals.update((i, float(np.linalg.norm(r))) for i, r in zip(forced, force_residuals))
        elapsed = time.perf_counter() - start
        reports = [
            LevelReport(stack_level_name(self.stack, i), residuals[i], "closed-form", elapsed) for i in range(len(p.levels))
        ]
        forces = {c.name: f_c[s] for c, s in zip(p.contacts, p.contact_slices.values())}
        unmet = self._levels_unreachable(solution, [reports[i] for i in motion], levels)
        warning = "; ".join(w for w in (self._limits_broken(gamma), unmet) if w)
        return Command(gamma, solution.qdd, forces, reports, warning=warning)

    def _limits_broken(self, tau: np.ndarray) -> str:
        """The closed form holds no inequality: name the torque limits its command breaks (the
        stack's ``TorqueLimits``, or the robot's own effort limits if it has none)."""
        limits = self.stack.torque_limits
        bounds = limits.bounds(self.robot) if limits is not None else self.robot.limits.tau_max
        excess = np.abs(tau) - bounds
        broken = np.flatnonzero(excess > 1e-9)
        if broken.size == 0:
            return ""
        worst = broken[np.argsort(-excess[broken])][:3]
        names = ", ".join(f"{self.robot.actuated_joints[i]} by {excess[i]:.3g}" for i in worst)
        return f"analytic: the closed form breaks {broken.size} torque limits (it holds no inequality): {names}"

    def _levels_unreachable(self, solution, reports: list[LevelReport], levels: list[TaskLevel]) -> str:
        """Name the levels above the lowest whose matrix was rank deficient and which miss their
        command by more than ``UNMET_FRACTION`` of it (a conflict with the levels above, or a
        singularity: solved in the least-squares sense). The lowest level takes what freedom is
        left and is not named."""
        named = []
        for level, report, task in list(zip(solution.priorities.levels, reports, levels))[:-1]:
            c = level.conditioning
            if c.singular and report.residual > UNMET_FRACTION * max(float(np.linalg.norm(task.f_star)), 1.0):
                named.append(f"{report.name!r} (rank {c.rank} of {c.dim}, residual {report.residual:.3g})")
        if not named:
            return ""
        return "analytic: levels not met, their matrix rank deficient (least squares): " + ", ".join(named)
