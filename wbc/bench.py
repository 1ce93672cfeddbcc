"""Benchmarks: wall time of the hot paths, as JSON-ready dicts (``wbc bench ...``)."""

from __future__ import annotations

import copy
import json
import os
import platform
import subprocess
import sys
import time

import numpy as np
import pinocchio as pin

import robots
from wbc import stacks
from wbc.controller import Controller
from wbc.sim import Simulation, scene
from wbc.sim.joint_hold import JointHold

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
"""The environment variables that set the BLAS and OpenMP thread counts."""
WARMUP = 20
"""Ticks of each run left out of the statistics (imports, first allocations)."""
PHASES = ("update", "rows", "solve", "total")
"""The phases of one control tick that ``Controller.tick`` times."""


def _stats(samples_s: list[float]) -> dict[str, float]:
    ms = np.asarray(samples_s) * 1e3
    return {"median_ms": float(np.median(ms)), "p90_ms": float(np.percentile(ms, 90)), "n": int(ms.size)}


def bench_sim(steps: int = 2000, configuration: str = "stand") -> dict:
    """Median wall time of one 1 ms MuJoCo step of the humanoid standing on the ground.

    The humanoid holds its standing configuration under :class:`JointHold` (computed outside the
    timed region); the real-time factor is the simulated time per wall time.
    """
    if steps < 10:
        raise ValueError(f"steps must be ≥ 10, got {steps}")
    robot = robots.load("humanoid")
    q0 = robot.configuration(configuration)
    sim = Simulation(robot, scene("ground"), q0=q0)
    hold = JointHold(robot, q0, support=("l_sole", "r_sole"))
    samples = []
    for _ in range(steps):
        tau = hold(*sim.state())
        start = time.perf_counter()
        sim.step(tau)
        samples.append(time.perf_counter() - start)
    stats = _stats(samples)
    return {
        "benchmark": "sim",
        "robot": "humanoid",
        "scene": "ground",
        "timestep_s": sim.timestep,
        "step": stats,
        "real_time_factor": sim.timestep / (stats["median_ms"] * 1e-3),
        "contacts_at_end": sim.data.ncon,
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
    }


def _record_states(robot, stack, q0: np.ndarray, ticks: int, world) -> list[tuple[np.ndarray, np.ndarray]]:
    """A closed-loop state sequence (HQP in MuJoCo, 1 kHz) for every back-end to be timed on."""
    controller = Controller(robot, copy.deepcopy(stack), backend="hqp")
    sim = Simulation(robot, world, q0=q0)
    states = []
    for _ in range(ticks):
        q, v = sim.state()
        states.append((q, v))
        sim.step(controller.tick(q, v, sim.t).tau)
    return states


def _cases() -> dict:
    humanoid = robots.load("humanoid")
    puma = robots.load("puma560", tool="probe")
    stand, single = humanoid.configuration("stand"), humanoid.configuration("single_support")
    probe = puma.configuration("probe_above")
    return {
        "humanoid-standing": (humanoid, stacks.humanoid_standing(humanoid, stand), stand, scene("ground")),
        "humanoid-single-support": (humanoid, stacks.humanoid_single_support(humanoid, single), single, scene("ground")),
        "puma-tracking": (puma, stacks.puma_tracking(puma, probe), probe, ()),
    }


def bench_controller(ticks: int = 300, backends: tuple[str, ...] = ("hqp", "analytic")) -> dict:
    """Per-phase wall time of ``Controller.tick`` (update, rows, solve, total), median and p90.

    Each case's states come from one closed-loop run; every back-end is then timed on the same
    state sequence, the back-ends interleaved tick by tick so machine noise hits them alike.
    """
    if ticks < 10:
        raise ValueError(f"ticks must be ≥ 10, got {ticks}")
    result = {"benchmark": "controller", "ticks": ticks, "cases": {}}
    for name, (robot, stack, q0, world) in _cases().items():
        states = _record_states(robot, stack, q0, ticks, world)
        controllers = {b: Controller(robot, copy.deepcopy(stack), backend=b) for b in backends}
        samples = {b: {phase: [] for phase in PHASES} for b in backends}
        floor = []
        data = robot.model.createData()
        for q, v in states:
            for backend, controller in controllers.items():
                timings = controller.tick(q, v).timings
                for phase in PHASES:
                    samples[backend][phase].append(timings[phase])
            start = time.perf_counter()
            pin.computeAllTerms(robot.model, data, q, v)
            floor.append(time.perf_counter() - start)
        result["cases"][name] = {
            "nv": robot.nv,
            "levels": len(stack.levels),
            "contacts": len(stack.contacts),
            # The rigid-body quantities alone, by Pinocchio's own computeAllTerms: no Python
            # wrapper of ours can go below it.
            "pinocchio_floor": _stats(floor),
            **{b: {phase: _stats(s) for phase, s in samples[b].items()} for b in backends},
        }
    result["machine"] = {"python": platform.python_version(), "processor": platform.machine()}
    return result


def tick_times(ticks: int = 300, solver: str = "proxqp") -> list[float]:
    """Per-tick wall times (s) of our HQP on the first ``ticks`` states of the swaying trajectory
    of ``wbc.bench_peers`` (recorded in MuJoCo first, then timed)."""
    from wbc import bench_peers

    robot = robots.load("humanoid")
    q0 = robot.configuration("stand")
    states = bench_peers.swaying_states(robot, q0, duration=ticks * 1e-3)
    return [c.timings["total"] for c in bench_peers.our_ticks(robot, q0, states, solver=solver)]


def bench_threads(ticks: int = 300, rounds: int = 3) -> dict:
    """The tick under the environment's default threading while another process keeps a core
    busy, against the same run with ``OMP_NUM_THREADS=1``; each in a fresh interpreter,
    interleaved over ``rounds``. The tick limits its thread pools itself, so the ratio of the
    medians should stay near 1 (BLAS's default threading once made a 0.9 ms tick 15 ms)."""
    if ticks <= WARMUP:
        raise ValueError(f"ticks must be > {WARMUP} (the first {WARMUP} of each run are warm-up), got {ticks}")
    code = f"import json; from wbc.bench import tick_times; print(json.dumps(tick_times({int(ticks)})))"
    load = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        samples: dict[str, list[float]] = {"default": [], "single": []}
        for _ in range(rounds):
            for mode in samples:
                env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
                if mode == "single":
                    env.update(dict.fromkeys(THREAD_VARIABLES, "1"))
                out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
                samples[mode] += json.loads(out.stdout)[WARMUP:]
    finally:
        load.kill()
        load.wait()
    stats = {mode: _stats(s) for mode, s in samples.items()}
    return {
        "benchmark": "threads",
        "ticks": ticks,
        "rounds": rounds,
        "load": "one busy process on another core",
        "tick": stats,
        "ratio_default_over_single": stats["default"]["median_ms"] / stats["single"]["median_ms"],
        "cpus": os.cpu_count(),
    }
