"""The PUMA560 force-control rig of Park 2006, Ch. 2.4, in MuJoCo (helper of :mod:`wbc.experiments.force_steps`).

A rig is the probe tip pressing on a compliant environment (the programmable DELTA spring or the
table), the vertical (contact-normal) force driven by a force law (the Active Observer or the PI
baseline), the other five tip directions held by a motion task on the same stack level (the
selection of (2.10)), at 500 Hz.

The loop, tick ``k`` at ``t_k = k h``
-------------------------------------
1. ``(q, v)`` from the simulation (the encoders; current).
2. The force. ``force_sensor="jr3"`` (default, as the thesis): the JR3 wrist reading
   (``Simulation.force_torque``, Gaussian noise ``force_noise_std`` N per axis), compensated for
   the weight of everything below the sensor (flange + probe: the subtree mass of body ``flange``,
   0.3 kg; sign convention as measured in ``robots/descriptions/puma560.xml``,
   ``F_on_env = ft_force + m g``), rotated into the contact frame. ``"contact"``: the simulated
   contact force itself plus the same noise. Either way the normal component is what the force
   law reads (``f = −F_z``, pressing positive) and the whole vector enters the dynamics as the
   known contact force (the ``f̂_c`` of (2.8)). MuJoCo evaluates sensors and contact forces at the
   *start* of a step, so after ``sim.step`` they describe the state one simulation step earlier:
   the measurement lags by ``timestep`` (1 ms; checked by re-running ``mj_forward`` on the stepped
   state).
3. The law's command ``u`` (the ``u`` of (2.24), m/s²) plus the velocity damping of (2.19),
   ``f* = u − k_d ϑ``, ``ϑ`` the tip velocity along the pressing direction from the encoders
   (:class:`tasks.force.DampedForceLaw`, fed ``ϑ`` by the force task). The PI law also gets ``ϑ`` for its own damping gain.
4. The controller's torque, applied by the simulation ``sim_dead_time`` later and held for ``h``.

What the force law's plant is
-----------------------------
* Dead time of the force path ``T_d = sim_dead_time + timestep`` (:attr:`LoopConfig.dead_time`:
  5 + 1 = 6 ms = 3 samples, the thesis's "3 sampling periods", Ch. 4.4.1). The zero-order hold is
  not an extra dead time: the exact ZOH discretisation (2.35)-(2.37) of the design models it.
* Damping ``k_d`` = the commanded ``velocity_damping`` + the joints' viscous friction
  (uncompensated on purpose) seen along the normal, ``(J A⁻¹ B J⁻¹)_nn`` = 1.77 1/s at
  ``probe_above`` (:func:`joint_damping_along_normal`); :func:`loop_damping` is their sum and is
  the AOB design's ``damping``.
* Three things the plant (2.24) of the design leaves out, all in the thesis's loop too, all in
  :func:`simulated_loop_matrix` (the exact sampled model of this loop, for comparison with
  :func:`wbc.analysis.sensitivity.closed_loop_matrix`): the damping command goes through the
  command dead time (the ``e^{−s T_d}`` on ``k_d`` of (2.21), which (2.23) drops); the
  contact-force compensation of (2.8) uses the measured (old) force, so ``(f − f̂_c)/m_n`` with
  ``m_n = 1/(J A⁻¹ Jᵀ)_nn`` (10.6 kg) acts on the tip; and the JR3 sits 0.3 kg of tool away from
  the contact, so it reads ``f + m_tool ϑ̇`` (``k_s − m_tool ω²`` instead of ``k_s``).
  MuJoCo's own integrator (forces at the start of a step, semi-implicit Euler) is modelled too
  (``integrator="mujoco"``): it acts about half a step earlier than the exact solution.

Measured (nominal 1,000 N/m, the experiments' AOB design, R = 0.6 N² constant, no Coulomb
friction, undamped spring): the analysis's critical ratio is 7.73; the exact model of this loop
gives 7.95 with the force measured at the contact (the delayed damping lowers it, the
compensation and the integrator raise it) and 10.76 through the JR3 (the tool's inertia
attenuates the measured force near the 15 Hz critical mode). The simulation goes unstable between
8.4 and 8.6 (contact) and 11 and 12 (JR3); with the joints' Coulomb friction on, stiction damps
the mode and the contact loop stays stable up to 10.5 and loses contact at 12. Identified
(pseudo-random ``u``, 7,000 N/m, no friction), the simulated plant matches the exact model within
1 % in gain below 10 Hz, 4 % at 15 Hz and 10 % at 20 Hz.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

import mujoco
import numpy as np
import scipy.linalg
import scipy.optimize

import robots
from robots import Robot
from tasks.aob import AOBController, AOBDesign
from tasks.contact import Contact
from tasks.force import ContactForceTask, DampedForceLaw, DampedOutput
from tasks.motion import FrameTask
from tasks.noise_estimator import NoiseVarianceEstimator
from tasks.pid_force import PIDForceController, PIDForceDesign
from tasks.stack import Stack
from wbc.controller import BACKENDS, Controller
from wbc.sim import SensorNoise, Simulation
from wbc.sim.scenes import DELTA_STIFFNESS_RANGE, SceneObject, delta_spring, table

__all__ = [
    "CONTACT_ROTATION",
    "FORCE_SENSORS",
    "DampedForceLaw",
    "ForceLoopTiming",
    "DampedOutput",
    "LoopConfig",
    "PumaForceRig",
    "Trace",
    "joint_damping_along_normal",
    "loop_damping",
    "normal_mass",
    "puma",
    "simulated_critical_ratio",
    "simulated_loop_matrix",
    "tool_mass",
]

CONTACT_ROTATION = np.diag([1.0, -1.0, -1.0])
"""Probe frame (z out of the probe, towards the surface) → contact frame (z out of the surface)."""

FORCE_SENSORS = ("jr3", "contact")
"""Where the force is measured: the JR3 wrist sensor (weight-compensated) or the contact itself."""

JOINT_VISCOUS_DAMPING = np.array([5.801822, 9.496869, 3.980426, 0.4116452, 0.4272830, 0.2158233])
"""The PUMA's joint viscous friction B G² [N m s/rad] (``damping`` in robots/descriptions/puma560.xml)."""


