"""A probe pressed with a known force on each stiffness object measures F/d within 2 % of k."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from robots.configurations import PUMA_SURFACE, puma_surface_origin
from wbc.sim import Simulation
from wbc.sim.scenes import book, delta_spring, sponge, table

CASES = [
    (lambda xy, top: sponge(xy, top), 300.0, 3.0),
    (lambda xy, top: book(xy, top), 6_000.0, 10.0),
    (lambda xy, top: table((xy[0] + 0.4, xy[1]), top), 50_000.0, 20.0),
    (lambda xy, top: delta_spring(xy, top, 2_000.0), 2_000.0, 10.0),
]


def _press(sim, robot, force, q_hold, duration=3.0):
    """Gravity compensation + tip force −F ẑ + Cartesian PD on the tip's other 5 directions."""
    robot.update(q_hold, np.zeros(robot.nv))
    target = robot.frame_placement("probe_tip").copy()
    for _ in range(int(duration / sim.control_period)):
        q, v = sim.state()
        robot.update(q, v)
        tip = robot.frame_placement("probe_tip")
        J = robot.frame_jacobian("probe_tip")
        error = np.concatenate([target.translation - tip.translation, pin.log3(target.rotation @ tip.rotation.T)])
        wrench = 400.0 * error - 40.0 * (J @ v)
        wrench[2] = -force - 20.0 * (J @ v)[2]
        sim.step(robot.g + J.T @ wrench - 0.5 * v)


@pytest.mark.parametrize(("make", "stiffness", "force"), CASES, ids=["sponge", "book", "table", "delta"])
def test_measured_stiffness_matches_the_set_one(load_robot, make, stiffness, force):
    robot = load_robot("puma560", "probe")
    origin = puma_surface_origin(robot)
    xy = tuple(origin[:2] + np.array(PUMA_SURFACE.point_xy))
    obj = make(xy, origin[2] + PUMA_SURFACE.height)
    q0 = robot.configuration("probe_above")
    sim = Simulation(robot, (obj,), q0=q0, joint_friction=False)
    _press(sim, robot, force, q0)
    on_object = [c for c in sim.contacts() if c.other == obj.name]
    assert len(on_object) == 1, "a round tip must touch in one point"
    normal_force = on_object[0].force_contact[0]
    assert normal_force == pytest.approx(force, rel=0.01)
    assert normal_force / on_object[0].penetration == pytest.approx(stiffness, rel=0.02)


@pytest.mark.parametrize("mu", [0.0, 0.3, 0.5, 1.5])
def test_stiffness_holds_whatever_the_friction(load_robot, mu):
    """MuJoCo's pyramidal cone makes an unscaled pair 2/(μ²(1 + μ²)) times stiffer (20× at μ = 0.3)."""
    robot = load_robot("puma560", "probe")
    origin = puma_surface_origin(robot)
    xy = tuple(origin[:2] + np.array(PUMA_SURFACE.point_xy))
    obj = dataclasses.replace(delta_spring(xy, origin[2] + PUMA_SURFACE.height, 2_000.0), friction=mu)
    q0 = robot.configuration("probe_above")
    sim = Simulation(robot, (obj,), q0=q0, joint_friction=False)
    _press(sim, robot, 10.0, q0)
    (point,) = [c for c in sim.contacts() if c.other == obj.name]
    assert point.force_contact[0] == pytest.approx(10.0, rel=0.01)
    assert point.force_contact[0] / point.penetration == pytest.approx(2_000.0, rel=0.02)


def test_each_object_keeps_its_stiffness_beside_others(load_robot):
    """MuJoCo's compiler reorders contact pairs: each is found by its geoms, not by position."""
    robot = load_robot("puma560", "probe")
    origin = puma_surface_origin(robot)
    xy = tuple(origin[:2] + np.array(PUMA_SURFACE.point_xy))
    delta = delta_spring(xy, origin[2] + PUMA_SURFACE.height, 2_000.0)
    elsewhere = table((xy[0] + 2.0, xy[1]), origin[2] + PUMA_SURFACE.height)
    q0 = robot.configuration("probe_above")
    sim = Simulation(robot, (elsewhere, delta), q0=q0, joint_friction=False)
    _press(sim, robot, 10.0, q0)
    (point,) = [c for c in sim.contacts() if c.other == delta.name]
    assert point.force_contact[0] / point.penetration == pytest.approx(2_000.0, rel=0.02)
