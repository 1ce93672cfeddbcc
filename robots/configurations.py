"""Named initial configurations, solved by inverse kinematics with placo's ``KinematicsSolver``.

Each configuration is the fixed point of a small IK problem (hard foot/hand placements, a CoM
target, soft orientation and posture terms) rather than hand-tuned joint angles, so it stays
right when a description changes. The environment geometry the configurations are solved for is
defined here (``HUMANOID_STANCE``, ``LADDER``, ``WINDOW``, ``PUMA_SURFACE``); the scenes of
``wbc.sim.scenes`` are built from the same numbers.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
import placo

from robots.humanoid import SIDES
from robots.robot import checked_vector

if TYPE_CHECKING:
    from robots.robot import Robot


@dataclass(frozen=True)
class Stance:
    """Double-support stance: sole centres at (0, ±half_width, 0) m, CoM at height ``com_height`` m."""

    half_width: float = 0.10
    com_height: float = 0.88


@dataclass(frozen=True)
class Ladder:
    """A ladder of round rungs along y, standing on the ground at x = ``distance`` m from the sole
    centres and leaning away from the robot at ``incline`` degrees from the ground (90: vertical)."""

    distance: float = 0.35
    first_rung: float = 0.28
    rung_spacing: float = 0.28
    n_rungs: int = 8
    rung_radius: float = 0.016
    width: float = 0.5
    grasp_height: float = 1.35
    hand_spacing: float = 0.36
    incline: float = 90.0

    def __post_init__(self) -> None:
        if not 45.0 <= self.incline <= 90.0:
            raise ValueError(f"ladder incline must be 45–90° from the ground, got {self.incline}")

    @property
    def rung_heights(self) -> list[float]:
        """Heights of the rung axes, m, lowest first."""
        return [self.first_rung + i * self.rung_spacing for i in range(self.n_rungs)]

    def x_at(self, z: float) -> float:
        """x (m) of the ladder's axis line at height ``z`` m."""
        return self.distance + z / np.tan(np.radians(self.incline)) if self.incline < 90.0 else self.distance

    def rung(self, i: int) -> np.ndarray:
        """The axis point (x, 0, z) of rung ``i`` (0: the lowest), m."""
        if not 0 <= i < self.n_rungs:
            raise ValueError(f"rung {i} is not on the ladder (rungs 0–{self.n_rungs - 1})")
        z = self.rung_heights[i]
        return np.array([self.x_at(z), 0.0, z])

    @property
    def normal(self) -> np.ndarray:
        """The unit normal of the ladder's plane, towards the robot (−x for a vertical ladder)."""
        a = np.radians(self.incline)
        return np.array([-np.sin(a), 0.0, np.cos(a)])

    @property
    def up(self) -> np.ndarray:
        """The unit vector up the ladder, along its rails."""
        a = np.radians(self.incline)
        return np.array([np.cos(a), 0.0, np.sin(a)])

    @property
    def grasp_rung(self) -> float:
        """The rung closest to ``grasp_height`` (m): the one the hands hold."""
        return min(self.rung_heights, key=lambda z: abs(z - self.grasp_height))


@dataclass(frozen=True)
class Window:
    """A window: a vertical plane facing the robot at x = ``distance`` m; the hand touches at ``touch``."""

    distance: float = 0.45
    z_range: tuple[float, float] = (0.6, 2.0)
    touch: tuple[float, float] = (-0.25, 1.20)


@dataclass(frozen=True)
class Surface:
    """A horizontal surface under the PUMA's tool: top at ``height`` m, tool point at ``point_xy``."""

    point_xy: tuple[float, float] = (0.55, -0.15)
    height: float = 0.30
    clearance: float = 0.005


HUMANOID_STANCE = Stance()
LADDER = Ladder()
CLIMBING_LADDER = Ladder(distance=0.25, n_rungs=10, hand_spacing=0.30, incline=55.0)
"""The ladder the climbing stances are solved for (``wbc.behaviours.climb_stances``; scene
"climb"), leaning at 55° like a step ladder: on the vertical ladder, or at 65–75°, the stances
with one foot a rung up are out of the legs' reach or put a thigh or shin 2–5 cm into the rungs
above (measured with placo's IK and MuJoCo's contacts)."""
WINDOW = Window()
PUMA_SURFACE = Surface()

