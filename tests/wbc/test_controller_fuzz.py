"""Property-based fuzzing of ``Controller.tick`` (hypothesis): any state, stack and contact
parameters give either a ``ValueError`` naming what is wrong, or a finite command that breaks
no hard constraint without saying so."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import robots
from tasks.contact import Contact
from tasks.internal_force import InternalForceTask
from tasks.limits import TorqueLimits
from tasks.motion import CoMTask, FrameTask, PostureTask
from tasks.stack import Stack
from wbc.controller import Controller

ROBOTS = {name: robots.load(name) for name in ("humanoid", "puma560")}
NAMED = ("q", "v", "mu", "mu_moment", "f_min", "f_max", "quaternion")


def _stack(robot, kind: int, mu: float, f_max: float, scale: float) -> Stack:
    limits = [TorqueLimits(scale=scale)]
    if robot.name == "puma560":
        stacks = [
            FrameTask("probe_tip") / PostureTask(),
            FrameTask("probe_tip"),
            PostureTask(),
        ]
        contacts = [[], [Contact("probe_tip", "plane", size=(0.02, 0.02), mu=mu, f_max=f_max)], []][kind % 3]
        return Stack(stacks[kind % 3], contacts=contacts, limits=limits)
    feet = [Contact(f, "plane", size=(0.25, 0.11), mu=mu, f_max=f_max) for f in ("l_sole", "r_sole")]
    stacks = [
        (CoMTask() / PostureTask(), feet),
        (FrameTask("l_sole") / CoMTask() / PostureTask(), feet),
        (CoMTask() / PostureTask(), []),
        ((FrameTask("r_sole") + CoMTask()) / PostureTask(), feet[:1]),
        (CoMTask() / InternalForceTask(*feet) / PostureTask(), feet),
    ]
    hierarchy, contacts = stacks[kind % len(stacks)]
    return Stack(hierarchy, contacts=contacts, limits=limits)


def _check(robot, stack, command) -> None:
    assert np.all(np.isfinite(command.tau)) and np.all(np.isfinite(command.qdd))
    said = "hard constraints broken" in command.warning or "level 0 is infeasible" in command.warning
    over = np.abs(command.tau) > stack.torque_limits.bounds(robot) * (1 + 1e-6) + 1e-6
    broken = bool(over.any())
    for contact in stack.rigid_contacts:
        C, d, _ = contact.inequalities()
        broken |= bool(np.any(C @ command.contact_forces[contact.name] > d + 1e-6 * (1 + np.abs(d))))
    assert said or not broken, command.warning
    for level in command.levels:
        assert level.optimal or level.name in command.warning or "level 0 is infeasible" in command.warning


def fuzz_case(robot_name, kind, seed, v_scale, mu, f_max, scale, quaternion_norm):
    robot = ROBOTS[robot_name]
    rng = np.random.default_rng(seed)
    q = robot.neutral()
    lo, hi = np.maximum(robot.limits.q_min, -np.pi), np.minimum(robot.limits.q_max, np.pi)
    q[robot.nq - robot.k :] = rng.uniform(lo, hi)
    if robot.floating:
        quat = rng.normal(size=4)
        q[3:7] = quaternion_norm * quat / np.linalg.norm(quat)
    v = v_scale * rng.normal(size=robot.nv)
    try:
        stack = _stack(robot, kind, mu, f_max, scale)
        command = Controller(robot, stack).tick(q, v)
    except ValueError as error:
        assert any(name in str(error) for name in NAMED), error
        return
    _check(robot, stack, command)


CASE = dict(
    robot_name=st.sampled_from(sorted(ROBOTS)),
    kind=st.integers(0, 11),
    seed=st.integers(0, 2**32 - 1),
    v_scale=st.sampled_from([0.0, 0.1, 1.0, 10.0, 1e3, 1e160]),
    mu=st.one_of(st.floats(0.0, 2.0), st.sampled_from([float("nan"), -0.5, float("inf")])),
    f_max=st.sampled_from([0.0, 10.0, 1e4]),
    scale=st.sampled_from([1e-3, 0.3, 1.0]),
    quaternion_norm=st.sampled_from([1.0, 1.0 + 1e-9, 2.0, 0.0]),
)


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(**CASE)
def test_tick_never_breaks_a_hard_constraint_silently(**case):
    fuzz_case(**case)


@pytest.mark.slow
@settings(max_examples=10_000, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(**CASE)
def test_tick_never_breaks_a_hard_constraint_silently_10000_cases(**case):
    fuzz_case(**case)


def test_contact_parameters_set_after_construction_are_checked_at_the_tick():
    robot = ROBOTS["humanoid"]
    feet = [Contact(f, "plane", size=(0.25, 0.11)) for f in ("l_sole", "r_sole")]
    controller = Controller(robot, Stack(CoMTask(), contacts=feet))
    q = robot.configuration("stand")
    for name, value in (("mu", float("nan")), ("mu", -0.5), ("f_max", -1.0)):
        feet[0].__dict__[name] = value
        with pytest.raises(ValueError, match=name):
            controller.tick(q, np.zeros(robot.nv))
        feet[0].__dict__.update(mu=0.7, f_max=1e4)


def test_a_base_quaternion_of_wrong_norm_is_refused():
    robot = ROBOTS["humanoid"]
    controller = Controller(robot, Stack(CoMTask()))
    q = robot.configuration("stand")
    for quaternion in ((0, 0, 0, 2), (0, 0, 0, 0)):
        q[3:7] = quaternion
        with pytest.raises(ValueError, match="quaternion"):
            controller.tick(q, np.zeros(robot.nv))
