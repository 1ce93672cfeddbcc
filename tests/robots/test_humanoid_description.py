"""The humanoid MJCF description ``robots/descriptions/humanoid.xml``.

Pins the file itself (independently of the library's loader): the joint/body/frame names other
code uses, that Pinocchio and MuJoCo read it identically (mass matrix, gravity, sites, armature,
damping, limits), the de Leva (1996) anthropometry it documents, the sole and palm frames, the
visual/collision split Pinocchio's parser applies, and that the neutral pose stands on z = 0.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

XML = Path(__file__).resolve().parents[2] / "robots" / "descriptions" / "humanoid.xml"

LEG = ["hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"]
ARM = ["shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw", "wrist_pitch", "wrist_roll"]
JOINTS = (
    [f"l_{j}" for j in LEG]
    + [f"r_{j}" for j in LEG]
    + ["waist_yaw", "waist_roll", "waist_pitch", "neck_yaw", "neck_pitch"]
    + [f"l_{j}" for j in ARM]
    + [f"r_{j}" for j in ARM]
)
# joint -> body that carries it (the API other code uses)
JOINT_BODY = {
    **{f"{s}_hip_yaw": f"{s}_hip_yaw_link" for s in "lr"},
    **{f"{s}_hip_roll": f"{s}_hip_roll_link" for s in "lr"},
    **{f"{s}_hip_pitch": f"{s}_thigh" for s in "lr"},
    **{f"{s}_knee": f"{s}_shin" for s in "lr"},
    **{f"{s}_ankle_pitch": f"{s}_ankle_link" for s in "lr"},
    **{f"{s}_ankle_roll": f"{s}_foot" for s in "lr"},
    **{f"{s}_shoulder_yaw": f"{s}_upper_arm" for s in "lr"},
    **{f"{s}_elbow": f"{s}_forearm" for s in "lr"},
    **{f"{s}_wrist_roll": f"{s}_hand" for s in "lr"},
    "waist_pitch": "torso",
    "neck_pitch": "head",
}
SITES = ["l_sole", "r_sole", "l_hand", "r_hand", "torso", "pelvis", "head"]
M_BODY = 70.0  # kg, the body mass de Leva's fractions are applied to
# de Leva (1996) Table 4, male: mass fraction of each anatomical segment -> bodies
DE_LEVA_MASS = {
    "pelvis": 0.1117, "abdomen": 0.1633, "torso": 0.1596, "head": 0.0694,
    "l_thigh": 0.1416, "l_shin": 0.0433, "l_foot": 0.0137,
    "l_upper_arm": 0.0271, "l_forearm": 0.0162, "l_hand": 0.0061,
}  # fmt: skip
CONNECTOR_MASS = 0.05
TOLERANCE = 1e-9


def _axis_kind(name: str) -> int:
    """World axis (0 x, 1 y, 2 z) of a joint in the neutral pose, from its name."""
    if name.endswith("_yaw"):
        return 2
    if name.endswith("_roll"):
        return 0
    return 1  # pitch, knee, elbow


@pytest.fixture(scope="module")
def mj() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(XML))


@pytest.fixture(scope="module")
def pm() -> pin.Model:
    return pin.buildModelFromMJCF(str(XML))


@pytest.fixture(scope="module")
def geoms(pm):
    return {
        kind: pin.buildGeomFromMJCF(pm, str(XML), kind)
        for kind in (pin.GeometryType.COLLISION, pin.GeometryType.VISUAL)
    }


@pytest.fixture(scope="module")
def neutral(mj) -> mujoco.MjData:
    data = mujoco.MjData(mj)
    data.qpos[:] = mj.qpos0
    mujoco.mj_forward(mj, data)
    return data


def _name(mj, obj, i):
    return mujoco.mj_id2name(mj, obj, i)


def _pin_q(mj, pm, qpos):
    """MuJoCo qpos -> Pinocchio q: quaternion order, and Pinocchio's free-joint placement offset."""
    q = np.empty(pm.nq)
    q[0:3] = qpos[0:3] - pm.jointPlacements[1].translation
    q[3:6], q[6] = qpos[4:7], qpos[3]
    q[7:] = qpos[7:]
    return q


# ---- structure ------------------------------------------------------------------------------