HUMANOID_CROUCH = {
    f"{side}_{joint}": angle
    for side in ("l", "r")
    for joint, angle in (("hip_pitch", -0.3), ("knee", 0.6), ("ankle_pitch", -0.3), ("elbow", -0.3))
}
"""Knees and elbows slightly bent: the humanoid's IK seed (straight knees make the CoM rows singular)."""
ARMS_FORWARD = {"l_shoulder_pitch": -1.2, "r_shoulder_pitch": -1.2}
"""Arms raised forward: the seed for reaching a rung or a window (hanging arms fall in a local minimum)."""
MOBILE_BASE_JOINTS = ("base_x", "base_y", "base_yaw")
"""Joints of the mobile PUMA's platform, held at zero by the named configurations."""
PUMA_NOMINAL = {"joint2": np.pi / 4, "joint3": -np.pi, "joint5": np.pi / 4}
"""Corke's nominal PUMA560 pose qn (q3 = −π, inside the joint-3 range), the IK seed for the arm."""
PLACEMENT_WEIGHT = 1e4
"""Weight of the placement tasks against the soft orientation (≤ 0.01) and posture (1e-3) terms."""
TOLERANCE = 1e-4
"""Largest hard-task error (m or rad) an accepted configuration may have."""


class InverseKinematics:
    """placo's kinematics solver on the robot's own MJCF text, in the robot's q layout.

    Placement tasks (frames, points, CoM) are soft tasks of weight ``PLACEMENT_WEIGHT``, far above
    the orientation and posture terms, so that the fixed point meets them to ``TOLERANCE``; hard
    equality tasks would make placo's QP rank-deficient or infeasible at singular seeds or against
    the joint limits.
    """

    def __init__(self, robot: Robot, seed: dict[str, float] | np.ndarray | None = None):
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "robot.xml"
            path.write_text(_placo_xml(robot.xml))
            with _stdout_silenced():
                self.wrapper = placo.RobotWrapper(str(path), placo.Flags.mjcf | placo.Flags.ignore_collisions)
        self.robot = robot
        # placo adds a free-flyer to a model whose root body has no joint: pin it to the world then.
        self.offset = self.wrapper.model.nq - robot.nq
        q0 = np.array(seed, dtype=float) if isinstance(seed, np.ndarray) else robot.neutral()
        for joint, value in (seed if isinstance(seed, dict) else {}).items():
            q0[robot.model.joints[robot.model.getJointId(joint)].idx_q] = value
        self.wrapper.state.q = np.concatenate([[0, 0, 0, 0, 0, 0, 1][: self.offset], q0])
        self.wrapper.update_kinematics()
        self.solver = placo.KinematicsSolver(self.wrapper)
        self.solver.mask_fbase(self.offset > 0)
        for joint in robot.actuated_joints:
            if joint in MOBILE_BASE_JOINTS:
                self.solver.mask_dof(joint)
        self.solver.enable_joint_limits(True)
        self.solver.add_regularization_task(1e-4)
        self.placements: list = []

    def frame(self, name: str, position: np.ndarray, rotation: np.ndarray = np.eye(3)) -> None:
        """Place frame ``name`` at ``position`` (m) with ``rotation``."""
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = rotation, position
        self.robot.frame_id(name)
        task = self.solver.add_frame_task(name, T)
        task.configure(name, "soft", PLACEMENT_WEIGHT, PLACEMENT_WEIGHT)
        self.placements += [task.position(), task.orientation()]

    def point(self, name: str, position: np.ndarray) -> None:
        """Put frame ``name``'s origin at ``position`` (m)."""
        self.robot.frame_id(name)
        task = self.solver.add_position_task(name, np.asarray(position, dtype=float))
        task.configure(name + "_position", "soft", PLACEMENT_WEIGHT)
        self.placements.append(task)

    def align(self, name: str, axis_local: np.ndarray, axis_world: np.ndarray, weight: float | None = None) -> None:
        """Turn frame ``name``'s ``axis_local`` along ``axis_world``: a placement, or soft if ``weight``."""
        self.robot.frame_id(name)
        task = self.solver.add_axisalign_task(name, np.asarray(axis_local, float), np.asarray(axis_world, float))
        task.configure(name + "_axis", "soft", PLACEMENT_WEIGHT if weight is None else weight)
        if weight is None:
            self.placements.append(task)

    def com(self, target: np.ndarray, axes: str = "xyz") -> None:
        """CoM at ``target`` (m) along ``axes``."""
        task = self.solver.add_com_task(np.asarray(target, dtype=float))
        task.mask.set_axises(axes)
        task.configure("com", "soft", PLACEMENT_WEIGHT)
        self.placements.append(task)

    def posture(self, weight: float = 1e-3, preferred: dict[str, float] | None = None) -> None:
        """Stay close to the neutral joint angles (soft): arms down, joints unbent; or to the
        ``preferred`` angles (rad) for the joints it names."""
        task = self.solver.add_joints_task()
        q0 = self.robot.neutral()[self.robot.nq - self.robot.k :]
        task.set_joints(dict(zip(self.robot.actuated_joints, q0.tolist())) | (preferred or {}))
        task.configure("posture", "soft", weight)

    def behind(self, name: str, x: float, weight: float = 1.0) -> None:
        """Pull frame ``name``'s origin towards x = ``x`` m (soft, along x only)."""
        self.robot.frame_id(name)
        task = self.solver.add_position_task(name, np.array([x, 0.0, 0.0]))
        task.mask.set_axises("x")
        task.configure(name + "_behind", "soft", weight)

    def upright(self, frame: str, weight: float = 1e-2) -> None:
        """Keep ``frame`` level with the world (soft)."""
        self.robot.frame_id(frame)
        self.solver.add_orientation_task(frame, np.eye(3)).configure(frame + "_upright", "soft", weight)

    def solve(self, name: str, iterations: int = 200, tolerance: float = TOLERANCE) -> np.ndarray:
        """Iterate to the fixed point; raise if a placement is not met to ``tolerance`` (m or rad)."""
        for _ in range(iterations):
            self.solver.solve(True)
            self.wrapper.update_kinematics()
        errors = {task.name: float(task.error_norm()) for task in self.placements}
        worst = max(errors, key=errors.get)
        if errors[worst] > tolerance:
            raise RuntimeError(
                f"configuration {name!r} of {self.robot.name!r} not reachable: "
                f"task {worst!r} error {errors[worst]:.2e} > {tolerance:.0e}"
            )
        q = np.array(self.wrapper.state.q[self.offset :])
        if self.robot.floating:
            q[3:7] /= np.linalg.norm(q[3:7])
        return q


