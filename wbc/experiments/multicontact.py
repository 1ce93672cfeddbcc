"""Experiment: multi-link multi-contact force control on the PUMA560 (Park 2006, Ch. 4.4).

The PUMA carries the two-bar tool (Fig. 4.2). Its contacts are compliant point contacts, each
force driven by its own Active Observer through :class:`tasks.contact_space.ContactSpaceForceTask`
(the contact space of (4.1)–(4.5) on top), motion in its null space on the level below, the
whole stack on either back-end. Three cases (``CASES``):

* ``ee2`` (Figs. 4.5–4.8): the table bar's tip on a horizontal table, the board bar's tip on a
  vertical board, both 6,000 N/m; square steps 10 ↔ 15 N on both contacts, first holding the
  wrist point still, then while it follows a sine along the table and the board (world y); the
  wrist point's y and the tool's orientation are the motion tasks.
* ``links3-static`` (Figs. 4.9–4.11): a third contact, the forearm (link 3) against a rigid
  frame (its force measured on the environment's side and projected on the link's normal, as
  the thesis's second JR3), 6,000 / 6,000 / 3,000 N/m for link 3 / table / board; a step
  10 → 15 → 10 N on one contact at a time while the others hold 10 N; motion: the link-3 point
  held along the link, joints 4 and 6 held (the 2 remaining DOF).
* ``links3-moving`` (Figs. 4.12–4.14): steps 5 ↔ 15 N on all three while joint 4 (the wrist's
  first joint) turns back and forth, so that all three contacts slide.

The loop (as :mod:`wbc.experiments.puma_force`): 500 Hz control, 1 ms MuJoCo steps, 5 ms command
dead time and the sensors' 1 ms lag (``T_d`` = 3 samples: the AOB has 6 states), joint Coulomb
friction on and uncompensated, the viscous joint damping compensated, the velocity damping of
(2.19) ``k_d`` = 60 1/s on each contact (the AOB's design damping). AOB: time constant 0.02 s,
``Q = P_0 = 1e-3 I``, ``R_k`` estimated online from the last 50 samples (Ch. 4.3) or, with
``noise_estimation=False``, the static 0.6 N² throughout. Motion: ``k_p = 900``, ``k_d = 60``
(critically damped, ω_n = 30 rad/s). Sensor noise: :class:`wbc.sim.sliding_noise.SlidingNoise`,
0.6 N² at rest rising to 100 N² when the contact slides (Fig. 4.8).

Differences from the thesis
---------------------------
* Each contact's force is measured at the contact (the simulated contact force plus the noise),
  not resolved from the wrist JR3's wrench; the noise is the model above, not a sensor's.
* The square waves of the contacts are staggered (``ee2``: the board's by a quarter period;
  ``links3-moving``: by a sixth) so that each contact's step happens while the others hold and
  the disturbance it causes on them can be measured; the thesis stepped them together.
* The environments are linear springs at their pre-estimated stiffness (the thesis's table
  stiffens to > 50,000 N/m at high force), friction coefficient 0.3, damping 20 N·s/m.
"""

from __future__ import annotations

import functools
import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

import robots  # noqa: E402
from robots import Robot  # noqa: E402
from robots.configurations import TWOBAR_SPHERE_RADIUS  # noqa: E402
from tasks.aob import AOBController, AOBDesign  # noqa: E402
from tasks.contact import Contact, surface_rotation  # noqa: E402
from tasks.contact_space import ContactSpace, ContactSpaceForceTask, LinkContacts  # noqa: E402
from tasks.force import DampedForceLaw  # noqa: E402
from tasks.motion import FrameTask, PostureTask  # noqa: E402
from tasks.noise_estimator import NoiseVarianceEstimator  # noqa: E402
from tasks.stack import Stack  # noqa: E402
from wbc.analysis.sensitivity import save_figure_atomic  # noqa: E402
from wbc.controller import Controller  # noqa: E402
from wbc.experiments.force_steps import _json, step_metrics  # noqa: E402
from wbc.experiments.puma_force import ForceLoopTiming  # noqa: E402
from wbc.sim import SceneObject, Simulation  # noqa: E402
from wbc.sim.scenes import block, vertical_board  # noqa: E402
from wbc.sim.sliding_noise import SlidingNoise  # noqa: E402

__all__ = [
    "CASES",
    "DESIGNED_SETTLING_S",
    "ContactSpec",
    "MultiContactConfig",
    "MultiContactRig",
    "Trace",
    "contact_metrics",
    "run",
]

