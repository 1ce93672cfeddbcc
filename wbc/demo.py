"""Demos a new user runs first (``wbc demo stand | walk | jump | wipe | climb``): a behaviour of
:mod:`wbc.behaviours` on the humanoid in MuJoCo under either back-end, recorded for Meshcat and
measured (see :func:`wbc.behaviours.run` for the metrics).

* ``stand``: balance on both feet (Ch. 5.4.1), pushed once on the torso; ``find_push_limit``
  searches the largest push it survives.
* ``walk``: 3.3 m straight in 0.3 m steps, then a 90° left turn while walking (Ch. 5.4.2).
* ``jump``: squat, thrust, flight, landing and standing (Ch. 5.4.3).
* ``wipe``: walk to a window, press a sponge on it at 10 N with the Active Observer (or the PI
  law) and wipe circles while stepping sideways along it (Ch. 5.4.5).
* ``climb``: climb ``rungs`` rungs of a 55° ladder, one limb at a time (Ch. 5.4.4).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

import robots
from wbc.behaviours import Push, run
from wbc.behaviours.climb import Climb
from wbc.behaviours.jump import Jump
from wbc.behaviours.runner import body_of
from wbc.behaviours.stand import Stand
from wbc.behaviours.walk import Walk
from wbc.behaviours.wipe import FORCE_LAWS, Wipe
from wbc.stacks import frames_of

DEMOS = ("stand", "walk", "jump", "wipe", "climb")
DIRECTIONS = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0])}
"""Push directions: x from behind (the robot faces +x), y from its right side."""
STAND_DURATION = 3.0
"""Default length (s) of the standing demo."""
PUSH_SEARCH_HIGH, PUSH_SEARCH_RESOLUTION = 800.0, 10.0
"""The push-limit search's ceiling and step (N)."""
ANALYTIC_NOTE = (
    "the analytic back-end is the thesis's closed form: it holds the contacts as equalities and no "
    "inequality — no unilateral force, friction cone, CoP, torque or joint limit — so what it "
    "commands may pull on the ground or exceed the motors; the metrics say what happened"
)


def demo(
    name: str,
    backend: str = "hqp",
    duration: float | None = None,
    push: float = 0.0,
    push_time: float | None = None,
    push_duration: float = 0.1,
    push_direction: str = "x",
    abrupt: bool = False,
    html: str | Path | None = None,
    live: bool = False,
    progress: Callable[[str], None] | None = None,
    force_law: str = "aob",
    robot: str = "humanoid",
    srdf: str | Path | None = None,
    rungs: int | None = None,
) -> dict:
    """Run the demo ``name`` (see ``DEMOS``) and return its metrics.

    A push of ``push`` N along ``push_direction`` ("x" or "y") acts on the torso for
    ``push_duration`` s from ``push_time`` s (default: 1 s standing, mid-walk, at the squat).
    ``abrupt`` switches contacts without the 5.3 force ramps. ``force_law`` ("aob" or "pid") is
    the wiping demo's force controller. ``robot`` (with ``srdf``) is what ``robots.load`` takes —
    a name or a URDF/MJCF file — for the standing demo; the others are the built-in humanoid's.
    ``rungs`` is how many rungs the climbing demo climbs (default 4). Bad values raise ``ValueError`` naming the option and what is allowed.
    """
    if name not in DEMOS:
        raise ValueError(f"unknown demo {name!r}; choose from {DEMOS}")
    if push_direction not in DIRECTIONS:
        raise ValueError(f"push direction must be one of {sorted(DIRECTIONS)}, got {push_direction!r}")
    if not (np.isfinite(push) and push >= 0):
        raise ValueError(f"--push must be a force ≥ 0 N, got {push}")
    if not push_duration > 0:
        raise ValueError(f"--push-duration must be > 0 s, got {push_duration}")
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"--duration must be > 0 s, got {duration}")
    if force_law not in FORCE_LAWS:
        raise ValueError(f"--force-law must be one of {FORCE_LAWS}, got {force_law!r}")
    if force_law != "aob" and name != "wipe":
        raise ValueError("--force-law chooses the wiping demo's force controller: use it with 'wbc demo wipe'")
    if (robot != "humanoid" or srdf is not None) and name != "stand":
        raise ValueError(f"--robot and --srdf work with 'wbc demo stand'; {name!r} is built for the built-in humanoid")
    if rungs is not None and name != "climb":
        raise ValueError("--rungs is how far the climbing demo climbs: use it with 'wbc demo climb'")
    model = robots.load(robot, srdf=srdf)
    if name == "wipe":
        behaviour = Wipe(model, force_law=force_law)
    elif name == "climb":
        behaviour = Climb(model, 4 if rungs is None else rungs)
    else:
        behaviour = _behaviour(name, model, duration)
    length = duration if duration is not None else behaviour.duration + (0.0 if name == "stand" else 1.0)
    if push_time is None:
        push_time = {"stand": 1.0, "walk": 0.45 * length, "jump": 0.5, "wipe": 0.45 * length, "climb": 0.45 * length}[name]
    if push > 0 and push_time >= length:
        raise ValueError(f"the push at {push_time} s would come after the end of the run ({length} s); "
                         f"lengthen --duration or move --push-time")
    torso = body_of(model, frames_of(model).torso)
    pushes = [Push(push_time, tuple(push * DIRECTIONS[push_direction]), push_duration, torso)] if push > 0 else []
    result = run(behaviour, backend, length, pushes, abrupt, html, live, progress=progress)
    if backend == "analytic":
        result["backend_note"] = ANALYTIC_NOTE
    return result


def find_push_limit(
    direction: str,
    backend: str = "hqp",
    push_duration: float = 0.1,
    high: float = PUSH_SEARCH_HIGH,
    resolution: float = PUSH_SEARCH_RESOLUTION,
    progress: Callable[[str], None] | None = None,
    robot: str = "humanoid",
    srdf: str | Path | None = None,
) -> float:
    """The largest push (N, to ``resolution``) on the torso along ``direction`` for
    ``push_duration`` s that the standing humanoid survives: bisection over multiples of
    ``resolution`` in [0, ``high``] N, one 3 s standing run per trial with the push at 1 s (of
    ``robot``, as :func:`demo` takes it). If it
    survives ``high`` itself, ``high`` is returned (the search's ceiling, not a limit)."""

    def stands(force: float) -> bool:
        outcome = demo("stand", backend, STAND_DURATION, force, 1.0, push_duration, direction, robot=robot, srdf=srdf)
        if progress is not None:
            progress(f"push limit {direction}: {force:g} N for {push_duration:g} s: {'fell' if outcome['fell'] else 'stood'}")
        return not outcome["fell"]

    if stands(high):
        return high
    survived, fell = 0.0, high
    while fell - survived > resolution:
        force = survived + resolution * max(1, int((fell - survived) / resolution) // 2)
        if stands(force):
            survived = force
        else:
            fell = force
    return survived


def _behaviour(name: str, robot: robots.Robot, duration: float | None):
    if name == "stand":
        return Stand(robot, STAND_DURATION if duration is None else duration)
    if name == "walk":
        return Walk(robot)
    return Jump(robot)
