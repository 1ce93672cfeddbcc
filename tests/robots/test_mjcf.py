"""robots.mjcf: MJCF text that says exactly what the specification holds."""

from __future__ import annotations

import mujoco
import numpy as np

from robots.mjcf import exact_xml, keyframes, write_inertias


def _spec() -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="link", pos=[1 / 3, 0.0, 2 / 7])
    body.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 1.0, 0.0])
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.2, 0.3], mass=1 / 7)
    spec.add_key(name="bent", qpos=[np.pi / 3])
    return spec


def test_every_number_keeps_its_double():
    model = mujoco.MjModel.from_xml_string(exact_xml(_spec()))
    assert model.body_pos[1, 0] == 1 / 3 and model.body_pos[1, 2] == 2 / 7
    assert model.body_mass[1] == 1 / 7
    rounded = mujoco.MjModel.from_xml_string(_spec().to_xml())  # MuJoCo's default: 6 digits
    assert rounded.body_pos[1, 0] != 1 / 3


def test_inertias_are_written_as_mujoco_computes_them_and_keyframes_read():
    spec = _spec()
    compiled = write_inertias(spec)
    body = spec.body("link")
    assert body.explicitinertial and body.mass == compiled.body_mass[1]
    np.testing.assert_array_equal(body.inertia, compiled.body_inertia[1])
    model = mujoco.MjModel.from_xml_string(exact_xml(spec))
    np.testing.assert_array_equal(model.body_inertia[1], compiled.body_inertia[1])
    assert list(keyframes(model)) == ["bent"] and keyframes(model)["bent"][0] == np.pi / 3
