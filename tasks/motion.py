"""Motion tasks with a PD law: frame pose (any axes, any expression frame), CoM, joint posture,
and the centroidal angular momentum.

Every law is the decoupled unit-mass command of the operational-space formulation (2.11):
f* = ẍ_ref + K_p (x_ref − x) + K_d (ẋ_ref − ẋ), with ``kp`` in 1/s² and ``kd`` in 1/s.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from tasks.base import Task, TaskRows, check_gains, check_weight, rotate_rows

if TYPE_CHECKING:
    from robots import Robot

AXES = ("x", "y", "z", "rx", "ry", "rz")
"""Axis names of a frame task: translations then rotations."""


def selection(axes: Sequence[str]) -> list[int]:
    """Indices into (x, y, z, rx, ry, rz) of the axis names (``AXES``); unknown names raise."""
    unknown = [a for a in axes if a not in AXES]
    if unknown or not axes or len(set(axes)) != len(axes):
        raise ValueError(f"axes must be distinct names from {AXES}, got {tuple(axes)}")
    return [AXES.index(a) for a in axes]


class FrameTask(Task):
    """Pose of a robot frame: any subset of its 6 axes, expressed in the world or a chosen frame.

    The generalized selection Ω of (2.9): with R the rotation of the expression frame (identity
    for ``"world"``, the task frame's own rotation for ``"local"``, or a fixed 3×3 matrix), the
    task rows are Σ blockdiag(Rᵀ, Rᵀ) applied to the world-aligned Jacobian, drift and PD command,
    Σ picking ``axes``. R is evaluated once per tick and held over it, as the thesis's Ω.

    References: ``target`` (pin.SE3, world), ``velocity`` and ``acceleration`` (6, world-aligned:
    linear m/s·m/s², angular rad/s·rad/s²). The orientation error is log₃(R_ref Rᵀ), world.
    """

    def __init__(
        self,
        frame: str,
        target: pin.SE3 | None = None,
        axes: Sequence[str] = AXES,
        expressed_in: str | np.ndarray = "world",
        kp: float = 100.0,
        kd: float = 20.0,
        weight: float = 1.0,
        name: str | None = None,
    ):
        self.frame = frame
        self.name = name or f"{frame}[{','.join(axes)}]"
        self.axes = tuple(axes)
        self._rows = selection(self.axes)
        self._world_rows = rotate_rows(np.eye(3), self._rows)
        if isinstance(expressed_in, str):
            if expressed_in not in ("world", "local"):
                raise ValueError(f"expressed_in must be 'world', 'local' or a 3×3 rotation, got {expressed_in!r}")
        else:
            expressed_in = np.asarray(expressed_in, dtype=float)
            if expressed_in.shape != (3, 3) or not np.allclose(expressed_in.T @ expressed_in, np.eye(3), atol=1e-9):
                raise ValueError("expressed_in as a matrix must be a 3×3 rotation")
        self.expressed_in = expressed_in
        check_gains(self.name, kp, kd)
        check_weight(self.name, weight)
        self.kp, self.kd, self.weight = kp, kd, weight
        self.target = target
        self.velocity = np.zeros(6)
        self.acceleration = np.zeros(6)

    def validate(self, robot: Robot) -> None:
        robot.frame_id(self.frame)

    def _rotation(self, robot: Robot) -> np.ndarray:
        if isinstance(self.expressed_in, np.ndarray):
            return self.expressed_in
        return np.eye(3) if self.expressed_in == "world" else robot.frame_placement(self.frame).rotation

    def error(self, robot: Robot) -> np.ndarray:
        """Pose error (6,), world-aligned: (position m, rotation vector rad)."""
        current = robot.frame_placement(self.frame)
        target = current if self.target is None else self.target
        return np.concatenate(
            [target.translation - current.translation, pin.log3(target.rotation @ current.rotation.T)]
        )

    def rows(self, robot: Robot) -> TaskRows:
        if self.target is None:
            self.target = robot.frame_placement(self.frame).copy()
        J = robot.frame_jacobian(self.frame)
        velocity = J @ robot.v
        command = self.acceleration + self.kp * self.error(robot) + self.kd * (self.velocity - velocity)
        if isinstance(self.expressed_in, str) and self.expressed_in == "world":
            omega = self._world_rows
        else:
            omega = rotate_rows(self._rotation(robot), self._rows)
        return TaskRows(self.name, omega @ J, omega @ robot.frame_drift(self.frame), omega @ command)


class CoMTask(Task):
    """Centre-of-mass position, any subset of the world axes x, y, z.

    References: ``target`` (3, m), ``velocity`` (3, m/s), ``acceleration`` (3, m/s²).
    """

    def __init__(
        self,
        target: np.ndarray | None = None,
        axes: Sequence[str] = ("x", "y", "z"),
        kp: float = 100.0,
        kd: float = 20.0,
        weight: float = 1.0,
        name: str = "com",
    ):
        self.name = name
        if not axes or any(a not in "xyz" for a in axes) or len(set(axes)) != len(axes):
            raise ValueError(f"CoM axes must be distinct names from ('x', 'y', 'z'), got {tuple(axes)}")
        self.axes = tuple(axes)
        self._select = np.eye(3)[["xyz".index(a) for a in axes]]
        check_gains(name, kp, kd)
        check_weight(name, weight)
        self.kp, self.kd, self.weight = kp, kd, weight
        self.target = None if target is None else np.asarray(target, dtype=float)
        self.velocity = np.zeros(3)
        self.acceleration = np.zeros(3)

    def validate(self, robot: Robot) -> None:
        if self.target is not None and self.target.shape != (3,):
            raise ValueError(f"task {self.name!r}: target must be a 3-vector (m), got shape {self.target.shape}")

    def rows(self, robot: Robot) -> TaskRows:
        if self.target is None:
            self.target = robot.com.copy()
        command = (
            self.acceleration + self.kp * (self.target - robot.com) + self.kd * (self.velocity - robot.com_velocity)
        )
        S = self._select
        return TaskRows(self.name, S @ robot.com_jacobian, S @ robot.com_drift, S @ command)


class PostureTask(Task):
    """Joint posture of a subset of the actuated joints (all by default); ``target`` in rad or m.

    Its rows are the selected rows of the identity (the thesis's posture in the null space, (3.8),
    when it is the lowest level). ``velocity`` and ``acceleration`` (arrays over the task's joints,
    rad/s and rad/s², or None for zero) are the references' feed-forward along a trajectory.
    """

    def __init__(
        self,
        target: dict[str, float] | np.ndarray | None = None,
        joints: Sequence[str] | None = None,
        kp: float = 50.0,
        kd: float = 14.0,
        weight: float = 1.0,
        name: str = "posture",
    ):
        self.name = name
        check_gains(name, kp, kd)
        check_weight(name, weight)
        self.kp, self.kd, self.weight = kp, kd, weight
        self.joints = None if joints is None else tuple(joints)
        self.target = target
        self.velocity: np.ndarray | None = None
        self.acceleration: np.ndarray | None = None
        self._index: np.ndarray | None = None

    def validate(self, robot: Robot) -> None:
        names = self.joints or tuple(robot.actuated_joints)
        unknown = [j for j in names if j not in robot.actuated_joints]
        if unknown:
            raise KeyError(f"task {self.name!r}: unknown joints {unknown}; actuated joints: {robot.actuated_joints}")
        self._index = np.array([robot.actuated_joints.index(j) for j in names])
        self._J = np.zeros((self._index.size, robot.nv))
        self._J[np.arange(self._index.size), robot.n_virtual + self._index] = 1.0
        self._drift = np.zeros(self._index.size)
        if isinstance(self.target, dict):
            missing = [j for j in self.target if j not in names]
            if missing:
                raise KeyError(f"task {self.name!r}: target names joints outside the task: {missing}")
        elif self.target is not None and np.shape(self.target) != (len(names),):
            raise ValueError(f"task {self.name!r}: target must have {len(names)} entries, got {np.shape(self.target)}")

    def rows(self, robot: Robot) -> TaskRows:
        if self._index is None:
            self.validate(robot)
        idx = self._index
        q = robot.q[robot.nq - robot.k :][idx]
        v = robot.v[robot.n_virtual :][idx]
        if self.target is None:
            self.target = q.copy()
        elif isinstance(self.target, dict):
            target = q.copy()
            names = self.joints or tuple(robot.actuated_joints)
            for joint, value in self.target.items():
                target[names.index(joint)] = value
            self.target = target
        velocity = 0.0 if self.velocity is None else np.asarray(self.velocity, dtype=float)
        acceleration = 0.0 if self.acceleration is None else np.asarray(self.acceleration, dtype=float)
        command = acceleration + self.kp * (np.asarray(self.target) - q) + self.kd * (velocity - v)
        return TaskRows(self.name, self._J, self._drift, command)


class AngularMomentumTask(Task):
    """The centroidal angular momentum L (about the CoM, world axes; Orin & Goswami 2008), per
    unit of the robot's mass so that its rows share the CoM task's scale (m²/s² for L̇/m).

    A damping law: L̇* = L̇_ref + K_d (L_ref − L), ``kd`` in 1/s; ``target`` is L_ref (N·m·s,
    default 0) and ``rate`` L̇_ref (N·m). Beside the CoM task it fixes the whole contact wrench
    (the CoM the net force, this task the net moment, hence the CoP), so that no lower level can
    move the centre of pressure to serve itself.
    """

    def __init__(self, kd: float = 10.0, target: np.ndarray | None = None, weight: float = 1.0, name: str = "angular-momentum"):
        self.name = name
        check_gains(name, 0.0, kd)
        check_weight(name, weight)
        self.kd, self.weight = kd, weight
        self.target = np.zeros(3) if target is None else np.asarray(target, dtype=float)
        self.rate = np.zeros(3)

    def validate(self, robot: Robot) -> None:
        if self.target.shape != (3,):
            raise ValueError(f"task {self.name!r}: target must be a 3-vector (N·m·s), got shape {self.target.shape}")

    def rows(self, robot: Robot) -> TaskRows:
        A = robot.centroidal_momentum_map[3:]
        momentum = A @ robot.v
        command = self.rate + self.kd * (self.target - momentum)
        m = robot.mass
        return TaskRows(self.name, A / m, robot.centroidal_momentum_drift[3:] / m, command / m)
