"""Lexicographic optimality of the HQP back-end against a reference cascade written here.

The reference shares no code with ``wbc.hqp``: level 0's rows are built again from the tick's
problem, each level is solved by quadprog (an active-set solver; Goldfarb–Idnani) in the null
space of the equalities above (level 0's, and each solved level's J_j q̈ held at its optimum),
and the stage's semidefinite Hessian is handled by proximal-point iterations
min f(z) + ε/2 ‖z − z_k‖², which converge to an exact minimiser of f (no bias from ε).

States: ≥ 200 random states where inequalities bind — double support on the real soles (μ 0.8,
yaw, CoP) with torque limits, the same with a level on the feet's internal forces (a task on the
contact forces), single support with a swing foot, the ladder with four contacts;
full and upper-body postures; CoM targets far enough to push the CoP to the sole's edge.
"""

from __future__ import annotations

import copy
import warnings

import numpy as np
import pinocchio as pin
import pytest
import quadprog

import robots

from tasks.contact import Contact
from tasks.internal_force import InternalForceTask
from tasks.limits import TorqueLimits
from tasks.motion import CoMTask, FrameTask, PostureTask
from tasks.stack import Stack
from wbc import formulation
from wbc.controller import Controller
from wbc.hqp import SOLVERS

SOLE = (0.25, 0.11)
UPPER_BODY = ("neck_yaw", "neck_pitch") + tuple(
    f"{s}_{j}" for s in "lr" for j in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw", "wrist_pitch", "wrist_roll")
)
RELATIVE = 1e-6
ABSOLUTE = 1e-9
"""A certified level's residual may exceed what it could reach by RELATIVE of it plus ABSOLUTE.

What a level can reach is the reference's optimum *less what its slack bought* (the bound of
:func:`reference_level`): the reference must allow the rows a slack beyond our own command's
rounding (quadprog finds the held values inconsistent otherwise), and where a level's optimum
sits on a thin face of the feasible set, how far the reference's point sits past its bounds
alone lowers it. On an AMD EPYC (OpenBLAS's Haswell kernels) the reference without that
correction put state 20 of the default 3 cm run 1.9e-6 below ours on the posture: its slack,
1.15e-8 there, bought 6.9e-3 of the 3694.88 residual by its multipliers, of a gap of 7.0e-3.

The correction counts each row's own distance past its bound at the reference's point, not the
slack asked for: at 15 cm CoM offsets, where the levels above saturate the contact and torque
limits, quadprog's point sat up to 4e-9 past rows it was asked to keep within 1e-10, and the
posture's multipliers summed to 7.5e10, so the slack asked for left the reference 5.0e-6 and
1.2e-5 below ours on the posture of two of the slow run's states (88 and 128, ProxQP); counted
row by row, ours is within 3e-7 of the bound on both. The figures are in the README."""
STRICT = 1e-6
"""The first level (nothing above it) must be within STRICT of the reference's optimum."""
HARD = 1e-7
"""Largest violation of a hard row (normalised) by our command."""


# ---- the reference cascade ---------------------------------------------------------------------


def _unit(M, *v):
    n = np.linalg.norm(M, axis=1)
    n = np.where(n > 1e-12, n, 1.0)
    return (M / n[:, None], *(x / n for x in v))


def reference_rows(p, stack):
    """Level 0 in x = (q̈, f_c): equalities (E, e) and inequalities l ≤ C x ≤ u, unit rows."""
    nv, nf = p.nv, p.nf
    E = [np.hstack([p.A[:6], p.Jc.T[:6]]), np.hstack([p.Jc, np.zeros((nf, nf))])]
    e = [-(p.b + p.g)[:6], -p.Jc_drift]
    C, lo, hi = [], [], []
    start = nv
    for contact in p.contacts:
        Cc, d, _ = contact.inequalities()
        block = np.zeros((len(d), nv + nf))
        block[:, start : start + contact.dim] = Cc
        start += contact.dim
        C.append(block), lo.append(np.full(len(d), -np.inf)), hi.append(d)
    tau = stack.torque_limits.bounds(p.robot)
    Sdyn = p.S @ np.hstack([p.A, p.Jc.T])
    offset = p.S @ (p.b + p.g)
    C.append(Sdyn), lo.append(-tau - offset), hi.append(tau - offset)
    E, e = _unit(np.vstack(E), np.concatenate(e))
    C, lo, hi = _unit(np.vstack(C), np.concatenate(lo), np.concatenate(hi))
    return E, e, C, lo, hi


