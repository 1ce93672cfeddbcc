"""One QP of a cascade stage, min ½ zᵀHz + gᵀz s.t. l ≤ C z ≤ u, by the solver of choice.

Each solver only has to find the active set: the stage then recomputes the solution exactly on
that set and certifies it (``wbc.hqp.certificate``), so a solver's tolerance never becomes the
level's error. A solver's outcome is a :class:`QPResult`; nothing here decides what is optimal.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass

import daqp
import numpy as np
import proxsuite
import qpsolvers

SOLVERS = ("proxqp", "daqp", "quadprog", "osqp", "clarabel")
"""Selectable QP solvers: ProxQP, DAQP and quadprog through their own APIs (with multipliers),
OSQP and Clarabel through ``qpsolvers``."""
PROXQP_EPS = 1e-6
"""ProxQP's absolute tolerance on the stage's normalised rows and unit-scaled objective."""
PROXQP_MAX_ITER = 20
"""ProxQP's outer and inner iteration caps. Its iterate at the cap is still polished and
certified (its active set is usually right long before its tolerance is met). Replayed through
the whole stage (solve, polish, refinement) on every ProxQP stage of the one-rung climb, the
jump and the wipe (86, 46 and 1,138), 20 against 50 gave the same points to the last bit and no
fallback, and the slowest stage 9.7 against 54 ms (climb), 8.6 against 12.5 ms (jump), 5.2
against 6.2 ms (wipe); with 10, a jump stage needed the fallback."""


@dataclass
class QPResult:
    """The solver's point, its multipliers of the rows (positive at an upper bound, negative at a
    lower one; None if the solver gives none), whether it claims success, and its own words."""

    z: np.ndarray
    dual: np.ndarray | None
    ok: bool
    status: str


class QPSolver:
    """Solves stage QPs with one solver; ProxQP's workspaces are kept per stage and shape (their
    memory only: each solve equilibrates its own QP and starts from the default proximal
    parameters, as a fresh workspace does)."""

    def __init__(self, solver: str = "proxqp"):
        if solver not in SOLVERS:
            raise ValueError(f"unknown QP solver {solver!r}; choose from {SOLVERS}")
        if solver not in installed_solvers():
            raise ValueError(
                f"QP solver {solver!r} is not installed (pip install the 'solvers' extra); installed: {installed_solvers()}"
            )
        self.name = solver
        self._proxqp: dict[Hashable, proxsuite.proxqp.dense.QP] = {}

    def solve(self, stage: Hashable, H: np.ndarray, g: np.ndarray, C: np.ndarray, l: np.ndarray, u: np.ndarray) -> QPResult:
        """Solve with this solver (``stage`` keys ProxQP's reusable workspace)."""
        if self.name == "proxqp":
            return self._solve_proxqp(stage, H, g, C, l, u)
        if self.name in DIRECT:
            return DIRECT[self.name](H, g, C, l, u)
        return _solve_qpsolvers(self.name, H, g, C, l, u)

    def _solve_proxqp(self, stage: Hashable, H, g, C, l, u) -> QPResult:
        n, n_in = H.shape[0], C.shape[0]
        qp = self._proxqp.get(stage)
        no_equalities = (np.zeros((0, n)), np.zeros(0))
        if qp is None or (qp.model.dim, qp.model.n_in) != (n, n_in):
            qp = proxsuite.proxqp.dense.QP(n, 0, n_in)
            settings = qp.settings
            settings.eps_abs, settings.eps_rel = PROXQP_EPS, 0.0
            settings.max_iter, settings.max_iter_in = PROXQP_MAX_ITER, PROXQP_MAX_ITER
            # The stage's bounds are widened to contain z = 0, so it is never infeasible:
            # infeasibility is certified only for real (the defaults, 1e-4, fire on degenerate
            # stages with many friction/CoP rows active).
            settings.eps_primal_inf = settings.eps_dual_inf = 1e-12
            settings.initial_guess = proxsuite.proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
            settings.verbose = False
            qp.init(H, g, *no_equalities, C, l, u)
            self._proxqp[stage] = qp
        else:
            # A workspace reused as it was kept the equilibration of the QP it was made for and its
            # last solve's proximal parameters: on the wiping demo, a stage that a fresh workspace
            # solves in 8 iterations (0.4 ms) took 773 (25 ms). Made afresh here, the reused
            # workspace takes a fresh one's iterations to its point (1,250 stage QPs of the demo).
            settings = qp.settings
            qp.update(H, g, *no_equalities, C, l, u, update_preconditioner=True, rho=settings.default_rho,
                      mu_eq=settings.default_mu_eq, mu_in=settings.default_mu_in)
        qp.solve()
        status = qp.results.info.status
        ok = status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        x = qp.results.x
        if not np.all(np.isfinite(x)):
            return QPResult(np.zeros(n), None, False, "proxqp returned a non-finite point")
        return QPResult(x.copy(), qp.results.z.copy(), ok, "proxqp:" + str(status).rsplit(".", 1)[-1].lower())


def solve_daqp(H, g, C, l, u) -> QPResult:
    """DAQP (dual active set); H must be positive definite (the stage regularises it)."""
    x, _, exitflag, info = daqp.solve(H, g, C, u, l, np.zeros(len(u), dtype=np.intc), eps_prox=0.0)
    ok = exitflag == 1 and bool(np.all(np.isfinite(x)))
    return QPResult(np.asarray(x) if ok else np.zeros(H.shape[0]), np.asarray(info["lam"]) if ok else None, ok, f"daqp:exitflag {exitflag}")


def solve_quadprog(H, g, C, l, u) -> QPResult:
    """quadprog (Goldfarb–Idnani dual active set); H must be positive definite."""
    import quadprog

    upper, lower = np.isfinite(u), np.isfinite(l)
    G = np.vstack([-C[upper], C[lower]]).T  # quadprog: Gᵀ z ≥ h
    h = np.concatenate([-u[upper], l[lower]])
    try:
        z, _, _, _, multipliers, _ = quadprog.solve_qp(H, -g, G, h)
    except ValueError as error:  # "constraints are inconsistent" or "matrix G is not positive definite"
        return QPResult(np.zeros(H.shape[0]), None, False, f"quadprog: {error}")
    dual = np.zeros(len(u))
    n_upper = int(upper.sum())
    dual[np.flatnonzero(upper)] += multipliers[:n_upper]
    dual[np.flatnonzero(lower)] -= multipliers[n_upper:]
    return QPResult(z, dual, True, "quadprog: solved")


DIRECT = {"daqp": solve_daqp, "quadprog": solve_quadprog}
"""The solvers called through their own API, by name (ProxQP keeps workspaces: ``QPSolver``)."""


def installed_solvers() -> list[str]:
    """The options of ``SOLVERS`` that can run here."""
    return [s for s in SOLVERS if s in ("proxqp", "daqp") or s in qpsolvers.available_solvers]


def fallback_solver(solver: str) -> str:
    """The rescue of a stage ``solver`` did not solve: quadprog where installed (an exact dual
    active-set method; alone on 2 × 210 stress states it left 0.2 % and 0.5 % of the levels
    uncertified against DAQP's 2.4 % and 5.9 %), else, or for quadprog itself, DAQP. quadprog is
    GPL-licensed, so it is an optional extra (``solvers``), not a dependency."""
    return "quadprog" if solver != "quadprog" and "quadprog" in installed_solvers() else "daqp"


def _solve_qpsolvers(solver: str, H, g, C, l, u) -> QPResult:
    finite_u, finite_l = np.isfinite(u), np.isfinite(l)
    G = np.vstack([C[finite_u], -C[finite_l]])
    h = np.concatenate([u[finite_u], -l[finite_l]])
    z = qpsolvers.solve_qp(H, g, G, h, solver=solver)
    if z is None or not np.all(np.isfinite(z)):
        return QPResult(np.zeros(H.shape[0]), None, False, f"{solver}: no solution")
    return QPResult(np.asarray(z), None, True, f"{solver}: solved")
