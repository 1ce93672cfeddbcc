"""Multi-link multi-contact force control on the simulated PUMA560 (Ch. 4, wbc/experiments/multicontact.py)."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from tasks.contact_space import ContactSpaceForceTask
from tasks.stack import Stack
from wbc.analytic.multicontact import multicontact_control
from wbc.controller import Controller
from wbc.experiments import multicontact
from wbc.experiments.multicontact import MultiContactConfig, MultiContactRig


class _Constant:
    """A force law commanding a fixed ``u`` (m/s²)."""

    def __init__(self, u: float):
        self.u = u

    def step(self, f_desired: float, f_measured: float) -> float:
        return self.u


def _state(rig: MultiContactRig, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rig.q0 + 0.03 * rng.standard_normal(6), 0.3 * rng.standard_normal(6)


def _links3_stack(rig: MultiContactRig, commands: np.ndarray):
    """The case's stack with constant force commands: the contact space above the motion."""
    task = ContactSpaceForceTask(rig.force_task().space, {name: _Constant(u) for name, u in zip(rig.names, commands)})
    along, wrist = rig.motion_tasks()
    wrist.target = rig.q0[[3, 5]] + 0.05
    return task, (along, wrist), Stack(task / (along + wrist), contacts=list(rig.contacts.values()))


def test_backends_and_the_closed_form_give_the_same_torques() -> None:
    """No inequality is active: the HQP, the analytic back-end and (4.26) agree on the links3 stack."""
    rig = MultiContactRig("links3-static")
    robot = rig.robot
    commands = np.array([0.4, -0.7, 1.1])
    for seed in range(3):
        q, v = _state(rig, seed)
        forces = np.array([8.0, 12.0, 10.0])
        sensed = {name: np.array([0.0, 0.0, -f]) for name, f in zip(rig.names, forces)}
        tau = {}
        for backend in ("hqp", "analytic"):
            _, _, stack = _links3_stack(rig, commands)
            tau[backend] = Controller(robot, stack, backend=backend).tick(q, v, sensed=sensed).tau
        task, motion, _ = _links3_stack(rig, commands)
        robot.update(q, v)
        Jc, drift = task.space.jacobian(robot)
        rows = [m.rows(robot) for m in motion]
        Jm, drift_m, fm = (np.vstack([r.J for r in rows]), np.concatenate([r.drift for r in rows]),
                           np.concatenate([r.desired for r in rows]))
        closed = multicontact_control(robot.A_inv, robot.b, robot.g, Jc, drift, commands, Jm, drift_m, fm, forces)
        np.testing.assert_allclose(tau["analytic"], closed.gamma, atol=1e-8)
        np.testing.assert_allclose(tau["hqp"], closed.gamma, atol=1e-6)


def test_each_contact_force_is_decoupled_in_the_ideal_model() -> None:
    """Pinocchio's forward dynamics with the contact forces applied: ϑ̇_c,i = f*_c,i (4.16) for
    each contact, whatever the others' commands, and the motion meets its own (4.25)."""
    rig = MultiContactRig("links3-static")
    robot = rig.robot
    model, data = robot.model, robot.model.createData()
    q, v = _state(rig, 7)
    forces = np.array([9.0, 13.0, 6.0])
    robot.update(q, v)
    task, motion, _ = _links3_stack(rig, np.zeros(3))
    Jc, drift = task.space.jacobian(robot)
    rows = [m.rows(robot) for m in motion]
    Jm, drift_m, fm = np.vstack([r.J for r in rows]), np.concatenate([r.drift for r in rows]), np.concatenate([r.desired for r in rows])
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    for contact, f in zip(task.space.contacts, forces):
        frame = model.frames[model.getFrameId(contact.frame)]
        on_robot = f * contact.surface[:, 2]  # the environment pushes back along its normal
        point = data.oMf[model.getFrameId(contact.frame)].translation
        world = pin.Force(on_robot, np.cross(point, on_robot))
        fext[frame.parentJoint] += data.oMi[frame.parentJoint].actInv(world)
    accelerations = []
    for commands in (np.array([0.5, -0.3, 0.8]), np.array([2.5, -0.3, 0.8])):
        gamma = multicontact_control(robot.A_inv, robot.b, robot.g, Jc, drift, commands, Jm, drift_m, fm, forces).gamma
        qdd = pin.aba(model, data, q, v, gamma, fext)
        np.testing.assert_allclose(Jc @ qdd + drift, commands, atol=1e-8)
        np.testing.assert_allclose(Jm @ qdd + drift_m, fm, atol=1e-8)
        accelerations.append(Jc @ qdd + drift)
    change = accelerations[1] - accelerations[0]
    assert change[0] == pytest.approx(2.0) and np.abs(change[1:]).max() < 1e-8