DESIGNED_SETTLING_S = 0.23
"""The settling time the thesis designed its force loops for (Ch. 4.4.2), s."""

FOREARM_RADIUS = 0.035
"""Radius of link 3's forearm capsule (m), ``robots/descriptions/puma560.xml``."""

FRAME_RADIUS = 0.015
"""Radius of the frame's bar the forearm presses on (m)."""

CONTACT_LOST_N = 0.05
"""A contact whose simulated force falls below this (N) has lost contact."""

STABILITY_OSCILLATION_N = 2.0
"""A run is unstable if a hold's residual oscillation (detrended std of the force over its last
40 %, :func:`~wbc.experiments.force_steps.step_metrics`) exceeds this (N), or a contact is lost."""

SLIDE_WINDOW_S = 0.1
"""A contact's sliding speed, which sets its sensor noise, is its net displacement along the surface
over the last ``SLIDE_WINDOW_S`` s divided by that time: sliding, not vibration, makes friction noise."""

COUPLING_WINDOW_S = 0.3
"""Window after one contact's step in which the others' deviation is its cross-coupling, s."""

COUPLING_BASELINE_S = 0.1
"""Window before the step in which the others' deviation is their baseline, s."""

SETTLING_BAND = 0.10
"""Band of the settling time reported per contact, a fraction of the step (10 %; the thesis gives none)."""


@dataclass(frozen=True)
class ContactSpec:
    """One contact of the experiments: its name, the robot site (a point of the link), the
    surface's rotation (z from the environment into the robot), the robot geom's radius at the
    site (m), the control point of its link, and its stiffness in each case (N/m)."""

    name: str
    site: str
    surface: np.ndarray
    radius: float
    control_frame: str


CONTACTS = {
    "link3": ContactSpec("link3", "link3_contact", surface_rotation((0, -1, 0), (1, 0, 0)), FOREARM_RADIUS, "link3_contact"),
    "table": ContactSpec("table", "bar_table_centre", np.eye(3), TWOBAR_SPHERE_RADIUS, "wrist_center"),
    "board": ContactSpec("board", "bar_board_centre", surface_rotation((-1, 0, 0), (0, 0, 1)), TWOBAR_SPHERE_RADIUS, "wrist_center"),
}


@dataclass(frozen=True)
class CaseSpec:
    """A case: figures, contacts with their stiffness (N/m), force profile, motion and duration."""

    figures: str
    description: str
    stiffness: dict[str, float]
    desired: Callable[[str, float], float]
    steps: Callable[[str], list[tuple[float, float, float]]]
    motion: str
    motion_start: float | None
    duration: float
    hold: float


