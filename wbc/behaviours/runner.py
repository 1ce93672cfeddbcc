"""One runner for every behaviour: step it in MuJoCo under the :class:`Controller`, record it for
Meshcat, and measure it.

Each tick: read the simulator's state and which bodies touch the world; ``Controller.tick``,
which updates the robot once and then lets the behaviour advance its schedule (a phase change
hands the controller the phase's stack), ramp the contacts' force bounds (5.3) and set the
references, before it builds the rows and solves; apply the torques. Pushes act on a body for
a set time. The metrics are measured from the simulation, not taken from the plan.
"""

from __future__ import annotations

import gc
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from robots import Robot
from robots.humanoid import sole_rectangle
from tasks.motion import CoMTask, FrameTask
from wbc.behaviours.behaviour import Behaviour, Schedule, Sensed
from wbc.controller import BACKENDS, Controller
from wbc.sim import Simulation, scene

FELL_COM_DROP = 0.25
"""A CoM more than this far (m) below its start counts as a fall."""
LOADED = 0.05
"""A contact body is *loaded* on a tick when it carries more than this fraction of the weight."""
COP_MARGIN = 1e-3
"""A CoP less than this (m) inside the sole's edge counts as outside: the foot is tipping."""
FORCE_SCALE = 1e-3
"""Drawn contact-force arrows: m per N (the weight of the humanoid is 0.7 m)."""
PUSH_SCALE = 5e-3
"""Drawn push arrows: m per N."""


@dataclass(frozen=True)
class Push:
    """A push of ``force`` N (world, (3,)) on ``body``'s centre of mass from ``time`` s for ``duration`` s."""

    time: float
    force: tuple[float, float, float]
    duration: float = 0.1
    body: str = "torso"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.time) and self.time >= 0 and self.duration > 0 and np.all(np.isfinite(self.force))):
            raise ValueError(f"push: need time ≥ 0 s, duration > 0 s and a finite force (N), got {self}")


def body_of(robot: Robot, frame: str) -> str:
    """The body (Pinocchio BODY frame) a frame is attached to."""
    model = robot.model
    f = model.frames[robot.frame_id(frame)]
    while f.type != pin.FrameType.BODY and f.parentFrame != 0:
        f = model.frames[f.parentFrame]
    return f.name


