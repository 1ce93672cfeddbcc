"""Ready-made stacks for the robots, used by the demos, the benchmark and the examples.

They are ordinary ``tasks.Stack`` objects: copy one and change it to make your own.
"""

from __future__ import annotations

import numpy as np

from robots import HUMANOID_FRAMES, HumanoidFrames, Robot
from tasks.contact import Contact
from tasks.limits import TorqueLimits
from tasks.motion import CoMTask, FrameTask, PostureTask
from tasks.stack import Stack

SOLE = HUMANOID_FRAMES.soles["left"].size
"""The built-in humanoid's sole, l_x × l_y in m (its foot collision box)."""


SUPPORT = 0.8
"""Fraction of the sole the controller lets the CoP use. The simulated sole is a soft contact:
with the CoP held at its very edge the foot starts to roll, then slides (measured on the earlier
standing demo, this module's ``humanoid_standing`` pushed with 100 N for 0.2 s: with the full
sole 0.107 m of slide and the CoP inside on 83 % of loaded ticks; with 80 % of it 0.045 m and
87 %)."""


def feet(*frames: str, mu: float = 0.8, support: float = SUPPORT, sole: tuple[float, float] = SOLE) -> list[Contact]:
    """Plane contacts of soles of size ``sole`` (l_x, l_y m; default the built-in humanoid's, both
    its soles), CoP within ``support`` of the sole."""
    size = (sole[0] * support, sole[1] * support)
    return [Contact(f, "plane", mu=mu, size=size) for f in frames or ("l_sole", "r_sole")]


def frames_of(robot: Robot) -> HumanoidFrames:
    """``robot.frames``, or a ``ValueError`` saying how to give them."""
    if robot.frames is None or not robot.frames.arm_joints:
        raise ValueError(
            f"robot {robot.name!r} has no HumanoidFrames (soles, pelvis, torso, arm joints): "
            "pass robots.load(..., frames=HumanoidFrames(...)) for the humanoid behaviours"
        )
    return robot.frames


def humanoid_standing(robot: Robot, q0: np.ndarray, limits: bool = True) -> Stack:
    """Balance on both feet (Ch. 5.4.1): CoM / chest + hip orientation / posture, three levels.

    Gains are those of a unit-mass PD: CoM 60 1/s², 15 1/s; orientations 100, 20; posture 30, 10.
    The references are the configuration ``q0``'s (set them each tick to move).
    """
    frames = frames_of(robot)
    robot.update(q0, np.zeros(robot.nv))
    com = CoMTask(robot.com.copy(), kp=60.0, kd=15.0)
    chest = FrameTask(frames.torso, axes=("rx", "ry", "rz"), kp=100.0, kd=20.0, name="chest")
    hip = FrameTask(frames.pelvis, axes=("rx", "ry", "rz"), kp=100.0, kd=20.0, name="hip")
    posture = PostureTask(q0[robot.nq - robot.k :].copy(), kp=30.0, kd=10.0)
    soles = [feet(s.frame, sole=s.size)[0] for s in frames.soles.values()]
    return Stack(com / (chest + hip) / posture, contacts=soles, limits=[TorqueLimits()] if limits else [])


def humanoid_single_support(robot: Robot, q0: np.ndarray, limits: bool = True) -> Stack:
    """Stand on the left foot, the right foot a swing task: (swing + CoM) / chest + hip / posture."""
    frames = frames_of(robot)
    left, right = frames.soles["left"], frames.soles["right"]
    robot.update(q0, np.zeros(robot.nv))
    swing = FrameTask(right.frame, robot.frame_placement(right.frame).copy(), kp=100.0, kd=20.0, name="swing")
    com = CoMTask(robot.com.copy(), kp=60.0, kd=15.0)
    chest = FrameTask(frames.torso, axes=("rx", "ry", "rz"), kp=100.0, kd=20.0, name="chest")
    hip = FrameTask(frames.pelvis, axes=("rx", "ry", "rz"), kp=100.0, kd=20.0, name="hip")
    posture = PostureTask(q0[robot.nq - robot.k :].copy(), kp=30.0, kd=10.0)
    stack = (swing + com) / (chest + hip) / posture
    return Stack(stack, contacts=feet(left.frame, sole=left.size), limits=[TorqueLimits()] if limits else [])


def puma_tracking(robot: Robot, q0: np.ndarray) -> Stack:
    """The PUMA's tool tip position and orientation, with a posture in the null space (3.8–3.14)."""
    robot.update(q0, np.zeros(robot.nv))
    tip = FrameTask("probe_tip", robot.frame_placement("probe_tip").copy(), kp=400.0, kd=40.0, name="tip")
    return Stack(tip / PostureTask(q0.copy(), kp=20.0, kd=9.0), limits=[TorqueLimits()])
