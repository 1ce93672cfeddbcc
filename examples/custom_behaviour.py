"""A behaviour of your own in a page: squat, then wave the right hand while standing.

A behaviour is data over time — phases, each a set of contacts and the tasks it uses — plus a
``references`` method that sets the task targets each tick. The runner steps it in MuJoCo under
the ordinary whole-body controller, records it and measures it::

    python examples/custom_behaviour.py            # prints the metrics
    python examples/custom_behaviour.py wave.html  # also writes the Meshcat recording
"""

from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin

import robots
from tasks.motion import FrameTask
from wbc.behaviours import Behaviour, Phase, run
from wbc.behaviours.body import HumanoidTasks
from wbc.behaviours.gait import smooth


class SquatAndWave(Behaviour):
    name = "squat-and-wave"

    def __init__(self, robot: robots.Robot):
        q0 = robot.configuration("stand")
        self.body = HumanoidTasks(robot, q0)  # CoM, soles, hip/chest/head, arms, posture, feet
        self.start = self.body.com.target.copy()
        self.hand = FrameTask("r_hand", axes=("x", "y", "z"), kp=100.0, kd=20.0, name="hand")
        self.shoulder = robot.frame_placement("torso").translation + np.array([0.25, -0.25, 0.35])
        feet = tuple(c.name for c in self.body.contacts.values())
        super().__init__(
            robot, q0, list(self.body.contacts.values()),
            [[self.body.com], [self.hand, *self.body.orientations], [self.body.posture]],
            [Phase("squat", 1.5, feet), Phase("wave", 3.0, feet, tasks=("hand",))],
            optional=["hand"], surfaces=self.body.surfaces,
        )

    def references(self, phase: Phase, s: float, t: float) -> None:
        sigma, rate, _ = smooth(t / 1.5)  # down 6 cm and back up, smoothly
        self.body.com.target = self.start - np.array([0.0, 0.0, 0.06 * np.sin(np.pi * sigma)])
        self.body.com.velocity = -np.array([0.0, 0.0, 0.06 * np.pi * np.cos(np.pi * sigma) * rate / 1.5])
        if phase.name == "wave":  # a 10 cm circle in front of the right shoulder, 0.5 Hz
            if s == 0.0 or self.hand.target is None:
                self.entry = self.robot.frame_placement("r_hand").translation.copy()
            angle = np.pi * s
            circle = self.shoulder + 0.1 * np.array([0.0, np.cos(angle), np.sin(angle)])
            reach = smooth(s / 1.0)[0]  # from where the hand hangs to the circle in 1 s
            self.hand.target = pin.SE3(np.eye(3), self.entry + reach * (circle - self.entry))
        self.body.level_soles(phase.contacts)
        self.body.face(0.0)


if __name__ == "__main__":
    result = run(SquatAndWave(robots.load("humanoid")), html=sys.argv[1] if len(sys.argv) > 1 else None)
    print(f"fell: {result['fell']}; CoM tracking RMS {1e3 * result['com_rms_m']:.1f} mm; "
          f"largest torque step {result['torque_jump_max']:.1f} N·m; tick median {result['tick_ms']['median']:.2f} ms")
