"""Cleaning a window while walking (Ch. 5.4.5, Fig. 5.11): hybrid motion/force control of a
sponge in the right hand on the glass, the Active Observer of Ch. 2 holding its normal force,
while the legs walk to the window and then step sideways along it.

The window is a compliant pane of known stiffness (``WINDOW_STIFFNESS``); the hand's force is
read by a wrist sensor with white noise (``SENSOR_NOISE``); the AOB is designed for that glass
and that sensor (:func:`aob_design`). The sponge (a ball on the right palm, ``SPONGE_RADIUS``)
makes a compliant point contact at its centre (the ``r_hand`` site; its force is measured, not a
decision variable) whose frame is the glass's. Levels: CoM + swing sole / the sponge's normal
force (a ``ContactForceTask``) and its path in the glass plane (a ``FrameTask`` on y and z along a
circle whose centre moves along the glass with the planned CoM) / trunk orientations, the arms'
postures and the palm's tilt / posture.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from robots import Robot
from robots.configurations import WINDOW, Window, humanoid_window
from tasks.aob import AOBController, AOBDesign
from tasks.contact import Contact
from tasks.force import ContactForceTask, DampedForceLaw
from tasks.motion import FrameTask, PostureTask
from tasks.pid_force import PIDForceController, PIDForceDesign
from wbc.behaviours.behaviour import Phase
from wbc.behaviours.gait import Move, sideways, smooth, straight
from wbc.behaviours.walk import Walk
from wbc.sim.scenes import ground, window

WINDOW_STIFFNESS = 5000.0
"""N/m: the pane on its compliant mount, within the DELTA range of the PUMA's objects (Ch. 2.4)."""
WINDOW_DAMPING = 10.0
"""N·s/m: the pane mount's damping."""
SENSOR_NOISE = 0.2
"""Standard deviation (N) of the wrist sensor's white noise on each force component."""
SAMPLE_TIME = 1e-3
"""The controller's period (s): the AOB's h."""
SENSOR_LAG = 1e-3
"""The force reading's age (s): MuJoCo's contact forces are those of the step before the state."""
VELOCITY_DAMPING = 60.0
"""k_d of (2.19), 1/s: the velocity damping of the force loop, as in the PUMA experiments."""
SPONGE = "r_hand"
"""The site at the sponge's centre (the right palm's centre, see the humanoid's MJCF)."""
SPONGE_RADIUS = 0.035
"""m: the sponge ball's radius (geom ``r_sponge`` of the humanoid's MJCF)."""
FORCE_LAWS = ("aob", "pid")
REACH = 0.30
"""Distance (m) from the middle of the feet to the glass while wiping."""
WIPE_CENTRE = (-0.45, 1.05)
"""The wiping circle's centre on the glass: lateral offset (m, negative to the right) from the
CoM and height (m): right of the right shoulder and below it, so that the arm goes round the
whole circle with its elbow out, clear of the trunk (centred 0.3 m right of the CoM, the upper
arm touched the abdomen on the circle's inner side: ``run(Wipe(robot))``)."""
APPROACH = 0.01
"""m: how far short of the glass the reach leaves the sponge; the force loop closes the gap."""
SPIN_UP = 1.0
"""s: how long the wiping circle takes to reach its speed from rest."""
WIPING_ARM = {"r_shoulder_pitch": -0.7, "r_shoulder_roll": -0.3, "r_elbow": -1.3, "r_wrist_roll": -1.0}
"""The right arm's preferred angles (rad) for the wiping posture: elbow bent and out to the side,
clear of the trunk (the IK's nearest solution otherwise presses the upper arm into the abdomen)."""
REACHING = ("left-arm", "right-arm", "palm-facing", "sponge-reach")
"""The optional tasks of the reach."""
ON_GLASS = ("left-arm", "right-arm", "palm-facing", "sponge-force", "sponge-path")
"""The optional tasks of every phase with the sponge on the glass."""
WRIST_MARGIN = 0.1
"""rad: how far the wiping arm's posture keeps each joint from its limits (the IK's wrist is at
its extension limit, the palm flat; the ball sponge takes the tilt this margin costs, up to 19°)."""
FACING_WEIGHT = 0.1
"""Weight of the palm's tilt towards its wiping orientation, beside the arm's posture (1): it keeps
the fingers' capsule off the glass as the arm goes round the circle."""
GLASS_FRAME = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
"""The glass's contact frame in the world: z the normal out of the glass (−x), towards the robot."""


