"""robots.humanoid: the frames of a humanoid, inferred from names or given, and its soles measured
from the collision geometry."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import robots
from robots.humanoid import HumanoidFrames, Sole, infer_names, measure_soles, sole_rectangle

FOOT = """<mujoco><worldbody>
  <body name="l_shin" pos="0 0.1 0.5"><freejoint/>
    <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.04" mass="1"/>
    <body name="l_foot" pos="0 0 -0.45" euler="0 0 0.3">
      <geom type="box" size="0.12 0.05 0.02" pos="0.03 0.01 0.02" euler="0 0 0" mass="0.5"/>
      <geom type="sphere" size="0.02" pos="0 0 0.06" mass="0.1"/>
    </body>
  </body>
</worldbody></mujoco>"""


def test_names_say_which_frames_are_soles_pelvis_torso_head_hands_and_arms():
    bodies = ["base_link", "torso_1_link", "torso_2_link", "head_1_link", "head_2_link", "arm_left_7_link",
              "gripper_left_base_link", "gripper_right_base_link", "leg_left_6_link", "left_sole_link", "right_sole_link"]
    joints = ["torso_1_joint", "arm_left_1_joint", "arm_right_4_joint", "leg_left_1_joint"]
    names = infer_names(bodies, joints)
    assert names["soles"] == {"left": "left_sole_link", "right": "right_sole_link"}
    assert (names["pelvis"], names["torso"], names["head"]) == ("base_link", "torso_2_link", "head_2_link")
    assert names["hands"] == {"left": "gripper_left_base_link", "right": "gripper_right_base_link"}
    assert names["arm_joints"] == ("arm_left_1_joint", "arm_right_4_joint")
    assert infer_names(["LeftFoot", "RightFoot", "Pelvis", "Chest"], [])["soles"] == {"left": "LeftFoot", "right": "RightFoot"}
    assert infer_names(["base", "link1", "link2"], ["j1"]) is None  # an arm: no soles


def test_a_sole_is_the_footprint_of_the_foots_collision_geometry():
    model = mujoco.MjModel.from_xml_string(FOOT)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    low, high, geoms = sole_rectangle(model, data, model.body("l_foot").id)
    np.testing.assert_allclose(low, [-0.09, -0.04, 0.0], atol=1e-12)  # the box, in the foot's frame
    np.testing.assert_allclose(high, [0.15, 0.06, 0.0], atol=1e-12)
    assert len(geoms) == 3  # the foot's two geoms and the shin's (above the slab)
    spec = mujoco.MjSpec.from_string(FOOT.replace("l_foot", "l_sole").replace("l_shin", "pelvis").replace(
        "</worldbody>", '<body name="r_sole" pos="0 -0.5 0"><geom type="box" size="0.1 0.05 0.01"/></body>'
        '<body name="chest" pos="0 0 2"><geom size="0.1"/></body></worldbody>'))
    frames = measure_soles(spec, {"soles": {"left": "l_sole", "right": "r_sole"}, "pelvis": "pelvis", "torso": "chest",
                                  "head": None, "hands": {}, "arm_joints": ()})
    assert frames.soles["left"].frame == "l_sole_centre" and frames.soles["left"].size == pytest.approx((0.24, 0.10))
    assert frames.soles["right"].frame == "r_sole_centre" and frames.soles["right"].size == pytest.approx((0.2, 0.1))  # its frame is the box's middle: the site is 1 cm down, on the bottom face
    np.testing.assert_allclose(spec.site("l_sole_centre").pos, [0.03, 0.01, 0.0], atol=1e-12)


def test_bad_frames_are_named():
    with pytest.raises(ValueError, match=r"sole 'x': size must be two lengths > 0 m"):
        Sole("x", (0.2, -0.1))
    with pytest.raises(ValueError, match=r"soles: need exactly the sides \('left', 'right'\)"):
        HumanoidFrames({"left": Sole("a", (0.2, 0.1))}, "p", "t")
    frames = HumanoidFrames({s: Sole(f"{s}_sole", (0.2, 0.1)) for s in ("left", "right")}, "pelvis", "chest")
    with pytest.raises(ValueError, match=r"robot 'humanoid' has no frame or joint \['left_sole', 'right_sole', 'chest'\]"):
        robots.Robot("humanoid", robots.load("humanoid").xml, frames=frames)


def test_the_built_in_humanoid_has_its_frames():
    robot = robots.load("humanoid")
    assert robot.frames is robots.HUMANOID_FRAMES and robot.frames.soles["left"] == Sole("l_sole", (0.25, 0.11))
