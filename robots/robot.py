"""The robot model: a Pinocchio model and data with the per-tick quantities of the thesis.

Floating base and virtual joints (Ch. 5.1, Fig. 5.2). The thesis attaches three prismatic and three
revolute *virtual joints* of zero mass to one physical link so that one model describes every
contact state. Pinocchio's free-flyer joint is exactly that chain collapsed into one joint: its 6
velocity coordinates ``v[0:6]`` are the virtual joints' rates (linear velocity of the base origin
then angular velocity, both in the base frame) and its configuration ``q[0:7]`` is the base position
and orientation quaternion (x, y, z, w). The actuated joints follow, ``k = nv - 6`` of them; for a
fixed-base robot there are no virtual joints and ``k = nv``. The selection matrix ``S`` (5.28–5.30)
maps the full torque vector to the actuated torques, ``Γᵏ = S Γ⁰`` and ``Γ⁰ = Sᵀ Γᵏ``.

``update(q, v)`` computes, once per control tick, everything the layers above read. The
quantities are properties of this object; none of them triggers another Pinocchio pass except the
ones documented as "on demand" (``A_inv`` and per-frame Jacobians/drifts, cached until the next
update).
"""

from __future__ import annotations

import difflib
import math
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from robots.humanoid import HumanoidFrames

WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class JointLimits:
    """Limits of the actuated joints, each an array of length k (actuated order).

    ``q_min``/``q_max`` in rad or m; ``v_max`` in rad/s or m/s; ``tau_max`` in N·m or N
    (symmetric: ``|Γᵏ| ≤ tau_max``).
    """

    q_min: np.ndarray
    q_max: np.ndarray
    v_max: np.ndarray
    tau_max: np.ndarray


QUATERNION_TOLERANCE = 1e-6
"""How far from 1 the norm of a floating base's quaternion may be."""


def checked_vector(name: str, x: np.ndarray, size: int) -> np.ndarray:
    """``x`` as a float vector of length ``size``; a wrong shape or a non-finite entry raises
    ``ValueError`` naming ``name`` (and the offending indices)."""
    x = np.asarray(x, dtype=float)
    if x.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {x.shape}")
    if not np.isfinite(x).all():
        bad = np.flatnonzero(~np.isfinite(x)).tolist()
        raise ValueError(f"{name} has non-finite entries at indices {bad}")
    return x


def qpos_from_pin(q: np.ndarray, floating: bool) -> np.ndarray:
    """MuJoCo ``qpos`` from a Pinocchio configuration of the same MJCF model (the free joint's
    quaternion w x y z where Pinocchio's is x y z w; the joints in the same order)."""
    qpos = np.array(q, dtype=float)
    if floating:
        qpos[3:7] = np.roll(q[3:7], 1)
    return qpos


def q_from_mujoco(qpos: np.ndarray, floating: bool) -> np.ndarray:
    """Pinocchio configuration from a MuJoCo ``qpos``."""
    q = np.array(qpos, dtype=float)
    if floating:
        q[3:7] = np.roll(qpos[3:7], -1)
    return q


