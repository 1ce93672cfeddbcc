"""The HQP back-end's own plain linear algebra (it shares no numerics with ``wbc.analytic``, so
that the two back-ends' agreement in ``wbc compare`` is a real check)."""

from __future__ import annotations

import functools

import numpy as np
from scipy.linalg import lapack

RANK_TOLERANCE = 1e-9
"""Singular values below this fraction of the largest (or of 1) count as zero."""


def least_squares_and_null_space(M: np.ndarray, r: np.ndarray, tol: float = RANK_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """The least-norm z minimising ‖M z + r‖ and an orthonormal basis of the null space of M.

    A column-pivoted (rank-revealing) QR of Mᵀ, several times cheaper than an SVD; an economic QR
    when M is tall and of full column rank. LAPACK is called directly: on these small matrices
    numpy's wrappers cost several times the factorisation itself.
    """
    m, n = M.shape
    if m == 0:
        return np.zeros(n), np.eye(n)
    if m > n:
        z = _full_column_rank_least_squares(M, r, tol)
        if z is not None:
            return z, np.zeros((n, 0))
    qr, pivots, tau, rank = _pivoted_qr_of_transpose(M, tol)
    Q = _orthogonal_factor(qr, tau)
    if rank == 0:
        return np.zeros(n), Q
    return Q[:, :rank] @ _range_coordinates(qr, pivots, rank, r, tol), Q[:, rank:]


def _orthogonal_factor(qr: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """The whole square Q (n, n) of a QR factorisation of an (n, m) matrix held as reflectors."""
    n, m = qr.shape
    full = np.zeros((n, n), order="F")
    k = min(m, n)
    full[:, :k] = qr[:, :k]
    Q, _, _ = lapack.dorgqr(full, tau)
    return Q


def _pivoted_qr_of_transpose(M: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Mᵀ[:, p] = Q R by LAPACK's column-pivoted QR (Q as reflectors in ``qr`` and ``tau``), p
    (0-based) and the rank ρ read off R's diagonal."""
    m, n = M.shape
    qr, jpvt, tau, _, _ = lapack.dgeqp3(np.asfortranarray(M.T))
    k = min(m, n)
    diagonal = np.abs(qr.diagonal()[:k])
    rank = int(np.count_nonzero(diagonal > tol * max(1.0, float(diagonal[0])))) if k else 0
    return qr, jpvt - 1, tau, rank


def _range_coordinates(qr: np.ndarray, pivots: np.ndarray, rank: int, r: np.ndarray, tol: float) -> np.ndarray:
    """y, the coordinates in Q[:, :ρ] of the least-norm z minimising ‖M z + r‖: the
    least-squares solution of R[:ρ]ᵀ y = −r[p]."""
    m = qr.shape[1]
    if rank == m:  # full row rank: Rᵀ is square and triangular (LAPACK reads R's upper triangle only)
        y, _ = lapack.dtrtrs(qr[:rank, :], -r[pivots], lower=0, trans=1)
        return y
    R = qr[:rank, :] * _upper_triangle(rank, m)  # (ρ, m): columns in pivot order
    return least_squares(R.T, r[pivots], tol)


def least_squares(M: np.ndarray, r: np.ndarray, tol: float = RANK_TOLERANCE) -> np.ndarray:
    """The least-norm z minimising ‖M z + r‖ (no null space: economic factorisations)."""
    m, n = M.shape
    if m == 0 or n == 0:
        return np.zeros(n)
    if m >= n:
        z = _full_column_rank_least_squares(M, r, tol)
        if z is not None:
            return z
        U, sv, Vt = _full_svd(M)
        rank = int(np.sum(sv > tol * max(1.0, sv[0]))) if sv.size else 0
        return -Vt[:rank].T @ ((U[:, :rank].T @ r) / sv[:rank])
    qr, pivots, tau, rank = _pivoted_qr_of_transpose(M, tol)
    if rank == 0:
        return np.zeros(n)
    Q, _, _ = lapack.dorgqr(qr[:, :rank], tau[:rank])  # the range's basis only
    return Q @ _range_coordinates(qr, pivots, rank, r, tol)


def _full_column_rank_least_squares(M: np.ndarray, r: np.ndarray, tol: float) -> np.ndarray | None:
    """argmin ‖M z + r‖ for a tall M of full column rank by economic QR; None if M is not."""
    n = M.shape[1]
    qr, tau, _, _ = lapack.dgeqrf(M)
    R = qr[:n, :n]  # its upper triangle; below it, the reflectors (LAPACK reads the triangle only)
    # The reflectors' entries are at most 1 in size (LAPACK's dlarfg), so against max(1, ·) the
    # largest entry of the whole block is the largest of R's.
    if float(np.abs(R.diagonal()).min()) <= tol * max(1.0, float(np.abs(R).max())):
        return None
    Qt_r, _, _ = lapack.dormqr("L", "T", qr, tau, r.reshape(-1, 1).copy(), max(1, n))
    y, _ = lapack.dtrtrs(R, Qt_r[:n, 0], lower=0)
    return -y


@functools.cache
def _upper_triangle(n: int, m: int) -> np.ndarray:
    """The mask of an (n, m) matrix's upper triangle (numpy's ``triu`` costs more than these
    small factorisations)."""
    return np.triu(np.ones((n, m), dtype=bool))


def _full_svd(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    U, sv, Vt, info = lapack.dgesdd(M, full_matrices=1)
    if info != 0:  # gesdd did not converge: the slower, always-converging gesvd
        U, sv, Vt, _ = lapack.dgesvd(M, full_matrices=1)
    return U, sv, Vt


def null_space(M: np.ndarray, n: int, tol: float = RANK_TOLERANCE) -> np.ndarray:
    """Orthonormal basis (n, n − rank) of the null space of M (m, n), by the rank-revealing QR of
    Mᵀ that :func:`least_squares_and_null_space` uses (without its least-squares solution)."""
    if M.shape[0] == 0:
        return np.eye(n)
    qr, _, tau, rank = _pivoted_qr_of_transpose(M, tol)
    return _orthogonal_factor(qr, tau)[:, rank:]


def psd_pseudo_inverse(M: np.ndarray, reference: float, rtol: float = 1e-9) -> np.ndarray:
    """Pseudo-inverse of a symmetric PSD matrix by eigendecomposition; eigenvalues below
    ``rtol · reference`` are dropped (``reference`` the size of the unprojected matrix)."""
    w, V = np.linalg.eigh(0.5 * (M + M.T))
    keep = w > rtol * reference
    return (V[:, keep] / w[keep]) @ V[:, keep].T
