"""The humanoid's operational-space coordinates shared by the locomotion behaviours (Ch. 5.4.2):
the CoM, each sole, the hip, chest and head orientations, the arms and the whole posture, and
the soles as plane contacts.

The orientations use moderate gains and share their level with a light arm posture, so that the
arms stay compliant (5.4.2) without being swung against their torque limits to serve the
orientations; the posture, lowest, uses low gains.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robots import Robot
from tasks.contact import Contact
from tasks.internal_force import InternalForceTask
from tasks.motion import CoMTask, FrameTask, PostureTask
from wbc.stacks import feet, frames_of

SOLE_GAINS = (900.0, 60.0)
"""K_p (1/s²), K_d (1/s) of a sole in the air: stiff, so that it lands where and as flat as
planned. (With the joints' damping compensated, 400 and 40 measure the same on a 1.2 m walk,
``run(Walk(robot, straight(1.2, 0.3)))`` with this constant changed: no tick with the CoP on a
sole's edge either way.)"""
ARM_WEIGHT = 0.1
"""Weight of the arms' posture beside the orientations. Without it the orientation level swings
the arms against their torque limits to cancel the legs' angular momentum (measured on the demo
walk, ``run(Walk(robot))`` with this constant at 1e-6: 94 ticks with a torque at its limit, the
largest torque step 161 N·m; at 0.1: none, and 5.6 N·m)."""

INTERNAL_WEIGHT = 1e-4
"""Weight of the feet's internal forces (``tasks.internal_force``, N·m and N) beside the
orientations (rad/s²) in double support. Without them, a level the push makes unreachable drives
the internal forces to a vertex of the friction and CoP polytope, and the vertex flips between
ticks (measured, ``wbc demo stand --push 100 --json`` before them: torque steps of 312 N·m, the
feet's lateral forces jumping between ±196 N, the simulated CoP on the sole's edge on 5 % of
loaded ticks). As a level of their own below the CoM they remove that (1.0 N·m) but take the
feet's moments from the orientations: the largest side push survived fell from 300 N to 230 N.
Beside the orientations, measured with ``run(Stand(robot), pushes=[Push(1.0, (F, 0, 0))])``
and this constant changed, the step at F = 100 N: 312.6 N·m at 1e-6, 2.6 at 1e-4, 1.0 at 1e-2;
a 300 N push from behind: stood at 1e-6 and 1e-4, fell at 1e-2; 300 N from the side: stood at
all three. The jump holds it in its first level, which the landing cannot meet (``wbc demo jump
--json``: landing steps 447 N·m before, at most 112 after; at 1e-3, the same steps and 333 ticks
with a torque at its limit instead of 293)."""


def yaw_rotation(angle: float) -> np.ndarray:
    """Rotation by ``angle`` rad about the world z axis."""
    return pin.utils.rpyToMatrix(0.0, 0.0, angle)


def yaw_of(R: np.ndarray) -> float:
    """The heading (rad) of a rotation matrix: the angle of its x axis in the ground plane."""
    return float(np.arctan2(R[1, 0], R[0, 0]))


class HumanoidTasks:
    """The tasks and contacts of a humanoid standing at ``q0`` (references at ``q0``), on the
    frames of ``robot.frames``."""

    def __init__(self, robot: Robot, q0: np.ndarray):
        frames = frames_of(robot)
        robot.update(q0, np.zeros(robot.nv))
        self.robot = robot
        self.com = CoMTask(robot.com.copy(), kp=60.0, kd=15.0)
        self.soles = {
            side: FrameTask(sole.frame, robot.frame_placement(sole.frame).copy(), kp=SOLE_GAINS[0], kd=SOLE_GAINS[1], name=f"{side}-sole")
            for side, sole in frames.soles.items()
        }
        orientations = [(frames.pelvis, "hip", 100.0, 20.0), (frames.torso, "chest", 100.0, 20.0)]
        if frames.head is not None:
            orientations.append((frames.head, "head", 30.0, 10.0))
        self.orientations = [FrameTask(frame, axes=("rx", "ry", "rz"), kp=kp, kd=kd, name=name) for frame, name, kp, kd in orientations]
        self.upright = {t.name: robot.frame_placement(t.frame).rotation.copy() for t in self.orientations}
        joints = q0[robot.nq - robot.k :]
        arms = list(frames.arm_joints)
        self.arms = PostureTask(
            np.array([joints[robot.actuated_joints.index(j)] for j in arms]), joints=arms, kp=30.0, kd=10.0, weight=ARM_WEIGHT, name="arms"
        )
        self.posture = PostureTask(joints.copy(), kp=30.0, kd=10.0)
        self.contacts: dict[str, Contact] = {
            side: feet(sole.frame, sole=sole.size)[0] for side, sole in frames.soles.items()
        }
        # The whole soles: the contacts' CoP regions are ``wbc.stacks.SUPPORT`` of them.
        self.surfaces = {self.contacts[side].name: sole.size for side, sole in frames.soles.items()}
        self.internal = InternalForceTask(self.contacts["left"], self.contacts["right"], weight=INTERNAL_WEIGHT)

    def face(self, heading: float, rate: float = 0.0) -> None:
        """Turn the hip, chest and head references to ``heading`` rad, turning at ``rate`` rad/s."""
        for task in self.orientations:
            task.target = pin.SE3(yaw_rotation(heading) @ self.upright[task.name], np.zeros(3))
            task.velocity = np.array([0.0, 0.0, 0.0, 0.0, 0.0, rate])

    def level_soles(self, held: tuple[str, ...]) -> None:
        """Ask each held sole contact to lie flat, at its present heading (Contact.level)."""
        for contact in self.contacts.values():
            if contact.name in held:
                contact.level = yaw_rotation(yaw_of(self.robot.frame_placement(contact.frame).rotation))
