"""Peer comparison: our strict QP hierarchy against TSID and placo on the same humanoid problem.

The problem: the humanoid standing on both feet (two rigid 6D sole contacts, μ = 0.8, soles
0.25 × 0.11 m) with three levels, CoM / chest + hip orientation / posture, evaluated at a smooth
sequence of states (1 kHz, recorded while our controller sways the CoM sideways in the MuJoCo
simulation, :func:`swaying_states`). Every controller sees the same states, the same targets and
the same gains; the peers are weighted QPs, so our levels become weights (``PEER_LEVEL_WEIGHTS``).

The peers run in their own virtual environment (TSID's wheels need Pinocchio 3.4, we use 3.8),
created on first use with ``PEER_PINS`` (:func:`ensure_peer_venv`), through the standalone script
``wbc/peers/run_peer.py`` (JSON job on stdin, JSON result on stdout). Timing is interleaved,
ours, tsid, placo, ours, ... for several rounds over the same states, so that machine noise hits
every contestant alike; the figure that holds on a noisy machine is the ratio ours/peer of the
per-round medians (> 1: ours is slower).

Times are wall times (``time.perf_counter``) per control tick, in s inside and ms in the report:
ours is ``Controller.tick`` in full (Pinocchio update, task rows, the QP cascade); a peer's is its
model update plus its solve (``run_peer.py`` documents the split of each library).
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

import robots
from robots import Robot
from tasks.contact import Contact
from tasks.motion import CoMTask, FrameTask, PostureTask
from tasks.stack import Stack
from wbc import formulation
from wbc.controller import Command, Controller
from wbc.hqp.qp import installed_solvers
from wbc.peers import RUN_PEER
from wbc.sim import Simulation, scene

PEERS = ("tsid", "placo")
"""Peers ``run_peer.py`` knows."""
PEER_PINS = ("pin==3.4.0", "placo==0.9.16", "tsid==1.7.1", "cmeel-urdfdom<5", "cmeel-tinyxml2<11")
"""The peer venv's packages: the newest all-wheel set with TSID (TSID for Pinocchio 3.8 only builds from source)."""
PEER_LEVEL_WEIGHTS = (1e6, 1e3, 1.0)
"""Weight of each of our levels in the peers' single weighted QP (CoM, orientations, posture): a
factor 10³ per level, so that the weighted optimum is close to the strict one where the upper
levels can be met (then the peers' q̈ is within ~0.1 % of ours on the swaying states)."""
PEER_REGULARISATION = 1e-5
"""TSID's contact-force regularisation weight and placo's torque cost (N⁻², (N·m)⁻²)."""
WARMUP_TICKS = 1
"""Ticks at the start of every run left out of the statistics (solver set-up, first allocations)."""
CONTACT_FRAMES = ("l_sole", "r_sole")
SOLE_SIZE = (0.25, 0.11)
"""Sole length (x) and width (y), m."""
MU = 0.8
"""Friction coefficient of the soles."""


# ---- the problem ----------------------------------------------------------------------------------


def make_stack(robot: Robot, q0: np.ndarray) -> Stack:
    """Our stack: CoM / (chest ``torso`` + hip ``pelvis`` orientation) / posture, targets taken at q0.

    Two plane contacts on the soles. The robot is left updated at (q0, 0).
    """
    robot.update(q0, np.zeros(robot.nv))
    feet = [Contact(f, "plane", mu=MU, size=SOLE_SIZE) for f in CONTACT_FRAMES]
    orientation = ("rx", "ry", "rz")
    chest = FrameTask("torso", target=robot.frame_placement("torso").copy(), axes=orientation, name="chest")
    hip = FrameTask("pelvis", target=robot.frame_placement("pelvis").copy(), axes=orientation, name="hip")
    stack = Stack(CoMTask(robot.com.copy()) / (chest + hip) / PostureTask(q0[7:].copy()), contacts=feet)
    stack.validate(robot)
    return stack


