"""Analytic vs HQP on the same stacks and states (``wbc compare``).

Each case is a robot, a configuration, a stack and a few states whose velocities keep the rigid
contacts at rest (v in the null space of J_c). Every level of the cases can be met, where the two
formulations realise the same unique solution; on a level that cannot be met they differ by
design (the closed form's least squares in task-force space, the QP's Euclidean one by default). For every state both back-ends run; the report
gives the largest torque and acceleration differences, each level's residual for each back-end,
the inequalities the QP found active and, for those, how far the analytic solution violates
them (the closed form knows no inequality).
"""

from __future__ import annotations

import copy
import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

import robots
from tasks.contact import Contact
from tasks.force import ContactForceTask
from tasks.internal_force import InternalForceTask
from tasks.pid_force import PIDForceController, PIDForceDesign
from tasks.motion import CoMTask, FrameTask, PostureTask
from tasks.stack import Hierarchy, Level, Stack
from wbc import bench_peers
from wbc.controller import LEVEL_MET, Command, Controller
from wbc.stacks import feet

PALM_TO_RUNG = np.diag([1.0, -1.0, -1.0])
"""Contact frame of a palm on a rung: the palm frame turned so that z points out of the rung."""


@dataclass
class Case:
    """A named comparison: a robot, its stack and the states to run it at."""

    name: str
    robot: robots.Robot
    stack: Stack
    states: list[tuple[np.ndarray, np.ndarray]]
    sensed: dict[str, np.ndarray]


def _states(robot: robots.Robot, q0: np.ndarray, contacts: list[Contact], n: int, rng: np.random.Generator, speed: float):
    """n states near q0 whose velocities keep the rigid contacts at rest."""
    states = []
    for _ in range(n):
        q = pin.integrate(robot.model, q0, 0.01 * rng.normal(size=robot.nv) * (0 if contacts else 1))
        robot.update(q, np.zeros(robot.nv))
        v = speed * rng.normal(size=robot.nv)
        rigid = [c for c in contacts if c.rigid]
        if rigid:
            Jc = np.vstack([c.jacobian(robot) for c in rigid])
            v -= np.linalg.pinv(Jc) @ (Jc @ v)
        states.append((q, v))
    return states


UPPER_BODY = ("neck_yaw", "neck_pitch") + tuple(
    f"{side}_{joint}" for side in "lr"
    for joint in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw", "wrist_pitch", "wrist_roll")
)
"""Joints no higher level of the humanoid cases needs: a posture on them can be met exactly."""


def _upper_body_posture(robot: robots.Robot, q0: np.ndarray, offset: float = 0.0) -> PostureTask:
    index = [robot.actuated_joints.index(j) for j in UPPER_BODY]
    target = q0[robot.nq - robot.k :][index] + offset
    return PostureTask(target, joints=UPPER_BODY, kp=10.0, kd=6.0)


def _humanoid_double_support(rng: np.random.Generator) -> Case:
    robot = robots.load("humanoid")
    q0 = robot.configuration("stand")
    robot.update(q0, np.zeros(robot.nv))
    soles = feet()
    com = CoMTask(robot.com + np.array([0.005, 0.005, -0.005]))
    chest = FrameTask("torso", axes=("rx", "ry", "rz"), name="chest")
    hip = FrameTask("pelvis", axes=("rx", "ry", "rz"), name="hip")
    posture = _upper_body_posture(robot, q0, offset=0.01)
    stack = Stack(com / (chest + hip) / posture, contacts=soles)
    return Case("humanoid-double-support", robot, stack, _states(robot, q0, soles, 3, rng, 0.02), {})


def _humanoid_cop_limit(rng: np.random.Generator) -> Case:
    """Double support asked for a CoM acceleration its soles cannot carry: the CoP limits bind."""
    case = _humanoid_double_support(rng)
    com = case.stack.levels[0].tasks[0]
    com.target = com.target + np.array([0.04, 0.0, 0.0])
    case.name = "humanoid-cop-limit"
    return case


def _humanoid_internal_forces(rng: np.random.Generator) -> Case:
    """Double support with the feet's internal forces (5.4.1's moment condition) as the second
    level: the HQP meets it at its level, the closed form after the motion, in the internal-force
    space. Both meet it; the closed form then shares the moment about the feet's axis by the least
    torque, which here moves a CoP past its limit. The HQP holds the limit, with the same q̈ where
    it still meets every level."""
    case = _humanoid_double_support(rng)
    com, orientations, posture = case.stack.levels
    internal = InternalForceTask(*case.stack.contacts)
    case.stack = Stack(Hierarchy([com, Level([internal]), orientations, posture]), contacts=case.stack.contacts)
    case.name = "humanoid-internal-forces"
    return case


def _humanoid_standing(rng: np.random.Generator) -> Case:
    """The standing stack with a posture of every joint (its last level cannot be met): the two
    back-ends differ there by design, and placo's DynamicsSolver gives a third opinion."""
    robot = robots.load("humanoid")
    q0 = robot.configuration("stand")
    stack = bench_peers.make_stack(robot, q0)
    return Case("humanoid-standing", robot, stack, _states(robot, q0, stack.contacts, 2, rng, 0.02), {})


def _humanoid_single_support(rng: np.random.Generator) -> Case:
    robot = robots.load("humanoid")
    q0 = robot.configuration("single_support")
    robot.update(q0, np.zeros(robot.nv))
    (foot,) = feet("l_sole")
    swing_target = robot.frame_placement("r_sole").copy()
    swing_target.translation += np.array([0.0, 0.0, 0.01])
    swing = FrameTask("r_sole", swing_target, kp=10.0, kd=6.0, name="swing")
    com = CoMTask(robot.com, kp=5.0, kd=4.0)
    chest = FrameTask("torso", axes=("rx", "ry", "rz"), name="chest")
    hip = FrameTask("pelvis", axes=("rx", "ry", "rz"), name="hip")
    stack = Stack((swing + com) / (chest + hip) / _upper_body_posture(robot, q0), contacts=[foot])
    return Case("humanoid-single-support", robot, stack, _states(robot, q0, [foot], 3, rng, 0.02), {})