def test_both_parsers_agree_on_dimensions_and_joint_order(mj, pm):
    assert (mj.nv, pm.nv) == (37, 37)
    assert (mj.nq, pm.nq) == (38, 38)
    mj_names = [_name(mj, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(mj.njnt)]
    assert mj_names == ["root", *JOINTS]
    assert list(pm.names) == ["universe", "root", *JOINTS]
    assert pm.joints[1].shortname() == "JointModelFreeFlyer"
    assert mj.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert all(t == mujoco.mjtJoint.mjJNT_HINGE for t in mj.jnt_type[1:])
    assert len(JOINTS) == 31


def test_root_body_and_joint_bodies(mj):
    assert _name(mj, mujoco.mjtObj.mjOBJ_BODY, mj.jnt_bodyid[0]) == "pelvis"
    assert mj.body_parentid[mj.jnt_bodyid[0]] == 0
    for joint, body in JOINT_BODY.items():
        jid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, joint)
        assert _name(mj, mujoco.mjtObj.mjOBJ_BODY, mj.jnt_bodyid[jid]) == body, joint
    # the waist joints sit between the pelvis and the torso
    chain, b = [], mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, "torso")
    while b != 0:
        chain += [_name(mj, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(mj.njnt) if mj.jnt_bodyid[j] == b]
        b = mj.body_parentid[b]
    assert chain == ["waist_pitch", "waist_roll", "waist_yaw", "root"]


def test_actuators_one_motor_per_joint_in_joint_order(mj):
    assert mj.nu == 31
    names = [_name(mj, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(mj.nu)]
    assert names == JOINTS
    targets = [_name(mj, mujoco.mjtObj.mjOBJ_JOINT, j) for j in mj.actuator_trnid[:, 0]]
    assert targets == JOINTS
    np.testing.assert_array_equal(mj.actuator_gear[:, 0], 1.0)
    np.testing.assert_array_equal(mj.actuator_ctrlrange, mj.jnt_actfrcrange[mj.actuator_trnid[:, 0]])
    assert np.all(mj.actuator_ctrllimited)


def test_joint_axes_are_world_aligned_in_the_neutral_pose(mj, neutral):
    for i, name in enumerate(JOINTS, start=1):
        axis = np.zeros(3)
        axis[_axis_kind(name)] = 1.0
        np.testing.assert_allclose(neutral.xaxis[i], axis, atol=1e-12, err_msg=name)


def test_file_uses_only_what_both_parsers_read():
    root = ET.parse(XML).getroot()
    tags = {el.tag for el in root.iter()}
    assert not tags & {"include", "frame", "option", "light", "camera", "mesh", "hfield"}
    assert not [g for g in root.iter("geom") if g.get("type") in ("plane", "mesh")]
    compiler = root.find("compiler")
    assert compiler.get("angle") == "radian" and compiler.get("autolimits") == "true"
    assert root.find("size").get("nuser_jnt") == "1"
    assert "de Leva (1996)" in XML.read_text()
    # every body has an explicit inertial (no geom-derived inertia)
    for body in root.iter("body"):
        inertial = body.find("inertial")
        assert inertial is not None and float(inertial.get("mass")) > 0, body.get("name")
        assert inertial.get("diaginertia") or inertial.get("fullinertia"), body.get("name")


# ---- Pinocchio vs MuJoCo --------------------------------------------------------------------


def test_mass_matrix_gravity_and_sites_agree_between_parsers(mj, pm):
    md, pd = mujoco.MjData(mj), pm.createData()
    rng = np.random.default_rng(5)
    lo, hi = mj.jnt_range[1:, 0], mj.jnt_range[1:, 1]
    site_frames = {s: pm.getFrameId(s, pin.FrameType.OP_FRAME) for s in SITES}
    for _ in range(12):
        md.qpos[:] = np.concatenate([rng.uniform(-1, 1, 3), [1, 0, 0, 0], rng.uniform(lo, hi)])
        md.qvel[:] = 0
        mujoco.mj_forward(mj, md)
        q = _pin_q(mj, pm, md.qpos)
        M_mj = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, md, M_mj)
        M_pin = pin.crba(pm, pd, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        assert np.abs(M_mj - M_pin).max() < TOLERANCE * np.abs(M_mj).max()
        g = pin.computeGeneralizedGravity(pm, pd, q)
        assert np.abs(g - md.qfrc_bias).max() < TOLERANCE * np.abs(md.qfrc_bias).max()
        pin.framesForwardKinematics(pm, pd, q)
        for s, fid in site_frames.items():
            sid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, s)
            np.testing.assert_allclose(pd.oMf[fid].translation, md.site_xpos[sid], atol=1e-12)
            np.testing.assert_allclose(pd.oMf[fid].rotation, md.site_xmat[sid].reshape(3, 3), atol=1e-12)


def test_armature_damping_and_limits_agree_between_parsers(mj, pm):
    np.testing.assert_allclose(pm.armature, mj.dof_armature, atol=0)
    np.testing.assert_allclose(pm.damping, mj.dof_damping, atol=0)
    np.testing.assert_array_equal(mj.dof_armature[:6], 0)  # nothing on the free joint
    np.testing.assert_array_equal(mj.dof_damping[:6], 0)
    np.testing.assert_allclose(pm.effortLimit[6:], mj.jnt_actfrcrange[1:, 1], atol=0)
    np.testing.assert_allclose(-pm.effortLimit[6:], mj.jnt_actfrcrange[1:, 0], atol=0)
    np.testing.assert_allclose(pm.lowerPositionLimit[7:], mj.jnt_range[1:, 0], atol=0)
    np.testing.assert_allclose(pm.upperPositionLimit[7:], mj.jnt_range[1:, 1], atol=0)
    assert np.all(mj.jnt_limited[1:]) and np.all(mj.jnt_actfrclimited[1:])


def test_free_joint_placement_is_the_pelvis_height(mj, pm):
    """Pinocchio folds the pelvis pos into the free joint; MuJoCo makes it qpos0."""
    np.testing.assert_allclose(pm.jointPlacements[1].translation, mj.qpos0[0:3], atol=0)
    np.testing.assert_allclose(pm.jointPlacements[1].rotation, np.eye(3), atol=0)
    np.testing.assert_array_equal(mj.qpos0[3:], [1, 0, 0, 0] + [0] * 31)


# ---- joint parameters -----------------------------------------------------------------------


def test_joint_ranges_armature_damping_and_velocity_limits_are_plausible(mj):
    lo, hi = mj.jnt_range[1:, 0], mj.jnt_range[1:, 1]
    assert np.all(lo <= 0) and np.all(hi >= 0) and np.all(hi - lo > 0.5)
    rng = dict(zip(JOINTS, mj.jnt_range[1:]))
    for s in "lr":
        assert rng[f"{s}_knee"][1] >= 2.3 and rng[f"{s}_knee"][0] > -0.1  # flexion positive
        assert rng[f"{s}_elbow"][0] <= -2.3 and rng[f"{s}_elbow"][1] < 0.1  # flexion negative
        assert rng[f"{s}_hip_pitch"][0] <= -2.0  # hip flexion negative (ladder climbing)
    assert np.all((mj.dof_armature[6:] >= 0.01) & (mj.dof_armature[6:] <= 0.1))
    assert np.all((mj.dof_damping[6:] >= 0.1) & (mj.dof_damping[6:] <= 1.0))
    assert mj.nuser_jnt == 1
    vel = dict(zip(JOINTS, mj.jnt_user[1:, 0]))
    assert all(4.0 <= v <= 15.0 for v in vel.values())
    assert all(8.0 <= vel[f"{s}_{j}"] <= 12.0 for s in "lr" for j in LEG)


def test_torque_limits(mj):
    tau = dict(zip(JOINTS, mj.jnt_actfrcrange[1:, 1]))
    np.testing.assert_array_equal(mj.jnt_actfrcrange[1:, 0], -mj.jnt_actfrcrange[1:, 1])
    for s in "lr":
        assert all(200 <= tau[f"{s}_{j}"] <= 300 for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee"))
        assert tau[f"{s}_ankle_pitch"] == tau[f"{s}_ankle_roll"] == 150
        assert all(80 <= tau[f"{s}_{j}"] <= 100 for j in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw"))
        assert tau[f"{s}_elbow"] == 60
        assert all(tau[f"{s}_wrist_{j}"] == 20 for j in ("yaw", "pitch", "roll"))
    assert all(tau[f"waist_{j}"] == 150 for j in ("yaw", "roll", "pitch"))
    assert tau["neck_yaw"] == tau["neck_pitch"] == 20


# ---- anthropometry --------------------------------------------------------------------------


def test_segment_masses_follow_de_leva(mj, pm):
    for body, fraction in DE_LEVA_MASS.items():
        for name in {body, body.replace("l_", "r_", 1)}:
            bid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, name)
            assert mj.body_mass[bid] == pytest.approx(fraction * M_BODY, abs=1e-3), name
    segments = sum(f * (2 if b.startswith("l_") else 1) for b, f in DE_LEVA_MASS.items())
    assert segments == pytest.approx(1.0, abs=1e-4)  # the table's fractions add up
    n_connectors = sum(1 for b in range(1, mj.nbody) if mj.body_mass[b] == CONNECTOR_MASS)
    assert n_connectors == 17
    total = mj.body_subtreemass[0]
    assert total == pytest.approx(M_BODY + n_connectors * CONNECTOR_MASS, abs=1e-9)
    assert 50.0 <= total <= 80.0
    assert pin.computeTotalMass(pm) == pytest.approx(total, abs=1e-9)


def test_inertias_are_physical(mj):
    root = ET.parse(XML).getroot()
    for body in root.iter("body"):
        I = np.array(body.find("inertial").get("diaginertia").split(), dtype=float)
        assert np.all(I > 0), body.get("name")
        assert all(I[a] + I[b] >= I[c] for a, b, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1))), body.get("name")
    for b in range(1, mj.nbody):
        I = mj.body_inertia[b]
        assert I.sum() >= 2 * I.max() - 1e-15


