"""Jumping (Ch. 5.4.3, Figs. 5.8–5.9): squat, thrust, flight, landing, standing.

The coordinates are the walking ones. The CoM's vertical trajectory goes down into a squat, then
up on a quintic that leaves the ground at ``takeoff_speed`` m/s with the acceleration of gravity,
so that the planned contact forces fall smoothly to zero at take-off (5.3: the force is zero when
the contacts leave the dynamics); in the air the CoM cannot be controlled and is left out of the stack, while the
soles are held under it at their standing distance, ready to land where they took off, and the
arms at their standing posture. Flight
ends when the simulator reports a sole on the ground; landing makes both contacts with their
force bounds ramped up and the CoM on very low gains (the robot is compliant and does not
bounce), then the gains return to the standing ones.
"""

from __future__ import annotations

import numpy as np

from robots import Robot
from tasks.motion import PostureTask
from wbc.behaviours.behaviour import Behaviour, Phase, Sensed
from wbc.behaviours.body import HumanoidTasks
from wbc.behaviours.gait import SIDES, blend, smooth
from wbc.behaviours.lipm import GRAVITY

LANDING_GAINS = (25.0, 10.0)
"""CoM K_p (1/s²), K_d (1/s) at landing: very low, as the thesis asks."""
ARMS_HOLD = "arms hold"
"""The flight's task holding the arms at their standing posture, in the first level."""
TUCK_TIME = 0.15
"""How long (s) the soles take after take-off to draw up to their standing distance below the CoM."""


