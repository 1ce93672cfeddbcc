"""wbc.sim.Simulation: conventions, dead-time, pushes, sensors, determinism and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.sim import SensorNoise, Simulation, scene
from wbc.sim.scenes import SceneObject, delta_spring


def test_state_round_trips_in_pinocchio_conventions(load_robot, random_state):
    robot = load_robot("humanoid")
    q, v = random_state(robot)
    sim = Simulation(robot)
    sim.reset(q, v)
    q_back, v_back = sim.state()
    np.testing.assert_allclose(q_back, q, atol=1e-12)
    np.testing.assert_allclose(v_back, v, atol=1e-12)


def test_free_fall_matches_gravity(load_robot):
    """With no contact and zero torque the CoM falls at g: damping and torques are internal forces."""
    robot = load_robot("humanoid")
    sim = Simulation(robot, q0=robot.neutral())
    robot.update(*sim.state())
    com0 = robot.com.copy()
    steps = 100
    for _ in range(steps):
        sim.step(np.zeros(robot.k))
    robot.update(*sim.state())
    dt = sim.timestep
    np.testing.assert_allclose(robot.com_velocity, [0, 0, -9.81 * dt * steps], atol=1e-9)
    euler_drop = 9.81 * dt**2 * steps * (steps + 1) / 2
    np.testing.assert_allclose(robot.com - com0, [0, 0, -euler_drop], atol=1e-5)


def test_control_period_holds_the_torque_over_substeps(load_robot):
    robot = load_robot("puma560", "probe")
    sim = Simulation(robot, timestep=1e-3, control_period=2e-3)
    sim.step(np.zeros(robot.k))
    assert sim.t == pytest.approx(2e-3)
    with pytest.raises(ValueError, match="control_period = 0.0015 s must be a multiple"):
        Simulation(robot, control_period=1.5e-3)


def test_dead_time_delays_the_command(load_robot):
    """A torque step reaches the joint exactly dead_time later."""
    robot = load_robot("puma560", "probe")
    kick = np.zeros(robot.k)
    kick[0] = 5.0
    responses = {}
    for dead_time in (0.0, 0.004):
        sim = Simulation(robot, dead_time=dead_time, joint_friction=False, q0=robot.neutral())
        robot.update(*sim.state())
        hold = robot.g.copy()
        sim.step(hold)
        first_motion = None
        for i in range(20):
            sim.step(hold + kick)
            if first_motion is None and abs(sim.state()[1][0]) > 1e-9:
                first_motion = i
        responses[dead_time] = first_motion
    assert responses[0.004] - responses[0.0] == 4


def test_reset_torque_acts_until_the_first_command_comes_through(load_robot):
    """``reset(q, tau=...)``: the torque holding the arm acts over the dead time, and MuJoCo's
    readings of the initial state are computed with it (not with zero torque)."""
    robot = load_robot("puma560", "probe")
    q0 = robot.neutral()
    robot.update(q0, np.zeros(robot.nv))
    hold = robot.g.copy()
    kick = hold.copy()
    kick[0] += 5.0
    sim = Simulation(robot, dead_time=0.004, joint_friction=False, q0=q0)
    sim.reset(q0, tau=hold)
    assert np.allclose(sim.data.qacc, 0.0, atol=1e-6)
    for _ in range(4):
        sim.step(kick)  # still the holding torque at the joints
    assert np.abs(sim.state()[1]).max() < 1e-9
    sim.step(kick)
    assert abs(sim.state()[1][0]) > 1e-6
    with pytest.raises(ValueError, match="tau"):
        sim.reset(q0, tau=np.zeros(robot.k + 1))


def test_non_finite_torque_raises_and_leaves_the_state_untouched(load_robot):
    robot = load_robot("humanoid")
    sim = Simulation(robot, scene("ground"))
    q, v = sim.state()
    tau = np.zeros(robot.k)
    tau[3] = np.nan
    with pytest.raises(ValueError, match=r"tau has non-finite entries at indices \[3\]"):
        sim.step(tau)
    with pytest.raises(ValueError, match=r"tau must have shape \(31,\)"):
        sim.step(np.zeros(5))
    q_after, v_after = sim.state()
    np.testing.assert_array_equal(q_after, q)
    np.testing.assert_array_equal(v_after, v)
    assert sim.t == 0.0


def test_push_applies_its_impulse(load_robot):
    """A 100 N push for 0.1 s on a floating robot in free fall changes its momentum by 10 N·s."""
    robot = load_robot("humanoid")
    sim = Simulation(robot)
    sim.push("pelvis", np.array([100.0, 0.0, 0.0]), duration=0.1)
    for _ in range(200):
        sim.step(np.zeros(robot.k))
    robot.update(*sim.state())
    assert robot.mass * robot.com_velocity[0] == pytest.approx(10.0, rel=1e-3)
    with pytest.raises(KeyError, match="no body 'pelvis2'"):
        sim.push("pelvis2", np.zeros(3), 0.1)


def test_standing_contact_forces_carry_the_weight(load_robot):
    robot = load_robot("humanoid")
    q0 = robot.configuration("stand")
    sim = Simulation(robot, scene("ground"), q0=q0)
    from wbc.sim.joint_hold import JointHold

    hold = JointHold(robot, q0, support=("l_sole", "r_sole"))
    for _ in range(500):
        sim.step(hold(*sim.state()))
    total = sum(c.force_world for c in sim.contacts())
    assert total[2] == pytest.approx(robot.mass * 9.81, rel=0.02)
    for foot in ("l_foot", "r_foot"):
        wrench = sim.body_wrench(foot)
        assert wrench[2] > 0.3 * robot.mass * 9.81 / 2
    for c in sim.contacts():
        np.testing.assert_allclose(c.frame @ c.force_world, c.force_contact, atol=1e-9)
        assert c.force_contact[0] >= 0


def test_force_sensor_reads_the_tip_force_and_its_noise_is_seeded(load_robot):
    """At rest, the wrist sensor carries the tip's contact force plus the weight of what it holds."""
    robot = load_robot("puma560", "probe")
    q0 = robot.configuration("probe_above")
    robot.update(q0, np.zeros(robot.nv))
    tip = robot.frame_placement("probe_tip").translation
    spring = delta_spring((tip[0], tip[1]), tip[2] - 0.005, 5_000.0)
    readings = []
    for seed in (7, 7, 8):
        sim = Simulation(robot, (spring,), q0=q0, joint_friction=False, sensor_noise=SensorNoise(0.5, 0.01), seed=seed)
        for _ in range(1500):
            q, v = sim.state()
            robot.update(q, v)
            push_down = robot.frame_jacobian("probe_tip").T @ np.array([0, 0, -10.0, 0, 0, 0])
            sim.step(robot.g + push_down - 2.0 * v)
        contact = [c for c in sim.contacts() if c.other == "delta"]
        assert len(contact) == 1 and contact[0].force_world[2] == pytest.approx(10.0, rel=0.01)
        readings.append(sim.force_torque()[0])
    clean = sim.sensor("ft_force")
    site = sim.data.site("ft_sensor")
    held_mass = sum(sim.model.body_mass[b] for b in range(sim.model.nbody) if _below(sim.model, b, "flange"))
    expected_world = contact[0].force_world + held_mass * sim.model.opt.gravity
    np.testing.assert_allclose(np.abs(site.xmat.reshape(3, 3) @ clean), np.abs(expected_world), atol=0.05)
    np.testing.assert_array_equal(readings[0], readings[1])
    assert not np.allclose(readings[0], readings[2])
    assert 0.1 < np.linalg.norm(readings[2] - clean) < 3.0


