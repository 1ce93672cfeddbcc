"""``robots.load(path)``: a user's MJCF file, with ``<include>``, relative mesh paths and a mesh
geom whose inertia only MuJoCo computes."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import robots
from wbc.sim import Simulation

MAIN = """<mujoco model="arm">
  <compiler meshdir="meshes"/>
  <asset><mesh name="tet" file="tet.obj" scale="2 2 2"/></asset>
  <worldbody><include file="parts/link.xml"/></worldbody>
  <actuator><motor joint="shoulder"/><motor joint="elbow"/></actuator>
</mujoco>"""

LINK = """<mujoco>
  <body name="upper" pos="0 0 0.5">
    <joint name="shoulder" type="hinge" axis="0 1 0"/>
    <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1.5"/>
    <body name="lower" pos="0.3 0 0">
      <joint name="elbow" type="hinge" axis="0 1 0"/>
      <geom type="mesh" mesh="tet" mass="0.7"/>
    </body>
  </body>
</mujoco>"""


@pytest.fixture
def arm_file(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "tet.obj").write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "link.xml").write_text(LINK)
    (tmp_path / "main.xml").write_text(MAIN)
    return tmp_path / "main.xml"


def test_a_file_with_includes_and_meshes_loads_as_mujoco_reads_it(arm_file, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path.parent)  # the file's own folder, not the working one, anchors its paths
    robot = robots.load(arm_file)
    assert robot.name == "arm" and robot.actuated_joints == ["shoulder", "elbow"]
    assert robot.mass == pytest.approx(2.2)
    model = mujoco.MjModel.from_xml_string(robot.xml)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, v = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        data.qpos[:], data.qvel[:] = q, v
        mujoco.mj_forward(model, data)
        M = np.zeros((2, 2))
        mujoco.mj_fullM(model, data, M)
        robot.update(q, v)
        np.testing.assert_allclose(robot.A, M, atol=1e-9)  # the mesh link's inertia, as MuJoCo computes it
        np.testing.assert_allclose(robot.b + robot.g, data.qfrc_bias, atol=1e-9)
    assert Simulation(robot).robot is robot


def test_bad_files_are_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="no MJCF file"):
        robots.load(tmp_path / "missing.xml")
    (tmp_path / "arm.urdf").write_text("<mujoco model='a'/>")
    with pytest.raises(ValueError, match="arm.urdf' is not a URDF"):
        robots.load(tmp_path / "arm.urdf")
    (tmp_path / "broken.xml").write_text("<mujoco><worldbody><body><joint type='nonsense'/></body></worldbody></mujoco>")
    with pytest.raises(ValueError, match="broken.xml' is not a valid MJCF description"):
        robots.load(tmp_path / "broken.xml")


def test_an_mjcf_files_keyframes_are_its_named_configurations(arm_file):
    arm_file.write_text(MAIN.replace("</mujoco>", '<keyframe><key name="reach" qpos="0.4 -1.2"/></keyframe></mujoco>'))
    robot = robots.load(arm_file)
    assert robot.configuration_names == ["reach"] and robot.frames is None
    np.testing.assert_array_equal(robot.configuration("reach"), [0.4, -1.2])