@dataclass(frozen=True)
class ForceLoopTiming:
    """The timing of a simulated force loop on the PUMA (this module's and the experiments' of Ch. 3
    and 4): control period ``sample_time`` h, MuJoCo ``timestep`` and command ``sim_dead_time`` [s];
    and the run's controller ``backend`` and sensor-noise ``seed``."""

    sample_time: float = 0.002
    timestep: float = 0.001
    sim_dead_time: float = 0.005
    backend: str = "hqp"
    seed: int = 0

    @property
    def measurement_delay(self) -> float:
        """Lag of MuJoCo's sensor and contact data after ``mj_step`` [s]: one step."""
        return self.timestep

    @property
    def dead_time(self) -> float:
        """``T_d`` of the force path [s]: command dead time + measurement lag."""
        return self.sim_dead_time + self.measurement_delay

    def check_backend(self) -> None:
        """``backend`` one of the controller's (``wbc.controller.BACKENDS``), else ``ValueError``."""
        if self.backend not in BACKENDS:
            raise ValueError(f"backend = {self.backend!r} is invalid: use {' or '.join(map(repr, BACKENDS))}")

    def check_numbers(self, positive: tuple[str, ...] = ()) -> None:
        """Every float field finite and ≥ 0, the periods and the fields named in ``positive`` > 0;
        a bad one raises ``ValueError`` naming it."""
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{f.name} = {value!r} is invalid: must be finite and >= 0")
        for name in ("sample_time", "timestep", *positive):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)!r} is invalid: must be > 0")


