"""Humanoid balancing (Ch. 5.4.1): CoM / chest + hip orientation / posture on two feet, pushed
with 60 N for 0.2 s at 0.5 s — a stack written out in Python and ticked by hand in MuJoCo.

Run: python examples/humanoid_balance.py [seconds] [--html balance.html]
"""

import sys

import numpy as np

import robots
from tasks.contact import Contact
from tasks.limits import TorqueLimits
from tasks.motion import CoMTask, FrameTask, PostureTask
from tasks.stack import Stack
from wbc.controller import Controller
from wbc.sim import Simulation, scene

args = sys.argv[1:]
html = args[args.index("--html") + 1] if "--html" in args else None
duration = float(args[0]) if args and not args[0].startswith("-") else 2.0

robot = robots.load("humanoid")
q0 = robot.configuration("stand")
robot.update(q0, np.zeros(robot.nv))

feet = [Contact(sole, "plane", mu=0.8, size=(0.25, 0.11)) for sole in ("l_sole", "r_sole")]
com = CoMTask(robot.com.copy(), kp=60.0, kd=15.0)
chest = FrameTask("torso", axes=("rx", "ry", "rz"), kp=100.0, kd=20.0, name="chest")
hip = FrameTask("pelvis", axes=("rx", "ry", "rz"), kp=100.0, kd=20.0, name="hip")
posture = PostureTask(q0[7:].copy(), kp=30.0, kd=10.0)
stack = Stack(com / (chest + hip) / posture, contacts=feet, limits=[TorqueLimits()])
controller = Controller(robot, stack, backend="hqp")

world = scene("ground")
sim = Simulation(robot, world, q0=q0, noslip_iterations=10)
frames = []
start_com, largest, pushed = robot.com.copy(), 0.0, False
while sim.t < duration:
    if not pushed and sim.t >= 0.5:
        sim.push("torso", np.array([60.0, 0.0, 0.0]), duration=0.2)
        pushed = True
    q, v = sim.state()
    command = controller.tick(q, v, sim.t)
    largest = max(largest, float(np.linalg.norm(robot.com - start_com)))
    if html and len(frames) < 50 * sim.t:
        frames.append(q)
    sim.step(command.tau)

robot.update(*sim.state())
final = float(np.linalg.norm(robot.com - start_com))
forces = [round(float(-f[2]), 1) for f in command.contact_forces.values()]
print(f"CoM moved up to {1e3 * largest:.2f} mm under the push (60 N for 0.2 s at 0.5 s), "
      f"{1e3 * final:.2f} mm from its start at {sim.t:.1f} s; normal forces on the ground: {forces} N")
if html:
    from wbc.viz import MeshcatRecorder

    with MeshcatRecorder(robot, world, fps=50) as recorder:
        for q in frames:
            recorder.add_frame(q)
        print(f"recording written to {recorder.save_html(html)}")