def run(
    behaviour: Behaviour,
    backend: str = "hqp",
    duration: float | None = None,
    pushes: Sequence[Push] = (),
    abrupt: bool = False,
    html: str | Path | None = None,
    live: bool = False,
    fps: float = 50.0,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Simulate ``behaviour`` for ``duration`` s (default: its schedule's length plus 1 s) and
    return its metrics (see :class:`Metrics` for each key). ``abrupt`` switches contacts without the 5.3 ramps.
    ``html`` writes a self-contained Meshcat recording (atomically); ``live`` shows the run in a
    Meshcat viewer on 127.0.0.1 as it is simulated, starting once a browser has opened it (or
    after ``LIVE_WAIT_S``). ``progress`` receives one line per simulated second (the CLI sends it
    to stderr)."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose from {BACKENDS}")
    duration = behaviour.duration + 1.0 if duration is None else float(duration)
    if not (np.isfinite(duration) and duration > 0 and fps > 0):
        raise ValueError(f"duration must be > 0 s and fps > 0, got duration={duration}, fps={fps}")
    if html is not None:
        _check_writable(Path(html))
    late = [p for p in pushes if p.time >= duration]
    if late:
        raise ValueError(f"pushes at {[p.time for p in late]} s fall after the end of the run ({duration} s)")
    robot = behaviour.robot
    world = scene(behaviour.scene) if isinstance(behaviour.scene, str) else tuple(behaviour.scene)
    sim = Simulation(robot, world, q0=behaviour.q0, noslip_iterations=behaviour.noslip_iterations,
                     grasps=behaviour.grasps, grasp_torque=behaviour.grasp_torque)
    schedule = Schedule(behaviour)
    # The simulated joints have the description's viscous damping; compensate it as a drive would
    # (measured, run(Walk(robot, straight(1.2, 0.3))) with joint_damping=False here: the swing
    # foot lags and lands on an edge, 0.31 % of loaded contact ticks with the CoP on the sole's
    # edge; with it 0.01 %).
    controller = Controller(robot, behaviour.stack(schedule.phase), backend=backend, joint_damping=True)
    metrics = Metrics(behaviour, sim)
    recorder = _recorder(robot, world, fps) if html is not None or live else None
    if live:
        say = progress or _stderr
        url = recorder.live(sim.state()[0])
        say(f"live view at {url} (127.0.0.1 only): waiting up to {LIVE_WAIT_S:g} s for a browser to open it")
        if recorder.wait_for_viewer(LIVE_WAIT_S):
            say("live view: a browser is connected; the run starts")
        else:
            say(f"live view: no browser opened it within {LIVE_WAIT_S:g} s; the run starts anyway")
    frame_every = max(1, round(1.0 / (fps * sim.control_period)))
    pending = sorted(pushes, key=lambda p: p.time)
    ticks = 0
    start = time.perf_counter()
    next_report = 1.0
    phase = schedule.phase
    touching: frozenset[str] = frozenset()
    sensed: dict[str, np.ndarray] = {}

    def step_behaviour(robot: Robot) -> None:
        # Run by the controller between its robot update and its rows: the schedule, the
        # phase's stack, the force bounds, the references and the sensed forces of the
        # phase's compliant contacts all read this tick's state.
        nonlocal phase
        phase, s = schedule.advance(Sensed(sim.t, robot, touching))
        controller.use(behaviour.stack(phase))
        behaviour.bound_contacts(phase, s, abrupt)
        behaviour.references(phase, s, sim.t)
        sensed.clear()
        sensed.update((k, f) for k, f in behaviour.sense(sim).items() if k in phase.contacts)

    with _frozen_heap():
        while sim.t < duration - 1e-9:
            q, v = sim.state()
            touching = metrics.touching()
            while pending and sim.t >= pending[0].time - 1e-9:
                p = pending.pop(0)
                sim.push(p.body, np.array(p.force, dtype=float), p.duration)
                metrics.pushes.append(p)
            command = controller.tick(q, v, sim.t, sensed=sensed, prepare=step_behaviour)
            hold_grasps(sim, behaviour, phase)
            metrics.observe(phase, command, touching)
            behaviour.observe(sim, phase, sim.t)
            if recorder is not None and ticks % frame_every == 0:
                recorder.add_frame(q, metrics.arrows())
            sim.step(command.tau)
            ticks += 1
            if progress is not None and sim.t >= next_report - 1e-9:
                progress(f"{behaviour.name}: t = {sim.t:4.1f} s of {duration:g} ({phase.name}), "
                         f"tick median {1e3 * np.median(metrics.tick_s):.2f} ms")
                next_report += 1.0
    wall = time.perf_counter() - start
    result = metrics.result(schedule, controller, wall)
    result.update(behaviour.metrics(), backend=backend, transitions="abrupt" if abrupt else "ramped (5.3)")
    if recorder is not None:
        with recorder:
            metrics.draw_paths(recorder)
            if html is not None:
                result["html"] = str(recorder.save_html(html))
            if live and sys.stdin.isatty():
                (progress or _stderr)("live view: the run is over; press Enter to close it")
                input()
            elif live:
                (progress or _stderr)("live view: the run is over; closing it (stdin is not a terminal)")
    return result


@contextmanager
def _frozen_heap() -> Iterator[None]:
    """Leave what is alive before the control loop out of the garbage collector's passes while
    it runs: a full collection scans every tracked object, and in the one-rung climb one took
    65 ms, inside a controller tick (with the heap frozen, none ran). Garbage is collected first,
    so nothing dead is kept, and the heap is unfrozen after; a heap the caller froze already is
    left to the caller."""
    if gc.get_freeze_count():
        yield
        return
    gc.collect()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def hold_grasps(sim: Simulation, behaviour: Behaviour, phase) -> None:
    """Close each of ``behaviour.grasps`` whose grasp contact ``phase`` holds, open the others
    (a grasp closes where its site is at that tick)."""
    held = {behaviour.contacts[name].frame for name in phase.contacts if behaviour.contacts[name].grasp}
    for site in behaviour.grasps:
        if (site in held) != sim.holding(site):
            sim.grasp(site, site in held)


SURFACE_MISMATCH = 5e-3
"""A plane contact's declared surface may exceed its body's collision footprint by this, m."""


def startup_checks(behaviour: Behaviour, sim: Simulation) -> list[str]:
    """What is wrong with the initial state before the first tick, as warnings: bodies that
    penetrate each other or the scene (``Simulation.penetrations``), and plane contacts whose
    declared surface (``Behaviour.surface``) exceeds the footprint of the body's collision
    geometry by more than ``SURFACE_MISMATCH`` (the controller would hold a CoP the foot has not;
    a smaller surface, a sole on a rung, is the controller being careful)."""
    said = [f"initial state: penetration {p}" for p in sim.penetrations()]
    model, data = sim.model, sim.data
    for name, contact in behaviour.contacts.items():
        if contact.kind != "plane" or contact.grasp:
            continue
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, contact.frame)
        body = int(model.site_bodyid[site]) if site >= 0 else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, contact.frame)
        try:
            low, high, _ = sole_rectangle(model, data, body)
        except ValueError as error:
            said.append(f"contact {name!r}: {error}")
            continue
        footprint, declared = high[:2] - low[:2], np.asarray(behaviour.surface(name))
        if np.max(declared - footprint) > SURFACE_MISMATCH:
            said.append(
                f"contact {name!r}: declared surface {declared[0]:.3f} × {declared[1]:.3f} m, but its collision "
                f"geometry stands on {footprint[0]:.3f} × {footprint[1]:.3f} m"
            )
    return said


