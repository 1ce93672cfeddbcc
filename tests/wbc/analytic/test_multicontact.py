"""Multi-contact kinematic model and control (Ch. 4.1-4.2)."""

import numpy as np

from tasks.contact_space import contact_normal_space
from wbc.analytic import linalg, multicontact


def _two_point_contact(rng):
    normals = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    lever_arms = 0.1 * rng.standard_normal((2, 3))
    return normals, lever_arms


def test_normal_space_is_the_wrench_of_the_contact_forces() -> None:
    rng = np.random.default_rng(0)
    normals, l = _two_point_contact(rng)
    Nc = contact_normal_space(normals, l)
    f = rng.standard_normal(2)
    force = sum(fi * ni for fi, ni in zip(f, normals))
    moment = sum(np.cross(-li, fi * ni) for fi, ni, li in zip(f, normals, l))
    assert np.allclose(Nc @ f, np.r_[force, moment])


def test_free_motion_space_keeps_contact_normal_velocities_zero() -> None:
    rng = np.random.default_rng(1)
    normals, l = _two_point_contact(rng)
    Nc = contact_normal_space(normals, l)
    T = multicontact.free_motion_space(Nc)
    assert T.shape == (6, 4)
    assert np.allclose(Nc.T @ T, 0) and np.allclose(T.T @ T, np.eye(4))
    twist = T @ rng.standard_normal(4)
    v, w = twist[:3], twist[3:]
    for n, li in zip(normals, l):
        assert np.isclose(n @ (v + np.cross(w, -li)), 0)
    Of, Om = multicontact.selection_from_contact_space(Nc)
    assert np.allclose(Of @ Nc, Nc) and np.allclose(Om @ T, T) and np.allclose(Of + Om, np.eye(6))
    assert np.allclose(Of @ Of, Of)


def test_stiffness_command_inverts_spring_model() -> None:
    k = np.array([1e3, 5e4])
    fdd = np.array([10.0, -3.0])
    assert np.allclose(k * multicontact.stiffness_command(fdd, k), fdd)


def test_multi_link_contact_force_and_null_space_motion(arm) -> None:
    """Contact on link3 (1 normal) and link6 (2 normals): ϑ̇_c = f_c* and ẍ_m = f_m*."""
    rng = np.random.default_rng(2)
    q = rng.uniform(-1, 1, 7)
    s = arm.state(q, rng.standard_normal(7))
    A_inv = linalg.inverse_inertia(s.A)
    N3 = contact_normal_space([[1.0, 0.0, 0.0]], 0.05 * rng.standard_normal((1, 3)))
    N6 = contact_normal_space(*_two_point_contact(rng))
    J3, J6 = arm.jacobian(q, "link3"), arm.jacobian(q, "link6")
    d3, d6 = arm.drift(q, s.v, "link3"), arm.drift(q, s.v, "link6")
    Jc, Jc_drift = multicontact.contact_space_jacobian([N3, N6], [J3, J6], [d3, d6])
    assert Jc.shape == (3, 7) and np.allclose(Jc[1:], N6.T @ J6)
    fc_hat = rng.standard_normal(3)
    fc_star, fm_star = rng.standard_normal(3), rng.standard_normal(3)
    out = multicontact.multicontact_control(
        A_inv, s.b, s.g, Jc, Jc_drift, fc_star, J6[3:], d6[3:], fm_star, fc_hat
    )
    qdd = arm.aba(q, s.v, out.gamma - Jc.T @ fc_hat)
    assert np.allclose(Jc @ qdd + Jc_drift, fc_star, atol=1e-8)
    assert np.allclose(arm.classical_acceleration(q, s.v, qdd, "link6")[3:], fm_star, atol=1e-8)
    assert np.allclose(Jc @ A_inv @ out.contact.N.T, 0, atol=1e-10)
