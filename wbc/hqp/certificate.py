"""Exactness of one cascade stage: recompute a solver's point on its active set, and certify it.

A stage is min ½‖M z + r‖² s.t. l ≤ C z ≤ u (rows of C of unit norm). A point z is optimal iff
it is feasible and the gradient Mᵀ(M z + r) is balanced by non-negative multipliers of the rows
at a bound (the KKT conditions of a convex QP); :func:`certify` measures both, finding the
multipliers by non-negative least squares, so degenerate active sets (a friction pyramid at
zero normal force: every face at its bound) are handled. :func:`polish` takes the active set a
solver found, solves the stage on it as an equality-constrained least-squares problem (exactly,
by QR/SVD), and keeps the first candidate that certifies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize

from wbc.hqp.linalg import least_squares_and_null_space

FEASIBILITY = 1e-10
"""Largest bound violation (normalised rows) of a certified point."""
STATIONARITY = 1e-9
"""Largest unbalanced gradient ‖Mᵀ(M z + r) + Σ λ_i c_i‖ of a certified point, relative to
‖M‖_F ‖M z + r‖: the gradient in units of the residual it could still remove, relative to it."""
RESIDUAL_FLOOR = 1e-12
"""A residual below this fraction of 1 + ‖r‖ (r the stage's starting residual) counts as met."""
CERTIFIED_SLACK = 1e-9
"""Rows within this of a bound may carry a multiplier in the certificate (complementarity)."""
ADDITIONS = 3
"""Rounds in which rows an exact step pushed past their bound join the active set."""
ACTIVE_SLACKS = (1e-6, 1e-9)
"""Slacks under which a row is taken as active, tried in turn when guessing the active set."""


@dataclass(frozen=True)
class Certificate:
    """Bound violation and relative stationarity error of a point; ``ok`` if both are small."""

    violation: float
    stationarity: float

    @property
    def ok(self) -> bool:
        return self.violation <= FEASIBILITY and self.stationarity <= STATIONARITY


def certify(M: np.ndarray, r: np.ndarray, C: np.ndarray, l: np.ndarray, u: np.ndarray, z: np.ndarray) -> Certificate:
    """The KKT residuals of z for min ½‖M z + r‖² s.t. l ≤ C z ≤ u."""
    residual = M @ z + r
    gradient = M.T @ residual
    Cz = C @ z
    violation = float(max(np.max(Cz - u, initial=0.0), np.max(l - Cz, initial=0.0)))
    upper, lower = u - Cz <= CERTIFIED_SLACK, Cz - l <= CERTIFIED_SLACK
    G = np.hstack([C[upper].T, -C[lower].T])
    if G.shape[1]:
        _, unbalanced = scipy.optimize.nnls(G, -gradient, maxiter=50 * G.shape[1])
    else:
        unbalanced = float(np.linalg.norm(gradient))
    if not M.size:
        return Certificate(violation, float(unbalanced))
    remaining = float(np.linalg.norm(residual))
    if remaining <= RESIDUAL_FLOOR * (1.0 + float(np.linalg.norm(r))):
        return Certificate(violation, 0.0)  # the level is met: nothing is left to remove
    return Certificate(violation, float(unbalanced) / (float(np.linalg.norm(M)) * remaining))


def polish(
    M: np.ndarray, r: np.ndarray, C: np.ndarray, l: np.ndarray, u: np.ndarray, z: np.ndarray, dual: np.ndarray | None
) -> tuple[np.ndarray, Certificate]:
    """The exact solution on the active set of the solver's point z (and multipliers ``dual``).

    Candidate active sets: the rows within each of ``ACTIVE_SLACKS`` of a bound, and the rows
    with a nonzero multiplier. Returns the first candidate that certifies, else the feasible
    candidate with the smallest stationarity error, or z itself if none is feasible.
    """
    Cz = C @ z
    candidates = []
    for slack in ACTIVE_SLACKS:
        upper, lower = u - Cz <= slack, Cz - l <= slack
        candidates.append((upper, lower & ~upper))
    if dual is not None:
        scale = max(1.0, float(np.abs(dual).max(initial=0.0)))
        candidates.append(((dual > 1e-9 * scale) & np.isfinite(u), (dual < -1e-9 * scale) & np.isfinite(l)))
    best = None
    seen = set()
    for upper, lower in candidates:
        key = (upper.tobytes(), lower.tobytes())
        if key in seen:
            continue
        seen.add(key)
        for _ in range(ADDITIONS + 1):
            active = upper | lower
            candidate = _least_squares_on(M, r, C[active], np.where(upper, u, l)[active], z)
            certificate = certify(M, r, C, l, u, candidate)
            Cz_new = C @ candidate
            above, below = Cz_new > u + FEASIBILITY, Cz_new < l - FEASIBILITY
            if certificate.ok or not (above.any() or below.any()):
                break
            upper, lower = upper | above, lower | below  # rows the step pushed past a bound join the set
        if certificate.ok:
            return candidate, certificate
        if certificate.violation <= FEASIBILITY and (best is None or certificate.stationarity < best[1].stationarity):
            best = (candidate, certificate)
    return best or (z, certify(M, r, C, l, u, z))


def _least_squares_on(M: np.ndarray, r: np.ndarray, E: np.ndarray, e: np.ndarray, z0: np.ndarray) -> np.ndarray:
    """min ‖M z + r‖ s.t. E z = e, the minimiser nearest z0 (the solver's point, which meets
    the rows outside the active set: the nearest exact solution is the one most likely to meet
    them too), by null-space reduction."""
    d_e, N = least_squares_and_null_space(E, E @ z0 - e)
    w, _ = least_squares_and_null_space(M @ N, M @ (z0 + d_e) + r)
    return z0 + d_e + N @ w
