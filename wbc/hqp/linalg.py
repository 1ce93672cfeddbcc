"""The HQP back-end's own plain linear algebra (it shares no numerics with ``wbc.analytic``, so
that the two back-ends' agreement in ``wbc compare`` is a real check)."""

from __future__ import annotations

import numpy as np
import scipy.linalg

RANK_TOLERANCE = 1e-9
"""Singular values below this fraction of the largest (or of 1) count as zero."""


def least_squares_and_null_space(M: np.ndarray, r: np.ndarray, tol: float = RANK_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """The least-norm z minimising ‖M z + r‖ and an orthonormal basis of the null space of M.

    A complete QR of Mᵀ when M (m, n) is wide and of full row rank (the usual case, several
    times cheaper than an SVD); the SVD otherwise.
    """
    m, n = M.shape
    if m == 0:
        return np.zeros(n), np.eye(n)
    if m <= n:
        Q, R = np.linalg.qr(M.T, mode="complete")
        diagonal = np.abs(np.diag(R))
        if diagonal.min() > tol * max(1.0, np.abs(R).max()):
            z = -Q[:, :m] @ scipy.linalg.solve_triangular(R[:m], r, trans="T")
            return z, Q[:, m:]
    U, sv, Vt = np.linalg.svd(M, full_matrices=True)
    rank = int(np.sum(sv > tol * max(1.0, sv[0]))) if sv.size else 0
    z = -Vt[:rank].T @ ((U[:, :rank].T @ r) / sv[:rank])
    return z, Vt[rank:].T


def null_space(M: np.ndarray, n: int, tol: float = RANK_TOLERANCE) -> np.ndarray:
    """Orthonormal basis (n, n − rank) of the null space of M (m, n), by SVD."""
    if M.shape[0] == 0:
        return np.eye(n)
    _, sv, Vt = np.linalg.svd(M)
    rank = int(np.sum(sv > tol * max(1.0, sv[0]))) if sv.size else 0
    return Vt[rank:].T


def psd_pseudo_inverse(M: np.ndarray, reference: float, rtol: float = 1e-9) -> np.ndarray:
    """Pseudo-inverse of a symmetric PSD matrix by eigendecomposition; eigenvalues below
    ``rtol · reference`` are dropped (``reference`` the size of the unprojected matrix)."""
    w, V = np.linalg.eigh(0.5 * (M + M.T))
    keep = w > rtol * reference
    return (V[:, keep] / w[keep]) @ V[:, keep].T
