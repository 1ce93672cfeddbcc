"""Standing on two feet (Ch. 5.4.1): the CoM, then the hip, chest and head orientations with the
arms and, lightly, the feet's internal forces (5.4.1's moment condition), then the posture, on
both soles; pushes come from the runner (``wbc.behaviours.Push``)."""

from __future__ import annotations

import numpy as np

from robots import Robot
from wbc.behaviours.behaviour import Behaviour, Phase
from wbc.behaviours.body import HumanoidTasks


class Stand(Behaviour):
    """Stand still at ``q0`` (default the robot's "stand") for ``duration`` s."""

    name = "stand"

    def __init__(self, robot: Robot, duration: float = 3.0, q0: np.ndarray | None = None):
        q0 = robot.configuration("stand") if q0 is None else q0
        body = self.body = HumanoidTasks(robot, q0)
        both = tuple(c.name for c in body.contacts.values())
        super().__init__(
            robot, q0, list(body.contacts.values()),
            [[body.com], [*body.orientations, body.arms, body.internal], [body.posture]],
            [Phase("stand", duration, both)], surfaces=body.surfaces,
        )

    def references(self, phase: Phase, s: float, t: float) -> None:
        self.body.level_soles(phase.contacts)
        self.body.face(0.0)