def test_height_com_and_the_neutral_pose_stands_on_the_ground(mj, pm, neutral):
    head = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, "head_col")
    top = neutral.geom_xpos[head][2] + mj.geom_size[head][0]
    assert top == pytest.approx(1.75, abs=2e-3)
    assert 1.5 <= top <= 1.8
    com = neutral.subtree_com[0]
    assert 0.53 * top <= com[2] <= 0.59 * top  # human CoM height ~0.55-0.57 stature
    assert com[2] == pytest.approx(0.9845, abs=2e-3)
    # CoM above the support polygon (both soles), nearer its centre than its edges
    site = {s: mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, s) for s in ("l_sole", "r_sole")}
    soles = [neutral.site_xpos[i] for i in site.values()]
    centre = (soles[0] + soles[1]) / 2
    assert abs(com[0] - centre[0]) < 0.05 and abs(com[1] - centre[1]) < 1e-9
    # Pinocchio's neutral configuration is the same standing pose
    pd = pm.createData()
    pin.framesForwardKinematics(pm, pd, pin.neutral(pm))
    np.testing.assert_allclose(pin.centerOfMass(pm, pd, pin.neutral(pm)), com, atol=1e-12)
    for s in ("l_sole", "r_sole"):
        assert abs(pd.oMf[pm.getFrameId(s, pin.FrameType.OP_FRAME)].translation[2]) < 1e-12