@contextlib.contextmanager
def _stdout_silenced() -> Iterator[None]:
    """Silence the process's standard output (placo's C++ loader prints "Loading model: ...")."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def _placo_xml(xml: str) -> str:
    """The MJCF as placo needs it to share the robot's q layout.

    The floating root body's pose moves into q (as ``Robot`` does with Pinocchio's model), and the
    sites that share their body's name go (placo cannot tell the two frames apart).
    """
    root = ET.fromstring(xml)
    for body in root.find("worldbody").findall("body"):
        if body.find("freejoint") is not None:
            for key in ("pos", "quat", "euler", "axisangle"):
                body.attrib.pop(key, None)
    for body in root.iter("body"):
        for site in body.findall("site"):
            if site.get("name") == body.get("name"):
                body.remove(site)
    return ET.tostring(root, encoding="unicode")


def _feet(ik: InverseKinematics, stance: Stance) -> None:
    ik.frame("l_sole", np.array([0.0, stance.half_width, 0.0]))
    ik.frame("r_sole", np.array([0.0, -stance.half_width, 0.0]))


def humanoid_stand(robot: Robot, stance: Stance = HUMANOID_STANCE) -> np.ndarray:
    """Standing: soles flat at (0, ±w, 0), CoM above the stance centre at the stance's height."""
    ik = InverseKinematics(robot, seed=HUMANOID_CROUCH)
    _feet(ik, stance)
    ik.com(np.array([0.0, 0.0, stance.com_height]))
    ik.upright("pelvis")
    ik.upright("torso")
    ik.posture()
    return ik.solve("stand")