def _square(low: float, high: float, settle: float, hold: float, offset: float, t: float) -> float:
    """``low`` until ``settle + offset``, then ``high`` and ``low`` alternately for ``hold`` s each."""
    if t < settle + offset:
        return low
    return high if int((t - settle - offset) // hold) % 2 == 0 else low


def _square_steps(low: float, high: float, settle: float, hold: float, offset: float, end: float) -> list:
    steps, start, rising = [], settle + offset, True
    while start + hold <= end + 1e-9:
        steps.append((start, low, high) if rising else (start, high, low))
        start, rising = start + hold, not rising
    return steps


SETTLE = 0.5
EE2_HOLD, EE2_MOTION = 1.0, 4.5
EE2_OFFSET = {"table": 0.0, "board": 0.5}
LINKS3_ORDER = ("link3", "table", "board")
LINKS3_HOLD = 1.0
MOVING_HOLD, MOVING_OFFSET = 1.0, {"link3": 0.0, "table": 1 / 3, "board": 2 / 3}


def _links3_static_desired(name: str, t: float) -> float:
    i = LINKS3_ORDER.index(name)
    start = SETTLE + 2 * LINKS3_HOLD * i
    return 15.0 if start <= t < start + LINKS3_HOLD else 10.0


CASES = {
    "ee2": CaseSpec(
        figures="4.5-4.8",
        description="two contacts at the end-effector (table, board): steps 10 <-> 15 N, still then moving along y",
        stiffness={"table": 6000.0, "board": 6000.0},
        desired=lambda name, t: _square(10.0, 15.0, SETTLE, EE2_HOLD, EE2_OFFSET[name], t),
        steps=lambda name: _square_steps(10.0, 15.0, SETTLE, EE2_HOLD, EE2_OFFSET[name], 8.5),
        motion="wrist",
        motion_start=EE2_MOTION,
        duration=8.5,
        hold=EE2_HOLD,
    ),
    "links3-static": CaseSpec(
        figures="4.9-4.11",
        description="three contacts over two links (link 3, table, board): a 10 -> 15 -> 10 N step on one at a time",
        stiffness={"link3": 6000.0, "table": 6000.0, "board": 3000.0},
        desired=_links3_static_desired,
        steps=lambda name: [
            (SETTLE + 2 * LINKS3_HOLD * LINKS3_ORDER.index(name), 10.0, 15.0),
            (SETTLE + 2 * LINKS3_HOLD * LINKS3_ORDER.index(name) + LINKS3_HOLD, 15.0, 10.0),
        ],
        motion="links3",
        motion_start=None,
        duration=SETTLE + 2 * LINKS3_HOLD * len(LINKS3_ORDER),
        hold=LINKS3_HOLD,
    ),
    "links3-moving": CaseSpec(
        figures="4.12-4.14",
        description="three contacts over two links: steps 5 <-> 15 N while joint 4 turns and the contacts slide",
        stiffness={"link3": 6000.0, "table": 6000.0, "board": 3000.0},
        desired=lambda name, t: _square(5.0, 15.0, SETTLE, MOVING_HOLD, MOVING_OFFSET[name], t),
        steps=lambda name: _square_steps(5.0, 15.0, SETTLE, MOVING_HOLD, MOVING_OFFSET[name], 6.5),
        motion="links3",
        motion_start=SETTLE,
        duration=6.5,
        hold=MOVING_HOLD,
    ),
}


@dataclass(frozen=True)
class MultiContactConfig(ForceLoopTiming):
    """Parameters of the loop and the designs (see the module docstring).

    Attributes:
        sample_time, timestep, sim_dead_time: control period, MuJoCo step, command delay [s]
            (:class:`~wbc.experiments.puma_force.ForceLoopTiming`).
        velocity_damping: ``k_d`` of (2.19) on each contact [1/s].
        time_constant: the AOB's designed closed-loop time constant [s].
        process_noise, initial_covariance: the AOB's ``Q`` and ``P_0`` (times I).
        static_variance: ``R`` [N²] the AOB starts from, and keeps without noise estimation.
        noise_estimation: ``R_k`` online from the last ``noise_window`` samples (Ch. 4.3).
        noise: the sensor's speed-dependent noise.
        motion_kp, motion_kd: the motion tasks' PD gains [1/s², 1/s].
        wrist_amplitude, wrist_period: ``ee2``'s sine of the wrist point along y [m, s].
        joint4_amplitude, joint4_period: ``links3-moving``'s sine of joint 4 [rad, s].
        friction: the environments' Coulomb coefficient; environment_damping [N s/m].
        joint_friction: the PUMA's Coulomb joint friction on.
        backend: ``"hqp"`` or ``"analytic"``.
        seed: the noise's seed.
    """

    velocity_damping: float = 60.0
    time_constant: float = 0.02
    process_noise: float = 1e-3
    initial_covariance: float = 1e-3
    static_variance: float = 0.6
    noise_estimation: bool = True
    noise_window: int = 50
    noise: SlidingNoise = field(default_factory=SlidingNoise)
    motion_kp: float = 900.0
    motion_kd: float = 60.0
    wrist_amplitude: float = 0.05
    wrist_period: float = 4.0
    joint4_amplitude: float = 0.15
    joint4_period: float = 4.0
    friction: float = 0.3
    environment_damping: float = 20.0
    joint_friction: bool = True
    compensate: str = "estimate"

    def __post_init__(self) -> None:
        self.check_backend()
        self.check_numbers(positive=("time_constant", "wrist_period", "joint4_period"))


@functools.lru_cache(maxsize=1)
def twobar_puma() -> tuple[Robot, np.ndarray]:
    """The PUMA560 with the two-bar tool at ``twobar_contact`` (loaded once, shared)."""
    robot = robots.load("puma560", tool="twobar")
    return robot, robot.configuration("twobar_contact")


@dataclass
class Trace:
    """One sample per control tick; per-contact arrays in dicts keyed by contact name.

    ``t`` [s]; ``desired``, ``measured`` (what the AOB read, noisy), ``contact`` (the simulated
    normal force, noise-free), ``estimate`` (the AOB's force estimate) [N, pressing positive];
    ``variance`` (the AOB's ``R_k``, N²); ``slide`` (the contact point's speed along the surface,
    m/s, see ``SLIDE_WINDOW_S``); ``touching`` (the surfaces overlap: in contact); ``motion`` (the motion coordinate: the wrist's y, m, or joint 4, rad) and its reference;
    ``warnings`` (ticks on which the controller warned); ``tau_max`` (largest |torque|, N·m).
    """

    t: np.ndarray
    desired: dict[str, np.ndarray]
    measured: dict[str, np.ndarray]
    contact: dict[str, np.ndarray]
    estimate: dict[str, np.ndarray]
    variance: dict[str, np.ndarray]
    slide: dict[str, np.ndarray]
    touching: dict[str, np.ndarray]
    motion: np.ndarray
    motion_reference: np.ndarray
    warnings: int = 0
    tau_max: float = 0.0


class MultiContactRig:
    """One case's scene, stack and simulation (see the module docstring)."""

    def __init__(self, case: str, config: MultiContactConfig | None = None, f0: float | None = None):
        if case not in CASES:
            raise ValueError(f"case = {case!r} is invalid: use one of {sorted(CASES)}")
        self.case, self.spec = case, CASES[case]
        self.config = config or MultiContactConfig()
        self.names = [n for n in CONTACTS if n in self.spec.stiffness]
        self.f0 = {n: self.spec.desired(n, 0.0) for n in self.names} if f0 is None else dict.fromkeys(self.names, f0)
        self.robot, self.q0 = twobar_puma()
        self.contacts = {
            n: Contact(
                CONTACTS[n].site, "point", stiffness=self.spec.stiffness[n], surface=CONTACTS[n].surface, name=n
            )
            for n in self.names
        }

    # ---- the pieces -----------------------------------------------------------------------------

    def aob_design(self, name: str) -> AOBDesign:
        """The AOB of contact ``name``: its stiffness, the loop's ``h``, ``T_d`` and ``k_d``."""
        cfg = self.config
        return AOBDesign(
            stiffness=self.spec.stiffness[name],
            sample_time=cfg.sample_time,
            dead_time=cfg.dead_time,
            damping=cfg.velocity_damping,
            time_constant=cfg.time_constant,
            process_noise=cfg.process_noise,
            measurement_noise=cfg.static_variance,
            initial_covariance=cfg.initial_covariance,
        )

    def force_task(self) -> ContactSpaceForceTask:
        """The contact space of the case's links and one damped AOB per contact."""
        links: dict[str, list[Contact]] = {}
        for n in self.names:
            links.setdefault(CONTACTS[n].control_frame, []).append(self.contacts[n])
        space = ContactSpace([LinkContacts(frame, tuple(cs)) for frame, cs in links.items()])
        cfg = self.config
        laws = {}
        for n in self.names:
            noise = (
                NoiseVarianceEstimator(cfg.sample_time, window=cfg.noise_window, initial_variance=cfg.static_variance)
                if cfg.noise_estimation
                else None
            )
            laws[n] = DampedForceLaw(AOBController(self.aob_design(n), noise_model=noise, f0=self.f0[n]), cfg.velocity_damping)
        return ContactSpaceForceTask(space, laws, desired=self.f0, compensate=self.config.compensate)

    def motion_tasks(self) -> tuple[Any, ...]:
        """The motion level's tasks: the wrist point's y and the tool's orientation (``ee2``), or
        the link-3 point along the link and joints 4 and 6 (``links3-*``)."""
        cfg = self.config
        if self.spec.motion == "wrist":
            return (FrameTask("wrist_center", axes=("y", "rx", "ry", "rz"), kp=cfg.motion_kp, kd=cfg.motion_kd, name="wrist"),)
        along = FrameTask("link3_contact", axes=("z",), expressed_in="local", kp=cfg.motion_kp, kd=cfg.motion_kd, name="link3-along")
        wrist = PostureTask(joints=("joint4", "joint6"), kp=cfg.motion_kp, kd=cfg.motion_kd, name="wrist-joints")
        return along, wrist

    def scene(self) -> tuple[SceneObject, ...]:
        """The environments, each pressed ``f0/k`` deep by its contact at the start configuration."""
        robot, cfg = self.robot, self.config
        robot.update(self.q0, np.zeros(robot.nv))
        objects = []
        for n in self.names:
            spec, k = CONTACTS[n], self.spec.stiffness[n]
            centre = robot.frame_placement(spec.site).translation
            depth = self.f0[n] / k
            face = centre - spec.surface[:, 2] * (spec.radius - depth)
            if n == "table":
                obj = block("table", (face[0], face[1]), face[2], (0.15, 0.25, 0.02), k, rgba=(0.55, 0.4, 0.25, 1))
            elif n == "board":
                obj = vertical_board(face[0], face[1], (face[2] - 0.25, face[2] + 0.15), k)
                obj = replace(obj, size=(obj.size[0], 0.25, obj.size[2]))
            else:
                obj = self._frame_bar(face, k)
            objects.append(replace(obj, damping=cfg.environment_damping, friction=cfg.friction))
        return tuple(objects)

    def _frame_bar(self, face: np.ndarray, k: float) -> SceneObject:
        """The rigid frame's bar: a capsule across the forearm (along the direction the forearm
        slides when joint 4 turns), touching it at the link-3 contact point."""
        axis_forearm = self.robot.frame_placement("link3_contact").rotation[:, 2]
        normal = CONTACTS["link3"].surface[:, 2]
        across = np.cross(normal, axis_forearm)
        centre = face - normal * FRAME_RADIUS
        x, y, z, w = Rotation.align_vectors([across], [[0.0, 0.0, 1.0]])[0].as_quat()
        return SceneObject(
            "frame", "capsule", (FRAME_RADIUS, 0.1), tuple(centre), (w, x, y, z), rgba=(0.75, 0.75, 0.8, 1), stiffness=k
        )

    def holding_torque(self, space: ContactSpace) -> np.ndarray:
        """Γ₀ = g + J_cᵀ f₀ (4.6) at rest at the start: the arm held pressing with ``f0`` (N·m),
        the torque before the first command (robot updated at ``q0``, at rest)."""
        Jc, _ = space.jacobian(self.robot)
        f0 = np.array([self.f0[c.name] for c in space.contacts])
        return self.robot.g + Jc.T @ f0

    # ---- the run --------------------------------------------------------------------------------

    def motion_reference(self, t: float) -> tuple[float, float, float]:
        """The motion coordinate's offset from its start, velocity and acceleration at ``t``."""
        cfg, start = self.config, self.spec.motion_start
        if start is None or t < start:
            return 0.0, 0.0, 0.0
        amplitude, period = (
            (cfg.wrist_amplitude, cfg.wrist_period) if self.spec.motion == "wrist" else (cfg.joint4_amplitude, cfg.joint4_period)
        )
        w = 2 * np.pi / period
        s = w * (t - start)
        return amplitude * np.sin(s), amplitude * w * np.cos(s), -amplitude * w * w * np.sin(s)

    def run(self, duration: float | None = None, progress: Callable[[str], None] | None = None) -> Trace:
        """Simulate ``duration`` s (default: the case's) and record every tick."""
        duration = self.spec.duration if duration is None else duration
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration = {duration!r} s is invalid: must be finite and > 0")
        cfg, robot = self.config, self.robot
        objects = self.scene()
        force = self.force_task()
        motion = self.motion_tasks()
        level = motion[0] if len(motion) == 1 else motion[0] + motion[1]
        stack = Stack(force / level, contacts=list(self.contacts.values()))
        controller = Controller(robot, stack, backend=cfg.backend, joint_damping=True)
        sim = Simulation(
            robot,
            objects,
            q0=self.q0,
            timestep=cfg.timestep,
            control_period=cfg.sample_time,
            dead_time=cfg.sim_dead_time,
            joint_friction=cfg.joint_friction,
            seed=cfg.seed,
        )
        robot.update(self.q0, np.zeros(robot.nv))
        sim.reset(self.q0, tau=self.holding_torque(force.space))
        rng = np.random.default_rng(cfg.seed)
        wrist0 = robot.frame_placement("wrist_center").translation.copy()
        q4_index = robot.actuated_joints.index("joint4")
        if self.spec.motion == "wrist":
            motion[0].target = robot.frame_placement("wrist_center").copy()
        else:
            motion[1].target = self.q0[[q4_index, robot.actuated_joints.index("joint6")]].copy()
        n = round(duration / cfg.sample_time)
        per = {key: {c: np.full(n, np.nan) for c in self.names} for key in ("fd", "fm", "fc", "fe", "r", "v")}
        touching = {c: np.zeros(n, dtype=bool) for c in self.names}
        t_log, motion_log, motion_ref = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
        warnings, tau_max, report = 0, 0.0, 1.0
        window = max(round(SLIDE_WINDOW_S / cfg.sample_time), 1) + 1
        history = {c: deque(maxlen=window) for c in self.names}
        for i in range(n):
            t = sim.t
            q, v = sim.state()
            robot.update(q, v)
            points = sim.contacts()
            sensed = {}
            for j, c in enumerate(self.names):
                obj = objects[j].name
                mine = [p for p in points if p.other == obj]
                touching[c][i] = bool(mine)
                on_robot = sum((p.force_world for p in mine), np.zeros(3))
                R = self.contacts[c].orientation(robot)
                on_env = R.T @ -on_robot
                point = robot.frame_placement(CONTACTS[c].site).translation
                history[c].append(point - (point @ R[:, 2]) * R[:, 2])
                slide = float(np.linalg.norm(history[c][-1] - history[c][0])) / (cfg.sample_time * max(len(history[c]) - 1, 1))
                noise = np.array(
                    [*rng.normal(0.0, math.sqrt(cfg.noise.static_variance), 2), cfg.noise.sample(rng, slide)]
                )
                sensed[c] = on_env + noise
                per["fc"][c][i], per["fm"][c][i], per["v"][c][i] = -on_env[2], -sensed[c][2], slide
                force.desired[c] = self.spec.desired(c, t)
            offset, velocity_ref, acceleration_ref = self.motion_reference(t)
            if self.spec.motion == "wrist":
                wrist = motion[0]
                wrist.target.translation[1] = wrist0[1] + offset
                wrist.velocity[1], wrist.acceleration[1] = velocity_ref, acceleration_ref
                motion_log[i], motion_ref[i] = robot.frame_placement("wrist_center").translation[1], wrist0[1] + offset
            else:
                wrist = motion[1]
                wrist.target[0] = self.q0[q4_index] + offset
                wrist.velocity, wrist.acceleration = np.array([velocity_ref, 0.0]), np.array([acceleration_ref, 0.0])
                motion_log[i], motion_ref[i] = q[q4_index], self.q0[q4_index] + offset
            command = controller.tick(q, v, t, sensed=sensed)
            warnings += bool(command.warning)
            tau_max = max(tau_max, float(np.max(np.abs(command.tau))))
            t_log[i] = t
            for c in self.names:
                out = force.outputs[c].law
                per["fd"][c][i], per["fe"][c][i], per["r"][c][i] = force.desired[c], out.force, out.noise_variance
            sim.step(command.tau)
            if progress is not None and sim.t >= report - 1e-9:
                progress(f"multicontact {self.case}: t = {sim.t:4.1f} of {duration:g} s")
                report += 1.0
        return Trace(
            t_log, per["fd"], per["fm"], per["fc"], per["fe"], per["r"], per["v"], touching, motion_log, motion_ref,
            warnings, tau_max,
        )


# ---- metrics -------------------------------------------------------------------------------------


def _rms(x: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean(x**2))) if x.size else None


