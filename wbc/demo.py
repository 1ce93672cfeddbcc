"""Demos a new user runs first (``wbc demo ...``), each ending with its metrics.

* ``stand``: the humanoid balancing in MuJoCo under the CoM / chest + hip orientation / posture
  stack (``wbc.stacks.humanoid_standing``), pushed once, with either back-end.
* ``hold``: the model check — support gravity compensation plus joint PD, no balance controller.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import robots
from wbc.controller import BACKENDS, Controller
from wbc.sim import Simulation, scene
from wbc.sim.joint_hold import JointHold
from wbc.stacks import SOLE, humanoid_standing

NOSLIP_ITERATIONS = 10
"""The ground's friction without creep (see ``wbc.sim.Simulation``)."""
FELL_COM_DROP = 0.25
"""A CoM more than this far (m) below its start counts as a fall."""


def stand(
    backend: str = "hqp",
    duration: float = 3.0,
    push_force: float = 60.0,
    push_time: float = 1.0,
    push_duration: float = 0.2,
    html: str | Path | None = None,
    live: bool = False,
    fps: float = 50.0,
) -> dict:
    """The humanoid balancing under the standing stack, pushed at ``push_time`` s (see ``_run``)."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose from {BACKENDS}")
    robot = robots.load("humanoid")
    q0 = robot.configuration("stand")
    controller = Controller(robot, humanoid_standing(robot, q0), backend=backend)
    ticks: list[float] = []
    warnings: list[str] = []

    def law(q: np.ndarray, v: np.ndarray, t: float) -> np.ndarray:
        command = controller.tick(q, v, t)
        ticks.append(command.timings["total"])
        if command.warning:
            warnings.append(f"t={t:.3f}s: {command.warning}")
        return command.tau

    result = _run("stand", robot, q0, law, duration, push_force, push_time, push_duration, html, live, fps)
    result.update(
        backend=backend,
        controller="CoM / chest + hip orientation / posture (wbc.stacks.humanoid_standing)",
        tick_ms={"median": 1e3 * float(np.median(ticks)), "p90": 1e3 * float(np.percentile(ticks, 90))},
        warnings=warnings[:5],
        warnings_total=len(warnings),  # the first five are listed
    )
    return result


def hold(
    duration: float = 3.0,
    push_force: float = 40.0,
    push_time: float = 1.0,
    push_duration: float = 0.2,
    html: str | Path | None = None,
    live: bool = False,
    fps: float = 50.0,
) -> dict:
    """The model check (:class:`JointHold` through the soles), pushed once (see ``_run``)."""
    robot = robots.load("humanoid")
    q0 = robot.configuration("stand")
    hold_law = JointHold(robot, q0, support=("l_sole", "r_sole"))
    result = _run("hold", robot, q0, lambda q, v, t: hold_law(q, v), duration, push_force, push_time, push_duration, html, live, fps)
    result["controller"] = "model check: support gravity compensation + joint PD (not a balance controller)"
    return result


def _run(
    name: str,
    robot: robots.Robot,
    q0: np.ndarray,
    law: Callable[[np.ndarray, np.ndarray, float], np.ndarray],
    duration: float,
    push_force: float,
    push_time: float,
    push_duration: float,
    html: str | Path | None,
    live: bool,
    fps: float,
) -> dict:
    """Simulate ``law`` on the ground with one push on the torso; record and measure it.

    A horizontal ``push_force`` (N, +x) acts for ``push_duration`` s from ``push_time`` s.
    Returns whether the robot fell, the CoM deviation (largest and final, m) and the simulation
    speed; writes a Meshcat HTML recording to ``html`` if given; with ``live`` shows the motion
    as it is simulated in a Meshcat viewer served on 127.0.0.1, open until Enter is pressed.
    """
    if not (duration > 0 and push_duration > 0 and fps > 0 and np.isfinite(push_force)):
        raise ValueError("duration, push_duration and fps must be > 0 and push_force finite")
    world = scene("ground")
    sim = Simulation(robot, world, q0=q0, noslip_iterations=NOSLIP_ITERATIONS)
    robot.update(q0, np.zeros(robot.nv))
    com0 = robot.com.copy()
    frame_every = max(1, round(1.0 / (fps * sim.control_period)))
    recorder = _recorder(robot, world, fps) if html is not None or live else None
    if live:
        print(f"live view at {recorder.live()} (127.0.0.1 only)", flush=True)
    deviation, posture, pushed, steps = 0.0, 0.0, False, 0
    feet = _FeetWatch(robot, sim)
    start = time.perf_counter()
    while sim.t < duration - 1e-9:
        if not pushed and sim.t >= push_time - 1e-9:
            sim.push("torso", np.array([push_force, 0.0, 0.0]), push_duration)
            pushed = True
        q, v = sim.state()
        tau = law(q, v, sim.t)
        deviation = max(deviation, float(np.linalg.norm(robot.com - com0)))
        feet.observe()
        posture = max(posture, float(np.abs(q[robot.nq - robot.k :] - q0[robot.nq - robot.k :]).max()))
        if recorder is not None and steps % frame_every == 0:
            recorder.add_frame(q)
        sim.step(tau)
        steps += 1
    wall = time.perf_counter() - start
    robot.update(*sim.state())
    result = {
        "demo": name,
        "push_N": push_force if pushed else 0.0,
        "push_s": push_duration if pushed else 0.0,
        "fell": bool(com0[2] - robot.com[2] > FELL_COM_DROP),
        "com_error_max_m": deviation,
        "com_error_final_m": float(np.linalg.norm(robot.com - com0)),
        **feet.metrics(),
        "posture_error_max_rad": posture,
        "simulated_s": sim.t,
        "real_time_factor": sim.t / wall,
    }
    if recorder is not None:
        with recorder:
            if html is not None:
                result["html"] = str(recorder.save_html(html))
            if live:
                input("press Enter to close the live view")
    return result


class _FeetWatch:
    """The simulated soles: how far they slide, and where their centre of pressure lies.

    A sole is *loaded* on a tick when the ground carries more than ``LOADED`` of the robot's
    weight through it; its CoP (from MuJoCo's contact points and forces) is *inside* when it lies
    at least ``COP_MARGIN`` within the sole's rectangle — on the edge the foot is tipping.
    """

    LOADED = 0.05
    COP_MARGIN = 1e-3
    SOLES = {"l_sole": "l_foot", "r_sole": "r_foot"}

    def __init__(self, robot: robots.Robot, sim: Simulation):
        self.robot, self.sim = robot, sim
        self.start = {s: robot.frame_placement(s).translation.copy() for s in self.SOLES}
        self.slide = 0.0
        self.loaded = self.inside = 0
        self.weight = robot.mass * float(np.linalg.norm(robot.model.gravity.linear))

    def observe(self) -> None:
        points = self.sim.contacts()
        for sole, body in self.SOLES.items():
            placement = self.robot.frame_placement(sole)
            shift = placement.translation - self.start[sole]
            self.slide = max(self.slide, float(np.linalg.norm(shift[:2])))
            mine = [c for c in points if c.body == body]
            normal = sum(c.force_world[2] for c in mine)
            if normal <= self.LOADED * self.weight:
                continue
            cop = sum(c.position * c.force_world[2] for c in mine) / normal
            local = placement.rotation.T @ (cop - placement.translation)
            self.loaded += 1
            half = np.array(SOLE) / 2 - self.COP_MARGIN
            self.inside += bool(np.all(np.abs(local[:2]) <= half))

    def metrics(self) -> dict:
        return {
            "sole_slide_max_m": self.slide,
            "cop_inside_fraction": self.inside / self.loaded if self.loaded else None,
        }


def _recorder(robot: robots.Robot, world: tuple, fps: float):
    from wbc.viz import MeshcatRecorder

    return MeshcatRecorder(robot, world, fps=fps)
