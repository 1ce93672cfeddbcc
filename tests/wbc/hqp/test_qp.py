"""The stage QP solvers (``wbc.hqp.qp``)."""

from pathlib import Path

import numpy as np

from wbc.hqp import qp as qp_module


def _stage_pair():
    data = np.load(Path(__file__).parent / "data" / "wipe_stage_pair_stale_preconditioner.npz")
    return [tuple(data[f"{which}_{name}"] for name in ("H", "g", "C", "l", "u")) for which in ("first", "later")]


def test_a_reused_proxqp_workspace_solves_as_a_fresh_one_does():
    """Two QPs one stage of the wiping demo solved in turn (25 variables, 86 rows). Kept with the
    equilibration of the first, the workspace took 773 iterations on the second where a fresh one
    takes 8; each solve now equilibrates its own QP: the same iterations and the same point."""
    first, later = _stage_pair()
    reused = qp_module.QPSolver("proxqp")
    assert reused.solve(2, *first).ok
    again = reused.solve(2, *later)
    fresh_solver = qp_module.QPSolver("proxqp")
    fresh = fresh_solver.solve(2, *later)
    assert again.ok and fresh.ok
    assert reused._proxqp[2].results.info.iter == fresh_solver._proxqp[2].results.info.iter <= 20
    np.testing.assert_allclose(again.z, fresh.z, rtol=0, atol=1e-12)


def test_daqp_and_quadprog_give_multipliers_signed_by_bound():
    """min ½‖z − (2, −2)‖² s.t. −1 ≤ z ≤ 1: z = (1, −1), the first row at its upper bound (positive
    multiplier), the second at its lower one (negative)."""
    H, g = np.eye(2), np.array([-2.0, 2.0])
    C, l, u = np.eye(2), np.full(2, -1.0), np.full(2, 1.0)
    for solver in [s for s in ("daqp", "quadprog") if s in qp_module.installed_solvers()]:
        result = qp_module.DIRECT[solver](H, g, C, l, u)
        assert result.ok, solver
        np.testing.assert_allclose(result.z, [1.0, -1.0], atol=1e-12)
        assert result.dual[0] > 0.5 and result.dual[1] < -0.5, (solver, result.dual)
