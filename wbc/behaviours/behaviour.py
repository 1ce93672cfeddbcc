"""A behaviour is data over time: a schedule of phases, each a contact set and the tasks it uses,
with references set every tick — built from the library's own tasks and contacts, run by the
ordinary :class:`wbc.controller.Controller`.

Contact transitions follow Ch. 5.3: a contact about to break (``Phase.releasing``) has its
normal-force bound driven smoothly to zero over the phase, so that its force is already zero
when it leaves the dynamics; a contact just made (``Phase.making``) has its bound, the force the
controller may *expect* of it, ramped up from zero over ``Behaviour.ramp`` s. The torques then
never jump at a change of contact state. ``abrupt=True`` switches contacts at once instead, to
measure the difference.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from robots import Robot
from tasks.base import Task
from tasks.contact import Contact
from tasks.limits import JointLimits, TorqueLimits
from tasks.stack import Hierarchy, Level, Stack
from wbc.behaviours.gait import smooth


TRANSITION_SUPPORT = 0.3
"""Fraction of a contact's CoP region left to it at zero force during a transition."""


@dataclass(frozen=True)
class Sensed:
    """What a phase's entry condition may read: the time (s), the robot (updated at this tick's
    state) and the names of the robot's bodies the simulator reports touching the world."""

    t: float
    robot: Robot
    touching: frozenset[str]


@dataclass(frozen=True)
class Phase:
    """One stretch of a behaviour.

    ``contacts`` names the contacts held during it and ``tasks`` the behaviour's optional tasks
    it uses (the others are always on). It lasts ``duration`` s, or, with ``ends_when``, until
    that condition holds, checked from ``earliest`` s into the phase on (``duration`` is then
    its expected longest: the phase goes on beyond it, and the run reports the overrun).
    ``releasing`` contacts break at its end (force bound driven to zero over the phase);
    ``making`` contacts are made at its start (force bound ramped up).
    """

    name: str
    duration: float
    contacts: tuple[str, ...]
    tasks: tuple[str, ...] = ()
    releasing: tuple[str, ...] = ()
    making: tuple[str, ...] = ()
    ends_when: Callable[[Sensed], bool] | None = None
    earliest: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"phase {self.name!r}: duration must be > 0 s, got {self.duration}")
        stray = sorted((set(self.releasing) | set(self.making)) - set(self.contacts))
        if stray:
            raise ValueError(f"phase {self.name!r}: releasing/making name contacts it does not hold: {stray}")


