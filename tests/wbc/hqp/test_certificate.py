"""wbc.hqp.certificate: the KKT certificate, the exact solve on an active set, and refinement."""

from __future__ import annotations

import numpy as np

from wbc.hqp.certificate import STATIONARITY, certify, held_rows, most_negative_multiplier, polish, refine, solve_on

# min ½‖z − (2, 0)‖² s.t. z₀ ≤ 1 (its optimum (1, 0) binds the row) or z₀ ≤ 3 (it does not).
M, r = np.eye(2), np.array([-2.0, 0.0])
C, l = np.array([[1.0, 0.0]]), np.array([-np.inf])


def test_an_interior_optimum_needs_no_multiplier():
    cert = certify(M, r, C, l, np.array([3.0]), np.array([2.0, 0.0]))
    assert cert.ok and cert.unconstrained and cert.violation == 0.0


def test_a_bound_optimum_is_certified_by_its_multiplier_only():
    cert = certify(M, r, C, l, np.array([1.0]), np.array([1.0, 0.0]))
    assert cert.ok and not cert.unconstrained
    upper, lower = cert.active
    assert upper.tolist() == [True] and lower.tolist() == [False]


def test_a_point_short_of_the_optimum_is_not_certified():
    cert = certify(M, r, C, l, np.array([1.0]), np.array([0.5, 0.0]))
    assert cert.violation == 0.0 and cert.stationarity > 1e3 * STATIONARITY and not cert.ok


def test_an_infeasible_point_reports_its_violation():
    cert = certify(M, r, C, l, np.array([1.0]), np.array([1.5, 0.0]))
    assert np.isclose(cert.violation, 0.5) and not cert.ok


def test_polish_solves_on_the_first_active_set_that_certifies():
    u = np.array([1.0])
    nothing, row = (np.array([False]), np.array([False])), (np.array([True]), np.array([False]))
    z, cert = polish(M, r, C, l, u, np.zeros(2), [nothing, row])
    assert cert.ok and np.allclose(z, [1.0, 0.0], atol=1e-14)


def test_refine_reaches_the_optimum_from_a_feasible_start():
    z, cert, iterations = refine(M, r, C, l, np.array([1.0]), np.array([-1.0, 5.0]))
    assert cert.ok and np.allclose(z, [1.0, 0.0], atol=1e-12) and 1 <= iterations <= 3


def test_solve_on_returns_the_candidate_even_where_it_breaks_a_row():
    """On no row at all, (2, 0) is the candidate; it breaks z₀ ≤ 1 by 1 and says so."""
    nothing = (np.array([False]), np.array([False]))
    z, cert = solve_on(M, r, C, l, np.array([1.0]), nothing, np.zeros(2))
    assert np.allclose(z, [2.0, 0.0], atol=1e-14) and np.isclose(cert.violation, 1.0) and not cert.ok


def test_the_row_to_release_is_the_one_whose_multiplier_has_the_wrong_sign():
    """Held at z₀ = 3 (upper bound) with the optimum at z₀ = 2 below it, the row pulls the wrong
    way; held at z₀ = 1 it does not."""
    row = (np.array([True]), np.array([False]))
    assert most_negative_multiplier(M, r, C, row, np.array([3.0, 0.0])) == 0
    assert most_negative_multiplier(M, r, C, row, np.array([1.0, 0.0])) is None


def test_held_rows_are_the_active_rows_at_the_bound_each_is_held_at():
    C = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    l, u = np.array([-1.0, -2.0, -3.0]), np.array([1.0, 2.0, 3.0])
    E, e = held_rows(C, l, u, (np.array([True, False, False]), np.array([False, False, True])))
    np.testing.assert_array_equal(E, C[[0, 2]])
    np.testing.assert_array_equal(e, [1.0, -3.0])