def _humanoid_ladder(rng: np.random.Generator) -> Case:
    robot = robots.load("humanoid")
    q0 = robot.configuration("ladder")
    robot.update(q0, np.zeros(robot.nv))
    contacts = feet()
    contacts += [Contact(h, "point", rotation=PALM_TO_RUNG, grasp=True, f_max=300.0) for h in ("l_hand", "r_hand")]
    com = CoMTask(robot.com + np.array([0.003, 0.0, 0.0]), kp=20.0, kd=9.0)
    chest = FrameTask("torso", axes=("rx", "ry", "rz"), name="chest")
    posture = PostureTask(joints=("neck_yaw", "neck_pitch"), kp=10.0, kd=6.0)
    return Case("humanoid-ladder", robot, Stack(com / chest / posture, contacts=contacts), _states(robot, q0, contacts, 3, rng, 0.01), {})


def _puma_hybrid(rng: np.random.Generator) -> Case:
    robot = robots.load("puma560", tool="probe")
    q0 = robot.configuration("probe_above")
    robot.update(q0, np.zeros(robot.nv))
    stiffness = 5_000.0
    contact = Contact("probe_tip", "point", stiffness=stiffness, rotation=np.diag([1.0, -1.0, -1.0]))
    law = PIDForceController(PIDForceDesign(stiffness, sample_time=0.002, bandwidth=20.0))
    force = ContactForceTask(contact, law, desired=10.0)
    motion = FrameTask("probe_tip", axes=("x", "y", "rx", "ry", "rz"), expressed_in="world", kp=400.0, kd=40.0, name="motion")
    sensed = {contact.name: np.array([0.0, 0.0, 8.0])}
    return Case("puma-hybrid-motion-force", robot, Stack(force + motion, contacts=[contact]), _states(robot, q0, [], 3, rng, 0.1), sensed)


CASES: dict[str, Callable[[np.random.Generator], Case]] = {
    "puma-hybrid-motion-force": _puma_hybrid,
    "humanoid-double-support": _humanoid_double_support,
    "humanoid-cop-limit": _humanoid_cop_limit,
    "humanoid-internal-forces": _humanoid_internal_forces,
    "humanoid-standing": _humanoid_standing,
    "humanoid-single-support": _humanoid_single_support,
    "humanoid-ladder": _humanoid_ladder,
}


def _violations(command: Command, stack: Stack, active: list[str]) -> dict[str, float]:
    """How far the analytic forces exceed each inequality the QP found active (N, normalised rows)."""
    out = {}
    for contact in stack.rigid_contacts:
        C, d, names = contact.inequalities()
        slack = C @ command.contact_forces[contact.name] - d
        for name, value in zip(names, slack):
            label = f"{contact.name}:{name}"
            if label in active:
                out[label] = float(value)
    return out


def compare_case(case: Case) -> dict:
    """Run both back-ends on every state of ``case``; the report of the module docstring."""
    # Each back-end gets its own copy of the stack: feedback laws (a force task's integral) hold state.
    controllers = {b: Controller(case.robot, copy.deepcopy(case.stack), backend=b) for b in ("analytic", "hqp")}
    report = {"case": case.name, "states": []}
    for q, v in case.states:
        commands = {b: c.tick(q, v, sensed=case.sensed) for b, c in controllers.items()}
        a, h = commands["analytic"], commands["hqp"]
        scale = max(np.abs(a.tau).max(), 1e-9)
        report["states"].append(
            {
                "all_levels_met": all(lv.residual < LEVEL_MET for c in (a, h) for lv in c.levels[: len(case.stack.levels)]),
                "max_dtau_rel": float(np.abs(a.tau - h.tau).max() / scale),
                "max_dtau": float(np.abs(a.tau - h.tau).max()),
                "max_dqdd": float(np.abs(a.qdd - h.qdd).max()),
                "residuals": {b: {lv.name: lv.residual for lv in c.levels} for b, c in commands.items()},
                "hqp_status": [lv.status for lv in h.levels],
                "active": h.active,
                "analytic_violation": _violations(a, case.stack, h.active),
            }
        )
    placo = _placo_opinion(case, controllers["hqp"])
    if placo is not None:
        report["placo"] = placo
    return report


def _placo_opinion(case: Case, hqp: Controller) -> dict | None:
    """placo's DynamicsSolver (a weighted QP) on the case's first state, where it can express the
    stack (CoM, orientation tasks, a full posture, plane contacts): the task accelerations of
    both, and their distance (``wbc.bench_peers.first_tick_agreement``)."""
    try:
        problem = bench_peers.peer_problem(case.robot, hqp.stack)  # references set by its ticks
    except ValueError:
        return None
    state = case.states[0]
    result = bench_peers.run_peer(sys.executable, bench_peers.make_job(problem, [state], "placo"))
    ours = hqp.tick(*state).qdd
    return bench_peers.first_tick_agreement(case.robot, hqp.stack, state, {"ours": ours, "placo": result["qdd"][0]})


def compare(names: list[str] | None = None, seed: int = 0) -> list[dict]:
    """Reports for the named cases (all of ``CASES`` by default)."""
    names = list(CASES) if names is None else names
    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise KeyError(f"unknown compare cases {unknown}; available: {list(CASES)}")
    rng = np.random.default_rng(seed)
    return [compare_case(CASES[n](rng)) for n in names]
