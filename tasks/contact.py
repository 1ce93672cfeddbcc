"""Contacts (Fig. 5.4): point, line and plane contacts with their contact conditions.

A contact lives at a robot frame whose z axis is the contact normal, pointing from the
environment into the robot (a sole frame: z up). Its force f_c follows the thesis's sign (5.2):
the force and moment the robot applies ON the environment, expressed in the contact frame, at
its origin. Pressing on the ground thus gives F_z < 0, and the contact conditions read

* unilateral normal force: f_min ≤ −F_z ≤ f_max;
* friction: |F_t| ≤ μ (−F_z), linearised as a pyramid of ``facets`` faces *inscribed* in the
  cone (inner approximation: every force it allows is inside the true cone);
* line contact (along the frame's y axis, length l_y, 5 rows, M_y free): |M_x| ≤ (−F_z) l_y / 2;
* plane contact (l_x × l_y rectangle, 6 rows): also |M_y| ≤ (−F_z) l_x / 2 (the CoP stays on
  the sole);
* line and plane: yaw moment |M_z| ≤ μ' (−F_z);
* a *grasp* (a hand closed around a rung) holds in every direction: only |F_i| ≤ f_max per
  component, no unilateral or friction condition.

A *rigid* contact is a constraint, J_c q̈ + J̇_c q̇ = ẍ_c* (5.4), and its force is a decision
variable; ẍ_c* = 0 unless the contact has a ``level`` reference: then the contact's tilt (its rx,
ry rows) is driven toward that orientation, ẍ_c* = K_p e − K_d ω on those rows (a foot that lands
on its edge is turned flat instead of being held tilted). A *compliant* contact (stiffness ``k_s`` in N/m, the environment of Ch. 2–4)
does not constrain the motion; its force is measured and enters the dynamics as known.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from tasks.base import rotate_rows

if TYPE_CHECKING:
    from robots import Robot

ROWS = {"point": (0, 1, 2), "line": (0, 1, 2, 3, 5), "plane": (0, 1, 2, 3, 4, 5)}
"""Constrained directions of each contact kind, as indices into (x, y, z, rx, ry, rz)."""


def surface_rotation(normal: np.ndarray, tangent: np.ndarray | None = None) -> np.ndarray:
    """A world rotation for ``Contact(surface=...)``: z the surface's ``normal`` towards the robot,
    x ``tangent`` (default: world z, or world x for a horizontal surface, made orthogonal to it)."""
    z = np.asarray(normal, dtype=float)
    z = z / np.linalg.norm(z)
    if tangent is None:
        tangent = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.asarray(tangent, dtype=float)
    x = x - (x @ z) * z
    x = x / np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


@dataclass
class Contact:
    """A contact of robot frame ``frame`` with the environment (see the module docstring).

    ``size`` = (l_x, l_y) in m for plane contacts, (0, l_y) for line contacts. ``f_min`` and
    ``f_max`` bound the normal force magnitude (N); ``f_max`` may be ramped every tick for smooth
    contact transitions (Ch. 5.3). ``mu`` and ``mu_moment`` (μ', m) are the static friction
    coefficients for forces and yaw moment. ``level`` (3×3 world rotation, or None) is the
    orientation the contact frame should have on its surface, ``level_gains`` (K_p 1/s², K_d
    1/s) how hard its tilt is driven there (see the module docstring). ``rotation`` (3×3) turns the robot frame into the
    contact frame when the frame's z axis is not the contact normal (e.g. a palm frame whose z
    points out of the palm, towards the environment: ``rotation = diag(1, −1, −1)``). ``surface``
    (3×3 world rotation, or None) fixes the contact frame to the environment's instead, its z the
    surface's normal towards the robot, whatever the robot frame's orientation (a ball touching
    a wall touches it along the wall's normal however the ball turns); give one of the two.
    """

    frame: str
    kind: str = "plane"
    mu: float = 0.7
    mu_moment: float = 0.01
    size: tuple[float, float] = (0.0, 0.0)
    f_min: float = 0.0
    f_max: float = 1e4
    facets: int = 4
    stiffness: float | None = None
    name: str = field(default="")
    rotation: np.ndarray | None = None
    grasp: bool = False
    level: np.ndarray | None = None
    level_gains: tuple[float, float] = (100.0, 20.0)
    surface: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.name = self.name or f"contact:{self.frame}"
        self.check()
        if self.rotation is not None and self.surface is not None:
            raise ValueError(f"contact {self.name!r}: give rotation (robot frame) or surface (world), not both")
        for name in ("rotation", "surface"):
            if getattr(self, name) is None:
                continue
            R = np.asarray(getattr(self, name), dtype=float)
            if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
                raise ValueError(f"contact {self.name!r}: {name} must be a 3×3 rotation matrix")
            setattr(self, name, R)

    def check(self) -> None:
        """Check the contact's parameters (run at construction and whenever one has changed,
        however it was set); a bad one raises ``ValueError`` naming it and what is allowed."""
        if self.kind not in ROWS:
            raise ValueError(f"contact {self.name!r}: kind must be one of {sorted(ROWS)}, got {self.kind!r}")
        if not (np.isfinite(self.mu) and self.mu >= 0):
            raise ValueError(f"contact {self.name!r}: friction mu must be finite and ≥ 0, got {self.mu}")
        if not (np.isfinite(self.mu_moment) and self.mu_moment >= 0):
            raise ValueError(f"contact {self.name!r}: mu_moment must be finite and ≥ 0 m, got {self.mu_moment}")
        if not (isinstance(self.facets, (int, np.integer)) and self.facets >= 3):
            raise ValueError(f"contact {self.name!r}: the friction pyramid needs ≥ 3 facets, got {self.facets}")
        lx, ly = self.size
        if not (np.isfinite(lx) and np.isfinite(ly)):
            raise ValueError(f"contact {self.name!r}: size must be finite (m), got {self.size}")
        if self.kind == "plane" and not (lx > 0 and ly > 0):
            raise ValueError(f"contact {self.name!r}: a plane contact needs size (l_x, l_y) > 0 m, got {self.size}")
        if self.kind == "line" and not ly > 0:
            raise ValueError(f"contact {self.name!r}: a line contact needs size (0, l_y) with l_y > 0 m")
        self.set_force_bounds(self.f_min, self.f_max)
        if self.stiffness is not None and not (np.isfinite(self.stiffness) and self.stiffness > 0):
            raise ValueError(f"contact {self.name!r}: stiffness must be > 0 N/m or None (rigid)")

    def set_force_bounds(self, f_min: float, f_max: float) -> None:
        """Bound the normal force magnitude, N (e.g. ramp ``f_max`` to zero to break contact)."""
        if not (np.isfinite(f_min) and np.isfinite(f_max) and 0 <= f_min <= f_max):
            raise ValueError(f"contact {self.name!r}: need 0 ≤ f_min ≤ f_max, got f_min={f_min}, f_max={f_max}")
        self.f_min, self.f_max = float(f_min), float(f_max)

    @property
    def rigid(self) -> bool:
        return self.stiffness is None

    @property
    def dim(self) -> int:
        """Number of constrained directions (3, 5 or 6)."""
        return len(ROWS[self.kind])

    def validate(self, robot: Robot) -> None:
        robot.frame_id(self.frame)

    def orientation(self, robot: Robot) -> np.ndarray:
        """World rotation of the contact frame (its z axis the contact normal)."""
        if self.surface is not None:
            return self.surface
        R = robot.frame_placement(self.frame).rotation
        return R if self.rotation is None else R @ self.rotation

    def _rotation_blocks(self, robot: Robot) -> np.ndarray:
        return rotate_rows(self.orientation(robot), ROWS[self.kind])

    def jacobian(self, robot: Robot) -> np.ndarray:
        """J_c (dim, nv) (5.3): the contact frame's velocity in its own axes, constrained rows."""
        return self._rotation_blocks(robot) @ robot.frame_jacobian(self.frame)

    def drift(self, robot: Robot) -> np.ndarray:
        """J̇_c q̇ (dim,) (5.4), in the contact axes held fixed (the contact is stationary)."""
        return self._rotation_blocks(robot) @ robot.frame_drift(self.frame)

    def motion_rows(self, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
        """(J_c, J̇_c q̇ − ẍ_c*): :meth:`jacobian`, and :meth:`drift` less :meth:`stabilisation`,
        with the contact axes computed once (the rows of (5.3)–(5.4) a controller holds)."""
        blocks = self._rotation_blocks(robot)
        drift = blocks @ robot.frame_drift(self.frame)
        if self.level is not None:
            drift = drift - self.stabilisation(robot)
        return blocks @ robot.frame_jacobian(self.frame), drift

    def stabilisation(self, robot: Robot) -> np.ndarray:
        """ẍ_c* (dim,), contact axes: K_p e − K_d ω on the tilt rows (rx, ry) toward ``level``,
        e the rotation vector from the contact frame to it; zeros without a ``level``."""
        target = np.zeros(self.dim)
        if self.level is None:
            return target
        kp, kd = self.level_gains
        R = self.orientation(robot)
        error = R.T @ pin.log3(np.asarray(self.level) @ R.T)
        omega = R.T @ robot.frame_velocity(self.frame)[3:]
        for row, axis in enumerate(ROWS[self.kind]):
            if axis in (3, 4):
                target[row] = kp * error[axis - 3] - kd * omega[axis - 3]
        return target

    def normal_row(self) -> int:
        """Index of F_z among this contact's force components."""
        return 2

    @property
    def condition_key(self) -> tuple:
        """The parameters the contact conditions depend on (equal keys, equal conditions)."""
        return (self.kind, self.mu, self.mu_moment, self.size, self.f_min, self.f_max, self.facets, self.grasp)

    def inequalities(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Contact conditions as C f_c ≤ d with rows ‖C_i‖ = 1, plus the names of the rows.

        Returns (C (r, dim), d (r,), names (r,)). Rows are normalised so a QP sees them at one
        scale. Computed once per set of parameters (they change when ``f_max`` is ramped).
        """
        key = self.condition_key
        if getattr(self, "_cache_key", None) != key:
            self.check()
            self._cache = self._inequalities()
            self._cache_key = key
        return self._cache

    def _inequalities(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.grasp:
            eye = np.eye(self.dim)
            C = np.vstack([eye, -eye])
            names = [f"grip{sign}{i}" for sign in "+-" for i in range(self.dim)]
            return C, np.full(2 * self.dim, self.f_max), np.array(names)
        fz = np.zeros(self.dim)
        fz[2] = 1.0
        # f_min ≤ −F_z ≤ f_max  ⇔  F_z ≤ −f_min  and  −F_z ≤ f_max
        rows, bounds, names = [fz, -fz], [-self.f_min, self.f_max], ["f_min", "f_max"]
        for i in range(self.facets):
            angle = 2 * np.pi * i / self.facets
            row = np.zeros(self.dim)
            row[0], row[1] = np.cos(angle), np.sin(angle)
            row[2] = self.mu * np.cos(np.pi / self.facets)
            rows.append(row)
            bounds.append(0.0)
            names.append(f"friction{i}")
        lx, ly = self.size
        if self.kind in ("line", "plane"):
            moments = [("cop_x", 3, ly / 2)]
            if self.kind == "plane":
                moments.append(("cop_y", 4, lx / 2))
            moments.append(("yaw", self.dim - 1, self.mu_moment))
            for label, index, arm in moments:
                for sign in (1.0, -1.0):
                    row = np.zeros(self.dim)
                    row[index], row[2] = sign, arm
                    rows.append(row)
                    bounds.append(0.0)
                    names.append(f"{label}{'+' if sign > 0 else '-'}")
        C = np.array(rows)
        norms = np.linalg.norm(C, axis=1)
        return C / norms[:, None], np.array(bounds) / norms, np.array(names)
