"""Exactness of one cascade stage: solve it on an active set, refine it, and certify it.

A stage is min ½‖M z + r‖² s.t. l ≤ C z ≤ u (rows of C of unit norm). A point z is optimal iff
it is feasible and the gradient Mᵀ(M z + r) is balanced by non-negative multipliers of the rows
at a bound (the KKT conditions of a convex QP). :func:`certify` measures both, finding the
multipliers by non-negative least squares, so degenerate active sets (a friction pyramid at
zero normal force: every face at its bound) are handled.

A QP solver's point is only as exact as its tolerance, and the stage's Hessian MᵀM is singular
wherever the level leaves freedom, which active-set solvers do not accept and first-order ones
converge on slowly. So the solver is used to *find* the active set: :func:`polish` solves the
stage on a guessed active set exactly, as an equality-constrained least-squares problem (by
QR/SVD), and :func:`refine` runs primal active-set iterations (steps to the working set's
minimiser with a ratio test, rows added where a step is blocked, dropped where their multiplier
has the wrong sign) from a feasible point until it certifies — exact on any active set, and
usually done in zero or one iteration from a good guess.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from wbc.hqp.linalg import least_squares, least_squares_and_null_space

FEASIBILITY = 1e-10
"""Largest bound violation (normalised rows) of a certified point."""
STATIONARITY = 1e-9
"""Largest unbalanced gradient ‖Mᵀ(M z + r) + Σ λ_i c_i‖ of a certified point, relative to
‖M‖_F ‖M z + r‖: the gradient in units of the residual it could still remove, relative to it."""
RESIDUAL_FLOOR = 1e-12
"""A residual below this fraction of 1 + ‖r‖ (r the stage's starting residual) counts as met."""
CERTIFIED_SLACK = 1e-9
"""Rows within this of a bound may carry a multiplier in the certificate (complementarity)."""
ACTIVE_SLACKS = (1e-6, 1e-9)
"""Slacks under which a row of a solver's point is taken as active, tried in turn."""
REFINE_ITERATIONS = 150
"""Primal active-set iterations of :func:`refine` before it gives up (the climb's first stages
needed 48–74 from ProxQP's point, measured on 15 of them)."""

ActiveSet = tuple[np.ndarray, np.ndarray]
"""(upper, lower): boolean masks of the rows held at their upper and at their lower bound."""


@dataclass(frozen=True)
class Certificate:
    """Bound violation and relative stationarity error of a point; ``ok`` if both are small.
    ``unconstrained``: the point needs no multiplier (its gradient alone is within
    ``STATIONARITY``), so the stage's unconstrained least squares reaches as low."""

    violation: float
    stationarity: float
    unconstrained: bool = False
    active: ActiveSet | None = None
    """The rows within ``CERTIFIED_SLACK`` of a bound at the point (as :func:`active_set`)."""

    @property
    def ok(self) -> bool:
        return self.violation <= FEASIBILITY and self.stationarity <= STATIONARITY


def certify(M: np.ndarray, r: np.ndarray, C: np.ndarray, l: np.ndarray, u: np.ndarray, z: np.ndarray) -> Certificate:
    """The KKT residuals of z for min ½‖M z + r‖² s.t. l ≤ C z ≤ u."""
    residual = M @ z + r
    Cz = C @ z
    above, below = Cz - u, l - Cz
    violation = max(float(above.max()), float(below.max()), 0.0) if Cz.size else 0.0
    upper, lower = above >= -CERTIFIED_SLACK, below >= -CERTIFIED_SLACK
    active = (upper, lower & ~upper)
    remaining = math.sqrt(residual @ residual)
    if remaining <= met_floor(math.sqrt(r @ r)):
        return Certificate(violation, 0.0, True, active)  # the level is met: nothing is left to remove
    gradient = M.T @ residual
    scale = math.sqrt(float(np.einsum("ij,ij->", M, M))) * remaining
    free = math.sqrt(gradient @ gradient) / scale
    if free <= STATIONARITY:
        return Certificate(violation, free, True, active)
    G = np.concatenate([C[upper], -C[lower]]).T
    if not G.shape[1]:
        return Certificate(violation, free, False, active)
    _, unbalanced = scipy.optimize.nnls(G, -gradient, maxiter=50 * G.shape[1])
    return Certificate(violation, float(unbalanced) / scale, False, active)


def met_floor(start: float) -> float:
    """The residual (rows at unit scale) below which a stage that started at residual ``start``
    counts its level met: ``RESIDUAL_FLOOR`` of 1 + ``start``, nothing left to remove."""
    return RESIDUAL_FLOOR * (1.0 + start)


def active_set(C: np.ndarray, l: np.ndarray, u: np.ndarray, z: np.ndarray, slack: float = CERTIFIED_SLACK) -> ActiveSet:
    """The rows of z within ``slack`` of their upper bound, and of their lower one (a row at both,
    an equality, counts as at its upper)."""
    Cz = C @ z
    upper = u - Cz <= slack
    return upper, (Cz - l <= slack) & ~upper


def guesses(C: np.ndarray, l: np.ndarray, u: np.ndarray, z: np.ndarray, dual: np.ndarray | None) -> list[ActiveSet]:
    """Active sets a solver's point z (and its multipliers ``dual``) suggest: the rows within
    each of ``ACTIVE_SLACKS`` of a bound, and the rows with a nonzero multiplier."""
    sets = [active_set(C, l, u, z, slack) for slack in ACTIVE_SLACKS]
    if dual is not None:
        scale = max(1.0, float(np.abs(dual).max(initial=0.0)))
        sets.append(((dual > 1e-9 * scale) & np.isfinite(u), (dual < -1e-9 * scale) & np.isfinite(l)))
    return sets


def polish(
    M: np.ndarray, r: np.ndarray, C: np.ndarray, l: np.ndarray, u: np.ndarray, z: np.ndarray, sets: list[ActiveSet]
) -> tuple[np.ndarray, Certificate]:
    """The stage solved exactly on each active set of ``sets`` (the solution nearest z), until
    one certifies. Returns it, else the feasible candidate with the smallest stationarity error,
    else z itself, with its certificate."""
    best = None
    seen = set()
    for upper, lower in sets:
        key = (upper.tobytes(), lower.tobytes())
        if key in seen:
            continue
        seen.add(key)
        candidate, certificate = solve_on(M, r, C, l, u, (upper, lower), z)
        if certificate.ok:
            return candidate, certificate
        if certificate.violation <= FEASIBILITY and (best is None or certificate.stationarity < best[1].stationarity):
            best = (candidate, certificate)
    return best or (z, certify(M, r, C, l, u, z))


def solve_on(
    M: np.ndarray, r: np.ndarray, C: np.ndarray, l: np.ndarray, u: np.ndarray, active: ActiveSet, z: np.ndarray
) -> tuple[np.ndarray, Certificate]:
    """The stage solved exactly with the rows of ``active`` at their bound (the solution nearest
    z), and its certificate."""
    candidate = _least_squares_on(M, r, *held_rows(C, l, u, active), z)
    return candidate, certify(M, r, C, l, u, candidate)


def held_rows(C: np.ndarray, l: np.ndarray, u: np.ndarray, active: ActiveSet) -> tuple[np.ndarray, np.ndarray]:
    """(E, e): the rows of ``active`` held at their bound as equalities E z = e."""
    upper, lower = active
    held = upper | lower
    return C[held], np.where(upper, u, l)[held]


def most_negative_multiplier(
    M: np.ndarray, r: np.ndarray, C: np.ndarray, active: ActiveSet, z: np.ndarray
) -> int | None:
    """The row of ``active`` whose least-squares multiplier at z has the most negative sign
    (releasing it lowers the objective), or None if none has."""
    upper, lower = active
    rows = np.flatnonzero(upper | lower)
    if not rows.size:
        return None
    signs = np.where(upper[rows], 1.0, -1.0)
    gradient = M.T @ (M @ z + r)
    multipliers = np.linalg.lstsq((C[rows] * signs[:, None]).T, -gradient, rcond=None)[0]
    worst = int(np.argmin(multipliers))
    return int(rows[worst]) if multipliers[worst] < 0 else None


def refine(
    M: np.ndarray, r: np.ndarray, C: np.ndarray, l: np.ndarray, u: np.ndarray, z: np.ndarray
) -> tuple[np.ndarray, Certificate, int]:
    """Primal active-set iterations from z (feasible, or nearly: a row it breaks joins the
    working set and is met exactly by the next step). Returns the point, its certificate and
    the iterations taken."""
    upper, lower = active_set(C, l, u, z)
    for iteration in range(REFINE_ITERATIONS):
        target = _least_squares_on(M, r, *held_rows(C, l, u, (upper, lower)), z)
        step = target - z
        if np.linalg.norm(step) <= 1e-13 * (1.0 + np.linalg.norm(z)):
            certificate = certify(M, r, C, l, u, z)
            if certificate.ok:
                return z, certificate, iteration
            # Optimal on the working set but not overall: drop the row whose multiplier has the
            # most negative sign.
            worst = most_negative_multiplier(M, r, C, (upper, lower), z)
            if worst is None:
                return z, certificate, iteration
            upper[worst] = lower[worst] = False
            continue
        Cd = C @ step
        Cz = C @ z
        free = ~(upper | lower)
        with np.errstate(divide="ignore", invalid="ignore"):
            to_upper = np.where(free & (Cd > 1e-14), (u - Cz) / Cd, np.inf)
            to_lower = np.where(free & (Cd < -1e-14), (l - Cz) / Cd, np.inf)
        blocking_upper, blocking_lower = int(np.argmin(to_upper)), int(np.argmin(to_lower))
        alpha = min(1.0, to_upper[blocking_upper], to_lower[blocking_lower])
        z = z + max(alpha, 0.0) * step
        if alpha < 1.0:
            if to_upper[blocking_upper] <= to_lower[blocking_lower]:
                upper[blocking_upper] = True
            else:
                lower[blocking_lower] = True
    return z, certify(M, r, C, l, u, z), REFINE_ITERATIONS


def _least_squares_on(M: np.ndarray, r: np.ndarray, E: np.ndarray, e: np.ndarray, z0: np.ndarray) -> np.ndarray:
    """min ‖M z + r‖ s.t. E z = e, the minimiser nearest z0 (a feasible point's nearest exact
    solution is the one most likely to stay feasible), by null-space reduction."""
    d_e, N = least_squares_and_null_space(E, E @ z0 - e)
    w = least_squares(M @ N, M @ (z0 + d_e) + r)
    return z0 + d_e + N @ w