@dataclass(frozen=True)
class LoopConfig(ForceLoopTiming):
    """Parameters of the simulated force loop (see the module docstring).

    Attributes:
        sample_time: control period ``h`` [s] (thesis: 500 Hz).
        timestep: MuJoCo step [s]; also the lag of its sensor readings.
        sim_dead_time: command delay of the simulation [s], a multiple of ``timestep``.
        velocity_damping: ``k_d`` of (2.19) applied in the command [1/s].
        force_noise_std: force-sensor noise, each axis [N] (JR3 torque noise: 1 % of it, N m).
        joint_friction: the PUMA's Coulomb friction (``frictionloss``) on.
        environment_damping: damping of the environment [N s/m]; None: the scene's default
            (DELTA 10, table 100 N s/m).
        motion_kp, motion_kd: PD gains of the five motion-controlled tip directions [1/s², 1/s].
        noise_estimation: the AOB's ``R_k`` estimated online (Ch. 4.3) instead of constant.
        force_sensor: ``"jr3"`` or ``"contact"`` (:data:`FORCE_SENSORS`).
        backend: the controller's back-end (``"hqp"`` or ``"analytic"``).
        seed: the sensor-noise seed.
    """

    velocity_damping: float = 60.0
    force_noise_std: float = 0.77
    joint_friction: bool = True
    environment_damping: float | None = None
    motion_kp: float = 900.0
    motion_kd: float = 60.0
    noise_estimation: bool = True
    force_sensor: str = "jr3"

    def __post_init__(self) -> None:
        if self.force_sensor not in FORCE_SENSORS:
            raise ValueError(f"force_sensor = {self.force_sensor!r} is invalid: use one of {FORCE_SENSORS}")
        self.check_backend()
        for name in ("sample_time", "timestep"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} is invalid: must be finite and > 0 s")
        for name in ("sim_dead_time", "velocity_damping", "force_noise_std", "motion_kp", "motion_kd"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0):
                raise ValueError(f"{name} = {value!r} is invalid: must be finite and >= 0")
        damping = self.environment_damping
        if damping is not None and not (isinstance(damping, int | float) and np.isfinite(damping) and damping >= 0):
            raise ValueError(f"environment_damping = {damping!r} is invalid: must be None or finite and >= 0 N s/m")


@functools.lru_cache(maxsize=1)
def puma() -> tuple[Robot, np.ndarray]:
    """The PUMA560 with the probe and its ``probe_above`` configuration (loaded once, shared)."""
    robot = robots.load("puma560", tool="probe")
    return robot, robot.configuration("probe_above")


def _contact(stiffness: float) -> Contact:
    return Contact("probe_tip", "point", stiffness=stiffness, rotation=CONTACT_ROTATION)


def _contact_jacobian(robot: Robot, q: np.ndarray) -> np.ndarray:
    """The probe tip's 6-D Jacobian in the contact frame's axes at ``q`` (robot updated at rest)."""
    robot.update(q, np.zeros(robot.nv))
    R = _contact(1.0).orientation(robot)
    J = robot.frame_jacobian("probe_tip").copy()
    J[:3] = R.T @ J[:3]
    J[3:] = R.T @ J[3:]
    return J


def joint_damping_along_normal(robot: Robot, q: np.ndarray) -> float:
    """The joints' viscous friction seen along the contact normal, ``(J A⁻¹ B J⁻¹)_nn`` [1/s].

    With the other five tip directions motion-controlled, a tip velocity ``ϑ`` along the normal
    costs the acceleration ``(J A⁻¹ B J⁻¹)_nn ϑ`` through the (uncompensated) joint damping ``B``.
    """
    J = _contact_jacobian(robot, q)
    return float((J @ robot.A_inv @ np.diag(JOINT_VISCOUS_DAMPING) @ np.linalg.inv(J))[2, 2])


def normal_mass(robot: Robot, q: np.ndarray) -> float:
    """``m_n = 1/(J A⁻¹ Jᵀ)_nn`` [kg]: a force error along the normal accelerates the tip by ``Δf/m_n``."""
    J = _contact_jacobian(robot, q)
    return float(1.0 / (J @ robot.A_inv @ J.T)[2, 2])


@functools.lru_cache(maxsize=1)
def tool_mass() -> float:
    """Mass below the JR3's measuring frame: the subtree of body ``flange`` [kg] (0.3 with the probe)."""
    robot, _ = puma()
    model = mujoco.MjModel.from_xml_string(robot.xml)
    return float(model.body_subtreemass[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "flange")])