def _null_space_form(E, e):
    U, s, Vt = np.linalg.svd(E)
    rank = int(np.sum(s > 1e-9 * max(1.0, s[0])))
    x0 = Vt[:rank].T @ ((U[:, :rank].T @ e) / s[:rank])
    return x0, Vt[rank:].T


def reference_level(E, e, C, lo, hi, M, r, slack=1e-11):
    """argmin ½‖M x + r‖² s.t. E x = e, lo − slack ≤ C x ≤ hi + slack (quadprog, proximal-point
    iterations), and what the slack bought: Σ λᵢ sᵢ, λ the rows' multipliers at the optimum and
    sᵢ how far row i sits past its bound there (about ``slack`` where it is active: the point is
    the optimum of the bounds moved by s, whatever quadprog's rounding made of ``slack``).

    The optimal value v(s) of a convex QP is a convex function of its bounds' shifts s, with
    ∂v/∂sᵢ = −λᵢ(s), so v(0) ≥ v(s) + Σ λᵢ(s) sᵢ: on the exact bounds the level could reach no
    lower than ½‖M x + r‖² plus what is returned (a lower bound, not an estimate)."""
    x0, Z = _null_space_form(E, e)
    scale = max(np.abs(M).max(), 1e-12)
    Mz, rz = M @ Z / scale, (M @ x0 + r) / scale
    H = Mz.T @ Mz
    g = Mz.T @ rz
    Cz, Cx0 = C @ Z, C @ x0
    keep = np.linalg.norm(Cz, axis=1) > 1e-10
    up, low = np.isfinite(hi) & keep, np.isfinite(lo) & keep
    G = np.vstack([-Cz[up], Cz[low]]).T  # quadprog: Gᵀ z ≥ h
    h = np.concatenate([-(hi[up] - Cx0[up]), lo[low] - Cx0[low]])
    eps = 1e-8 * max(1.0, np.linalg.norm(H, 2))
    z = np.zeros(Z.shape[1])
    for _ in range(300):
        solution = quadprog.solve_qp(H + eps * np.eye(len(z)), -(g - eps * z), G, h - slack)
        z_next, multipliers = solution[0], solution[4]  # at z_next = z the prox term's gradient is 0
        done = np.linalg.norm(z_next - z) <= 1e-12 * (1.0 + np.linalg.norm(z))
        z = z_next
        if done:
            break
    beyond = h - G.T @ z  # how far past its bound each row sits at z: about `slack` where active
    return x0 + Z @ z, scale**2 * float(multipliers @ beyond)


def reference_cascade(p, stack, held=None):
    """The lowest residual each level can reach, given the levels above, on the lexicographic
    optimum (levels 1…N): √(‖M x + r‖² + 2 Σ λᵢ s) of :func:`reference_level`, which no point
    meeting the rows exactly goes below. With ``held`` (an x of ours), level i is solved with the
    levels above held at *their values in held*: what each of our levels could reach given what
    our levels above reached."""
    nf = p.nf
    E, e, C, lo, hi = reference_rows(p, stack)
    slack = 1e-11
    if held is not None:  # our rows may be met only to our tolerance: loosen by as much
        Cx = C @ held
        slack = 1e-10 + max(0.0, float(np.max(np.maximum(Cx - hi, lo - Cx))))
    residuals = []
    for i in range(len(p.levels)):
        J, drift, desired = p.level_matrix(i)
        F = p.level_force_matrix(i)
        M = np.hstack([J, np.zeros((J.shape[0], nf)) if F is None else F])
        for widen in (1.0, 10.0, 100.0):  # quadprog may find the held values inconsistent at first
            try:
                x, bought = reference_level(E, e, C, lo, hi, M, drift - desired, slack=slack * widen)
                break
            except ValueError:
                if held is None or widen == 100.0:
                    raise
        residuals.append(float(np.sqrt(np.sum((M @ x + drift - desired) ** 2) + 2.0 * bought)))
        E, e = np.vstack([E, M]), np.concatenate([e, M @ (x if held is None else held)])
    return residuals, (C, lo, hi, x)


# ---- random binding states ---------------------------------------------------------------------


def _posture(robot, q0, rng):
    joints = None if rng.random() < 0.5 else UPPER_BODY
    target = q0[7:] + 0.2 * rng.normal(size=robot.k)
    if joints is not None:
        target = target[[robot.actuated_joints.index(j) for j in joints]]
    return PostureTask(target, joints=joints, kp=float(rng.uniform(10, 60)), kd=10.0)


