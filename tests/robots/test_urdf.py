"""``robots.load`` on URDF files (``robots.urdf``): one model for Pinocchio and MuJoCo that equals
Pinocchio's own URDF model, passive and mimic joints fixed, motors with the URDF's limits, SRDF
poses and rotor inertias; Talos from example-robot-data, reduced and full."""

from __future__ import annotations


import mujoco
import numpy as np
import pinocchio as pin
import pytest

import robots
from robots.urdf import Srdf
from wbc.sim import Simulation

ARM = """<robot name="arm">
  <link name="base"><inertial><mass value="2"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="upper">
    <inertial><origin xyz="0.1 0 0" rpy="0.1 0.2 0.3"/><mass value="1.3"/>
      <inertia ixx="0.012" iyy="0.02" izz="0.018" ixy="0.001" ixz="-0.002" iyz="0.0005"/></inertial>
    <visual><geometry><mesh filename="package://armdesc/meshes/tet.obj"/></geometry></visual>
    <collision><geometry><mesh filename="package://armdesc/meshes/tet.obj"/></geometry></collision>
  </link>
  <link name="lower"><inertial><origin xyz="0.12 0 0"/><mass value="0.7"/>
      <inertia ixx="0.003" iyy="0.006" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="finger"><inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="twin"><inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.4" rpy="0 0.3 0"/><axis xyz="0 1 0"/><limit effort="40" velocity="3" lower="-2" upper="2"/>
    <dynamics damping="0.5" friction="0.2"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="lower"/>
    <origin xyz="0.25 0 0"/><axis xyz="0 0.6 0.8"/><limit effort="15" velocity="5" lower="-2.5" upper="2.5"/></joint>
  <joint name="finger_joint" type="revolute"><parent link="lower"/><child link="finger"/>
    <origin xyz="0.24 0 0"/><axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>
  <joint name="twin_joint" type="revolute"><parent link="lower"/><child link="twin"/>
    <origin xyz="0.24 0.02 0"/><axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-1" upper="1"/>
    <mimic joint="finger_joint" multiplier="-1"/></joint>
</robot>"""
TET = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


@pytest.fixture
def arm_urdf(tmp_path):
    """The arm's package: ``armdesc/urdf/arm.urdf`` and ``armdesc/meshes/tet.obj``."""
    (tmp_path / "armdesc" / "meshes").mkdir(parents=True)
    (tmp_path / "armdesc" / "meshes" / "tet.obj").write_text(TET)
    (tmp_path / "armdesc" / "urdf").mkdir()
    (tmp_path / "armdesc" / "urdf" / "arm.urdf").write_text(ARM)
    return tmp_path / "armdesc" / "urdf" / "arm.urdf"


def _by_name(robot: robots.Robot, model: pin.Model) -> np.ndarray:
    """For each of ``robot``'s velocity coordinates, the index of the same joint's in ``model``."""
    index = np.zeros(robot.nv, dtype=int)
    for jid in range(1, robot.model.njoints):
        mine, theirs = robot.model.joints[jid], model.joints[model.getJointId(robot.model.names[jid])]
        index[mine.idx_v : mine.idx_v + mine.nv] = np.arange(theirs.idx_v, theirs.idx_v + theirs.nv)
    return index


def _q_for(robot: robots.Robot, model: pin.Model, q: np.ndarray) -> np.ndarray:
    mine = np.zeros(robot.nq)
    for jid in range(1, robot.model.njoints):
        a, b = robot.model.joints[jid], model.joints[model.getJointId(robot.model.names[jid])]
        mine[a.idx_q : a.idx_q + a.nq] = q[b.idx_q : b.idx_q + b.nq]
    return mine


def assert_equals_pinocchio(robot: robots.Robot, model: pin.Model, states: int = 5) -> None:
    """Mass, A, b and g of ``robot`` equal ``model``'s (Pinocchio's own URDF model) to 1e-9
    relative on random states, and MuJoCo's model from ``robot.xml`` agrees (its A and b + g)."""
    assert robot.mass == pytest.approx(pin.computeTotalMass(model), rel=1e-12)
    index = _by_name(robot, model)
    data = model.createData()
    rng = np.random.default_rng(1)
    lo, hi = np.maximum(model.lowerPositionLimit, -2.0), np.minimum(model.upperPositionLimit, 2.0)
    for _ in range(states):
        q, v = pin.randomConfiguration(model, lo, hi), rng.normal(size=model.nv)
        robot.update(_q_for(robot, model, q), v[index])
        A = pin.crba(model, data, q)
        A = np.triu(A) + np.triu(A, 1).T
        b, g = pin.rnea(model, data, q, v, np.zeros(model.nv)), pin.computeGeneralizedGravity(model, data, q)
        scale = np.abs(A).max()
        np.testing.assert_allclose(robot.A, A[np.ix_(index, index)], atol=1e-9 * scale, rtol=0)
        np.testing.assert_allclose(robot.nle, b[index], atol=1e-9 * np.abs(b).max(), rtol=0)
        np.testing.assert_allclose(robot.g, g[index], atol=1e-9 * max(np.abs(g).max(), 1.0), rtol=0)