# ---- frames ---------------------------------------------------------------------------------


def test_all_named_frames_exist(mj, pm):
    for s in SITES:
        assert mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, s) >= 0, s
        assert pm.existFrame(s, pin.FrameType.OP_FRAME), s


def test_body_frames_coincide_with_the_sites_of_the_same_name(pm):
    """Pinocchio has a BODY and an OP_FRAME named pelvis/torso/head/l_hand/r_hand: same placement."""
    for s in ("pelvis", "torso", "head", "l_hand", "r_hand"):
        site = pm.frames[pm.getFrameId(s, pin.FrameType.OP_FRAME)]
        body = pm.frames[pm.getFrameId(s, pin.FrameType.BODY)]
        assert site.parentJoint == body.parentJoint
        assert site.placement == body.placement, s


def test_soles_flat_at_z0_and_match_the_foot_collision_box(mj, neutral):
    for s in "lr":
        sid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, f"{s}_sole")
        gid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, f"{s}_foot_col")
        assert abs(neutral.site_xpos[sid][2]) < 1e-12
        np.testing.assert_allclose(neutral.site_xmat[sid].reshape(3, 3), np.eye(3), atol=1e-12)
        assert mj.geom_type[gid] == mujoco.mjtGeom.mjGEOM_BOX
        assert mj.geom_bodyid[gid] == mj.site_bodyid[sid]
        half = mj.geom_size[gid]
        assert 0.22 <= 2 * half[0] <= 0.25 and 0.10 <= 2 * half[1] <= 0.12
        # box centred on the site horizontally, bottom face through the site, box axes = site axes
        np.testing.assert_allclose(mj.geom_pos[gid] - mj.site_pos[sid], [0, 0, half[2]], atol=1e-12)
        np.testing.assert_allclose(mj.geom_quat[gid], [1, 0, 0, 0], atol=0)
        np.testing.assert_allclose(mj.site_quat[sid], [1, 0, 0, 0], atol=0)
        assert mj.geom_friction[gid][0] == pytest.approx(1.0)
    # one box per foot
    feet = [mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, f"{s}_foot") for s in "lr"]
    for f in feet:
        boxes = [g for g in range(mj.ngeom) if mj.geom_bodyid[g] == f and mj.geom_contype[g]]
        assert len(boxes) == 1 and mj.geom_type[boxes[0]] == mujoco.mjtGeom.mjGEOM_BOX