def _orientation(frame, name, rng):
    return FrameTask(frame, axes=("rx", "ry", "rz"), kp=float(rng.uniform(50, 200)), kd=20.0, name=name)


def random_case(robot, rng, kind, reach=0.15):
    """A stack and a state (q, v) of ``kind`` (double, single, ladder, internal: double support
    with the feet's internal forces as the second level), the CoM target up to ``reach`` (m) away
    horizontally."""
    q0 = robot.configuration({"double": "stand", "internal": "stand", "single": "single_support", "ladder": "ladder"}[kind])
    q = pin.integrate(robot.model, q0, 0.02 * rng.normal(size=robot.nv))
    robot.update(q, np.zeros(robot.nv))
    if kind == "ladder":
        flip = np.diag([1.0, -1.0, -1.0])
        contacts = [Contact(f, "plane", mu=0.8, size=SOLE) for f in ("l_sole", "r_sole")]
        contacts += [Contact(h, "point", rotation=flip, grasp=True, f_max=float(rng.uniform(50, 300))) for h in ("l_hand", "r_hand")]
    else:
        feet = ("l_sole",) if kind == "single" else ("l_sole", "r_sole")
        contacts = [Contact(f, "plane", mu=0.8, mu_moment=0.02, size=SOLE) for f in feet]
    offset = rng.uniform([-reach, -reach, -0.05], [reach, reach, 0.03])
    com = CoMTask(robot.com + offset, kp=float(rng.uniform(40, 300)), kd=15.0)
    chest, hip = _orientation("torso", "chest", rng), _orientation("pelvis", "hip", rng)
    posture = _posture(robot, q0, rng)
    if kind == "single":
        target = robot.frame_placement("r_sole").copy()
        target.translation += rng.uniform(-0.05, 0.05, 3)
        swing = FrameTask("r_sole", target, kp=float(rng.uniform(50, 300)), kd=20.0, name="swing")
        hierarchy = (swing + com) / (chest + hip) / posture
    elif kind == "internal":
        hierarchy = com / InternalForceTask(*contacts) / (chest + hip) / posture
    else:
        hierarchy = com / (chest + hip) / posture
    stack = Stack(hierarchy, contacts=contacts, limits=[TorqueLimits(scale=float(rng.uniform(0.3, 1.0)))])
    Jc = np.vstack([c.jacobian(robot) for c in contacts])
    v = 0.3 * rng.normal(size=robot.nv)
    v -= np.linalg.pinv(Jc) @ (Jc @ v)
    return stack, q, v


def binding_states(robot, n, seed, reach=0.15):
    """n (kind, stack, q, v, reference residuals, reference rows) where inequalities bind."""
    rng = np.random.default_rng(seed)
    out = []
    kinds = ("double", "single", "ladder", "internal")
    while len(out) < n:
        kind = kinds[len(out) % len(kinds)]
        stack, q, v = random_case(robot, rng, kind, reach)
        robot.update(q, v)
        p = formulation.build(robot, copy.deepcopy(stack))
        try:
            residuals, (C, lo, hi, x) = reference_cascade(p, stack)
        except ValueError:  # quadprog: level 0 infeasible (a later level cannot be, it holds x)
            continue
        Cx = C @ x
        if np.max(np.maximum(Cx - hi, lo - Cx)) > 1e-7:
            continue  # level 0 infeasible: not an optimality case
        if not np.any((hi - Cx < 1e-7) | (Cx - lo < 1e-7)):
            continue  # nothing binds
        out.append((kind, stack, q, v, residuals))
    return out


DEFAULT_STATES, ALL_STATES = 45, 210
"""States of the default run and of the slow-marked run."""


@pytest.fixture(scope="module")
def humanoid():
    return robots.load("humanoid")