def _held_steps(trace: Trace, spec: CaseSpec, name: str) -> list[tuple[float, float, float]]:
    """The steps of contact ``name`` whose whole hold the trace covers."""
    end = trace.t[-1] + (trace.t[1] - trace.t[0])
    return [step for step in spec.steps(name) if step[0] + spec.hold <= end + 1e-9]


def _coupling(trace: Trace, spec: CaseSpec, source: str, names: list[str]) -> dict:
    """The largest deviation ``|f_j − f_d,j|`` (N) of the other contacts within
    ``COUPLING_WINDOW_S`` after each step of ``source``, while their own desired force holds, and
    the same in the ``COUPLING_BASELINE_S`` before the step (their fluctuation without it); None
    when no such step was measured."""
    after, before, measured = 0.0, 0.0, False
    t = trace.t
    for start, _, _ in _held_steps(trace, spec, source):
        window = (t >= start - 1e-9) & (t < start + COUPLING_WINDOW_S - 1e-9)
        prior = (t >= start - COUPLING_BASELINE_S - 1e-9) & (t < start - 1e-9)
        for other in names:
            if other == source or np.ptp(trace.desired[other][window | prior]) > 0:
                continue
            error = np.abs(trace.contact[other] - trace.desired[other])
            after = max(after, float(np.max(error[window])))
            before = max(before, float(np.max(error[prior])))
            measured = True
    if not measured:
        return {"cross_coupling_N": None, "cross_coupling_baseline_N": None}
    return {"cross_coupling_N": after, "cross_coupling_baseline_N": before}


