"""MuJoCo simulation of a robot in a scene, in Pinocchio's conventions.

The MuJoCo model is built from the robot's own MJCF text (the file Pinocchio read) plus the scene
geoms. ``step(tau)`` takes the actuated torques Γᵏ (N·m or N, the robot's actuated order) and
advances one *control period* (default: one simulation step), holding the torque over its
simulation steps (zero-order hold). Torques beyond a joint's limit are clipped by the motor's
``ctrlrange``, as a real amplifier saturates.

Compliant contacts. For a scene object of stiffness k (N/m) and damping b (N·s/m), each
(object geom, robot collision geom) pair is an explicit MuJoCo contact pair with
``solimp = (d, d, 0.001, 0.5, 2)``, d = 0.01, and
``solref = (−k (1 − d) Â c(μ), −b (1 − d) Â c(μ))`` with Â the sum of the two bodies'
``body_invweight0`` (the diagonal approximation MuJoCo scales the reference by, ``diagexact``
off) and c(μ) = μ²(1 + μ²)/2 for the object's friction μ: on MuJoCo's pyramidal friction cone
the unscaled pair is 2/(μ²(1 + μ²)) times as stiff (measured: 6.4× at μ = 0.5, 20.4× at 0.3;
exact at μ = 1). A frictionless object (μ = 0) makes frictionless pairs (condim 1, c = 1). The
normal force is then k·(penetration) + b·(penetration rate) (``test_contact_stiffness``). The
object's own geom takes part in no other contact.

Dead-time. ``dead_time`` (s, a multiple of the simulation step) delays every command, the
thesis's T_d (2.18, 2.29); before the first command the delay line is filled with it.

Forces reported by this module are those the environment exerts ON the robot (the thesis's f_c,
(5.2), is the opposite: the force on the environment). Contacts and sensor readings after
``step`` are those MuJoCo computed at the start of its last simulation step, i.e. one simulation
step (1 ms) older than ``state()`` — as a real sensor's sample is older than the next state. The
force experiments count this step in the loop's dead-time.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from robots import Robot, checked_vector
from wbc.sim import conversions
from wbc.sim.scenes import Scene, SceneObject

GRASP_SOLREF = (0.005, 1.0)
"""Time constant (s) and damping ratio of a closed grasp (MuJoCo's default, 0.02 s, is 16 times
softer)."""
PENETRATION_CHECK = 1e-3
"""Depth (m) from which a contact of the initial state counts as a penetration (start-up check)."""
IMPEDANCE = 0.01
"""The constant solver impedance d of compliant contacts (see the module docstring)."""


@dataclass(frozen=True)
class ContactPoint:
    """One contact of a robot body with the environment (or another robot body).

    ``frame`` (3×3) has the contact normal as its first row, pointing from the environment into
    ``body``, then two tangents. ``force_contact`` is the force on ``body`` in that frame (normal,
    t1, t2; N); ``force_world`` the same in the world. ``penetration`` (m) is positive when the
    geoms overlap.
    """

    body: str
    other: str
    position: np.ndarray
    frame: np.ndarray
    force_contact: np.ndarray
    force_world: np.ndarray
    penetration: float


@dataclass(frozen=True)
class SensorNoise:
    """Gaussian white noise added to force/torque sensor readings: standard deviations (N, N·m)."""

    force_std: float = 0.0
    torque_std: float = 0.0

    def __post_init__(self) -> None:
        if not (self.force_std >= 0 and self.torque_std >= 0):
            raise ValueError(f"sensor noise standard deviations must be ≥ 0, got {self}")


@dataclass(frozen=True)
class Push:
    """An external wrench on a body's centre of mass, world frame (N, N·m), over [start, end) s."""

    body: str
    force: np.ndarray
    torque: np.ndarray
    start: float
    end: float