LIVE_WAIT_S = 60.0
"""How long (s) a live run waits for a browser to open its viewer before it starts anyway."""


class Metrics:
    """What the runner measures, tick by tick, from the simulation. :meth:`result` returns:

    * ``fell`` (and ``fell_at_s``, ``fell_how``): a robot body other than the behaviour's contact bodies
      touched the world, or the CoM dropped more than ``FELL_COM_DROP`` below its start;
    * ``steps``: contacts made (phases that make a contact, entered before any fall);
      ``distance_m``: the path of the middle of the contact frames, sampled at each of them;
      ``average_speed_mps``: that distance over the time from the first swing to the last
      contact made; ``turned_deg``: the pelvis's heading change, unwrapped;
    * ``com_rms_m`` (``com_error_max_m``): RMS (largest) distance between the CoM and its task's
      target; ``swing_rms_m``: RMS
      position error of the tasks moving a contact frame through the air (a swinging sole);
    * ``jump_height_m``: the highest the lowest sole corner rose above the ground;
    * ``cone_violation_fraction``: of the ticks a contact body carried more than ``LOADED`` of
      the weight (MuJoCo's contact forces), those where that force left the friction cone the
      controller holds it to (its μ) or its centre of pressure came within ``COP_MARGIN`` of the
      sole's edge (the foot tipping);
    * ``torque_jump_max`` (and where): the largest tick-to-tick change of any commanded torque,
      N·m; ``saturation_ticks`` (and ``saturated_joints``): ticks with a torque at its limit;
    * ``contact_slide_max_m``: the farthest a rigid contact's frame moved along its surface
      while held (from where it was when its phase made it); ``posture_error_max_rad``: the largest joint
      deviation from the starting configuration ``q0`` (for walking, large by design);
    * ``tick_ms`` median, p90, p99 and largest of ``Controller.tick``, ``real_time_factor`` simulated over wall
      time, the HQP's stage counts, the phases entered and any that overran, and the first five
      warnings of ``Command.warning`` with their total.
    """

    def __init__(self, behaviour: Behaviour, sim: Simulation):
        self.behaviour, self.sim, self.robot = behaviour, sim, behaviour.robot
        robot = self.robot
        robot.update(behaviour.q0, np.zeros(robot.nv))
        self.com0 = robot.com.copy()
        self.weight = robot.mass * float(np.linalg.norm(robot.model.gravity.linear))
        self.contact_bodies = {name: body_of(robot, c.frame) for name, c in behaviour.contacts.items()}
        self.soles = {name: behaviour.surface(name) for name in behaviour.contacts}
        self.contact_frames = {c.frame for c in behaviour.contacts.values()}
        self.robot_bodies = {robot.model.frames[i].name for i in range(len(robot.model.frames))
                             if robot.model.frames[i].type == pin.FrameType.BODY}
        self.tau_max = robot.limits.tau_max
        self.tick_s: list[float] = []
        self.errors: dict[str, list[float]] = {"com": [], "swing": []}
        self.cone_ticks = self.loaded_ticks = self.saturated = 0
        self.saturated_joints: Counter[str] = Counter()
        self.torque_jump, self._last_tau = 0.0, None
        self.torque_jump_where: tuple[float, str, str] | None = None
        self.lowest_max = 0.0
        self.posture_error = self.slide = 0.0
        self._held_at: dict[str, np.ndarray] = {}
        self.warnings: list[str] = startup_checks(behaviour, sim)
        self.pushes: list = []
        self.fell_at: float | None = None
        self.fell_how: str | None = None
        self.com_path, self.foot_paths = [], {name: [] for name in behaviour.contacts}
        self.touchdowns: list[tuple[float, np.ndarray]] = []
        self._points: list = []
        self._pelvis = robot.frames.pelvis if robot.frames is not None else None
        self._yaw0 = _yaw(robot.frame_placement(self._pelvis).rotation) if self._pelvis else 0.0
        self._yaw_turned, self._yaw_last = 0.0, self._yaw0
        self._phase_name = None

    def touching(self) -> frozenset[str]:
        self._points = [c for c in self.sim.contacts() if c.other not in self.robot_bodies]
        return frozenset(c.body for c in self._points)

    def observe(self, phase, command, touching: frozenset[str]) -> None:
        robot = self.robot
        self.tick_s.append(command.timings["total"])
        if command.warning:
            self.warnings.append(f"t={self.sim.t:.3f}s: {command.warning}")
        tau = command.tau
        if self._last_tau is not None:
            jump = np.abs(tau - self._last_tau)
            if jump.max() > self.torque_jump:
                self.torque_jump = float(jump.max())
                self.torque_jump_where = (self.sim.t, self.robot.actuated_joints[int(jump.argmax())], phase.name)
        self._last_tau = tau.copy()
        at_limit = np.abs(tau) >= self.tau_max * (1 - 1e-6)
        if at_limit.any():
            self.saturated += 1
            self.saturated_joints.update(self.robot.actuated_joints[i] for i in np.flatnonzero(at_limit))
        active = {t.name for level in self.behaviour.stack(phase).levels for t in level.tasks}
        for name, task in self.behaviour.tasks.items():
            if name not in active or getattr(task, "target", None) is None:
                continue
            if isinstance(task, CoMTask):
                self.errors["com"].append(float(np.linalg.norm(task.target - robot.com)))
            elif (isinstance(task, FrameTask) and name in self.behaviour.optional and task.frame in self.contact_frames
                  and {"x", "y", "z"} <= set(task.axes)):  # a sole's pitch task is not a swing
                self.errors["swing"].append(float(np.linalg.norm(task.error(robot)[:3])))
        allowed = set(self.contact_bodies.values())
        if self.fell_at is None and (touching - allowed or self.com0[2] - robot.com[2] > FELL_COM_DROP):
            self.fell_at = self.sim.t
            stray = sorted(touching - allowed)
            self.fell_how = (f"{', '.join(stray)} touched the world" if stray else
                             f"the CoM dropped {self.com0[2] - robot.com[2]:.2f} m (more than {FELL_COM_DROP} m)")
        self._cones()
        lowest = min(self._lowest_point(c.frame, self.soles[c.name]) for c in self.behaviour.contacts.values())
        self.lowest_max = max(self.lowest_max, lowest)
        joints = robot.q[robot.nq - robot.k :] - self.behaviour.q0[robot.nq - robot.k :]
        self.posture_error = max(self.posture_error, float(np.abs(joints).max()))
        for name, contact in self.behaviour.contacts.items():
            if name not in phase.contacts or not contact.rigid:  # a compliant contact may slide (a sponge wiping)
                self._held_at.pop(name, None)
                continue
            where = robot.frame_placement(contact.frame).translation[:2]
            start = self._held_at.setdefault(name, where.copy())
            self.slide = max(self.slide, float(np.linalg.norm(where - start)))
        self.com_path.append(robot.com.copy())
        for name, c in self.behaviour.contacts.items():
            self.foot_paths[name].append(robot.frame_placement(c.frame).translation.copy())
        if phase.name != self._phase_name:
            if self._phase_name is not None and phase.making and self.fell_at is None:
                sole_middle = np.mean([robot.frame_placement(c.frame).translation for c in self.behaviour.contacts.values()], axis=0)
                self.touchdowns.append((self.sim.t, sole_middle))
            self._phase_name = phase.name
        if self._pelvis:
            yaw = _yaw(robot.frame_placement(self._pelvis).rotation)
            self._yaw_turned += float(np.arctan2(np.sin(yaw - self._yaw_last), np.cos(yaw - self._yaw_last)))
            self._yaw_last = yaw

    def _cones(self) -> None:
        """The simulated force on each loaded contact body, against the friction cone the
        controller holds it to (its μ) and the sole's rectangle."""
        for c in self.behaviour.contacts.values():
            body = self.contact_bodies[c.name]
            mine = [p for p in self._points if p.body == body]
            if not mine or c.grasp:  # a grasp holds in every direction: no cone, no CoP
                continue
            force = sum(p.force_world for p in mine)
            placement = self.robot.frame_placement(c.frame)
            normal = c.orientation(self.robot)[:, 2]
            fn = float(force @ normal)
            if fn <= LOADED * self.weight:
                continue
            self.loaded_ticks += 1
            tangential = float(np.linalg.norm(force - fn * normal))
            bad = tangential > c.mu * fn
            if c.kind == "plane":
                cop = sum(p.position * float(p.force_world @ normal) for p in mine) / fn
                local = placement.rotation.T @ (cop - placement.translation)
                half = np.array(self.soles[c.name]) / 2 - COP_MARGIN
                bad |= bool(np.any(np.abs(local[:2]) > half))
            self.cone_ticks += bool(bad)

    def _lowest_point(self, frame: str, size: tuple[float, float]) -> float:
        placement = self.robot.frame_placement(frame)
        lx, ly = np.array(size) / 2
        corners = np.array([[sx * lx, sy * ly, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
        return float((placement.translation + corners @ placement.rotation.T)[:, 2].min())

    def arrows(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """This tick's arrows: each contact body's simulated force at its centre of pressure, each
        closed grasp's force at its site, and the pushes acting now."""
        arrows = {}
        for body in set(self.contact_bodies.values()):
            mine = [p for p in self._points if p.body == body]
            force = sum((p.force_world for p in mine), np.zeros(3))
            if np.linalg.norm(force) > 1.0:
                weights = np.array([max(float(p.force_world @ force), 0.0) for p in mine])
                where = np.average([p.position for p in mine], axis=0, weights=weights if weights.sum() > 0 else None)
                arrows[f"force:{body}"] = (where, FORCE_SCALE * force)
        for site in self.sim.grasps:
            if self.sim.holding(site):
                force = self.sim.grasp_force(site)
                if np.linalg.norm(force) > 1.0:
                    arrows[f"force:{site}"] = (self.robot.frame_placement(site).translation.copy(), FORCE_SCALE * force)
        for i, p in enumerate(self.pushes):
            if p.time <= self.sim.t < p.time + p.duration:
                vector = PUSH_SCALE * np.array(p.force, dtype=float)
                point = self.robot.frame_placement(p.body).translation if p.body in self.robot.frame_names else self.robot.com
                arrows[f"push:{i}"] = (point - vector, vector)
        return arrows

    def draw_paths(self, recorder) -> None:
        if len(self.com_path) > 1:
            recorder.add_path("com-path", np.array(self.com_path)[::10], (0.1, 0.7, 0.1, 1.0))
        for name, points in self.foot_paths.items():
            if len(points) > 1:
                recorder.add_path(f"path:{name}", np.array(points)[::10], (0.15, 0.3, 0.9, 1.0))
        for i in range(len(self.pushes)):
            recorder.style_arrow(f"push:{i}", (1.0, 0.55, 0.0, 1.0))

    def result(self, schedule: Schedule, controller: Controller, wall: float) -> dict:
        ticks = np.array(self.tick_s)
        steps = len(self.touchdowns)
        distance = sum(float(np.linalg.norm((b - a)[:2])) for (_, a), (_, b) in zip(self.touchdowns, self.touchdowns[1:]))
        if self.touchdowns:
            first = next((start for name, start in schedule.log if "swing" in name), 0.0)
            middle0 = np.mean([self.foot_paths[n][0] for n in self.foot_paths], axis=0)
            distance += float(np.linalg.norm((self.touchdowns[0][1] - middle0)[:2]))
            walking = self.touchdowns[-1][0] - first
        else:
            walking = 0.0
        rms = {k: float(np.sqrt(np.mean(np.square(v)))) if v else None for k, v in self.errors.items()}
        return {
            "demo": self.behaviour.name,
            "robot": self.robot.name,
            "fell": self.fell_at is not None,
            "fell_at_s": self.fell_at,
            "fell_how": self.fell_how,
            "steps": steps,
            "distance_m": distance,
            "average_speed_mps": distance / walking if walking > 0 else 0.0,
            "turned_deg": float(np.degrees(self._yaw_turned)),
            "com_rms_m": rms["com"],
            "com_error_max_m": max(self.errors["com"], default=None),
            "swing_rms_m": rms["swing"],
            "jump_height_m": self.lowest_max,
            "cone_violation_fraction": self.cone_ticks / self.loaded_ticks if self.loaded_ticks else 0.0,
            "torque_jump_max": self.torque_jump,
            "torque_jump_at": None if self.torque_jump_where is None else dict(zip(("time_s", "joint", "phase"), self.torque_jump_where)),
            "contact_slide_max_m": self.slide,
            "posture_error_max_rad": self.posture_error,
            "saturation_ticks": self.saturated,
            "saturated_joints": dict(self.saturated_joints),
            "pushes": [{"time_s": p.time, "force_N": list(p.force), "duration_s": p.duration, "body": p.body} for p in self.pushes],
            "phases": len(schedule.log),
            "phase_overruns": schedule.overruns,
            "tick_ms": dict(zip(("median", "p90", "p99", "max"), (1e3 * float(t) for t in np.percentile(ticks, [50, 90, 99, 100])))),
            "hqp_stages": dict(controller.hqp.counts) if controller.hqp is not None else None,
            "simulated_s": self.sim.t,
            "real_time_factor": self.sim.t / wall,
            "warnings": [w[:2000] for w in self.warnings[:5]],
            "warnings_total": len(self.warnings),
        }


def _yaw(R: np.ndarray) -> float:
    return float(np.arctan2(R[1, 0], R[0, 0]))


def _check_writable(path: Path) -> None:
    """Fail before the simulation, not after it, when the recording cannot be written."""
    if path.is_dir():
        raise ValueError(f"html {path}: is a folder; give a file name such as walk.html")
    if not path.parent.exists():
        raise ValueError(f"html {path}: the folder {path.parent} does not exist")


def _stderr(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _recorder(robot: Robot, world: tuple, fps: float):
    from wbc.viz import MeshcatRecorder

    return MeshcatRecorder(robot, world, fps=fps)