def loop_damping(config: LoopConfig) -> float:
    """The damping ``k_d`` of the plant (2.24) the force sees [1/s]: commanded + the joints' viscous."""
    robot, q0 = puma()
    return config.velocity_damping + joint_damping_along_normal(robot, q0)


@dataclass
class Trace:
    """One sample per control tick.

    ``t`` [s]; ``desired``, ``measured`` (what the law read), ``contact`` (the simulated contact's
    normal force, noise-free; like every MuJoCo reading it is the state 1 ms before ``t``) [N,
    pressing positive]; ``command`` (``f*`` along the pressing direction, m/s²); ``active`` (the
    AOB's active state, m/s²; NaN for the PI law); ``noise_variance`` (the AOB's ``R_k``, N²;
    NaN for the PI law); ``tip_error`` (largest x/y position error of the tip, m); ``warnings``
    (ticks on which the controller warned).
    """

    t: np.ndarray
    desired: np.ndarray
    measured: np.ndarray
    contact: np.ndarray
    command: np.ndarray
    active: np.ndarray
    noise_variance: np.ndarray
    tip_error: np.ndarray
    warnings: int = 0


@dataclass
class PumaForceRig:
    """The PUMA pressing on one environment with one force law (see the module docstring).

    Attributes:
        environment: ``"delta"`` (1,000–10,000 N/m) or ``"table"``.
        stiffness: the environment's true stiffness [N/m].
        law: ``"aob"`` or ``"pid"``.
        design_stiffness: the stiffness the law is designed for [N/m].
        config: the loop parameters.
        f0: initial force [N]: the environment's top is placed ``f0/stiffness`` above the probe
            tip of ``probe_above`` (same x, y), so the run starts at rest pressing with ``f0``.
        aob_parameters: :class:`~tasks.aob.AOBDesign` arguments (``bandwidth``, Q, R, P0, ...).
        pid_parameters: :class:`~tasks.pid_force.PIDForceDesign` arguments (``integral_zero``, ...).
    """

    environment: str
    stiffness: float
    law: str
    design_stiffness: float
    config: LoopConfig = field(default_factory=LoopConfig)
    f0: float = 5.0
    aob_parameters: dict = field(default_factory=dict)
    pid_parameters: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.environment not in ("delta", "table"):
            raise ValueError(f"environment = {self.environment!r} is invalid: use 'delta' or 'table'")
        if self.environment == "delta":
            lo, hi = DELTA_STIFFNESS_RANGE
            if not (np.isfinite(self.stiffness) and lo <= self.stiffness <= hi):
                raise ValueError(
                    f"stiffness = {self.stiffness!r} N/m is invalid: the DELTA is programmable in [{lo:g}, {hi:g}] N/m"
                )
        elif not (np.isfinite(self.stiffness) and self.stiffness > 0):
            raise ValueError(f"stiffness = {self.stiffness!r} N/m is invalid: must be finite and > 0")
        if self.law not in ("aob", "pid"):
            raise ValueError(f"law = {self.law!r} is invalid: use 'aob' or 'pid'")
        if not (np.isfinite(self.design_stiffness) and self.design_stiffness > 0):
            raise ValueError(f"design_stiffness = {self.design_stiffness!r} N/m is invalid: must be finite and > 0")
        if not (np.isfinite(self.f0) and self.f0 > 0):
            raise ValueError(f"f0 = {self.f0!r} N is invalid: the run starts pressing, > 0")

    # ---- designs --------------------------------------------------------------------------------

    def aob_design(self) -> AOBDesign:
        """The AOB design for ``design_stiffness`` in this loop (its ``h``, ``T_d`` and ``k_d``)."""
        params: dict[str, Any] = {
            "bandwidth": 20.0,
            "process_noise": 1e-3,
            "measurement_noise": 0.6,
            "initial_covariance": 1e-3,
        }
        params.update(self.aob_parameters)
        if "time_constant" in self.aob_parameters or "poles" in self.aob_parameters:
            params.pop("bandwidth", None)
        return AOBDesign(
            stiffness=self.design_stiffness,
            sample_time=self.config.sample_time,
            dead_time=self.config.dead_time,
            damping=loop_damping(self.config),
            **params,
        )

    def pid_design(self) -> PIDForceDesign:
        """The PI + damping design for ``design_stiffness`` (same ``h`` and plant damping as the AOB)."""
        params: dict[str, Any] = {"bandwidth": 20.0}
        params.update(self.pid_parameters)
        return PIDForceDesign(
            stiffness=self.design_stiffness,
            sample_time=self.config.sample_time,
            plant_damping=loop_damping(self.config),
            **params,
        )

    def make_law(self) -> AOBController | PIDForceController:
        """A fresh controller of the chosen law, at rest at ``f0``."""
        if self.law == "aob":
            design = self.aob_design()
            noise = NoiseVarianceEstimator(design.sample_time) if self.config.noise_estimation else None
            return AOBController(design, noise_model=noise, f0=self.f0)
        return PIDForceController(self.pid_design(), f0=self.f0)

    # ---- the run --------------------------------------------------------------------------------

    def scene_object(self) -> SceneObject:
        """The environment, its top ``f0/stiffness`` above the probe tip at ``probe_above``."""
        robot, q0 = puma()
        robot.update(q0, np.zeros(robot.nv))
        tip = robot.frame_placement("probe_tip").translation
        top = float(tip[2]) + self.f0 / self.stiffness
        xy = (float(tip[0]), float(tip[1]))
        damping = self.config.environment_damping
        if self.environment == "delta":
            if damping is None:
                return delta_spring(xy, top, self.stiffness)
            return delta_spring(xy, top, self.stiffness, damping)
        obj = table(xy, top, self.stiffness)
        if damping is None:
            return obj
        return SceneObject(
            obj.name, obj.kind, obj.size, obj.pos, obj.quat, obj.rgba, obj.stiffness, float(damping), obj.friction
        )

    def run(self, desired: Callable[[float], float], duration: float, law: Any = None) -> Trace:
        """Simulate ``duration`` s with the desired force ``desired(t)`` [N, pressing positive].

        ``law`` replaces the force law (anything with ``step(f_desired, f_measured)`` returning an
        object with ``command``, m/s²); default :meth:`make_law`.
        """
        if not (np.isfinite(duration) and duration > 0):
            raise ValueError(f"duration = {duration!r} s is invalid: must be finite and > 0")
        cfg = self.config
        robot, q0 = puma()
        obj = self.scene_object()
        contact = _contact(self.design_stiffness)
        damped = DampedForceLaw(self.make_law() if law is None else law, cfg.velocity_damping)
        force = ContactForceTask(contact, damped, desired=self.f0)
        motion = FrameTask(
            "probe_tip", axes=("x", "y", "rx", "ry", "rz"), kp=cfg.motion_kp, kd=cfg.motion_kd, name="motion"
        )
        controller = Controller(robot, Stack(force + motion, contacts=[contact]), backend=cfg.backend)
        jr3 = cfg.force_sensor == "jr3"
        sim = Simulation(
            robot,
            (obj,),
            q0=q0,
            timestep=cfg.timestep,
            control_period=cfg.sample_time,
            dead_time=cfg.sim_dead_time,
            joint_friction=cfg.joint_friction,
            sensor_noise=SensorNoise(cfg.force_noise_std, 0.01 * cfg.force_noise_std) if jr3 else None,
            seed=cfg.seed,
        )
        rng = np.random.default_rng(cfg.seed)
        weight = tool_mass() * np.asarray(sim.model.opt.gravity, dtype=float)
        n = round(duration / cfg.sample_time)
        rec = {key: np.full(n, np.nan) for key in ("t", "fd", "fm", "fc", "u", "p", "r", "tip")}
        warnings = 0
        for i in range(n):
            t = sim.t
            q, v = sim.state()
            robot.update(q, v)
            points = [c for c in sim.contacts() if c.other == obj.name]
            rotation = contact.orientation(robot)
            if jr3:
                f_site, _ = sim.force_torque()
                on_env = rotation.T @ (robot.frame_placement("ft_sensor").rotation @ f_site + weight)
            else:
                on_robot = sum((c.force_world for c in points), np.zeros(3))
                on_env = rotation.T @ -on_robot + rng.normal(0.0, cfg.force_noise_std, 3)
            force.desired = float(desired(t))
            command = controller.tick(q, v, t, sensed={contact.name: on_env})
            warnings += bool(command.warning)
            out = force.output
            rec["t"][i], rec["fd"][i], rec["fm"][i] = t, force.desired, -on_env[2]
            rec["fc"][i] = sum(c.force_contact[0] for c in points)
            rec["u"][i] = out.command
            rec["p"][i] = getattr(out.law, "active_state", np.nan)
            rec["r"][i] = getattr(out.law, "noise_variance", np.nan)
            rec["tip"][i] = float(np.max(np.abs(motion.error(robot)[:2])))
            sim.step(command.tau)
        return Trace(rec["t"], rec["fd"], rec["fm"], rec["fc"], rec["u"], rec["p"], rec["r"], rec["tip"], warnings)