def stand_on_soles(robot: Robot, seed: np.ndarray | None = None) -> np.ndarray:
    """Standing, for any humanoid with :class:`~robots.humanoid.HumanoidFrames`: from ``seed``
    (default the neutral pose; its knees should be bent), the soles flat on the ground at
    (0, ±w, 0) with ``w`` the seed's half distance between them, the CoM above the stance centre at
    the seed's height above the soles, pelvis and torso upright, the seed's joint angles preferred."""
    if robot.frames is None:
        raise ValueError(f"robot {robot.name!r} has no HumanoidFrames: cannot tell its soles to stand on")
    seed = robot.neutral() if seed is None else checked_vector("seed", seed, robot.nq)
    robot.update(seed, np.zeros(robot.nv))
    left, right = (robot.frame_placement(robot.frames.soles[s].frame).translation for s in SIDES)
    half_width = float(np.linalg.norm((left - right)[:2])) / 2
    height = float(robot.com[2] - (left[2] + right[2]) / 2)
    ik = InverseKinematics(robot, seed=seed)
    for side, sign in (("left", 1.0), ("right", -1.0)):
        ik.frame(robot.frames.soles[side].frame, np.array([0.0, sign * half_width, 0.0]))
    ik.com(np.array([0.0, 0.0, height]))
    ik.upright(robot.frames.pelvis)
    ik.upright(robot.frames.torso)
    ik.posture(preferred=dict(zip(robot.actuated_joints, seed[robot.nq - robot.k :].tolist())))
    return ik.solve("stand")


def humanoid_single_support(robot: Robot, stance: Stance = HUMANOID_STANCE, lift: float = 0.05) -> np.ndarray:
    """On the left foot: the CoM above the left sole centre, the right sole ``lift`` m up, level."""
    ik = InverseKinematics(robot, seed=HUMANOID_CROUCH)
    ik.frame("l_sole", np.array([0.0, stance.half_width, 0.0]))
    ik.frame("r_sole", np.array([0.0, -stance.half_width, lift]))
    ik.com(np.array([0.0, stance.half_width, stance.com_height]))
    ik.upright("pelvis")
    ik.upright("torso")
    ik.posture()
    return ik.solve("single_support")


def humanoid_ladder(robot: Robot, stance: Stance = HUMANOID_STANCE, ladder: Ladder = LADDER) -> np.ndarray:
    """Standing at the ladder, both palms on the grasp rung (palm normal facing the ladder, +x)."""
    ik = InverseKinematics(robot, seed=HUMANOID_CROUCH | ARMS_FORWARD)
    _feet(ik, stance)
    ik.com(np.zeros(3), "xy")
    ik.upright("pelvis", 1e-3)
    ik.posture()
    palm_x = ladder.distance - ladder.rung_radius
    for side, sign in (("l", 1.0), ("r", -1.0)):
        target = np.array([palm_x, sign * ladder.hand_spacing / 2, ladder.grasp_rung])
        ik.point(f"{side}_hand", target)
        ik.align(f"{side}_hand", np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), weight=0.01)
    return ik.solve("ladder")