def test_two_contacts_follow_a_step_and_stay_in_contact() -> None:
    """ee2 for 1.5 s: the table steps 10 → 15 N at 0.5 s while the board holds 10 N."""
    rig = MultiContactRig("ee2")
    trace = rig.run(1.5)
    assert trace.warnings == 0 and np.isfinite(trace.tau_max)
    assert all(trace.touching[name][1:].all() for name in rig.names)
    late = (trace.t >= 1.2) & (trace.t < 1.5)
    hold = (trace.t >= 0.7) & (trace.t < 1.0)
    assert np.mean(trace.contact["table"][late]) == pytest.approx(15.0, abs=1.5)
    assert np.mean(trace.contact["board"][hold]) == pytest.approx(10.0, abs=1.5)
    assert np.mean(trace.variance["table"][trace.t > 0.2]) < 30.0, "still, the estimated noise stays near its static level"


def test_three_contact_run_reports_every_metric_as_strict_json() -> None:
    result = multicontact.run("links3-static", duration=1.6)
    text = json.dumps(result, allow_nan=False)
    assert json.loads(text)["case"] == "links3-static"
    assert result["stable"] and not result["lost_contact"]
    by_name = {c["name"]: c for c in result["contacts"]}
    assert set(by_name) == {"link3", "table", "board"}
    (step,) = by_name["link3"]["steps"]
    assert step["from_N"] == 10.0 and step["to_N"] == 15.0
    assert by_name["link3"]["cross_coupling_N"] > by_name["link3"]["cross_coupling_baseline_N"]
    assert by_name["link3"]["noise_variance_N2"]["moving"] is None
    assert result["contacts"][2]["stiffness_N_m"] == 3000.0


def test_bad_cases_and_parameters_are_named() -> None:
    with pytest.raises(ValueError, match="case = 'ee3'"):
        MultiContactRig("ee3")
    with pytest.raises(ValueError, match="unknown overrides"):
        multicontact.run("ee2", stiffness=3.0)
    with pytest.raises(ValueError, match="backend"):
        MultiContactConfig(backend="osqp")
    with pytest.raises(ValueError, match="time_constant"):
        MultiContactConfig(time_constant=0.0)
    with pytest.raises(ValueError, match="duration"):
        MultiContactRig("ee2").run(-1.0)


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(multicontact.CASES))
def test_online_noise_estimation_keeps_the_contacts_and_a_fixed_r_does_not(case) -> None:
    """Ch. 4.4: with R_k online every case is stable; with R fixed at 0.6 N² the three-contact
    cases lose contact and the two-contact case tracks worse while moving."""
    online = multicontact.run(case)
    fixed = multicontact.run(case, noise_estimation=False)
    assert online["stable"] and not online["lost_contact"]
    if case == "ee2":
        for a, b in zip(online["contacts"], fixed["contacts"]):
            assert b["tracking_rms_moving_N"] > 2.0 * a["tracking_rms_moving_N"]
    else:
        assert fixed["lost_contact"] and not fixed["stable"]


def test_without_friction_and_motion_noise_a_step_settles_as_designed_and_barely_disturbs_the_other() -> None:
    """The loop's design checked in closed loop: no joint or surface friction, the static noise only;
    the table's 10 → 15 N step at 0.5 s settles (10 %) within 0.15 s (τ = 0.02 s, plus the 0.1 s
    averaging of the metric), and moves the board's force by little more than its own jitter."""
    from wbc.sim.sliding_noise import SlidingNoise

    result = multicontact.run(
        "ee2", duration=1.5, joint_friction=False, friction=0.0, noise=SlidingNoise(0.6, 0.6)
    )
    table = next(c for c in result["contacts"] if c["name"] == "table")
    (step,) = table["steps"]
    assert step["settling_time_10pct"] < 0.15
    assert table["cross_coupling_N"] < table["cross_coupling_baseline_N"] + 0.5