def contact_metrics(trace: Trace, spec: CaseSpec, name: str, names: list[str]) -> dict:
    """One contact's metrics (see :func:`run`)."""
    t, motion_start = trace.t, spec.motion_start
    loaded = t >= SETTLE
    error = trace.contact[name] - trace.desired[name]
    static = loaded & (t < (motion_start if motion_start is not None else np.inf))
    moving = t >= motion_start if motion_start is not None else np.zeros_like(loaded)
    steps = [
        step_metrics(t, trace.contact[name], start, f_from, f_to, spec.hold) | {"start_s": start, "from_N": f_from, "to_N": f_to}
        for start, f_from, f_to in _held_steps(trace, spec, name)
    ]
    settling = [s["settling_time_10pct"] for s in steps]
    defined = [x for x in settling if x is not None]
    return {
        "name": name,
        "stiffness_N_m": spec.stiffness[name],
        "tracking_rms_N": _rms(error[loaded]),
        "tracking_rms_static_N": _rms(error[static]),
        "tracking_rms_moving_N": _rms(error[moving]),
        "estimate_rms_N": _rms((trace.estimate[name] - trace.contact[name])[loaded]),
        "settling_s": float(np.mean(defined)) if defined else None,
        "settling_not_reached": len(settling) - len(defined),
        **_coupling(trace, spec, name, names),
        "noise_variance_N2": {
            "static": float(np.mean(trace.variance[name][static])) if static.any() else None,
            "moving": float(np.mean(trace.variance[name][moving])) if moving.any() else None,
        },
        "slide_speed_mean_m_s": {
            "static": float(np.mean(trace.slide[name][static])) if static.any() else None,
            "moving": float(np.mean(trace.slide[name][moving])) if moving.any() else None,
        },
        "lost_contact_ticks": int(np.sum(~trace.touching[name][1:])),
        "force_min_N": float(np.min(trace.contact[name][1:])),
        "residual_oscillation_max_N": max((s["residual_oscillation"] for s in steps), default=None),
        "steps": steps,
    }