def _below(model, body: int, ancestor: str) -> bool:
    while body:
        if model.body(body).name == ancestor:
            return True
        body = model.body_parentid[body]
    return False


def test_scene_objects_validate_their_parameters():
    with pytest.raises(ValueError, match="stiffness must be a positive number"):
        SceneObject("x", "box", (1, 1, 1), stiffness=-5.0)
    with pytest.raises(ValueError, match="unknown kind 'mesh'"):
        SceneObject("x", "mesh", (1, 1, 1))
    with pytest.raises(ValueError, match=r"DELTA stiffness must lie in \[1000, 10000\]"):
        delta_spring((0, 0), 0.3, 20_000.0)
    with pytest.raises(KeyError, match="unknown scene 'moon'"):
        scene("moon")


def test_noslip_iterations_are_set_and_checked(load_robot):
    robot = load_robot("humanoid")
    assert Simulation(robot, noslip_iterations=10).model.opt.noslip_iterations == 10
    assert Simulation(robot).model.opt.noslip_iterations == 0
    with pytest.raises(ValueError, match="noslip_iterations must be an integer ≥ 0"):
        Simulation(robot, noslip_iterations=-1)


SERVO_ARM = """<mujoco><worldbody><body name="link"><joint name="hinge" type="hinge" axis="0 1 0"/>
<geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/></body></worldbody>
<actuator>{actuator}</actuator></mujoco>"""


@pytest.mark.parametrize(
    ("actuator", "message"),
    [
        ('<position joint="hinge" kp="100"/>', "is not a torque motor"),
        ('<velocity joint="hinge" kv="10"/>', "is not a torque motor"),
        ('<motor joint="hinge" gear="50"/>', "is not a torque motor"),
        ("", "passive joint is not supported"),
    ],
    ids=["position servo", "velocity servo", "geared", "passive"],
)
def test_only_torque_motors_drive_the_joints(actuator, message):
    """A position servo taken as a torque motor gave 150 N·m for a zero command (issue 10)."""
    from robots import Robot

    robot = Robot("servo_arm", SERVO_ARM.format(actuator=actuator))
    with pytest.raises(ValueError, match=message):
        Simulation(robot)
    assert Simulation(Robot("motor_arm", SERVO_ARM.format(actuator='<motor joint="hinge"/>'))).robot.k == 1