class Robot:
    """A Pinocchio model with the thesis's per-tick rigid-body quantities.

    Build it with :func:`robots.load`. ``xml`` is the MJCF text the model was read from; the
    simulator builds its MuJoCo model from the same text. ``frames`` says which frames are a
    humanoid's soles, pelvis, torso, head and hands (None for other robots); ``fixed_joints`` the
    joints of the source description that were fixed (passive or mimic joints of a URDF).
    """

    def __init__(
        self,
        name: str,
        xml: str,
        configurations: dict[str, Callable[[Robot], np.ndarray]] | None = None,
        frames: HumanoidFrames | None = None,
        fixed_joints: Sequence[str] = (),
    ):
        self.name = name
        self.xml = xml
        self.fixed_joints = list(fixed_joints)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{name}.xml"
            path.write_text(xml)
            self.model: pin.Model = pin.buildModelFromMJCF(str(path))
            self.visual_model = pin.buildGeomFromMJCF(self.model, str(path), pin.GeometryType.VISUAL)
            self.collision_model = pin.buildGeomFromMJCF(
                self.model, str(path), pin.GeometryType.COLLISION
            )
        self.floating = self.model.nq > 1 and self.model.joints[1].shortname() == "JointModelFreeFlyer"
        self._neutral = pin.neutral(self.model)
        if self.floating:
            # Pinocchio puts the root body's MJCF pose in the free-flyer's placement; MuJoCo makes it
            # the free joint's qpos0. Move it into the configuration so that both read q the same way.
            root = self.model.jointPlacements[1]
            self._neutral[0:7] = pin.SE3ToXYZQUAT(root)
            self.model.jointPlacements[1] = pin.SE3.Identity()
        self.data: pin.Data = self.model.createData()
        self.n_virtual = 6 if self.floating else 0
        self.nq, self.nv = self.model.nq, self.model.nv
        self.k = self.nv - self.n_virtual
        self.S = np.hstack([np.zeros((self.k, self.n_virtual)), np.eye(self.k)])
        first = 2 if self.floating else 1
        self.actuated_joints: list[str] = list(self.model.names[first:])
        self.limits = self._read_limits()
        self._solvers = dict(configurations or {})
        self._configurations: dict[str, np.ndarray] = {}
        self._frame_ids = self._unique_frame_ids()
        self._lower = np.tril(np.ones((self.nv, self.nv), dtype=bool), -1)
        self._updated = False
        self._jacobians: dict[int, np.ndarray] = {}
        self._drifts: dict[int, np.ndarray] = {}
        self._A_inv: np.ndarray | None = None
        self._centroidal_data = self.model.createData()
        self._centroidal_cache: tuple[np.ndarray, np.ndarray] | None = None
        if frames is not None:
            frames.check(name, self.frame_names, self.actuated_joints)
        self.frames = frames

    def _unique_frame_ids(self) -> dict[str, int]:
        """Frame name → index; a name shared by two frames (say a body and a site) is an error."""
        ids: dict[str, int] = {}
        for i, frame in enumerate(self.model.frames):
            if frame.name in ids and self.model.frames[ids[frame.name]].placement != frame.placement:
                raise ValueError(
                    f"robot {self.name!r}: two frames named {frame.name!r} at different places "
                    "(a body, joint or site share the name); rename one in the description"
                )
            ids.setdefault(frame.name, i)
        return ids

    def _read_limits(self) -> JointLimits:
        """Position and torque limits from Pinocchio; velocity limits from MuJoCo's joint ``user``."""
        mj = mujoco.MjModel.from_xml_string(self.xml)
        iq = slice(self.nq - self.k, self.nq)
        v_max = np.full(self.k, np.inf)
        if mj.nuser_jnt >= 1:
            for i, name in enumerate(self.actuated_joints):
                value = mj.jnt_user[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, name), 0]
                v_max[i] = value if value > 0 else np.inf
        return JointLimits(
            q_min=self.model.lowerPositionLimit[iq].copy(),
            q_max=self.model.upperPositionLimit[iq].copy(),
            v_max=v_max,
            tau_max=self.model.effortLimit[self.n_virtual :].copy(),
        )

    # ---- configurations -------------------------------------------------------------------------

    def neutral(self) -> np.ndarray:
        """The model's reference configuration (MJCF ``qpos0``), Pinocchio layout (nq,)."""
        return self._neutral.copy()

    @property
    def configuration_names(self) -> list[str]:
        """Names of the named initial configurations available for this robot."""
        return sorted(self._solvers)

    def add_configurations(self, solvers: dict[str, Callable[[Robot], np.ndarray]]) -> None:
        """Name more configurations, each given by a function of the robot returning q (nq,)."""
        self._solvers.update(solvers)

    def q_from_joint_values(self, values: dict[str, Sequence[float]]) -> np.ndarray:
        """q (nq,) from joint name → its coordinates (an SRDF ``group_state``: the free joint's as
        x y z qx qy qz qw), the neutral value for joints not named; names the model does not have
        (joints fixed in it) are skipped, wrong sizes are a ``ValueError``."""
        q = self.neutral()
        for name, value in values.items():
            if not self.model.existJointName(name):
                continue
            joint = self.model.joints[self.model.getJointId(name)]
            if len(value) != joint.nq:
                raise ValueError(f"joint {name!r} of {self.name!r} has {joint.nq} coordinates, got {len(value)}")
            q[joint.idx_q : joint.idx_q + joint.nq] = value
        return q

    def configuration(self, name: str) -> np.ndarray:
        """A named initial configuration (nq,), e.g. ``"stand"``; unknown names list the known ones.

        Each is solved by inverse kinematics the first time it is asked for (see
        ``robots.configurations``), then cached.
        """
        if name not in self._solvers:
            raise KeyError(
                f"robot {self.name!r} has no configuration {name!r}; "
                f"available: {self.configuration_names}"
            )
        if name not in self._configurations:
            q = self._solvers[name](self)
            self._configurations[name] = checked_vector(f"configuration {name!r}", q, self.nq)
        return self._configurations[name].copy()

    # ---- the per-tick update --------------------------------------------------------------------

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Compute this tick's rigid-body quantities at state (q, v) in Pinocchio's layout.

        One pass of Pinocchio's ``computeAllTerms`` (kinematics with zero joint acceleration, so
        that frame and CoM accelerations are the drifts J̇q̇; the joint-space inertia ``A``, armature
        included; nonlinear effects ``b + g`` and gravity ``g``; joint Jacobians; the CoM and its
        Jacobian: half the time of one call per quantity), then the frame placements and the CoM's
        drift. Raises ``ValueError`` for a wrong size or a non-finite
        entry, naming the argument.
        """
        q = checked_vector("q", q, self.nq)
        v = checked_vector("v", v, self.nv)
        if self.floating:
            norm = math.sqrt(float(q[3:7] @ q[3:7]))
            if abs(norm - 1.0) > QUATERNION_TOLERANCE:
                raise ValueError(
                    f"q[3:7], the base orientation quaternion (x, y, z, w), must have unit norm "
                    f"(to {QUATERNION_TOLERANCE:g}); got norm {norm:.9g}"
                )
        model, data = self.model, self.data
        pin.computeAllTerms(model, data, q, v)
        pin.updateFramePlacements(model, data)
        pin.centerOfMass(model, data, pin.KinematicLevel.ACCELERATION, True)
        M = data.M  # a view of Pinocchio's matrix: its upper triangle is filled, mirrored here in place
        np.copyto(M, M.T, where=self._lower)
        if not (np.isfinite(data.nle).all() and np.isfinite(data.acom[0]).all()):
            self._updated = False
            raise ValueError(
                f"v gives non-finite Coriolis/centrifugal terms (largest |v| {np.abs(v).max():.3g}); "
                "velocities must be small enough that v² stays finite"
            )
        self.q, self.v = q, v
        self._jacobians.clear()
        self._drifts.clear()
        self._A_inv = None
        self._centroidal_cache = None
        self._updated = True

    def _require_update(self) -> None:
        if not self._updated:
            raise RuntimeError("call Robot.update(q, v) before reading per-tick quantities")

    # ---- joint-space dynamics (5.1) -------------------------------------------------------------

    @property
    def A(self) -> np.ndarray:
        """Joint-space inertia matrix A(q) (5.1), (nv, nv), rotor armature included."""
        self._require_update()
        return self.data.M

    @property
    def nle(self) -> np.ndarray:
        """Nonlinear effects b(q, q̇) + g(q) (5.1), (nv,), N·m or N."""
        self._require_update()
        return self.data.nle

    @property
    def g(self) -> np.ndarray:
        """Gravity torques g(q) (5.1), (nv,), N·m or N."""
        self._require_update()
        return self.data.g

    @property
    def b(self) -> np.ndarray:
        """Coriolis and centrifugal torques b(q, q̇) (5.1), (nv,), N·m or N."""
        return self.nle - self.g

    @property
    def A_inv(self) -> np.ndarray:
        """A(q)⁻¹ by Cholesky, computed on demand and cached until the next ``update``.

        LAPACK's ``dpotrf`` and ``dpotri`` called directly (the inverse's upper triangle,
        mirrored): 18 against 46 µs for scipy's ``cho_factor`` and ``cho_solve`` on the
        humanoid's 37 × 37 A (timeit), the same inverse to 7e-15."""
        self._require_update()
        if self._A_inv is None:
            factor, info = lapack.dpotrf(self.data.M, lower=0, clean=0)
            if info != 0:
                raise ValueError(f"the joint-space inertia A(q) is not positive definite (LAPACK dpotrf info {info})")
            inverse, _ = lapack.dpotri(factor, lower=0)
            np.copyto(inverse, inverse.T, where=self._lower)
            self._A_inv = inverse
        return self._A_inv

    # ---- frames ---------------------------------------------------------------------------------

    @property
    def frame_names(self) -> list[str]:
        """All frame names of the model (bodies, joints, sites)."""
        return list(self._frame_ids)

    def frame_id(self, name: str) -> int:
        """Pinocchio frame index of ``name``; an unknown name raises listing the closest ones."""
        try:
            return self._frame_ids[name]
        except KeyError:
            close = difflib.get_close_matches(name, self._frame_ids, n=5, cutoff=0.3)
            raise KeyError(
                f"robot {self.name!r} has no frame {name!r}; closest: {close}"
                f" ({len(self._frame_ids)} frames in all, see Robot.frame_names)"
            ) from None

    def frame_placement(self, name: str) -> pin.SE3:
        """World placement of frame ``name`` (rotation and position, m)."""
        self._require_update()
        return self.data.oMf[self.frame_id(name)]

    def frame_jacobian(self, name: str) -> np.ndarray:
        """Frame Jacobian (6, nv), world-aligned at the frame origin: rows (linear m/s, angular rad/s)."""
        self._require_update()
        fid = self.frame_id(name)
        if fid not in self._jacobians:
            self._jacobians[fid] = pin.getFrameJacobian(self.model, self.data, fid, WORLD_ALIGNED)
        return self._jacobians[fid]

    def frame_velocity(self, name: str) -> np.ndarray:
        """Frame velocity (6,), world-aligned: (linear m/s, angular rad/s)."""
        self._require_update()
        return pin.getFrameVelocity(self.model, self.data, self.frame_id(name), WORLD_ALIGNED).vector

    def frame_drift(self, name: str) -> np.ndarray:
        """The drift J̇q̇ (6,) of the frame: its classical acceleration at q̈ = 0, world-aligned.

        Linear part in m/s² (the second derivative of the frame origin's position), angular part in
        rad/s², so that ẍ = J q̈ + J̇q̇ (5.4) with ``J = frame_jacobian(name)``.
        """
        self._require_update()
        fid = self.frame_id(name)
        if fid not in self._drifts:
            self._drifts[fid] = pin.getFrameClassicalAcceleration(
                self.model, self.data, fid, WORLD_ALIGNED
            ).vector
        return self._drifts[fid]

    # ---- centre of mass -------------------------------------------------------------------------

    @property
    def mass(self) -> float:
        """Total mass, kg."""
        return float(self.data.mass[0]) if self._updated else float(pin.computeTotalMass(self.model))

    @property
    def com(self) -> np.ndarray:
        """Centre-of-mass position (3,), world, m."""
        self._require_update()
        return self.data.com[0]

    @property
    def com_velocity(self) -> np.ndarray:
        """Centre-of-mass velocity (3,), world, m/s."""
        self._require_update()
        return self.data.vcom[0]

    @property
    def com_jacobian(self) -> np.ndarray:
        """Centre-of-mass Jacobian (3, nv), world."""
        self._require_update()
        return self.data.Jcom

    @property
    def com_drift(self) -> np.ndarray:
        """Centre-of-mass drift J̇_com q̇ (3,), world, m/s²."""
        self._require_update()
        return self.data.acom[0]

    @property
    def centroidal_momentum_map(self) -> np.ndarray:
        """A_g (6, nv): the centroidal momentum h = A_g q̇ (linear N·s, then angular about the CoM
        N·m·s, world axes), on demand, cached until the next ``update``."""
        return self._centroidal()[0]

    @property
    def centroidal_momentum_drift(self) -> np.ndarray:
        """Ȧ_g q̇ (6,): the rate of change of the centroidal momentum at q̈ = 0, N and N·m."""
        return self._centroidal()[1]

    def _centroidal(self) -> tuple[np.ndarray, np.ndarray]:
        self._require_update()
        if self._centroidal_cache is None:
            data = self._centroidal_data  # a Data of its own: the pass must not touch the tick's
            pin.computeCentroidalMapTimeVariation(self.model, data, self.q, self.v)
            self._centroidal_cache = (data.Ag.copy(), data.dAg @ self.v)
        return self._centroidal_cache

    # ---- torques --------------------------------------------------------------------------------

    def full_torque(self, tau_actuated: np.ndarray) -> np.ndarray:
        """Γ⁰ = Sᵀ Γᵏ (5.29): zero at the virtual joints, (nv,)."""
        return self.S.T @ checked_vector("tau_actuated", tau_actuated, self.k)

    def __repr__(self) -> str:
        base = "floating base (6 virtual joints)" if self.floating else "fixed base"
        return f"Robot({self.name!r}, {base}, {self.k} actuated joints, {self.mass:.1f} kg)"