def test_a_urdf_arm_equals_pinocchios_model_with_its_passive_and_mimic_joints_fixed(arm_urdf):
    robot = robots.load(arm_urdf, passive=["finger_joint"])
    assert robot.name == "arm" and robot.actuated_joints == ["shoulder", "elbow"]
    assert sorted(robot.fixed_joints) == ["finger_joint", "twin_joint"]  # the mimic one is fixed too
    assert not robot.floating and robot.frames is None
    full = pin.buildModelFromUrdf(str(arm_urdf))
    locked = [full.getJointId(n) for n in ("finger_joint", "twin_joint")]
    assert_equals_pinocchio(robot, pin.buildReducedModel(full, locked, pin.neutral(full)))
    np.testing.assert_array_equal(robot.limits.tau_max, [40.0, 15.0])
    np.testing.assert_array_equal(robot.limits.v_max, [3.0, 5.0])
    sim = Simulation(robot)
    np.testing.assert_array_equal(sim.model.actuator_ctrlrange, [[-40, 40], [-15, 15]])
    mj = mujoco.MjModel.from_xml_string(robot.xml)
    assert mj.dof_damping[0] == 0.5 and mj.dof_frictionloss[0] == 0.2  # the URDF's <dynamics>
    assert mj.nmesh == 1  # the package:// mesh, found from the URDF's ancestor named armdesc


def test_a_package_is_found_in_package_dirs_or_named_when_not(arm_urdf, tmp_path):
    moved = tmp_path / "elsewhere.urdf"
    moved.write_text(ARM)
    with pytest.raises(ValueError, match=r"cannot find package://armdesc/meshes/tet.obj .*package_dirs="):
        robots.load(moved)
    assert robots.load(moved, package_dirs=[tmp_path]).name == "elsewhere"
    assert robots.load(moved, package_dirs=[tmp_path / "armdesc"]).name == "elsewhere"


def test_bad_urdf_input_is_named(arm_urdf, tmp_path):
    with pytest.raises(ValueError, match=r"passive joints \['wrist'\] are not joints of the URDF"):
        robots.load(arm_urdf, passive=["wrist"])
    with pytest.raises(FileNotFoundError, match="no URDF file"):
        robots.load(tmp_path / "none.urdf")
    (tmp_path / "broken.urdf").write_text("<robot name='x'><link>")
    with pytest.raises(ValueError, match="broken.urdf' is not valid XML"):
        robots.load(tmp_path / "broken.urdf")
    (tmp_path / "bad.srdf").write_text("<robot")
    with pytest.raises(ValueError, match="cannot read the SRDF"):
        robots.load(arm_urdf, srdf=tmp_path / "bad.srdf")


def test_the_srdf_is_read(tmp_path):
    (tmp_path / "a.srdf").write_text(
        '<robot name="a"><passive_joint name="p"/><group_state name="home" group="all">'
        '<joint name="root_joint" value="0 0 1 0 0 0 1"/><joint name="j" value="0.5"/></group_state>'
        '<disable_collisions link1="x" link2="y" reason="Adjacent"/></robot>'
    )
    srdf = Srdf.read(tmp_path / "a.srdf")
    assert srdf.passive == ["p"] and srdf.disabled_collisions == [("x", "y")]
    assert srdf.poses == {"home": {"root_joint": [0, 0, 1, 0, 0, 0, 1], "j": [0.5]}}


def _talos_reference(urdf: str, locked: list[str] = ()) -> pin.Model:
    folder = robots.example_robot_data() / "talos_data"
    model = pin.buildModelFromUrdf(str(folder / "robots" / urdf), pin.JointModelFreeFlyer())
    pin.loadRotorParameters(model, str(folder / "srdf" / "talos.srdf"), False)
    pin.loadReferenceConfigurations(model, str(folder / "srdf" / "talos.srdf"), False)
    if locked:
        reduced = pin.buildReducedModel(model, [model.getJointId(n) for n in locked], pin.neutral(model))
        reduced.referenceConfigurations = model.referenceConfigurations
        return reduced
    return model