def peer_problem(robot: Robot, stack: Stack) -> dict:
    """The job for ``run_peer.py`` without states and peer: robot MJCF, tasks, contacts (JSON-ready).

    Only the tasks of :func:`make_stack` translate (CoM, orientation-only frame tasks, a posture of
    every actuated joint); another task raises ``ValueError``.
    """
    if len(stack.levels) > len(PEER_LEVEL_WEIGHTS):
        raise ValueError(f"the peers' weights cover {len(PEER_LEVEL_WEIGHTS)} levels, the stack has {len(stack.levels)}")
    problem: dict = {"mjcf": robot.xml, "joints": list(robot.actuated_joints), "orientations": []}
    for level, weight in zip(stack.levels, PEER_LEVEL_WEIGHTS):
        for task in level.tasks:
            gains = {"kp": getattr(task, "kp", None), "kd": getattr(task, "kd", None), "weight": weight * task.weight}
            if isinstance(task, CoMTask) and task.axes == ("x", "y", "z"):
                problem["com"] = {"target": task.target.tolist(), **gains}
            elif isinstance(task, FrameTask) and task.axes == ("rx", "ry", "rz") and task.expressed_in == "world":
                target = task.target.rotation.tolist()
                problem["orientations"].append({"name": task.name, "frame": task.frame, "target": target, **gains})
            elif isinstance(task, PostureTask) and task.joints is None:
                problem["posture"] = {"target": np.asarray(task.target, dtype=float).tolist(), **gains}
            else:
                raise ValueError(f"task {task.name!r} has no peer equivalent here")
    if any(not c.rigid or c.kind != "plane" for c in stack.contacts):
        raise ValueError("the peers take rigid plane contacts only")
    problem["contacts"] = [
        {"frame": c.frame, "mu": c.mu, "size": list(c.size), "f_min": c.f_min, "f_max": c.f_max}
        for c in stack.rigid_contacts
    ]
    problem["regularisation"] = PEER_REGULARISATION
    return problem


def default_problem() -> dict:
    """:func:`peer_problem` of :func:`make_stack` on the humanoid standing (configuration "stand")."""
    robot = robots.load("humanoid")
    return peer_problem(robot, make_stack(robot, robot.configuration("stand")))


def make_job(problem: dict, states: Sequence[tuple[np.ndarray, np.ndarray]], peer: str, dt: float = 1e-3) -> dict:
    """The JSON job of one peer run: ``problem`` plus the states (q, v) and the tick ``dt`` (s)."""
    if peer not in PEERS:
        raise ValueError(f"unknown peer {peer!r}; choose from {PEERS}")
    return {
        **problem,
        "peer": peer,
        "dt": dt,
        "q": [np.asarray(q, dtype=float).tolist() for q, _ in states],
        "v": [np.asarray(v, dtype=float).tolist() for _, v in states],
    }


def our_ticks(
    robot: Robot,
    q0: np.ndarray,
    states: Sequence[tuple[np.ndarray, np.ndarray]],
    counts: Counter | None = None,
    solver: str = "proxqp",
) -> list[Command]:
    """Our HQP controller with ``solver``, freshly built on :func:`make_stack`, ticked through
    ``states`` in order; its stage tallies are added to ``counts``."""
    controller = Controller(robot, make_stack(robot, q0), backend="hqp", solver=solver)
    commands = [controller.tick(q, v, t=i * 1e-3) for i, (q, v) in enumerate(states)]
    if counts is not None:
        counts.update(controller.hqp.counts)
    return commands