def quintic(start: tuple[float, float, float], end: tuple[float, float, float], T: float) -> np.ndarray:
    """Coefficients c_0..c_5 of the quintic from (p, ṗ, p̈) ``start`` at 0 to ``end`` at T s."""
    M = np.array([
        [1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
        [1, T, T**2, T**3, T**4, T**5], [0, 1, 2 * T, 3 * T**2, 4 * T**3, 5 * T**4], [0, 0, 2, 6 * T, 12 * T**2, 20 * T**3],
    ], dtype=float)
    return np.linalg.solve(M, [*start, *end])


def evaluate(c: np.ndarray, t: float) -> tuple[float, float, float]:
    """(p, ṗ, p̈) of the quintic ``c`` at t s."""
    return (
        float(sum(c[i] * t**i for i in range(6))),
        float(sum(i * c[i] * t ** (i - 1) for i in range(1, 6))),
        float(sum(i * (i - 1) * c[i] * t ** (i - 2) for i in range(2, 6))),
    )


class Jump(Behaviour):
    """Jump in place from ``q0`` (default the robot's "stand"): rise ``rise`` m (the stand's
    knees are bent 1 rad; squatting deeper from there puts the ankles against their dorsiflexion
    limit), squat ``squat`` m for ``squat_time`` s, thrust for ``thrust_time`` s to
    ``takeoff_speed`` m/s at ``extension`` m above the risen CoM height, fly with the soles drawn
    up to their standing distance below the CoM, land, and stand for ``stand_time`` s."""

    name = "jump"

    def __init__(
        self,
        robot: Robot,
        q0: np.ndarray | None = None,
        rise: float = 0.05,
        squat: float = 0.10,
        squat_time: float = 0.6,
        extension: float = 0.02,
        thrust_time: float = 0.3,
        takeoff_speed: float = 1.0,
        stand_time: float = 2.0,
    ):
        q0 = robot.configuration("stand") if q0 is None else q0
        body = self.body = HumanoidTasks(robot, q0)
        self.height = float(robot.com[2])
        self.top = self.height + rise
        self.com_xy = robot.com[:2].copy()
        self.sole_drop = {side: self.height - robot.frame_placement(robot.frames.soles[side].frame).translation[2] for side in SIDES}
        self.takeoff_soles = {side: robot.frame_placement(robot.frames.soles[side].frame).copy() for side in SIDES}
        self.squat_depth = squat
        self.takeoff_height = self.top + extension
        self.thrust = quintic((self.top - squat, 0.0, 0.0), (self.takeoff_height, takeoff_speed, -GRAVITY), thrust_time)
        both = tuple(c.name for c in body.contacts.values())
        soles = tuple(t.name for t in body.soles.values())
        internal = body.internal.name
        on_both = ("com", internal)  # the tasks of every phase on both feet
        feet_bodies = frozenset({"l_foot", "r_foot"})

        def landed(sensed: Sensed) -> bool:
            return bool(sensed.touching & feet_bodies)

        phases = [
            Phase("stand", 0.5, both, tasks=on_both),
            Phase("squat", squat_time, both, tasks=on_both),
            Phase("thrust", thrust_time, both, tasks=on_both),
            Phase("flight", 0.6, (), tasks=(*soles, ARMS_HOLD), ends_when=landed, earliest=0.05),
            Phase("landing", 0.6, both, tasks=on_both, making=both),
            Phase("standing", stand_time, both, tasks=on_both),
        ]
        weight = robot.mass * float(np.linalg.norm(robot.model.gravity.linear))
        # The hip's orientation beside the CoM and the soles: in the air the angular momentum is
        # conserved, and drawing the legs up below the orientation level pitched the trunk 0.36
        # rad forward by landing; it then folded at the hips (measured, ``wbc demo jump``). The
        # feet's internal forces sit there too, on both feet: the landing cannot meet that level,
        # which otherwise spent them at flipping vertices (``body.INTERNAL_WEIGHT``).
        hip, *others = body.orientations
        # In the air the arms are held in the first level: with the hip orientation and the
        # soles unreachable in the first airborne ticks, that level otherwise swung the arms
        # between their acceleration bounds for ~25 ms, the shoulders' torques alternating
        # between ±88 N·m tick to tick (measured: 14 airborne ticks stepped by more than 50 N·m;
        # with the hold none by more than 10 after the first).
        arms = body.arms
        hold = PostureTask(arms.target.copy(), joints=arms.joints, kp=arms.kp, kd=arms.kd, name=ARMS_HOLD)
        super().__init__(
            robot, q0, list(body.contacts.values()),
            [[body.com, hip, *body.soles.values(), body.internal, hold], [*others, body.arms], [body.posture]],
            phases, optional=["com", internal, *soles, ARMS_HOLD], ramp=0.1, ramp_force=2.5 * weight, surfaces=body.surfaces,
        )
        self._touchdown: float | None = None  # the CoM height (m) when the soles landed

    def references(self, phase: Phase, s: float, t: float) -> None:
        body, com = self.body, self.body.com
        com.kp, com.kd = 60.0, 15.0
        z, vz, az = self.height, 0.0, 0.0
        if phase.name == "stand":
            z, vz, az = blend(self.height, self.top, s, phase.duration)
        elif phase.name == "squat":
            z, vz, az = blend(self.top, self.top - self.squat_depth, s, phase.duration)
        elif phase.name == "thrust":
            z, vz, az = evaluate(self.thrust, s)
        elif phase.name == "flight":
            self._touchdown = None
            tuck = smooth(s / TUCK_TIME)[0]
            for side, task in body.soles.items():
                target = self.takeoff_soles[side].copy()
                drop = (1 - tuck) * (self.takeoff_height - self.takeoff_soles[side].translation[2]) + tuck * self.sole_drop[side]
                target.translation[2] = max(0.0, self.robot.com[2] - drop)
                task.target = target
                task.velocity = np.zeros(6)
                task.velocity[2] = self.robot.com_velocity[2] if target.translation[2] > 0 else 0.0
        elif phase.name == "landing":
            com.kp, com.kd = LANDING_GAINS
            if self._touchdown is None:
                self._touchdown = float(self.robot.com[2])
            z = blend(self._touchdown, self.height, s, phase.duration)[0]
        com.target = np.array([*self.com_xy, z])
        com.velocity = np.array([0.0, 0.0, vz])
        com.acceleration = np.array([0.0, 0.0, az])
        body.level_soles(phase.contacts)
        body.face(0.0)