def test_pinocchio_foot_box_matches_the_sole_frame(pm, geoms):
    col = geoms[pin.GeometryType.COLLISION]
    for s in "lr":
        box = col.geometryObjects[col.getGeometryId(f"{s}_foot_0")]
        sole = pm.frames[pm.getFrameId(f"{s}_sole", pin.FrameType.OP_FRAME)]
        assert box.parentJoint == sole.parentJoint
        rel = sole.placement.inverse() * box.placement
        half = box.geometry.halfSide
        np.testing.assert_allclose(rel.translation, [0, 0, half[2]], atol=1e-12)
        np.testing.assert_allclose(rel.rotation, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(2 * half[:2], [0.25, 0.11], atol=1e-12)


def test_palms_face_the_thighs_in_the_neutral_pose_and_sit_on_the_hand_geom(mj, neutral):
    for s, inward in (("l", [0, -1, 0]), ("r", [0, 1, 0])):
        sid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, f"{s}_hand")
        R = neutral.site_xmat[sid].reshape(3, 3)
        np.testing.assert_allclose(R[:, 2], inward, atol=1e-12)  # z out of the palm, medially
        np.testing.assert_allclose(R[:, 0], [1, 0, 0], atol=1e-12)  # x forward
        # the palm site lies on the surface of the hand collision capsule, on its +z side
        gid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, f"{s}_hand_col")
        assert mj.geom_bodyid[gid] == mj.site_bodyid[sid]
        axis_point = neutral.geom_xpos[gid]
        offset = neutral.site_xpos[sid] - axis_point
        gz = neutral.geom_xmat[gid].reshape(3, 3)[:, 2]
        radial = offset - gz * (gz @ offset)
        np.testing.assert_allclose(radial, mj.geom_size[gid][0] * np.asarray(inward), atol=1e-12)
        assert mj.geom_friction[gid][0] == pytest.approx(1.0)
        # hand below the hip, beside the thigh
        assert 0.7 < neutral.site_xpos[sid][2] < 0.9


# ---- geometry -------------------------------------------------------------------------------


def test_visual_and_collision_split_follows_pinocchios_rule(mj, geoms):
    """Pinocchio: contype = conaffinity = 0 -> VISUAL only; group > 2 -> COLLISION only."""
    visual = (mj.geom_contype == 0) & (mj.geom_conaffinity == 0)
    collision = ~visual
    assert np.all(mj.geom_group[visual] <= 2) and np.all(mj.geom_group[collision] > 2)
    assert geoms[pin.GeometryType.VISUAL].ngeoms == int(visual.sum())
    assert geoms[pin.GeometryType.COLLISION].ngeoms == int(collision.sum())
    assert int(visual.sum()) >= 30 and int(collision.sum()) == 17  # 16 body parts and the right hand's sponge
    colliding = {_name(mj, mujoco.mjtObj.mjOBJ_BODY, mj.geom_bodyid[g]) for g in np.flatnonzero(collision)}
    expected = ["pelvis", "torso", "abdomen", "head"]
    expected += [f"{s}_{b}" for s in "lr" for b in ("thigh", "shin", "foot", "upper_arm", "forearm", "hand")]
    assert set(expected) == colliding
    # visual geoms are coloured (a colour per body part)
    assert len({tuple(c) for c in mj.geom_rgba[visual]}) >= 5


def test_no_self_collision_in_the_neutral_pose(neutral):
    assert neutral.ncon == 0