# ---- the exact sampled model of this loop ---------------------------------------------------------


def simulated_loop_matrix(
    design: AOBDesign,
    actual_stiffness: float,
    config: LoopConfig,
    sensor: str | None = None,
    environment_damping: float = 0.0,
    compensation: bool = True,
    integrator: str = "mujoco",
) -> np.ndarray:
    """The closed loop AOB + simulated plant, exactly sampled (linear, no friction, no noise).

    The same loop as :func:`wbc.analysis.sensitivity.closed_loop_matrix` (steady-state Kalman
    gain, ``u = −L x̂``), but the plant is the one this module simulates, on the simulation's
    1 ms grid: ``ϑ̇ = a − k_j ϑ − (f − f̂_c)/m_n`` with ``f = k_a x + b ϑ`` the environment force,
    ``a = u − k_d ϑ`` and ``f̂_c`` (the measured force) computed at ``t_k``, applied
    ``sim_dead_time`` later and held for ``h``; the force measured ``timestep`` before ``t_k``,
    through the JR3 (``f + m_tool ϑ̇``) or at the contact (``f``). ``k_j``, ``m_n``, ``m_tool``
    from the PUMA at ``probe_above``. ``compensation=False`` drops ``f − f̂_c`` (a perfect
    compensation). With ``velocity_damping = 0``, no compensation, contact sensing and a design of
    ``damping = k_j``, ``dead_time = config.dead_time`` its eigenvalues are those of
    ``closed_loop_matrix`` (plus zeros): the measurement lag and the command delay add up.

    Returns the transition matrix of the state ``[x(t_k), ϑ(t_k), x, ϑ at t_k − j·timestep
    (j = 1..lag), queued (a, f̂_c) pairs, x̂_k]``.
    """
    sensor = config.force_sensor if sensor is None else sensor
    if sensor not in FORCE_SENSORS:
        raise ValueError(f"sensor = {sensor!r} is invalid: use one of {FORCE_SENSORS}")
    robot, q0 = puma()
    kj = joint_damping_along_normal(robot, q0)
    m_n = normal_mass(robot, q0)
    m_tool = tool_mass() if sensor == "jr3" else 0.0
    dt = config.timestep
    per_tick = round(config.sample_time / dt)
    delay = round(config.sim_dead_time / dt)
    lag = round(config.measurement_delay / dt)
    k, b, kd = float(actual_stiffness), float(environment_damping), config.velocity_damping
    # continuous plant z = [x, ϑ], inputs w = [a, f̂_c]
    coupling = 1.0 / m_n if compensation else 0.0
    A = np.array([[0.0, 1.0], [-k * coupling, -kj - b * coupling]])
    B = np.array([[0.0, 0.0], [1.0, coupling]])
    if integrator == "exact":
        M = np.zeros((4, 4))
        M[:2, :2], M[:2, 2:] = A, B
        E = scipy.linalg.expm(M * dt)
        F, G = E[:2, :2], E[:2, 2:]
    elif integrator == "mujoco":
        # MuJoCo's step: forces at the start of the step, the joints' damping implicit
        # (implicitfast), then v⁺ = v + dt ϑ̇, x⁺ = x + dt v⁺ (semi-implicit Euler)
        explicit = A.copy()
        explicit[1, 1] += kj
        row_v = (np.eye(2)[1] + dt * explicit[1]) / (1.0 + dt * kj)
        G_v = dt * B[1] / (1.0 + dt * kj)
        F = np.vstack([np.eye(2)[0] + dt * row_v, row_v])
        G = np.vstack([dt * G_v, G_v])
    else:
        raise ValueError(f"integrator = {integrator!r} is invalid: use 'mujoco' or 'exact'")
    queued = int(np.ceil((delay + per_tick) / per_tick))
    n_obs = design.model.phi.shape[0]
    n_plant = 2 + 2 * lag + 2 * queued
    eye = np.eye(n_plant + n_obs)
    z = eye[0:2]
    history = [eye[2 + 2 * j : 4 + 2 * j] for j in range(lag)]  # z(t_k − (j+1) dt)
    queue = [eye[2 + 2 * lag + 2 * j : 4 + 2 * lag + 2 * j] for j in range(queued)]  # w_{k−1−j}
    x_prev = eye[n_plant:]

    # the measurement, taken lag·dt before t_k (fine step per_tick − lag of tick k − 1)
    zm = history[lag - 1] if lag else z
    y = k * zm[0:1] + b * zm[1:2]
    if m_tool:
        w_m = _acting(per_tick - lag, delay, per_tick, queue) if lag else _acting(0, delay, per_tick, [None, *queue])
        y = y + m_tool * (A[1:2] @ zm + B[1:2] @ w_m)
    L, K = design.feedback_gain, design.steady_state_gain
    phi, gamma, c = design.model.phi, design.model.gamma, design.model.c
    x_hat = (np.eye(n_obs) - K @ c) @ (phi @ x_prev + gamma @ (-L @ x_prev)) + K @ y
    u = -L @ x_hat
    w_k = np.vstack([u - kd * z[1:2], y])
    commands = [w_k, *queue]
    states = [z]
    for step in range(per_tick):
        z = F @ z + G @ _acting(step, delay, per_tick, commands)
        states.append(z)
    new_history = [states[per_tick - 1 - j] for j in range(lag)]
    return np.vstack([z, *new_history, *commands[:queued], x_hat])


