"""wbc.Controller: analytic vs HQP, an independent check in Pinocchio, bad input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import robots
from tasks.contact import Contact
from tasks.force import ContactForceTask
from tasks.pid_force import PIDForceController, PIDForceDesign
from tasks.limits import TorqueLimits
from tasks.motion import CoMTask, FrameTask, PostureTask
from tasks.stack import Stack
from wbc.compare import CASES, compare
from wbc.controller import Controller


@pytest.fixture(scope="module")
def reports():
    return {r["case"]: r for r in compare()}


def test_backends_agree_when_no_inequality_is_active(reports):
    checked = 0
    for report in reports.values():
        for state in report["states"]:
            if not state["active"] and state["all_levels_met"]:
                assert state["max_dtau_rel"] < 1e-6, report["case"]
                assert all(s in ("solved", "no freedom left") for s in state["hqp_status"]), report["case"]
                checked += 1
    assert checked >= 10


def test_levels_that_cannot_be_met_differ_by_design_and_placo_agrees_on_the_met_ones(reports):
    standing = reports["humanoid-standing"]
    assert not any(s["all_levels_met"] for s in standing["states"])
    placo = standing["placo"]
    assert placo["placo"]["contact_residual"] < 1e-6
    for task in ("com", "chest", "hip"):
        assert placo["placo"]["task_acceleration_distance_to_ours"][task] < 1e-3, task


def test_qp_respects_the_limits_the_closed_form_violates(reports):
    states = reports["humanoid-cop-limit"]["states"]
    assert any(max(s["analytic_violation"].values(), default=0.0) > 1.0 for s in states)
    assert all(s["active"] for s in states)


def _pinocchio_contact_models(robot, contacts):
    models = []
    for c in contacts:
        kind = pin.ContactType.CONTACT_6D if c.dim == 6 else pin.ContactType.CONTACT_3D
        fid = robot.frame_id(c.frame)
        frame = robot.model.frames[fid]
        models.append(pin.RigidConstraintModel(kind, robot.model, frame.parentJoint, frame.placement, pin.ReferenceFrame.LOCAL))
    return models


@pytest.mark.parametrize("case_name", ["humanoid-double-support", "humanoid-single-support", "humanoid-ladder"])
@pytest.mark.parametrize("backend", ["analytic", "hqp"])
def test_torques_give_the_commanded_accelerations_in_pinocchio(case_name, backend):
    """pin.constraintDynamics with the stack's rigid contacts, fed each back-end's torques."""
    case = CASES[case_name](np.random.default_rng(3))
    robot = case.robot
    controller = Controller(robot, case.stack, backend=backend)
    models = _pinocchio_contact_models(robot, case.stack.rigid_contacts)
    datas = [m.createData() for m in models]
    for q, v in case.states:
        command = controller.tick(q, v)
        data = robot.model.createData()
        pin.initConstraintDynamics(robot.model, data, models)
        settings = pin.ProximalSettings(1e-12, 1e-12, 20)
        qdd = pin.constraintDynamics(robot.model, data, q, v, robot.full_torque(command.tau), models, datas, settings)
        robot.update(q, v)
        for contact in case.stack.rigid_contacts:
            np.testing.assert_allclose(contact.jacobian(robot) @ qdd + contact.drift(robot), 0.0, atol=1e-6)
        for level, report in zip(case.stack.levels[:-1], command.levels):
            for task in level.tasks:
                rows = task.rows(robot)
                np.testing.assert_allclose(rows.residual(qdd), 0.0, atol=1e-6, err_msg=f"{task.name} in {report.name}")


def test_puma_force_task_drives_the_normal_acceleration(load_robot):
    robot = load_robot("puma560", "probe")
    q = robot.configuration("probe_above")
    contact = Contact("probe_tip", "point", stiffness=5000.0, rotation=np.diag([1.0, -1.0, -1.0]))
    force = ContactForceTask(contact, PIDForceController(PIDForceDesign(5000.0, sample_time=0.002)), desired=10.0)
    stack = Stack(force + FrameTask("probe_tip", axes=("x", "y", "rx", "ry", "rz")), contacts=[contact])
    command = Controller(robot, stack).tick(q, np.zeros(robot.nv), sensed={contact.name: np.array([0.0, 0.0, -6.0])})
    robot.update(q, np.zeros(robot.nv))
    normal_acceleration = contact.jacobian(robot)[2] @ command.qdd + contact.drift(robot)[2]
    assert force.output.measurement_used
    assert normal_acceleration == pytest.approx(-force.output.command, rel=1e-6)


def _probe_asked_far_up(load_robot):
    """The PUMA with its probe above the surface and a tip target 0.3 m higher: (robot, q, target)."""
    robot = load_robot("puma560", "probe")
    q = robot.configuration("probe_above")
    robot.update(q, np.zeros(robot.nv))
    target = robot.frame_placement("probe_tip").copy()
    target.translation += np.array([0.0, 0.0, 0.3])
    return robot, q, target


def test_torque_limits_hold_in_the_qp(load_robot):
    robot, q, target = _probe_asked_far_up(load_robot)
    stack = Stack(FrameTask("probe_tip", target, kp=2000.0), limits=[TorqueLimits(scale=0.5)])
    command = Controller(robot, stack).tick(q, np.zeros(robot.nv))
    assert np.all(np.abs(command.tau) <= 0.5 * robot.limits.tau_max + 1e-6)
    assert any(name.startswith("torque:") for name in command.active)
    unlimited = Controller(robot, Stack(FrameTask("probe_tip", target, kp=2000.0))).tick(q, np.zeros(robot.nv))
    assert np.any(np.abs(unlimited.tau) > 0.5 * robot.limits.tau_max)


def test_infeasible_contact_conditions_are_relaxed_and_reported(load_robot):
    """Standing on ice (μ = 0.01) with almost no torque: no force distribution meets the contacts."""
    robot = load_robot("humanoid")
    q = robot.configuration("stand")
    feet = [Contact(f, "plane", size=(0.25, 0.11), mu=0.01, mu_moment=0.0) for f in ("l_sole", "r_sole")]
    stack = Stack(CoMTask() / PostureTask(), contacts=feet, limits=[TorqueLimits(scale=1e-3)])
    command = Controller(robot, stack).tick(q, np.zeros(robot.nv))
    assert "level 0 is infeasible" in command.warning and "hard constraints broken by the command" in command.warning
    assert command.levels[0].status == "relaxed"
    assert np.all(np.isfinite(command.tau))


def _tip_up_and_down(load_robot):
    """The PUMA at ``probe_above`` and two targets for its tip, 0.1 m above and below it."""
    robot = load_robot("puma560", "probe")
    q = robot.configuration("probe_above")
    robot.update(q, np.zeros(robot.nv))
    up, down = robot.frame_placement("probe_tip").copy(), robot.frame_placement("probe_tip").copy()
    up.translation[2] += 0.1
    down.translation[2] -= 0.1
    return robot, q, up, down


def test_conflicting_levels_are_met_as_well_as_possible(load_robot):
    robot, q, up, down = _tip_up_and_down(load_robot)
    stack = Stack(FrameTask("probe_tip", up, axes=("z",), name="up") / FrameTask("probe_tip", down, axes=("z",), name="down"))
    for backend in ("hqp", "analytic"):
        command = Controller(robot, stack, backend=backend).tick(q, np.zeros(robot.nv))
        assert command.levels[0].residual < 1e-6
        assert command.levels[1].residual == pytest.approx(100.0 * 0.2, rel=1e-6)
        assert np.all(np.isfinite(command.tau))


def test_singular_configuration_gives_a_finite_command(load_robot):
    robot = load_robot("puma560", "probe")
    q = robot.neutral()  # arm straight up: shoulder, elbow and wrist singular
    robot.update(q, np.zeros(robot.nv))
    target = robot.frame_placement("probe_tip").copy()
    target.translation += np.array([0.0, 0.0, 0.05])
    for backend in ("hqp", "analytic"):
        command = Controller(robot, Stack(FrameTask("probe_tip", target) / PostureTask()), backend=backend).tick(q, np.zeros(robot.nv))
        assert np.all(np.isfinite(command.tau)) and np.all(np.isfinite(command.qdd))


def test_bad_input(load_robot):
    robot = load_robot("humanoid")
    with pytest.raises(ValueError, match="unknown backend 'osqp'"):
        Controller(robot, Stack(CoMTask()), backend="osqp")
    with pytest.raises(KeyError, match="no frame 'left_hand'"):
        Controller(robot, Stack(FrameTask("left_hand")))
    controller = Controller(robot, Stack(CoMTask()))
    with pytest.raises(ValueError, match="q has non-finite entries"):
        controller.tick(np.full(robot.nq, np.nan), np.zeros(robot.nv))
    with pytest.raises(KeyError, match="sensed forces for unknown contacts"):
        controller.tick(robot.neutral(), np.zeros(robot.nv), sensed={"hand": np.zeros(3)})


@pytest.mark.parametrize("solver", ["quadprog", "osqp", "daqp", "clarabel"])
def test_other_qp_solvers_agree_with_proxqp_where_inequalities_bind(solver):
    import copy
    import warnings

    case = CASES["humanoid-cop-limit"](np.random.default_rng(1))
    q, v = case.states[1]
    reference = Controller(case.robot, copy.deepcopy(case.stack)).tick(q, v)
    assert reference.active, "the case must exercise the inequalities"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # qpsolvers converts dense matrices for the sparse solvers
        other = Controller(case.robot, copy.deepcopy(case.stack), solver=solver).tick(q, v)
    # Every solver's point is polished on its active set: the accelerations agree to rounding.
    # (The torques may not: this state's torque regularisation is not certified, see README.)
    np.testing.assert_allclose(other.qdd, reference.qdd, atol=1e-6 * np.abs(reference.qdd).max())
    for ours, theirs in zip(reference.levels[:3], other.levels[:3]):
        assert theirs.residual == pytest.approx(ours.residual, rel=1e-6, abs=1e-9)


def test_task_inertia_metric_reproduces_the_closed_form_on_a_level_that_cannot_be_met():
    """The full posture of the standing stack cannot be met: the closed form's least squares is in
    task-force space (App. A), which the QP reproduces with level_metric="task-inertia"."""
    import copy

    case = CASES["humanoid-standing"](np.random.default_rng(0))
    for q, v in case.states:
        analytic = Controller(case.robot, copy.deepcopy(case.stack), backend="analytic").tick(q, v)
        hqp = Controller(case.robot, copy.deepcopy(case.stack), level_metric="task-inertia").tick(q, v)
        assert analytic.levels[-1].residual > 1.0
        np.testing.assert_allclose(hqp.tau, analytic.tau, atol=1e-8 * np.abs(analytic.tau).max())


def test_use_switches_the_stack_and_the_hqp_forgets_its_active_sets(load_robot):
    from wbc.stacks import humanoid_single_support, humanoid_standing

    robot = load_robot("humanoid")
    q = robot.configuration("stand")
    standing = humanoid_standing(robot, q)
    controller = Controller(robot, standing)
    controller.tick(q, np.zeros(robot.nv))
    controller.hqp._memory[0] = (np.zeros(1, bool), np.zeros(1, bool))
    controller.use(standing)  # the same stack: nothing forgotten
    assert 0 in controller.hqp._memory
    single = humanoid_single_support(robot, q)
    controller.use(single)
    assert controller.stack is single and controller.hqp._memory == {}
    command = controller.tick(q, np.zeros(robot.nv))
    assert list(command.contact_forces) == ["contact:l_sole"]
    with pytest.raises(KeyError):
        controller.use(Stack(FrameTask("no_such_frame")))
    assert controller.stack is single


def test_joint_damping_is_compensated_on_request(load_robot, random_state):
    from wbc import formulation

    robot = load_robot("humanoid")
    q, v = random_state(robot)
    robot.update(q, v)
    stack = Stack(PostureTask())
    plain, damped = formulation.build(robot, stack), formulation.build(robot, stack, joint_damping=True)
    np.testing.assert_allclose(damped.b - plain.b, robot.model.damping * v, atol=1e-12)
    assert np.abs(robot.model.damping[robot.n_virtual :]).min() > 0  # the humanoid's joints have it


def test_the_closed_form_says_when_it_breaks_a_torque_limit(load_robot):
    robot, q, target = _probe_asked_far_up(load_robot)
    stack = Stack(FrameTask("probe_tip", target, kp=2000.0), limits=[TorqueLimits(scale=0.5)])
    command = Controller(robot, stack, backend="analytic").tick(q, np.zeros(robot.nv))
    assert np.any(np.abs(command.tau) > 0.5 * robot.limits.tau_max)
    assert "breaks" in command.warning and "torque limits" in command.warning
    holding = Stack(FrameTask("probe_tip", robot.frame_placement("probe_tip").copy()), limits=[TorqueLimits()])
    assert Controller(robot, holding, backend="analytic").tick(q, np.zeros(robot.nv)).warning == ""


def test_the_closed_form_checks_the_robots_own_limits_without_a_torque_limit(load_robot):
    robot, q, target = _probe_asked_far_up(load_robot)
    command = Controller(robot, Stack(FrameTask("probe_tip", target, kp=2e5)), backend="analytic").tick(q, np.zeros(robot.nv))
    assert np.any(np.abs(command.tau) > robot.limits.tau_max)
    assert "breaks" in command.warning and "torque limits" in command.warning


def test_the_closed_form_names_an_upper_level_it_cannot_meet(load_robot):
    """Three levels in a row ask the tip up, then down, then a posture: the middle one is rank
    deficient in what the first leaves and not met, and is named; the lowest is never named."""
    robot, q, up, down = _tip_up_and_down(load_robot)
    stack = Stack(
        FrameTask("probe_tip", up, axes=("z",), name="up")
        / FrameTask("probe_tip", down, axes=("z",), name="down")
        / PostureTask(kp=1e3)
    )
    warning = Controller(robot, stack, backend="analytic").tick(q, np.zeros(robot.nv)).warning
    assert "levels not met" in warning and "down' (rank 0 of 1, residual 20)" in warning and "posture" not in warning
    met = Stack(FrameTask("probe_tip", up, axes=("z",), name="up") / PostureTask())
    assert Controller(robot, met, backend="analytic").tick(q, np.zeros(robot.nv)).warning == ""


def test_prepare_runs_between_the_update_and_the_rows(load_robot):
    from wbc.stacks import humanoid_single_support, humanoid_standing

    robot = load_robot("humanoid")
    q = robot.configuration("stand")
    controller = Controller(robot, humanoid_standing(robot, q))
    single = humanoid_single_support(robot, q)
    seen = []

    def prepare(r):
        seen.append(r.q.copy())  # already at this tick's state
        controller.use(single)  # and the stack it switches to is the one solved

    moved = q.copy()
    moved[7] += 0.01
    command = controller.tick(moved, np.zeros(robot.nv), prepare=prepare)
    assert len(seen) == 1 and np.array_equal(seen[0], moved)
    assert list(command.contact_forces) == ["contact:l_sole"]
    assert command.timings["prepare"] >= 0 and command.timings["total"] > 0


@pytest.mark.parametrize("outside", [1, 2])
def test_the_tick_runs_its_linear_algebra_on_one_thread_and_leaves_the_pools_as_they_were(load_robot, outside):
    import threadpoolctl

    from wbc.stacks import humanoid_standing

    robot = load_robot("humanoid")
    q = robot.configuration("stand")
    controller = Controller(robot, humanoid_standing(robot, q))

    def sizes():
        return {pool["num_threads"] for pool in threadpoolctl.threadpool_info()}

    inside = []
    with threadpoolctl.threadpool_limits(limits=outside):
        controller.tick(q, np.zeros(robot.nv), prepare=lambda _: inside.append(sizes()))
        after = sizes()
    assert inside == [{1}] and after == {outside}


def test_relative_effort_spends_each_motor_by_its_own_limit(load_robot):
    """TorqueLimits(effort="relative"): on the ladder (feet and two grasps: internal forces free),
    the last stage minimises Σ (Γᵢ / τ_max,ᵢ)² instead of Σ Γᵢ², leaving the levels above as
    they were. The least-norm torque holds the body on the 20 N·m wrists, one at its limit."""
    robot = load_robot("humanoid")
    q = robot.configuration("ladder")
    robot.update(q, np.zeros(robot.nv))
    contacts = [Contact(f, "plane", mu=0.8, size=(0.25, 0.11)) for f in ("l_sole", "r_sole")]
    contacts += [Contact(h, "plane", size=(0.1, 0.1), grasp=True, f_max=300.0, surface=np.eye(3)) for h in ("l_hand", "r_hand")]

    def command(effort):
        stack = Stack(CoMTask(robot.com.copy()) / PostureTask(q[7:]), contacts=contacts, limits=[TorqueLimits(effort=effort)])
        return Controller(robot, stack).tick(q, np.zeros(robot.nv))

    absolute, relative = command("absolute"), command("relative")
    tau_max = robot.limits.tau_max
    wrists = [i for i, j in enumerate(robot.actuated_joints) if "wrist" in j]
    assert np.abs(absolute.tau[wrists]).max() == pytest.approx(20.0) and np.abs(relative.tau[wrists]).max() < 1.0  # measured 0.46
    assert np.sum((relative.tau / tau_max) ** 2) < 0.2 * np.sum((absolute.tau / tau_max) ** 2)  # measured 0.30 against 3.16
    assert np.sum(relative.tau**2) > np.sum(absolute.tau**2)  # each stage is optimal for its own weights
    for a, r in zip(absolute.levels[:2], relative.levels[:2]):
        assert r.status == a.status == "solved" and r.residual == pytest.approx(a.residual, abs=1e-9)
    with pytest.raises(ValueError, match="the analytic back-end's torque is the least-norm one"):
        Controller(robot, Stack(CoMTask(), contacts=contacts, limits=[TorqueLimits(effort="relative")]), backend="analytic")


def test_relative_effort_needs_every_limit_positive():
    robot = robots.load("puma560", "probe")  # its own copy: its limits are changed
    robot.limits = dataclasses.replace(robot.limits, tau_max=np.r_[robot.limits.tau_max[:2], 0.0, robot.limits.tau_max[3:]])
    with pytest.raises(ValueError, match=r"not positive and finite: \{'joint3': 0.0\}"):
        Controller(robot, Stack(PostureTask(robot.neutral()), limits=[TorqueLimits(effort="relative")]))
