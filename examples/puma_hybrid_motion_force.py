"""PUMA560 hybrid motion/force control (Ch. 2): press 10 N on a 5,000 N/m surface, hold the rest.

The probe tip's normal force is a force task driven by the Active Observer (Ch. 2.2), designed for
the surface's stiffness, the loop's period and dead time, with the velocity damping of (2.19);
the other five directions of the tip are a motion task on the same level: the generalized
selection of (2.9) as two tasks. The PUMA's joint friction is on and left to the AOB's active
state. (The PI baseline, ``tasks.pid_force.PIDForceController``, plugs in the same way.)
Run: python examples/puma_hybrid_motion_force.py [seconds]
"""

import sys

import numpy as np

import robots
from robots.configurations import PUMA_SURFACE, puma_surface_origin
from tasks.aob import AOBController, AOBDesign
from tasks.contact import Contact
from tasks.force import ContactForceTask, DampedForceLaw
from tasks.motion import FrameTask
from tasks.stack import Stack
from wbc.controller import Controller
from wbc.sim import Simulation
from wbc.sim.scenes import delta_spring

duration = float(sys.argv[1]) if len(sys.argv) > 1 else 2.0
stiffness, period = 5_000.0, 0.002

robot = robots.load("puma560", tool="probe")
q0 = robot.configuration("probe_above")
origin = puma_surface_origin(robot)
surface = delta_spring(tuple(origin[:2] + PUMA_SURFACE.point_xy), origin[2] + PUMA_SURFACE.height, stiffness)

# The contact frame's z is the surface normal (out of the surface): the probe frame turned over.
tip = Contact("probe_tip", "point", stiffness=stiffness, rotation=np.diag([1.0, -1.0, -1.0]))
damping = 60.0  # k_d of (2.19), 1/s
design = AOBDesign(stiffness, sample_time=period, dead_time=0.0, damping=damping, bandwidth=20.0)
force = ContactForceTask(tip, DampedForceLaw(AOBController(design), damping), desired=10.0)
motion = FrameTask("probe_tip", axes=("x", "y", "rx", "ry", "rz"), kp=400.0, kd=40.0, name="motion")
controller = Controller(robot, Stack(force + motion, contacts=[tip]), backend="hqp")

sim = Simulation(robot, (surface,), q0=q0, control_period=period)
last_second = []
while sim.t < duration:
    q, v = sim.state()
    normal = sum(c.force_contact[0] for c in sim.contacts() if c.other == "delta")
    command = controller.tick(q, v, sim.t, sensed={tip.name: np.array([0.0, 0.0, -normal])})
    sim.step(command.tau)
    if sim.t > duration - 1.0:
        last_second.append(normal)

print(f"normal force after {sim.t:.1f} s: {normal:.2f} N (desired {force.desired} N); "
      f"over the last second {np.mean(last_second):.2f} ± {np.std(last_second):.2f} N")