def _check(command, stack, robot, q, v, ref_residuals, relative):
    """What the command gets wrong: a level reported optimal above the optimum it could reach
    (the reference's, with our levels above held at our values), a level not certified without
    a warning, or a hard row broken without a warning. Returns (failures, levels not certified,
    each certified level's excess over its reach relative to it, 0 where it is not above)."""
    robot.update(q, v)
    p = formulation.build(robot, copy.deepcopy(stack))
    x = np.concatenate([command.qdd, *command.contact_forces.values()])
    reachable, _ = reference_cascade(p, stack, held=x)
    failures, uncertified, excess = [], 0, []
    for i, (ours, ref) in enumerate(zip(command.levels, reachable)):
        if ours.optimal:
            excess.append((ours.residual - ref) / ref if ours.residual > ref + ABSOLUTE else 0.0)
        if ours.optimal and ours.residual > ref * (1 + relative) + ABSOLUTE:
            failures.append(f"level {i + 1} says {ours.status} at {ours.residual:.6e}, reachable {ref:.6e}")
        if not ours.optimal:
            uncertified += 1
            if ours.name not in command.warning and "level 0 is infeasible" not in command.warning:
                failures.append(f"level {i + 1} is {ours.status} with no warning")
    if command.levels[0].optimal and command.levels[0].residual > ref_residuals[0] * (1 + STRICT) + ABSOLUTE:
        failures.append(f"level 1 says {command.levels[0].status} above the optimum {ref_residuals[0]:.6e}")
    E, e, C, lo, hi = reference_rows(p, stack)
    Cx = C @ x
    broken = max(np.max(np.abs(E @ x - e)), np.max(np.maximum(Cx - hi, lo - Cx)))
    if broken > HARD and "hard constraints broken" not in command.warning:
        failures.append(f"hard rows broken by {broken:.2e} with no warning")
    return failures, uncertified, excess


def _run(robot, cases, running, relative, solver="proxqp"):
    kept: dict[str, Controller] = {}
    failures, uncertified, levels, excess = [], 0, 0, []
    for n, (kind, stack, q, v, ref) in enumerate(cases):
        if running:
            controller = kept.setdefault(kind, Controller(robot, copy.deepcopy(stack), solver=solver))
            controller.stack = copy.deepcopy(stack)  # its solver workspaces are reused
        else:
            controller = Controller(robot, copy.deepcopy(stack), solver=solver)
        command = controller.tick(q, v)
        found, missed, above = _check(command, stack, robot, q, v, ref, relative)
        failures += [f"state {n} ({kind}): {f}" for f in found]
        uncertified += missed
        excess += above
        levels += len(ref)
    return failures, uncertified / levels, np.array(excess)


@pytest.mark.parametrize("running", [False, True], ids=["fresh", "running"])
@pytest.mark.parametrize("reach", [0.03, 0.15])
def test_no_level_claims_an_optimum_it_does_not_reach(humanoid, running, reach):
    """CoM targets 3 cm and 15 cm away at stiff gains, by a fresh controller per state and by
    one per kind kept running through the states. Not yet met: every level certified; the
    uncertified ones say so (their fraction is measured in the README)."""
    failures, uncertified, _ = _run(humanoid, binding_states(humanoid, DEFAULT_STATES, seed=7, reach=reach), running, RELATIVE)
    assert not failures, "\n".join(failures[:20])
    assert uncertified < {0.03: 0.05, 0.15: 0.15}[reach]


_SLOW_STATES: dict[float, list] = {}


def slow_states(robot, reach):
    """The slow run's states at ``reach``, built once for all its tests (about a minute each)."""
    if reach not in _SLOW_STATES:
        _SLOW_STATES[reach] = binding_states(robot, ALL_STATES, seed=11, reach=reach)
    return _SLOW_STATES[reach]


def _report(label, uncertified, excess):
    print(
        f"{label}: uncertified levels {uncertified:.1%}; certified levels more than 1e-6 above "
        f"their reach {np.count_nonzero(excess > 1e-6)} of {excess.size}, the worst {excess.max():.2g}"
    )


@pytest.mark.slow
@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("reach", [0.03, 0.15])
def test_no_level_claims_an_optimum_it_does_not_reach_on_all_states(humanoid, reach, solver):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # qpsolvers converts dense matrices for the sparse solvers
        failures, uncertified, excess = _run(humanoid, slow_states(humanoid, reach), False, RELATIVE, solver)
    assert not failures, "\n".join(failures[:20])
    _report(f"{solver}, reach {reach} m", uncertified, excess)


@pytest.mark.slow
@pytest.mark.parametrize("reach", [0.03, 0.15])
def test_a_running_controller_claims_no_optimum_it_does_not_reach_on_all_states(humanoid, reach):
    """The default solver kept running through the states, one controller per kind: each stage
    starts from the previous state's active set, the paths a closed loop takes."""
    failures, uncertified, excess = _run(humanoid, slow_states(humanoid, reach), True, RELATIVE)
    assert not failures, "\n".join(failures[:20])
    _report(f"running, reach {reach} m", uncertified, excess)