class Simulation:
    """A robot in a scene, simulated by MuJoCo, read and driven in Pinocchio's conventions.

    ``noslip_iterations`` > 0 runs MuJoCo's noslip post-solver each step: its soft friction
    otherwise lets a loaded contact creep under any tangential force, which a dry high-friction
    floor does not (measured, 10 s of quiet standing under the HQP: the soles crept 3.1 mm and the
    posture 0.036 rad without it, 0.1 mm and 0.0035 rad with 10 iterations; a step costs ~2.5×).
    It also redistributes the forces of compliant contacts, so the force experiments keep it off.

    ``grasps`` names robot sites that can grasp the scene (a hand closing on a rung): each gets a
    ball joint (MuJoCo's ``connect``) to a mocap body of the world, off until :meth:`grasp`
    closes it where the site then is. It holds the site's position, not its orientation: a hand
    on a rung turns about its grip, as the point grasp of ``tasks.contact`` assumes;
    ``grasp_torque`` makes it a weld that holds the orientation too (a power grasp, the 6-D grasp
    contact). A grasping site's body does not collide with the scene: the grasp carries its
    forces (a palm's collision with the rung it holds fought the ball joint with 0.1–1.2 kN).
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene = (),
        *,
        timestep: float = 1e-3,
        control_period: float | None = None,
        dead_time: float = 0.0,
        joint_friction: bool = True,
        sensor_noise: SensorNoise | None = None,
        seed: int = 0,
        q0: np.ndarray | None = None,
        v0: np.ndarray | None = None,
        noslip_iterations: int = 0,
        grasps: Sequence[str] = (),
        grasp_torque: bool = False,
    ):
        if not (np.isfinite(timestep) and timestep > 0):
            raise ValueError(f"timestep must be a positive number of seconds, got {timestep}")
        control_period = timestep if control_period is None else control_period
        self.substeps = _multiple_of(control_period, timestep, "control_period", minimum=1)
        delay = _multiple_of(dead_time, timestep, "dead_time", minimum=0)
        self.robot = robot
        self.scene = tuple(scene)
        self.timestep, self.control_period, self.dead_time = timestep, control_period, dead_time
        self.joint_friction = joint_friction
        if not (isinstance(noslip_iterations, int) and noslip_iterations >= 0):
            raise ValueError(f"noslip_iterations must be an integer ≥ 0, got {noslip_iterations!r}")
        self.noslip_iterations = noslip_iterations
        self.sensor_noise = sensor_noise or SensorNoise()
        self.grasps = tuple(grasps)
        self.grasp_torque = bool(grasp_torque)
        self._rng = np.random.default_rng(seed)
        self.model = self._build_model()
        self.data = mujoco.MjData(self.model)
        self._actuator_of = self._actuator_map()
        self._delay: deque[np.ndarray] = deque(maxlen=delay + 1)
        self._pushes: list[Push] = []
        self._body_names = [self.model.body(i).name for i in range(self.model.nbody)]
        self.reset(robot.neutral() if q0 is None else q0, v0)

    # ---- model building -------------------------------------------------------------------------

    def _build_model(self) -> mujoco.MjModel:
        spec = mujoco.MjSpec.from_string(self.robot.xml)
        spec.option.timestep = self.timestep
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.noslip_iterations = self.noslip_iterations
        if not self.joint_friction:
            for joint in spec.joints:
                joint.frictionloss = 0.0
        for i, geom in enumerate(spec.geoms):
            if not geom.name:
                geom.name = f"{geom.parent.name}_geom{i}"
        robot_geoms = [g for g in spec.geoms if (g.contype or g.conaffinity) and _moves(g.parent)]
        self._compliant: list[tuple[SceneObject, str, str]] = []
        for obj in self.scene:
            geom = spec.worldbody.add_geom(
                name=obj.name,
                type=getattr(mujoco.mjtGeom, f"mjGEOM_{obj.kind.upper()}"),
                size=list(obj.size) + [0.0] * (3 - len(obj.size)),
                pos=list(obj.pos),
                quat=list(obj.quat),
                rgba=list(obj.rgba),
                friction=[obj.friction, 0.005, 0.0001],
            )
            if obj.stiffness is not None:
                geom.contype = geom.conaffinity = 0
                for robot_geom in robot_geoms:
                    spec.add_pair(
                        geomname1=obj.name,
                        geomname2=robot_geom.name,
                        condim=3 if obj.friction > 0 else 1,
                        friction=[obj.friction, obj.friction, 0.005, 0.0001, 0.0001],
                        solimp=[IMPEDANCE, IMPEDANCE, 0.001, 0.5, 2.0],
                    )
                    self._compliant.append((obj, obj.name, robot_geom.name))
        sites = {site.name: site for site in spec.sites}
        for name in self.grasps:
            if name not in sites:
                raise ValueError(f"grasps: {name!r} is not a site of {self.robot.name!r}; sites: {sorted(sites)}")
            spec.add_exclude(bodyname1=sites[name].parent.name, bodyname2="world")
            holder = spec.worldbody.add_body(name=f"grasp:{name}", mocap=True)
            holder.add_site(name=f"grasp:{name}")
            spec.add_equality(
                name=f"grasp:{name}", type=mujoco.mjtEq.mjEQ_WELD if self.grasp_torque else mujoco.mjtEq.mjEQ_CONNECT,
                objtype=mujoco.mjtObj.mjOBJ_SITE,
                name1=name, name2=f"grasp:{name}", active=False, solref=list(GRASP_SOLREF),
            )
        model = spec.compile()
        self._set_compliant_solref(model)
        return model

    def _set_compliant_solref(self, model: mujoco.MjModel) -> None:
        # the compiler orders pairs its own way: find each one by its two geoms
        index = {(int(g1), int(g2)): i for i, (g1, g2) in enumerate(zip(model.pair_geom1, model.pair_geom2))}
        for obj, geom1, geom2 in self._compliant:
            g1 = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom1)
            g2 = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom2)
            diag = model.body_invweight0[model.geom_bodyid[g1], 0] + model.body_invweight0[model.geom_bodyid[g2], 0]
            scale = (1.0 - IMPEDANCE) * diag * _pyramid_factor(obj.friction)
            model.pair_solref[index[g1, g2]] = (-obj.stiffness * scale, -obj.damping * scale)

    def _actuator_map(self) -> np.ndarray:
        """Index of the motor driving each actuated joint (the robot's actuated order)."""
        index = np.empty(self.robot.k, dtype=int)
        for i, joint in enumerate(self.robot.actuated_joints):
            jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, joint)
            motors = np.flatnonzero(
                (self.model.actuator_trnid[:, 0] == jid)
                & (self.model.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT)
            )
            if motors.size != 1:
                raise ValueError(
                    f"joint {joint!r} needs exactly one motor in the MJCF, found {motors.size}: every joint but "
                    "the floating base is torque-controlled (a passive joint is not supported; give it a <motor>)"
                )
            a = motors[0]
            plain = (
                self.model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
                and self.model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE
                and self.model.actuator_dyntype[a] == mujoco.mjtDyn.mjDYN_NONE
                and self.model.actuator_gainprm[a, 0] == 1.0
                and self.model.actuator_gear[a, 0] == 1.0
            )
            if not plain:
                raise ValueError(
                    f"actuator {self.model.actuator(a).name!r} of joint {joint!r} is not a torque motor (a position or "
                    "velocity servo, a filtered or geared actuator): the controller commands joint torques, so it "
                    f'needs <motor joint="{joint}"/> (gear 1, no bias, no dynamics)'
                )
            index[i] = a
        return index

    # ---- state ----------------------------------------------------------------------------------

    @property
    def t(self) -> float:
        """Simulated time, s."""
        return float(self.data.time)

    def reset(self, q: np.ndarray, v: np.ndarray | None = None, tau: np.ndarray | None = None) -> None:
        """Set the state (Pinocchio layout), time to 0, clear pushes and the command delay line.

        ``tau`` (k,), N·m: the torque acting before the first command has come through the dead
        time (and in the sensor readings of the initial state, which MuJoCo computes from the
        torque applied); default: the first command, and zero in the initial readings.
        """
        q = checked_vector("q", q, self.robot.nq)
        v = np.zeros(self.robot.nv) if v is None else checked_vector("v", v, self.robot.nv)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = conversions.qpos_from_pin(q, self.robot.floating)
        self.data.qvel[:] = conversions.qvel_from_pin(q, v, self.robot.floating)
        self._delay.clear()
        self._pushes.clear()
        if tau is not None:
            tau = checked_vector("tau", tau, self.robot.k)
            self._delay.extend([tau] * self._delay.maxlen)
            self.data.ctrl[self._actuator_of] = tau
        mujoco.mj_forward(self.model, self.data)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) in Pinocchio's layout and conventions."""
        q = conversions.q_from_mujoco(self.data.qpos, self.robot.floating)
        return q, conversions.v_from_mujoco(q, self.data.qvel, self.robot.floating)

    # ---- stepping -------------------------------------------------------------------------------

    def step(self, tau: np.ndarray) -> None:
        """Apply actuated torques Γᵏ (k,) for one control period.

        A wrong size or a non-finite entry raises ``ValueError`` before anything changes.
        """
        tau = checked_vector("tau", tau, self.robot.k)
        if not self._delay:
            self._delay.extend([tau] * self._delay.maxlen)
        for _ in range(self.substeps):
            self._delay.append(tau)
            self.data.ctrl[self._actuator_of] = self._delay[0]
            self._apply_pushes()
            mujoco.mj_step(self.model, self.data)

    def push(self, body: str, force: np.ndarray, duration: float, torque: np.ndarray | None = None) -> None:
        """Push ``body`` with a world-frame ``force`` (N) and ``torque`` (N·m) for ``duration`` s from now."""
        if body not in self._body_names:
            raise KeyError(f"no body {body!r}; bodies: {self._body_names}")
        force = np.asarray(force, dtype=float)
        torque = np.zeros(3) if torque is None else np.asarray(torque, dtype=float)
        if force.shape != (3,) or torque.shape != (3,) or not np.all(np.isfinite([*force, *torque])):
            raise ValueError("push force and torque must be finite 3-vectors (N, N·m)")
        if not duration > 0:
            raise ValueError(f"push duration must be > 0 s, got {duration}")
        self._pushes.append(Push(body, force, torque, self.t, self.t + duration))

    def _apply_pushes(self) -> None:
        self.data.xfrc_applied[:] = 0.0
        for p in self._pushes:
            if p.start <= self.t < p.end:
                self.data.xfrc_applied[self._body_names.index(p.body)] += np.concatenate([p.force, p.torque])

    # ---- contacts and sensors -------------------------------------------------------------------

    def contacts(self) -> list[ContactPoint]:
        """The active contacts involving a robot body, with the forces on the robot body.

        A contact between two robot bodies is reported once for each of them.
        """
        points = []
        f6 = np.zeros(6)
        flip = np.diag([-1.0, 1.0, -1.0])
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            mujoco.mj_contactForce(self.model, self.data, i, f6)
            frame2 = c.frame.reshape(3, 3).copy()
            force2 = f6[:3].copy()
            sides = (
                (self.model.geom_bodyid[c.geom2], c.geom1, frame2, force2),
                (self.model.geom_bodyid[c.geom1], c.geom2, flip @ frame2, -flip @ force2),
            )
            for body, other_geom, frame, force in sides:
                if body == 0:
                    continue
                other_body = self.model.geom_bodyid[other_geom]
                points.append(
                    ContactPoint(
                        body=self._body_names[body],
                        other=self._body_names[other_body] if other_body else self.model.geom(other_geom).name,
                        position=c.pos.copy(),
                        frame=frame,
                        force_contact=force,
                        force_world=frame.T @ force,
                        penetration=-float(c.dist),
                    )
                )
        return points

    def _grasp(self, site: str) -> int:
        """The equality of ``site``'s grasp; a site that cannot grasp is a ``ValueError``."""
        if site not in self.grasps:
            raise ValueError(f"{site!r} cannot grasp; the simulation's grasps are {list(self.grasps)}")
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_EQUALITY, f"grasp:{site}")

    def grasp(self, site: str, hold: bool) -> None:
        """Close (``hold``) the grasp of ``site`` where the site is now, or open it."""
        eq = self._grasp(site)
        if hold:
            i = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, site)
            mocap = self.model.body_mocapid[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, f"grasp:{site}")]
            self.data.mocap_pos[mocap] = self.data.site_xpos[i]
            mujoco.mju_mat2Quat(self.data.mocap_quat[mocap], self.data.site_xmat[i])
        self.data.eq_active[eq] = hold

    def holding(self, site: str) -> bool:
        """Whether the grasp of ``site`` is closed."""
        return bool(self.data.eq_active[self._grasp(site)])

    def grasp_force(self, site: str) -> np.ndarray:
        """The force (3,) the closed grasp of ``site`` exerts on the robot, world frame (N; zeros
        when open), from the ball joint's constraint forces."""
        eq = self._grasp(site)
        if not self.data.eq_active[eq]:
            return np.zeros(3)
        rows = np.flatnonzero((self.data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (self.data.efc_id == eq))
        return self.data.efc_force[rows[:3]].copy() if rows.size in (3, 6) else np.zeros(3)

    def penetrations(self, depth: float = PENETRATION_CHECK) -> list[str]:
        """The contacts of the present state deeper than ``depth`` m, each as "body–other: d mm"
        (robot with robot or with the scene): the start-up check of a configuration that was
        solved without the collision geometry (an empty list when it is clear)."""
        deepest: dict[tuple[str, str], float] = {}
        for p in self.contacts():
            pair = tuple(sorted((p.body, p.other)))
            deepest[pair] = max(deepest.get(pair, 0.0), p.penetration)
        return [f"{a}–{b}: {1e3 * d:.1f} mm" for (a, b), d in deepest.items() if d > depth]

    def body_wrench(self, body: str, point: np.ndarray | None = None) -> np.ndarray:
        """Total contact wrench on ``body`` (6,): world force (N), torque about ``point`` (N·m).

        ``point`` defaults to the body frame's origin.
        """
        if body not in self._body_names:
            raise KeyError(f"no body {body!r}; bodies: {self._body_names}")
        point = self.data.xpos[self._body_names.index(body)] if point is None else np.asarray(point)
        wrench = np.zeros(6)
        for c in self.contacts():
            if c.body == body:
                wrench[:3] += c.force_world
                wrench[3:] += np.cross(c.position - point, c.force_world)
        return wrench

    def sensor(self, name: str) -> np.ndarray:
        """Raw MuJoCo sensor reading ``name`` (noise-free)."""
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        if sid < 0:
            names = [self.model.sensor(i).name for i in range(self.model.nsensor)]
            raise KeyError(f"no sensor {name!r}; sensors: {names}")
        adr, dim = self.model.sensor_adr[sid], self.model.sensor_dim[sid]
        return self.data.sensordata[adr : adr + dim].copy()

    def force_torque(self, prefix: str = "ft") -> tuple[np.ndarray, np.ndarray]:
        """Force/torque sensor reading (N, N·m) in the sensor site's frame, with the noise model."""
        force = self.sensor(f"{prefix}_force") + self._rng.normal(0.0, self.sensor_noise.force_std, 3)
        torque = self.sensor(f"{prefix}_torque") + self._rng.normal(0.0, self.sensor_noise.torque_std, 3)
        return force, torque


def _moves(body: mujoco.MjsBody) -> bool:
    """Whether a body of the spec has a joint between it and the world."""
    while body.name != "world":
        if body.joints:
            return True
        body = body.parent
    return False


def _multiple_of(value: float, step: float, name: str, minimum: int) -> int:
    """``value / step`` as an integer ≥ ``minimum``; raise if it is not one."""
    if not np.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be a finite number of seconds ≥ 0, got {value}")
    n = int(round(value / step))
    if n < minimum or abs(n * step - value) > 1e-9 * max(1.0, value):
        raise ValueError(
            f"{name} = {value} s must be a multiple (≥ {minimum}) of the simulation step {step} s"
        )
    return n


def _pyramid_factor(mu: float) -> float:
    """c(μ) of the module docstring: the solref scale that makes a pair on the pyramidal cone of
    friction μ as stiff as asked (1 for a frictionless pair)."""
    return mu * mu * (1.0 + mu * mu) / 2.0 if mu > 0 else 1.0