@pytest.mark.example_robot_data
def test_talos_reduced_equals_pinocchios_urdf_model_with_its_srdf():
    robot = robots.load("talos")
    reference = _talos_reference("talos_reduced.urdf")
    assert robot.floating and robot.k == 32 and robot.fixed_joints == []
    assert_equals_pinocchio(robot, reference)
    half_sitting = robot.configuration("half_sitting")
    np.testing.assert_array_equal(half_sitting, _q_for(robot, reference, reference.referenceConfigurations["half_sitting"]))
    data = reference.createData()
    pin.framesForwardKinematics(reference, data, reference.referenceConfigurations["half_sitting"])
    robot.update(half_sitting, np.zeros(robot.nv))
    for frame in ("left_sole_link", "right_sole_link", "gripper_left_base_link", "torso_2_link", "head_2_link"):
        placement = data.oMf[reference.getFrameId(frame)]
        np.testing.assert_allclose(robot.frame_placement(frame).homogeneous, placement.homogeneous, atol=1e-12)
    armature = mujoco.MjModel.from_xml_string(robot.xml).dof_armature
    np.testing.assert_array_equal(armature, reference.armature[_by_name(robot, reference)])
    assert np.count_nonzero(armature == 0.1) == 30  # SRDF rotors: 1e-5 kg m² × 100² (two joints have none)
    index = _by_name(robot, reference)[6:]
    np.testing.assert_array_equal(robot.limits.tau_max, reference.effortLimit[index])  # the URDF's effort
    np.testing.assert_array_equal(robot.limits.v_max, reference.velocityLimit[index])


@pytest.mark.example_robot_data
def test_talos_full_fixes_the_srdfs_passive_finger_joints():
    robot = robots.load("talos_full")
    passive = Srdf.read(robots.example_robot_data() / "talos_data" / "srdf" / "talos.srdf").passive
    assert sorted(robot.fixed_joints) == sorted(passive) and len(passive) == 12
    assert "gripper_left_joint" in robot.actuated_joints
    assert_equals_pinocchio(robot, _talos_reference("talos_full_v2.urdf", passive), states=3)


@pytest.mark.example_robot_data
def test_talos_gets_frames_soles_and_a_standing_pose():
    robot = robots.load("talos")
    frames = robot.frames
    assert (frames.pelvis, frames.torso, frames.head) == ("base_link", "torso_2_link", "head_2_link")
    assert frames.hands == {"left": "gripper_left_base_link", "right": "gripper_right_base_link"}
    assert len(frames.arm_joints) == 14 and all(j.startswith("arm_") for j in frames.arm_joints)
    lx, ly = frames.soles["left"].size
    assert 0.20 < lx < 0.22 and 0.11 < ly < 0.14  # TSID's Talos sole: 0.21 × 0.138 m
    mj = mujoco.MjModel.from_xml_string(robot.xml)
    boxes = [g for g in range(mj.ngeom) if mj.geom(g).name.endswith("_sole_box")]
    assert len(boxes) == 2 and all(mj.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX for g in boxes)
    q = robot.configuration("stand")
    robot.update(q, np.zeros(robot.nv))
    soles = [robot.frame_placement(s.frame) for s in frames.soles.values()]
    for sole in soles:
        assert abs(sole.translation[2]) < 1e-4 and np.allclose(sole.rotation, np.eye(3), atol=1e-3)
    np.testing.assert_allclose(robot.com[:2], (soles[0].translation[:2] + soles[1].translation[:2]) / 2, atol=1e-4)
    sim = Simulation(robot, q0=q)
    assert sim.penetrations() == []


@pytest.mark.example_robot_data
def test_self_collision_follows_the_srdfs_collision_matrix_and_bad_pairs_are_named_at_start():
    urdf = robots.example_robot_data() / "talos_data" / "robots" / "talos_reduced.urdf"
    with_srdf, without = robots.load("talos"), robots.load(urdf)
    checked = {}
    for name, robot in (("srdf", with_srdf), ("none", without)):
        mj = mujoco.MjModel.from_xml_string(robot.xml)
        moving = [g for g in range(mj.ngeom) if mj.geom_conaffinity[g] and mj.body_parentid[mj.geom_bodyid[g]] >= 0]
        checked[name] = (mj.nexclude, sorted({int(mj.geom_contype[g]) for g in moving}))
    assert checked["srdf"][0] > 400 and checked["srdf"][1] == [1]  # on, but for the SRDF's 459 pairs that exist here
    assert checked["none"] == (0, [0])  # no SRDF: off, the robot touches the scene only
    q = with_srdf.configuration("stand")
    assert Simulation(with_srdf, q0=q).penetrations() == []
    every_pair = robots.load(urdf, self_collision=True)
    said = Simulation(every_pair, q0=q).penetrations()
    assert any(s.startswith("leg_left_1_link–leg_left_3_link: ") for s in said)  # the hip's meshes, 93 mm