def run(
    case: str,
    noise_estimation: bool = True,
    backend: str = "hqp",
    plot_path: str | None = None,
    progress: Callable[[str], None] | None = None,
    duration: float | None = None,
    **overrides: Any,
) -> dict:
    """Run one experiment of Ch. 4.4 on the simulated PUMA560 and measure it.

    Args:
        case: ``"ee2"``, ``"links3-static"`` or ``"links3-moving"`` (``CASES``).
        noise_estimation: ``R_k`` online (Ch. 4.3); False: the static 0.6 N² throughout.
        backend: ``"hqp"`` or ``"analytic"``.
        plot_path: if given, the figure (forces measured, simulated, estimated and desired per
            contact; ``R_k``; the motion), written atomically.
        progress: receives a line per simulated second.
        duration: simulated time [s] (default: the case's); only the steps it holds to their end are measured.
        **overrides: :class:`MultiContactConfig` fields.

    Returns:
        A JSON-safe dict (non-finite numbers as None): ``case``, ``figures``, ``description``,
        ``stable`` (no contact lost and no hold's residual oscillation above
        ``STABILITY_OSCILLATION_N``), ``lost_contact``, ``contacts`` (per contact:
        ``tracking_rms_N`` of the simulated force against the desired after the first 0.5 s, also
        ``_static_N`` and ``_moving_N``; ``estimate_rms_N`` (the AOB's estimate against it);
        ``settling_s``, the mean 10 % settling time of its steps (``settling_not_reached``: how
        many did not settle within their hold), against ``designed_settling_s``;
        ``cross_coupling_N``, the largest deviation its steps cause on the others within 0.3 s,
        beside ``cross_coupling_baseline_N``, theirs in the 0.1 s before; ``noise_variance_N2``
        {``static``, ``moving``}, the mean ``R_k`` before and after the motion starts;
        ``lost_contact_ticks``; each step's metrics), ``motion`` (its RMS tracking error and unit),
        ``parameters``, ``warnings``, ``tau_max_Nm``, ``wall_time_s``.
    """
    if case not in CASES:
        raise ValueError(f"case = {case!r} is invalid: use one of {sorted(CASES)}")
    unknown = sorted(set(overrides) - {f.name for f in fields(MultiContactConfig)})
    if unknown:
        raise ValueError(f"unknown overrides {unknown}; allowed: {sorted(f.name for f in fields(MultiContactConfig))}")
    config = MultiContactConfig(noise_estimation=noise_estimation, backend=backend, **overrides)
    start = time.perf_counter()
    rig = MultiContactRig(case, config)
    trace = rig.run(duration, progress=progress)
    spec = rig.spec
    contacts = [contact_metrics(trace, spec, name, rig.names) for name in rig.names]
    lost = any(c["lost_contact_ticks"] > 0 for c in contacts)
    oscillating = any((c["residual_oscillation_max_N"] or 0.0) > STABILITY_OSCILLATION_N for c in contacts)
    moving = trace.t >= (spec.motion_start if spec.motion_start is not None else np.inf)
    motion_error = (trace.motion - trace.motion_reference)[moving]
    result = {
        "case": case,
        "figures": spec.figures,
        "description": spec.description,
        "backend": backend,
        "noise_estimation": noise_estimation,
        "stable": bool(not lost and not oscillating and np.isfinite(trace.tau_max)),
        "lost_contact": lost,
        "designed_settling_s": DESIGNED_SETTLING_S,
        "settling_band": SETTLING_BAND,
        "contacts": contacts,
        "motion": {
            "coordinate": "wrist point y" if spec.motion == "wrist" else "joint 4",
            "unit": "m" if spec.motion == "wrist" else "rad",
            "start_s": spec.motion_start,
            "tracking_rms": _rms(motion_error),
        },
        "parameters": {f.name: getattr(config, f.name) for f in fields(MultiContactConfig) if f.name != "noise"}
        | {"noise": {f.name: getattr(config.noise, f.name) for f in fields(SlidingNoise)}, "dead_time_s": config.dead_time},
        "duration_s": round(trace.t.size * config.sample_time, 9),
        "warnings": trace.warnings,
        "tau_max_Nm": trace.tau_max,
        "wall_time_s": time.perf_counter() - start,
    }
    if plot_path is not None:
        _plot(plot_path, rig, trace, result)
    return _json(result)