class Behaviour:
    """Phases over the contacts and the task hierarchy of one robot (see the module docstring).

    ``levels`` is the whole hierarchy, highest first; tasks named in ``optional`` are on only in
    the phases that list them. ``ramp`` is how long (s) a made contact's force bound takes to
    rise; ``ramp_force`` (N) the bound ramps go between and zero (default: 1.5 × the robot's
    weight). ``surfaces`` gives the physical extent (l_x, l_y) m of a contact's surface where it
    is larger than the CoP region the controller is allowed (the runner measures the simulated
    CoP against it). Subclasses set the references in :meth:`references`.
    """

    name = "behaviour"
    scene: str | tuple = "ground"
    """A scene name of ``wbc.sim.scenes.SCENES``, or the scene objects themselves."""
    noslip_iterations = 10
    """MuJoCo's noslip iterations for this behaviour's simulation (see ``wbc.sim.Simulation``):
    the ground's friction without creep; 0 where a compliant contact must keep its own forces."""
    grasps: tuple[str, ...] = ()
    """Robot sites that grasp the scene (``wbc.sim.Simulation(grasps=...)``): the runner closes
    a site's grasp while a phase holds a grasp contact on that frame, and opens it otherwise."""
    grasp_torque = False
    """Whether those grasps hold the site's orientation too (MuJoCo's weld), not only its position."""

    def __init__(
        self,
        robot: Robot,
        q0: np.ndarray,
        contacts: Sequence[Contact],
        levels: Sequence[Sequence[Task]],
        phases: Sequence[Phase],
        optional: Sequence[str] = (),
        limits: Sequence[TorqueLimits | JointLimits] = (TorqueLimits(), JointLimits()),
        ramp: float = 0.1,
        ramp_force: float | None = None,
        surfaces: Mapping[str, tuple[float, float]] | None = None,
    ):
        self.robot, self.q0 = robot, np.asarray(q0, dtype=float).copy()
        self.contacts = {c.name: c for c in contacts}
        self.levels = [list(level) for level in levels]
        self.tasks = {t.name: t for level in self.levels for t in level}
        self.optional = frozenset(optional)
        self.phases = list(phases)
        self.limits = list(limits)
        self.ramp = float(ramp)
        weight = robot.mass * float(np.linalg.norm(robot.model.gravity.linear))
        self.ramp_force = 1.5 * weight if ramp_force is None else float(ramp_force)
        self._f_max = {name: c.f_max for name, c in self.contacts.items()}
        self._f_min = {name: c.f_min for name, c in self.contacts.items()}
        self._size = {name: tuple(c.size) for name, c in self.contacts.items()}
        self._stacks: dict[tuple, Stack] = {}
        self._surfaces = dict(surfaces or {})
        unknown = sorted({n for p in self.phases for n in p.contacts if n not in self.contacts})
        unknown += sorted({n for p in self.phases for n in p.tasks if n not in self.optional})
        if unknown or not self.phases:
            raise ValueError(f"behaviour {self.name!r}: phases name unknown contacts or non-optional tasks {unknown}"
                             f" (contacts {sorted(self.contacts)}, optional tasks {sorted(self.optional)})")

    @property
    def duration(self) -> float:
        """The schedule's length if every phase runs its full duration, s."""
        return float(sum(p.duration for p in self.phases))

    def surface(self, contact: str) -> tuple[float, float]:
        """The physical extent (l_x, l_y) m of a contact's surface (default: its CoP region)."""
        return self._surfaces.get(contact, self._size[contact])

    def references(self, phase: Phase, s: float, t: float) -> None:
        """Set the tasks' references for time t (s) of the behaviour, s (s) into ``phase``."""

    def sense(self, sim) -> dict[str, np.ndarray]:
        """The measured forces of the held compliant contacts, for ``Controller.tick(sensed=...)``
        (contact name → its ``dim`` components on the environment, contact frame, N). None here."""
        return {}

    def observe(self, sim, phase: Phase, t: float) -> None:
        """Called after each tick: record what this behaviour's own metrics need."""

    def metrics(self) -> dict:
        """This behaviour's own metrics, added to the runner's."""
        return {}

    def stack(self, phase: Phase) -> Stack:
        """The stack of ``phase``: its contacts, the always-on tasks and its optional ones."""
        key = (phase.contacts, phase.tasks)
        if key not in self._stacks:
            levels = [[t for t in level if t.name not in self.optional or t.name in phase.tasks] for level in self.levels]
            hierarchy = Hierarchy([Level(level) for level in levels if level])
            self._stacks[key] = Stack(hierarchy, [self.contacts[n] for n in phase.contacts], self.limits)
        return self._stacks[key]

    def bound_contacts(self, phase: Phase, s: float, abrupt: bool) -> None:
        """Set each held contact's normal-force bound at s (s) into ``phase`` (5.3 ramps).

        The centre-of-pressure region of a plane or line contact shrinks with its force, to
        ``TRANSITION_SUPPORT`` of its size at zero force: a foot carrying little weight cannot hold
        a moment at its edge without tipping (measured, ``run(Walk(robot, straight(1.2, 0.3)))``
        with ``TRANSITION_SUPPORT`` = 1: 0.52 % of loaded contact ticks had the simulated CoP on
        the sole's edge; with 0.3: 0.01 %)."""
        for name in phase.contacts:
            contact, f_max, size = self.contacts[name], self._f_max[name], self._size[name]
            level = None
            if not abrupt and name in phase.releasing:
                level = 1.0 - smooth(s / phase.duration)[0]
            elif not abrupt and name in phase.making and s < self.ramp:
                level = smooth(s / self.ramp)[0]
            if level is not None:
                f_max = min(f_max, self.ramp_force * level)
                shrink = TRANSITION_SUPPORT + (1.0 - TRANSITION_SUPPORT) * level
                size = (size[0] * shrink, size[1] * shrink)
            if size != contact.size:
                contact.size = size
            f_min = min(self._f_min[name], f_max)
            if (f_min, f_max) != (contact.f_min, contact.f_max):
                contact.set_force_bounds(f_min, f_max)


class Schedule:
    """Which phase of ``behaviour`` is under way: timed phases end after their duration, the
    others when their entry condition holds. Records every phase's start (``log``)."""

    def __init__(self, behaviour: Behaviour):
        self.behaviour = behaviour
        self.index, self.start = 0, 0.0
        self.log: list[tuple[str, float]] = [(behaviour.phases[0].name, 0.0)]
        self.overruns: list[str] = []
        self._t = 0.0

    @property
    def phase(self) -> Phase:
        return self.behaviour.phases[self.index]

    @property
    def finished(self) -> bool:
        return self.index == len(self.behaviour.phases) - 1 and self._elapsed_beyond(self.phase.duration)

    def _elapsed_beyond(self, duration: float) -> bool:
        return self._t - self.start >= duration - 1e-9

    def advance(self, sensed: Sensed) -> tuple[Phase, float]:
        """The phase under way at ``sensed.t`` and the time (s) into it."""
        self._t = sensed.t
        while self.index + 1 < len(self.behaviour.phases):
            phase = self.phase
            if phase.ends_when is not None:
                if self._t - self.start < phase.earliest or not phase.ends_when(sensed):
                    if self._elapsed_beyond(phase.duration) and phase.name not in self.overruns:
                        self.overruns.append(phase.name)
                    break
            elif not self._elapsed_beyond(phase.duration):
                break
            self.start = sensed.t if phase.ends_when is not None else self.start + phase.duration
            self.index += 1
            self.log.append((self.phase.name, self.start))
        return self.phase, sensed.t - self.start