def humanoid_window(
    robot: Robot, stance: Stance = HUMANOID_STANCE, window: Window = WINDOW, arm: dict[str, float] | None = None
) -> np.ndarray:
    """Standing before the window, the right palm flat on the glass at ``window.touch``.

    ``arm`` (joint → rad) seeds the right arm and becomes its preferred posture, weighted 3e-3
    against the palm's alignment (1e-2): the arm then keeps to that branch (e.g. the elbow out,
    clear of the trunk) at the cost of a few degrees of palm tilt. Default: the arm seeded
    raised forward, preferring the neutral angles (1e-3)."""
    ik = InverseKinematics(robot, seed=HUMANOID_CROUCH | (arm or {"r_shoulder_pitch": ARMS_FORWARD["r_shoulder_pitch"]}))
    _feet(ik, stance)
    ik.com(np.zeros(3), "xy")
    ik.upright("pelvis", 1e-3)
    ik.upright("torso", 1e-3)
    if arm:
        ik.posture(3e-3, preferred=arm)
    else:
        ik.posture()
    y, z = window.touch
    ik.point("r_hand", np.array([window.distance, y, z]))
    ik.align("r_hand", np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), weight=0.01)
    return ik.solve("window")


def puma_tool_above(robot: Robot, surface: Surface = PUMA_SURFACE) -> np.ndarray:
    """The probe tip ``clearance`` above the surface point, the tool axis pointing down."""
    ik = InverseKinematics(robot, seed=PUMA_NOMINAL)
    target = puma_surface_origin(robot) + np.array([*surface.point_xy, surface.height + surface.clearance])
    ik.point("probe_tip", target)
    ik.align("probe_tip", np.array([0, 0, 1.0]), np.array([0, 0, -1.0]))
    return ik.solve("probe_above")


TWOBAR_SPHERE_RADIUS = 0.010
"""Radius of the two-bar tool's round tips (m), ``robots/descriptions/puma560_twobar.xml``."""


TWOBAR_TILT = np.radians(-30.0)
"""Tilt of the two-bar tool about world y at ``twobar_contact`` (rad): the table bar points down
and back, the board bar forward and down. Upright, the board's contact depended on the wrist's
turn through a 9 cm lever only (the rows of three contacts and the link-3 point along its link had
a smallest singular value of 0.031 m/rad; tilted, 0.117)."""


def puma_twobar_contact(robot: Robot, surface: Surface = PUMA_SURFACE) -> np.ndarray:
    """The two-bar tool touching the surface (Fig. 4.2): the table bar's sphere resting on it at
    ``surface.point_xy``, the tool tilted by ``TWOBAR_TILT`` in the x–z plane, the board bar
    pointing forward (world +x) to a vertical board."""
    ik = InverseKinematics(robot, seed=PUMA_NOMINAL | {"joint6": np.pi / 2})
    target = puma_surface_origin(robot) + np.array([*surface.point_xy, surface.height + TWOBAR_SPHERE_RADIUS])
    tool_axis = np.array([np.sin(TWOBAR_TILT), 0.0, -np.cos(TWOBAR_TILT)])
    board_bar = np.array([np.cos(TWOBAR_TILT), 0.0, np.sin(TWOBAR_TILT)])
    ik.point("bar_table_centre", target)
    ik.align("bar_table_centre", np.array([0, 0, 1.0]), tool_axis)
    ik.align("bar_board_centre", np.array([0, 0, 1.0]), board_bar)
    return ik.solve("twobar_contact")


def puma_surface_origin(robot: Robot) -> np.ndarray:
    """World position (m) of the PUMA pedestal's foot at the neutral configuration.

    ``PUMA_SURFACE`` is given relative to it, so the same surface sits under the arm whether the
    arm stands on the floor or on the mobile base.
    """
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.neutral())
    return data.oMf[robot.frame_id("pedestal")].translation.copy()


def solvers_for(name: str, tool: str | None) -> dict[str, Callable[[Robot], np.ndarray]]:
    """The named configurations of robot ``name`` carrying ``tool`` and the solvers producing them."""
    if name == "humanoid":
        return {
            "stand": humanoid_stand,
            "single_support": humanoid_single_support,
            "ladder": humanoid_ladder,
            "window": humanoid_window,
        }
    return {"probe": {"probe_above": puma_tool_above}, "twobar": {"twobar_contact": puma_twobar_contact}}.get(tool, {})
