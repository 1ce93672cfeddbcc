"""wbc.hqp.linalg: the HQP's least squares and null spaces against numpy's SVD-based lstsq."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.hqp.linalg import least_squares, least_squares_and_null_space, null_space, psd_pseudo_inverse


def _matrix(rng, m, n, rank):
    return rng.normal(size=(m, rank)) @ rng.normal(size=(rank, n)) if rank else np.zeros((m, n))


SHAPES = [(3, 31, 3), (12, 31, 12), (31, 22, 16), (31, 22, 22), (13, 6, 6), (13, 6, 4), (6, 28, 5), (5, 5, 0), (40, 49, 30)]
"""(rows, columns, rank): wide and tall, of full and deficient rank, as the cascade's stages are."""


@pytest.mark.parametrize("m, n, rank", SHAPES)
def test_least_squares_is_the_least_norm_minimiser(m, n, rank):
    rng = np.random.default_rng(m * 100 + n + rank)
    M, r = _matrix(rng, m, n, rank), rng.normal(size=m)
    expected = -np.linalg.lstsq(M, r, rcond=None)[0]
    scale = 1.0 + np.linalg.norm(expected)
    assert np.linalg.norm(least_squares(M, r) - expected) <= 1e-9 * scale
    z, N = least_squares_and_null_space(M, r)
    assert np.linalg.norm(z - expected) <= 1e-9 * scale
    assert N.shape == (n, n - rank)
    assert np.allclose(N.T @ N, np.eye(n - rank), atol=1e-12)
    assert np.abs(M @ N).max(initial=0.0) <= 1e-9 * max(1.0, np.abs(M).max())


@pytest.mark.parametrize("m, n, rank", SHAPES)
def test_null_space_matches_the_rank(m, n, rank):
    rng = np.random.default_rng(rank)
    M = _matrix(rng, m, n, rank)
    N = null_space(M, n)
    assert N.shape == (n, n - rank) and np.abs(M @ N).max(initial=0.0) <= 1e-9 * max(1.0, np.abs(M).max())


def test_no_rows_leave_everything_free():
    z, N = least_squares_and_null_space(np.zeros((0, 4)), np.zeros(0))
    assert np.all(z == 0) and np.array_equal(N, np.eye(4))


def test_psd_pseudo_inverse_drops_the_null_directions():
    rng = np.random.default_rng(3)
    B = rng.normal(size=(6, 4))
    P = B @ B.T  # rank 4 of 6
    assert np.allclose(psd_pseudo_inverse(P, np.linalg.norm(P, 2)), np.linalg.pinv(P, rcond=1e-9), atol=1e-9)