def swaying_states(
    robot: Robot,
    q0: np.ndarray,
    duration: float = 0.5,
    amplitude: float = 0.02,
    frequency: float = 1.0,
    lead_in: float = 0.1,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """States (q, v) at 1 kHz while our controller sways the CoM target sideways, simulated on the ground.

    The CoM target moves by ``amplitude`` (m) · sin(2π ``frequency`` (Hz) t) along y from q0 at
    rest; the states of the first ``lead_in`` s are dropped (at rest every task is met by q̈ = 0,
    a trivial first tick), the next ``duration`` s are returned, each the state the controller is
    given at that tick.
    """
    stack = make_stack(robot, q0)
    com = stack.levels[0].tasks[0]
    centre = com.target.copy()
    controller = Controller(robot, stack, backend="hqp")
    sim = Simulation(robot, scene("ground"), q0=q0)
    states = []
    skip = round(lead_in / sim.timestep)
    for _ in range(skip + round(duration / sim.timestep)):
        com.target = centre + np.array([0.0, amplitude * np.sin(2 * np.pi * frequency * sim.t), 0.0])
        q, v = sim.state()
        states.append((q, v))
        sim.step(controller.tick(q, v, t=sim.t).tau)
    return states[skip:]


# ---- the peer venv and runs -----------------------------------------------------------------------


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def default_peer_venv() -> Path:
    """``$XDG_CACHE_HOME/wbc/peers-venv`` (``~/.cache/wbc/peers-venv`` by default)."""
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "wbc" / "peers-venv"


def _run(command: list[str], what: str) -> None:
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        tail = "\n".join(done.stderr.strip().splitlines()[-15:])
        raise RuntimeError(f"{what}: `{' '.join(command)}` failed (exit {done.returncode}); stderr ends:\n{tail}")


def ensure_peer_venv(venv: Path | None = None, log: Callable[[str], None] = _log) -> Path:
    """The peer venv's python, creating the venv with ``PEER_PINS`` if it is missing or stale.

    A venv counts as ready when its marker file lists exactly ``PEER_PINS`` (written after the
    install and an import check passed). Creation takes a few minutes (downloads); failures raise
    ``RuntimeError`` naming the command and the end of its stderr.
    """
    venv = venv or default_peer_venv()
    python = venv / "bin" / "python"
    marker = venv / "wbc-peer-pins.txt"
    pins = "\n".join(PEER_PINS) + "\n"
    if python.exists() and marker.exists() and marker.read_text() == pins:
        log(f"peer venv: {venv}")
        return python
    log(f"peer venv: creating {venv} with {' '.join(PEER_PINS)} (once; a few minutes)")
    _run([sys.executable, "-m", "venv", "--clear", str(venv)], "creating the peer venv")
    _run([str(python), "-m", "pip", "install", "--disable-pip-version-check", *PEER_PINS], "installing the peers")
    _run([str(python), "-c", "import pinocchio, placo, tsid.tsid_pywrap"], "checking the peer venv")
    marker.write_text(pins)
    log(f"peer venv: ready at {venv}")
    return python


def run_peer(python: Path | str, job: dict) -> dict:
    """Run ``run_peer.py`` on ``job`` with interpreter ``python``; its JSON result (see the script)."""
    done = subprocess.run([str(python), str(RUN_PEER)], input=json.dumps(job), capture_output=True, text=True, check=False)
    if done.returncode != 0:
        tail = "\n".join(done.stderr.strip().splitlines()[-15:])
        raise RuntimeError(f"peer {job['peer']!r}: `{python} {RUN_PEER}` failed (exit {done.returncode}); stderr ends:\n{tail}")
    result = json.loads(done.stdout)
    if len(result["failed"]) == len(job["q"]):
        raise RuntimeError(f"peer {job['peer']!r}: every solve failed")
    return result


# ---- statistics -----------------------------------------------------------------------------------


def interleaved(contestants: Sequence[str], rounds: int) -> list[str]:
    """Run order: every contestant once per round, in the given order, ``rounds`` times."""
    if rounds < 1:
        raise ValueError(f"rounds must be ≥ 1, got {rounds}")
    return [name for _ in range(rounds) for name in contestants]


def stats_ms(samples_s: Sequence[float]) -> dict[str, float]:
    """Median, 90th and 99th percentiles (ms) and count of per-tick times given in s."""
    ms = np.asarray(samples_s, dtype=float) * 1e3
    p90, p99 = np.percentile(ms, [90, 99])
    return {"median_ms": float(np.median(ms)), "p90_ms": float(p90), "p99_ms": float(p99), "n": int(ms.size)}


def summarise(rounds_s: dict[str, list[list[float]]], reference: str = "ours", warmup: int = WARMUP_TICKS) -> dict:
    """Statistics of every contestant and the ratios ``reference``/other.

    ``rounds_s`` maps a contestant to its per-round lists of per-tick times (s). The first
    ``warmup`` ticks of each round are dropped. Per contestant: pooled median/p90 (ms) and each
    round's median. Per other contestant, ratios: ``median`` is the median over rounds of the
    round's median ratio (the robust figure), ``pooled_median`` and ``p90`` compare pooled statistics.
    """
    kept = {name: [r[warmup:] for r in rounds] for name, rounds in rounds_s.items()}
    if any(not r for rounds in kept.values() for r in rounds):
        raise ValueError(f"every round needs more than {warmup} ticks")
    stats = {}
    for name, rounds in kept.items():
        stats[name] = stats_ms([t for r in rounds for t in r])
        stats[name]["round_median_ms"] = [float(np.median(r)) * 1e3 for r in rounds]
    ratios = {}
    ours = stats[reference]
    for name, s in stats.items():
        if name == reference:
            continue
        per_round = [a / b for a, b in zip(ours["round_median_ms"], s["round_median_ms"])]
        ratios[name] = {
            "median": float(np.median(per_round)),
            "per_round": per_round,
            "pooled_median": ours["median_ms"] / s["median_ms"],
            "p90": ours["p90_ms"] / s["p90_ms"],
            "p99": ours["p99_ms"] / s["p99_ms"],
        }
    return {"stats": stats, "ratios": ratios}


def run_peers(
    states: Sequence[tuple[np.ndarray, np.ndarray]],
    ours: Mapping[str, Callable[[Sequence[tuple[np.ndarray, np.ndarray]]], Sequence[float]]],
    peers: Sequence[str] = PEERS,
    rounds: int = 5,
    *,
    problem: dict | None = None,
    python: Path | str | None = None,
) -> dict:
    """Time each of ``ours`` and each peer on ``states``, interleaved over ``rounds`` rounds.

    ``ours`` maps a name (a solver option) to a function that runs our controller on the states
    and returns its per-tick times (s); ``problem`` is the peers' job without states (default:
    :func:`default_problem`); ``python`` runs ``run_peer.py`` (default: the peer venv, created on
    first use). Returns every contestant's statistics, the ratios of each of ours to each peer
    (:func:`summarise`), the run order, each peer's library facts and timing split (its update
    and solve separately, ms), and each peer's joint accelerations at the first tick.
    """
    problem = problem or default_problem()
    python = python or ensure_peer_venv()
    jobs = {peer: make_job(problem, states, peer) for peer in peers}
    order = interleaved([*ours, *peers], rounds)
    times: dict[str, list[list[float]]] = {name: [] for name in [*ours, *peers]}
    parts: dict[str, dict[str, list[float]]] = {peer: {"update": [], "solve": []} for peer in peers}
    facts: dict[str, dict] = {}
    for name in order:
        if name in ours:
            times[name].append([float(t) for t in ours[name](states)])
            continue
        result = run_peer(python, jobs[name])
        times[name].append([u + s for u, s in zip(result["update_s"], result["solve_s"])])
        parts[name]["update"] += result["update_s"][WARMUP_TICKS:]
        parts[name]["solve"] += result["solve_s"][WARMUP_TICKS:]
        facts[name] = {key: result[key] for key in ("library", "version", "pinocchio", "solver", "n_variables", "split")}
        facts[name]["failed_ticks"] = len(result["failed"])
        facts[name]["first_tick_qdd"] = result["qdd"][0]
    stats, ratios = {}, {}
    for name in ours:
        summary = summarise({name: times[name], **{peer: times[peer] for peer in peers}}, reference=name)
        stats.update(summary["stats"])
        ratios[name] = summary["ratios"]
    for peer in peers:
        facts[peer]["update"] = stats_ms(parts[peer]["update"])
        facts[peer]["solve"] = stats_ms(parts[peer]["solve"])
    return {
        "rounds": rounds,
        "ticks": len(states),
        "warmup_ticks_excluded": WARMUP_TICKS,
        "order": order,
        "time": stats,
        "ratio_ours_over_peer": ratios,
        "peers": facts,
    }


# ---- agreement ------------------------------------------------------------------------------------


def first_tick_agreement(
    robot: Robot, stack: Stack, state: tuple[np.ndarray, np.ndarray], qdd: dict[str, Sequence[float] | None]
) -> dict:
    """How each contestant's joint accelerations meet the tasks and contacts at ``state``.

    ``qdd`` maps a contestant ("ours" among them) to its q̈ (nv,), or None where its solve failed
    (reported as such). Per contestant: the task accelerations J q̈ + J̇q̇ of every level but the
    last (CoM m/s², orientations rad/s²); per task the residual ‖J q̈ + J̇q̇ − f*‖; the contact
    residual ‖J_c q̈ + J̇_c q̇‖; ‖q̈‖; for the others, the distance of each task acceleration to ours and
    ‖q̈ − q̈_ours‖. Ours, a strict hierarchy, meets the upper levels exactly and the posture only
    within their null space; a weighted peer meets each only up to its weight, so the two agree
    on the CoM and orientation accelerations (where both meet the task) and need not on posture.
    """
    robot.update(*state)
    p = formulation.build(robot, stack)
    ours = qdd["ours"]
    rows = [r for level in p.levels for r in level]
    report: dict = {}
    for name, a in qdd.items():
        if a is None:
            report[name] = {"failed": True}
            continue
        a = np.asarray(a, dtype=float)
        entry = {
            "task_acceleration": {r.name: (r.J @ a + r.drift).tolist() for level in p.levels[:-1] for r in level},
            "task_residual": {r.name: float(np.linalg.norm(r.J @ a + r.drift - r.desired)) for r in rows},
            "contact_residual": float(np.linalg.norm(p.Jc @ a + p.Jc_drift)),
            "qdd_norm": float(np.linalg.norm(a)),
        }
        if name != "ours":
            entry["task_acceleration_distance_to_ours"] = {r.name: float(np.linalg.norm(r.J @ (a - ours))) for r in rows}
            entry["qdd_distance_to_ours"] = float(np.linalg.norm(a - ours))
        report[name] = entry
    return report


def peer_report(rounds: int = 5, python: Path | str | None = None, solvers: Sequence[str] | None = None) -> dict:
    """The whole peer comparison with defaults (humanoid, 0.5 s of swaying states), JSON-ready.

    ``python`` runs the peers (default: the peer venv, created on first use); each of our QP
    ``solvers`` (default: ProxQP, DAQP and quadprog where installed) is timed as a contestant of its own, and its stage tallies are reported (how many
    stages needed a QP, were solved from the previous tick's active set, were certified, fell
    back to DAQP, stayed uncertified, and how many solved a run of met levels as one stage or tried and undid it).
    """
    if solvers is None:
        solvers = [s for s in ("proxqp", "daqp", "quadprog") if s in installed_solvers()]
    robot = robots.load("humanoid")
    q0 = robot.configuration("stand")
    states = swaying_states(robot, q0)
    problem = peer_problem(robot, make_stack(robot, q0))
    counts: dict[str, Counter] = {solver: Counter() for solver in solvers}

    def timed(solver: str) -> Callable[[Sequence[tuple[np.ndarray, np.ndarray]]], list[float]]:
        return lambda s: [c.timings["total"] for c in our_ticks(robot, q0, s, counts[solver], solver)]

    ours = {f"ours:{solver}": timed(solver) for solver in solvers}
    result = run_peers(states, ours, rounds=rounds, problem=problem, python=python)
    first = {"ours": our_ticks(robot, q0, states[:1])[0].qdd}
    first.update({peer: facts["first_tick_qdd"] for peer, facts in result["peers"].items()})
    return {
        "benchmark": "peers",
        "robot": "humanoid",
        "problem": "two 6D sole contacts; CoM / chest+hip orientation / posture (ours strict, peers weighted "
        f"{list(PEER_LEVEL_WEIGHTS)})",
        "states": {
            "count": len(states),
            "rate_hz": 1000,
            "motion": "recorded from t = 0.1 s while our controller sways the CoM target ±0.02 m in y at 1 Hz "
            "(MuJoCo, ground); every controller's targets stay at the standing pose",
        },
        **result,
        "our_qp_stages": {
            f"ours:{solver}": {key: c[key] for key in ("qp", "warm", "certified", "fallback", "uncertified", "optimal at its start", "met in one stage", "one stage undone")}
            for solver, c in counts.items()
        },
        "first_tick": first_tick_agreement(robot, make_stack(robot, q0), states[0], first),
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
    }