def test_a_closed_grasp_holds_the_hand_where_it_closed_and_lets_it_go_when_opened(load_robot):
    robot = load_robot("humanoid", None)
    q = robot.configuration("stand")
    q[2] += 0.5  # in the air, nothing to stand on
    sim = Simulation(robot, (), q0=q, grasps=("l_hand", "r_hand"))
    assert not sim.holding("l_hand")
    for hand in sim.grasps:
        sim.grasp(hand, True)
    site = sim.model.site("l_hand").id
    start = sim.data.site_xpos[site].copy()
    for _ in range(500):
        sim.step(np.zeros(robot.k))
    assert np.linalg.norm(sim.data.site_xpos[site] - start) < 2e-3  # hanging by the hands
    lift = sim.grasp_force("l_hand")[2] + sim.grasp_force("r_hand")[2]
    assert lift > 0.3 * robot.mass * 9.81  # the grips carry the body (it swings about them)
    sim.grasp("l_hand", False)
    sim.grasp("r_hand", False)
    assert not sim.holding("l_hand") and not sim.grasp_force("l_hand").any()
    for _ in range(200):
        sim.step(np.zeros(robot.k))
    assert sim.data.site_xpos[site][2] < start[2] - 0.1  # let go: it falls
    assert not any(c.body in ("l_hand", "r_hand") and c.other in ("ground", "rung0") for c in sim.contacts())
    with pytest.raises(ValueError, match=r"'pelvis' cannot grasp; the simulation's grasps are \['l_hand', 'r_hand'\]"):
        sim.grasp("pelvis", True)
    with pytest.raises(ValueError, match=r"grasps: 'palm' is not a site of 'humanoid'"):
        Simulation(robot, (), grasps=("palm",))


def test_an_inclined_ladders_rungs_and_rails_lean_away_at_its_incline():
    from robots.configurations import CLIMBING_LADDER, Ladder

    objects = {o.name: o for o in scene("climb")}
    for i in (0, 9):
        rung = np.array(objects[f"rung{i}"].pos)
        np.testing.assert_allclose(rung, CLIMBING_LADDER.rung(i))
        assert rung[0] == pytest.approx(0.25 + rung[2] / np.tan(np.radians(55.0)))
    rail = objects["rail_left"]
    tilt = 2 * np.degrees(np.arctan2(rail.quat[2], rail.quat[0]))
    assert tilt == pytest.approx(35.0)  # 90° − 55°, about y, the top towards +x
    np.testing.assert_allclose(CLIMBING_LADDER.normal @ CLIMBING_LADDER.up, 0.0, atol=1e-15)
    assert {o.name: o.pos for o in scene("ladder")}["rung0"] == (0.35, 0.0, 0.28)  # the vertical one as before
    with pytest.raises(ValueError, match="ladder incline must be 45–90° from the ground, got 30"):
        Ladder(incline=30)
    with pytest.raises(ValueError, match=r"rung 10 is not on the ladder \(rungs 0–9\)"):
        CLIMBING_LADDER.rung(10)


def test_a_grasp_with_torque_holds_the_hand_s_orientation_too(load_robot):
    robot = load_robot("humanoid", None)
    q = robot.configuration("stand")
    q[2] += 0.5
    turns = {}
    for torque in (False, True):
        sim = Simulation(robot, (), q0=q, grasps=("l_hand",), grasp_torque=torque)
        sim.grasp("l_hand", True)
        site = sim.model.site("l_hand").id
        start = sim.data.site_xmat[site].reshape(3, 3).copy()
        for _ in range(400):
            sim.step(np.zeros(robot.k))
        turned = sim.data.site_xmat[site].reshape(3, 3) @ start.T
        turns[torque] = float(np.arccos(np.clip((np.trace(turned) - 1) / 2, -1, 1)))
        assert np.linalg.norm(sim.data.site_xpos[site] - sim.data.mocap_pos[0]) < 5e-3  # it hangs by one hand
    assert turns[True] < 0.02 < turns[False]  # the weld holds the hand's orientation; the ball joint lets it swing


def test_a_grasping_hand_passes_through_the_scene_the_grasp_carries_its_forces(load_robot):
    from wbc.sim import scene

    robot = load_robot("humanoid", None)
    q = robot.configuration("stand")
    sim = Simulation(robot, scene("climb"), q0=q, grasps=("l_hand",))
    hands = [g for g in range(sim.model.ngeom) if sim.model.geom_bodyid[g] == sim.model.body("l_hand").id and sim.model.geom_contype[g]]
    pairs = {(int(s) >> 16, int(s) & 0xFFFF) for s in sim.model.exclude_signature}
    assert hands and (0, sim.model.body("l_hand").id) in pairs