def _acting(step: int, delay: int, per_tick: int, commands: list) -> np.ndarray:
    """The input on fine step ``step`` of a tick whose commands, newest first, are ``commands``.

    ``commands[j]`` (computed ``j`` ticks before) acts on the fine steps
    ``[delay − j·per_tick, delay − j·per_tick + per_tick)`` of the tick.
    """
    for j, w in enumerate(commands):
        if delay - j * per_tick <= step < delay - j * per_tick + per_tick:
            if w is None:
                break
            return w
    raise ValueError("the command queue does not cover this dead time")


def simulated_critical_ratio(
    design: AOBDesign,
    config: LoopConfig,
    sensor: str | None = None,
    environment_damping: float = 0.0,
    compensation: bool = True,
    integrator: str = "mujoco",
    ratio_max: float = 100.0,
    samples: int = 200,
) -> float:
    """Smallest ``k_a/k_n > 1`` at which :func:`simulated_loop_matrix` leaves the unit disc (inf if none)."""

    def excess(log_ratio: float) -> float:
        k_a = np.exp(log_ratio) * design.stiffness
        m = simulated_loop_matrix(design, k_a, config, sensor, environment_damping, compensation, integrator)
        return float(np.max(np.abs(np.linalg.eigvals(m)))) - 1.0

    grid = np.linspace(0.0, np.log(ratio_max), samples)
    for lo, hi in itertools.pairwise(grid):
        if excess(lo) >= 0.0:
            return float(np.exp(lo))
        if excess(hi) >= 0.0:
            return float(np.exp(scipy.optimize.brentq(excess, lo, hi, xtol=1e-10)))
    return float("inf")