def aob_design(stiffness: float = WINDOW_STIFFNESS) -> AOBDesign:
    """The AOB a user sets for this glass and sensor (Ch. 2.2): k_s the pane's stiffness, h the
    1 ms tick, T_d the sensor's one-step lag, k_d ``VELOCITY_DAMPING``, the thesis's 20 rad/s
    bandwidth, R the sensor's noise variance (N²), Q = P₀ = 1e-3 (Ch. 2.4)."""
    return AOBDesign(
        stiffness=stiffness, sample_time=SAMPLE_TIME, dead_time=SENSOR_LAG, damping=VELOCITY_DAMPING, bandwidth=20.0,
        process_noise=1e-3, measurement_noise=SENSOR_NOISE**2, initial_covariance=1e-3,
    )


class Wipe(Walk):
    """Walk ``approach`` m to the window, put the sponge on the glass, press ``force`` N and wipe
    circles of ``radius`` m (one every ``period`` s) while stepping ``sideways_distance`` m along
    it (negative: to the right). ``force_law`` "aob" (the Active Observer) or "pid" (the PI
    baseline designed for the same bandwidth). The robot walks to the window with its right arm
    already raised in the wiping posture (``WIPING_ARM``)."""

    name = "wipe"
    noslip_iterations = 0  # MuJoCo's noslip solver would redistribute the glass's compliant force

    def __init__(
        self,
        robot: Robot,
        force: float = 10.0,
        force_law: str = "aob",
        approach: float = 0.6,
        sideways_distance: float = -0.4,
        radius: float = 0.15,
        period: float = 3.0,
        stiffness: float = WINDOW_STIFFNESS,
        seed: int = 0,
    ):
        if force_law not in FORCE_LAWS:
            raise ValueError(f"force_law must be one of {FORCE_LAWS}, got {force_law!r}")
        if not (np.isfinite(force) and force > 0):
            raise ValueError(f"force must be > 0 N, got {force}")
        if not (np.isfinite(radius) and 0 < radius <= 0.2):
            raise ValueError(f"radius must be in (0, 0.2] m (the arm's reach), got {radius}")
        if not (np.isfinite(period) and period > 0):
            raise ValueError(f"period must be > 0 s, got {period}")
        if not (np.isfinite(stiffness) and stiffness > 0):
            raise ValueError(f"stiffness must be > 0 N/m, got {stiffness}")
        self.stiffness = float(stiffness)
        self.force, self.radius, self.period = float(force), float(radius), float(period)
        self.settle, self.reach_time, self.press_time = 0.8, 1.0, 0.5
        pause = self.settle + self.reach_time + self.press_time + period  # one circle standing
        moves = [*straight(approach, 0.3)[:-1], Move(pause=pause), *sideways(sideways_distance, 0.1)]
        self.spec = Window(distance=REACH + approach, z_range=WINDOW.z_range, touch=WIPE_CENTRE)
        self.scene = (ground(), window(self.spec, stiffness=stiffness, damping=WINDOW_DAMPING))
        # The arm with the sponge at the circle's centre: the posture it walks in and keeps while
        # wiping. (The wrist cannot bend back far enough for a palm flat on the glass from a
        # hanging arm: a Cartesian reach from there ends with the elbow straight and the wrist
        # at its limits.) Each joint is kept WRIST_MARGIN off its limits — pressed against one,
        # footfalls jolted the sponge off the glass (seen while the simulated glass was 20x too
        # stiff, before the compliant pairs were scaled for their friction; kept) — and the ball
        # sponge takes the palm's remaining tilt.
        wiping = humanoid_window(robot, window=Window(distance=REACH - SPONGE_RADIUS, touch=WIPE_CENTRE), arm=WIPING_ARM)
        arm = [j for j in robot.actuated_joints if j.startswith(("r_shoulder", "r_elbow", "r_wrist"))]
        index = robot.nq - robot.k + np.array([robot.actuated_joints.index(j) for j in arm])
        lower, upper = robot.model.lowerPositionLimit[index], robot.model.upperPositionLimit[index]
        q0 = robot.configuration("stand")
        q0[index] = np.clip(wiping[index], lower + WRIST_MARGIN, upper - WRIST_MARGIN)
        self.right_arm = PostureTask(q0[index], joints=arm, kp=30.0, kd=10.0, weight=1.0, name="right-arm")
        robot.update(q0, np.zeros(robot.nv))
        self.facing = FrameTask(SPONGE, pin.SE3(robot.frame_placement(SPONGE).rotation, np.zeros(3)), axes=("ry", "rz"),
                                kp=30.0, kd=10.0, weight=FACING_WEIGHT, name="palm-facing")
        # The sponge's contact frame is the glass's, whatever the palm's tilt (a ball touches the
        # glass straight below its centre).
        self.palm = Contact(SPONGE, "point", stiffness=stiffness, surface=GLASS_FRAME, name="contact:sponge")
        design = aob_design(stiffness)
        law = AOBController(design) if force_law == "aob" else PIDForceController(PIDForceDesign.matching(design))
        self.force_law = force_law
        self.press = ContactForceTask(self.palm, DampedForceLaw(law, VELOCITY_DAMPING), name="sponge-force")
        self.path = FrameTask(SPONGE, axes=("y", "z"), kp=400.0, kd=40.0, name="sponge-path")
        self.reach = FrameTask(SPONGE, axes=("x", "y", "z"), kp=100.0, kd=20.0, name="sponge-reach")
        self._rng = np.random.default_rng(seed)
        self._reach_from: np.ndarray | None = None
        self._errors: dict[str, list[float]] = {"standing": [], "stepping": [], "path": []}
        self._on_glass = np.zeros(3)
        self._wiping_steps = 0
        self._wiping_since: float | None = None
        self._last_phase = ""
        self._lost = 0
        super().__init__(robot, moves, q0=q0, single=0.5, double=0.15)

    def _contacts(self) -> list:
        return [*super()._contacts(), self.palm]

    def _levels(self) -> list[list]:
        body = self.body
        left = [(j, float(q)) for j, q in zip(body.arms.joints, body.arms.target) if j.startswith("l_")]
        self.left_arm = PostureTask(
            np.array([q for _, q in left]), joints=[j for j, _ in left], kp=30.0, kd=10.0, weight=1.0, name="left-arm"
        )
        return [
            [body.com, *body.soles.values()],
            [self.reach, self.press, self.path],
            [*body.orientations, body.arms, self.left_arm, self.right_arm, self.facing],
            [body.posture],
        ]

    def _optional(self) -> list[str]:
        return [*super()._optional(), *{*REACHING, *ON_GLASS, "arms"}]

    def _phases(self) -> list[Phase]:
        """The walk's phases. Walking to the window, both arms keep their posture; the long double
        support at the window is split into settle, reach, press and the first circle; from the
        press on, every phase holds the sponge on the glass."""
        out: list[Phase] = []
        for phase in super()._phases():
            stride = self._strides[phase.name]
            if out and self.palm.name in out[-1].contacts:
                parts = [replace(phase, contacts=(*phase.contacts, self.palm.name), tasks=(*phase.tasks, *ON_GLASS))]
            elif stride.swing is None and stride.duration > self.settle + self.reach_time + self.press_time:
                parts = self._at_window(phase)
            else:
                parts = [replace(phase, tasks=(*phase.tasks, "arms"))]
            self._strides.update((part.name, stride) for part in parts)
            out += parts
        return out

    def _at_window(self, phase: Phase) -> list[Phase]:
        """The stop at the window: settle (still releasing nothing), reach, press, first circle."""
        held = (*phase.contacts, self.palm.name)
        wipe = phase.duration - self.settle - self.reach_time - self.press_time
        return [
            replace(phase, name=f"{phase.name}: settle", duration=self.settle, releasing=(), tasks=("arms",)),
            replace(phase, name=f"{phase.name}: reach", duration=self.reach_time, making=(), releasing=(), tasks=REACHING),
            replace(phase, name=f"{phase.name}: press", duration=self.press_time, making=(), releasing=(), contacts=held, tasks=ON_GLASS),
            replace(phase, name=f"{phase.name}: wipe", duration=wipe, making=(), contacts=held, tasks=ON_GLASS),
        ]

    def references(self, phase: Phase, s: float, t: float) -> None:
        super().references(phase, s, t)
        if phase.name.endswith(": reach"):
            if self._reach_from is None:
                self._reach_from = self.robot.frame_placement(SPONGE).translation.copy()
            goal = self._circle(t, 0.0)[0] - np.array([APPROACH, 0.0, 0.0])
            blend, rate, _ = smooth(s / phase.duration)
            self.reach.target = pin.SE3(np.eye(3), self._reach_from + blend * (goal - self._reach_from))
            self.reach.velocity = np.concatenate([rate / phase.duration * (goal - self._reach_from), np.zeros(3)])
            return
        if "sponge-force" not in phase.tasks:
            return
        pressing = phase.name.endswith(": press")
        self.press.desired = self.force * (smooth(s / phase.duration)[0] if pressing else 1.0)
        if self._wiping_since is None and not pressing:
            self._wiping_since = t
        angle, rate, spin = self._angle(t)
        point, velocity, acceleration = self._circle(t, angle, rate, spin)
        self.path.target = pin.SE3(np.eye(3), point)
        self.path.velocity = np.concatenate([velocity, np.zeros(3)])
        self.path.acceleration = np.concatenate([acceleration, np.zeros(3)])

    def _angle(self, t: float) -> tuple[float, float, float]:
        """The wiping angle (rad, 0 at the top), its rate (rad/s) and acceleration (rad/s²) at
        time t (s): the rate rises from 0 to 2π/period on a minimum-jerk ramp over ``SPIN_UP`` s
        from the start of wiping, so that the sponge's acceleration does not jump."""
        if self._wiping_since is None:
            return 0.0, 0.0, 0.0
        s, w = t - self._wiping_since, 2 * np.pi / self.period
        if s >= SPIN_UP:
            return w * (s - SPIN_UP / 2), w, 0.0
        x = s / SPIN_UP
        ramp, slope, _ = smooth(x)
        area = SPIN_UP * (2.5 * x**4 - 3 * x**5 + x**6)  # the ramp's integral
        return w * area, w * ramp, w * slope / SPIN_UP

    def _circle(self, t: float, angle: float, rate: float = 0.0, spin: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The wiping point at ``angle`` rad (0 at the top) on the circle, turning at ``rate``
        rad/s with ``spin`` rad/s²: position, velocity, acceleration (m, m/s, m/s²). The circle's centre is
        ``WIPE_CENTRE`` on the glass, carried along it with the planned CoM (smooth, unlike the
        footsteps); the point is the sponge's centre, ``SPONGE_RADIUS`` off the glass."""
        c, cd, cdd = self.plan.com.at(t)
        y, z = WIPE_CENTRE
        centre = np.array([self.spec.distance - SPONGE_RADIUS, c[1] + y, z])
        r = self.radius
        point = centre + r * np.array([0.0, np.sin(angle), np.cos(angle)])
        velocity = np.array([0.0, cd[1], 0.0]) + r * rate * np.array([0.0, np.cos(angle), -np.sin(angle)])
        acceleration = (
            np.array([0.0, cdd[1], 0.0])
            - r * rate**2 * np.array([0.0, np.sin(angle), np.cos(angle)])
            + r * spin * np.array([0.0, np.cos(angle), -np.sin(angle)])
        )
        return point, velocity, acceleration

    def sense(self, sim) -> dict[str, np.ndarray]:
        """The wrist sensor: the hand's contact force on the glass (the sum over the hand's
        contacts with the window, kept for :meth:`observe`), in the glass frame, with noise."""
        self._on_glass = -sum((c.force_world for c in sim.contacts() if c.body == "r_hand" and c.other == "window"), np.zeros(3))
        return {self.palm.name: GLASS_FRAME.T @ self._on_glass + self._rng.normal(0.0, SENSOR_NOISE, 3)}

    def observe(self, sim, phase: Phase, t: float) -> None:
        if self._wiping_since is None or "sponge-force" not in phase.tasks:
            return
        pressing = float(-GLASS_FRAME[:, 2] @ self._on_glass)  # this tick's, read by sense
        self._errors["standing" if phase.name.endswith(": wipe") else "stepping"].append(pressing - self.press.desired)
        self._lost += pressing <= 0.0
        self._errors["path"].append(float(np.linalg.norm(self.path.error(self.robot)[1:3])))
        if phase.making and phase.name != self._last_phase:
            self._wiping_steps += 1
        self._last_phase = phase.name

    def metrics(self) -> dict:
        errors = {**self._errors, "force": self._errors["standing"] + self._errors["stepping"]}
        rms = {k: float(np.sqrt(np.mean(np.square(v)))) if v else None for k, v in errors.items()}
        return {
            "force_law": self.force_law,
            "force_N": self.force,
            "force_rms_N": rms["force"],
            "force_rms_standing_N": rms["standing"],
            "force_rms_stepping_N": rms["stepping"],
            "contact_lost_ticks": self._lost,
            "wipe_path_rms_m": rms["path"],
            "steps_while_wiping": self._wiping_steps,
            "contact_stiffness_N_per_m": self.stiffness,
            "sensor_noise_N": SENSOR_NOISE,
        }

