"""Walking (Ch. 5.4.2, Figs. 5.6–5.7): the CoM, the swing foot, and the hip, chest and head
orientations as operational-space coordinates; the feet as plane contacts with friction, CoP and
yaw conditions; the gait from :mod:`wbc.behaviours.gait`.

Levels: (CoM + swing sole) / (hip + chest + head orientation + arms) / posture. The CoM follows
the preview-control trajectory of the footstep plan; the swinging sole its minimum-jerk path;
the orientations turn with the feet (their mean yaw). In each double support the foot that will
swing next is unloaded (its force bound driven to zero) and the foot just landed loaded (5.3).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from robots import Robot
from wbc.behaviours.behaviour import Behaviour, Phase
from wbc.behaviours.body import HumanoidTasks, yaw_rotation
from wbc.behaviours.gait import SIDES, Move, WalkPlan, blend, footsteps, smooth, straight, turn

WALK_RISE = 0.05
"""How much (m) the CoM rises from the standing pose before the first step. The stand's knees
are bent 1 rad; walking that low puts the trailing ankle against its dorsiflexion limit (−0.7
rad) at the end of each double support, and the foot rolls onto its toe (measured,
``run(Walk(robot, straight(1.2, 0.3)))``: with no rise 0.10 % of loaded contact ticks have the
CoP on the sole's edge and the largest torque step is 9.8 N·m; with the rise 0.01 % and 5.6)."""


def default_moves(distance: float = 3.3, step_length: float = 0.3, turn_deg: float = 90.0) -> list[Move]:
    """The demo walk: ``distance`` m straight in steps ≤ ``step_length`` m, then a turn of
    ``turn_deg`` degrees to the left (18° per step pair) while advancing 0.1 m per pair."""
    moves = straight(distance, step_length)[:-1]
    if turn_deg:
        moves += turn(np.radians(turn_deg), np.radians(18.0), forward=0.1)
    return moves + [Move()]


class Walk(Behaviour):
    """Walk along ``moves`` (see :mod:`wbc.behaviours.gait`; default :func:`default_moves`) from
    ``q0`` (default: the robot's "stand"). ``single`` and ``double`` support durations (s) and
    ``step_height`` (m) as :class:`WalkPlan`'s; the CoM walks ``WALK_RISE`` above its start."""

    name = "walk"

    def __init__(
        self,
        robot: Robot,
        moves: Sequence[Move] | None = None,
        q0: np.ndarray | None = None,
        single: float = 0.4,
        double: float = 0.12,
        step_height: float = 0.06,
    ):
        q0 = robot.configuration("stand") if q0 is None else q0
        body = self.body = HumanoidTasks(robot, q0)
        soles = {side: robot.frame_placement(robot.frames.soles[side].frame).translation for side in SIDES}
        middle = (soles["left"] + soles["right"]) / 2
        half_width = float(np.linalg.norm(soles["left"] - soles["right"])) / 2
        self.com_start = float(robot.com[2])
        self.plan = WalkPlan(
            footsteps(list(default_moves() if moves is None else moves), half_width, (middle[0], middle[1], 0.0)),
            self.com_start + WALK_RISE, single=single, double=double, step_height=step_height,
        )
        self._strides = {stride.name: stride for stride in self.plan.strides}
        self._lift: tuple[str, np.ndarray, np.ndarray] | None = None
        super().__init__(
            robot, q0, self._contacts(), self._levels(), self._phases(), optional=self._optional(),
            ramp=double, surfaces=body.surfaces,
        )

    def _contacts(self) -> list:
        return list(self.body.contacts.values())

    def _levels(self) -> list[list]:
        body = self.body
        return [[body.com, *body.soles.values()], [*body.orientations, body.arms], [body.posture]]

    def _optional(self) -> list[str]:
        return [t.name for t in self.body.soles.values()]

    def _phases(self) -> list[Phase]:
        """One phase a stride: a swing phase uses its sole's task; a double support makes the
        contact of the foot that just landed and releases the one that swings next."""
        by_side = {side: c.name for side, c in self.body.contacts.items()}
        strides, phases = self.plan.strides, []
        for i, stride in enumerate(strides):
            held = tuple(by_side[s] for s in stride.support)
            if stride.swing is not None:
                phases.append(Phase(stride.name, stride.duration, held, tasks=(self.body.soles[stride.swing].name,)))
                continue
            before = strides[i - 1] if i > 0 else None
            after = strides[i + 1] if i + 1 < len(strides) else None
            making = (by_side[before.swing],) if before is not None and before.swing else ()
            releasing = (by_side[after.swing],) if after is not None and after.swing else ()
            phases.append(Phase(stride.name, stride.duration, held, releasing=releasing, making=making))
        return phases

    def references(self, phase: Phase, s: float, t: float) -> None:
        plan, body = self.plan, self.body
        c, cd, cdd = plan.com.at(t)
        z, vz, az = blend(self.com_start, plan.com_height, t, plan.rest)
        body.com.target = np.array([c[0], c[1], z])
        body.com.velocity = np.array([cd[0], cd[1], vz])
        body.com.acceleration = np.array([cdd[0], cdd[1], az])
        stride = self._strides[phase.name]
        if stride.swing is not None:
            self._swing(body.soles[stride.swing], phase, stride, s)
        body.level_soles(phase.contacts)
        heading = plan.heading_at(t)
        body.face(heading, (plan.heading_at(t + 1e-3) - plan.heading_at(t - 1e-3)) / 2e-3)

    def _swing(self, task, phase: Phase, stride, s: float) -> None:
        position, yaw, velocity, acceleration = self.plan.swing_at(stride, stride.start + s)
        target = pin.SE3(yaw_rotation(yaw), position)
        if self._lift is None or self._lift[0] != phase.name:
            # The unloaded sole at lift-off is not exactly where the plan has it, nor still (the
            # ground is soft, an unloaded foot slips): start from its pose and velocity and blend
            # the differences out over the swing, so that the torques do not jump at lift-off.
            placement = self.robot.frame_placement(task.frame)
            self._lift = (phase.name, pin.log6(target.inverse() * placement).vector, self.robot.frame_velocity(task.frame).copy())
        blend = 1.0 - smooth(s / phase.duration)[0]
        task.target = target * pin.exp6(pin.Motion(self._lift[1] * blend))
        task.velocity = np.array([*velocity[:3], 0.0, 0.0, velocity[3]]) + blend * self._lift[2]
        task.acceleration = np.array([*acceleration[:3], 0.0, 0.0, acceleration[3]])