def _plot(path: str, rig: MultiContactRig, trace: Trace, result: dict) -> None:
    """Per contact: measured (grey), simulated, estimated and desired force; then ``R_k``; then the motion."""
    names = rig.names
    fig, axes = plt.subplots(len(names) + 2, 1, figsize=(10.0, 2.0 * (len(names) + 2)), sharex=True)
    for ax, name in zip(axes, names, strict=False):
        ax.plot(trace.t, trace.measured[name], color="0.75", lw=0.4, label="measured (sensor)")
        ax.plot(trace.t, trace.contact[name], lw=0.9, label="contact (simulated)")
        ax.plot(trace.t, trace.estimate[name], lw=0.9, label="estimated (AOB)")
        ax.plot(trace.t, trace.desired[name], "k--", lw=0.8, label="desired")
        ax.set_ylim(-2.0, 25.0)
        ax.set_ylabel(f"{name} [N]")
        ax.grid(True, alpha=0.4)
    axes[0].legend(fontsize=7, ncol=4, loc="upper right")
    for name in names:
        axes[-2].semilogy(trace.t, trace.variance[name], lw=0.9, label=name)
    axes[-2].set_ylabel("R_k [N²]")
    axes[-2].legend(fontsize=7, ncol=len(names))
    axes[-2].grid(True, alpha=0.4)
    motion = result["motion"]
    axes[-1].plot(trace.t, trace.motion - trace.motion[0], lw=0.9, label=motion["coordinate"])
    axes[-1].plot(trace.t, trace.motion_reference - trace.motion[0], "k--", lw=0.8, label="reference")
    axes[-1].set_ylabel(f"motion [{motion['unit']}]")
    axes[-1].set_xlabel("time [s]")
    axes[-1].legend(fontsize=7)
    axes[-1].grid(True, alpha=0.4)
    estimation = "online R_k" if result["noise_estimation"] else "fixed R = 0.6 N²"
    fig.suptitle(
        f"Figs. {result['figures']} (simulated PUMA560, {result['backend']}, {estimation}): {result['description']}",
        fontsize=9,
    )
    fig.tight_layout()
    save_figure_atomic(fig, path)
    plt.close(fig)
