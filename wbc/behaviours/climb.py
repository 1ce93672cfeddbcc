"""Climbing a ladder (Ch. 5.4.4, Fig. 5.10): hands grasping rungs, feet standing on rungs, one
limb moving at a time, the body one rung higher after each cycle of four moves.

A cycle moves the left foot, the left hand, the right foot and the right hand up one rung each
(``CYCLE``). Each move is three phases (Ch. 5.3): ``unload`` drives the limb's contact force to
zero, ``move`` carries the limb along a collision-free path to the next rung with the other
three contacts held, ``load`` makes the contact again and ramps its force bound up. The path
and the whole body's motion along it are planned before the run: for each move, four
configurations (:class:`~wbc.behaviours.climb_stances.StanceSolver`, clear of the rungs and of
the robot itself by MuJoCo's distances) — the stance before, the limb lifted off its rung
(a foot straight up, ``FOOT_LIFT`` above the rung it goes to, ``FOOT_BACK`` behind; a hand
``HAND_CLEARANCE`` off the ladder), the limb above its new rung, the stance after — each with
the CoM ``COM_AHEAD`` ahead of the soles, so the feet carry the weight and the hands balance it
(5.44–5.49: the grasp forces stay inside their bounds). The configurations are solved as one
chain (:func:`plan_cycle`), so the arms that hold a rung keep their branch from one configuration
to the next, and the cycle ends on its first stance one rung up. Between them every reference
(the limb's placement, the CoM, the pelvis and torso orientations, the joints) follows the same
minimum-jerk blend, with its velocity and acceleration fed forward. A foot's move ends when the
foot touches its rung (from its descent on), and its load ramps the sole's least force up over
the whole load (5.3).

The task hierarchy: the moving limb's placement; the CoM and the pitch of each held sole about
its rung (a line contact holds no moment about its own line: without this level a sole rolls
on its rung); each held sole's moments (:class:`~tasks.internal_force.LineMomentTask`, 5.4.1: no twist, its pressure
centred); the pelvis and torso orientations with the posture. Feet are line contacts across
their rungs with μ = ``FOOT_MU`` and at least ``FOOT_LOAD`` N while held (the controller keeps
``FOOT_MARGIN`` above it); hands are grasps holding force and moment (MuJoCo's weld,
``Simulation(grasp_torque=True)``) within ``HAND_FORCE`` N per world component. The last stage
spends each motor by its own limit (``TorqueLimits(effort="relative")``): with the least-norm
torque the 20 N·m wrists were at their limit on 16,925 of four rungs' 67,800 ticks. The controller
holds each command ``FORCE_MARGIN`` inside its bounds, and the metrics check a contact being made
against its own bounds, not against its load's ramp (:meth:`Climb.bound_contacts`). With point
(ball-joint) grasps the wrists, free about the grip, drifted to their limits and the climb fell
in the second move (measured while building this).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from robots import Robot
from robots.configurations import CLIMBING_LADDER, Ladder
from tasks.contact import Contact
from tasks.internal_force import LineMomentTask
from tasks.limits import JointLimits, TorqueLimits
from tasks.motion import CoMTask, FrameTask, PostureTask
from wbc.behaviours.behaviour import Behaviour, Phase, Sensed
from wbc.behaviours.climb_stances import LIMB_FRAMES, Stance, StanceSolver, places
from wbc.behaviours.gait import smooth
from wbc.behaviours.runner import body_of

CYCLE = (
    ("l_sole", Stance((0, 0), (3, 3)), Stance((1, 0), (3, 3))),
    ("l_hand", Stance((1, 0), (3, 3)), Stance((1, 0), (4, 3))),
    ("r_sole", Stance((1, 0), (4, 3)), Stance((1, 1), (4, 3))),
    ("r_hand", Stance((1, 1), (4, 3)), Stance((1, 1), (4, 4))),
)
"""One climbing cycle: (limb frame, stance before, stance after) of each move, in order."""
SOLES = ("l_sole", "r_sole")
HAND_FORCE = 450.0
"""Bound (N) of each component of a grasp's force and moment (N·m), in the world's axes (the
grasp is welded to the rung: its contact frame is the world's, ``Contact(surface=...)``, the
axes the simulated grasp force is measured in; bounded in the hand's axes instead, the
commanded force sat on its bound in the hand's frame while a world component passed it, on
2.7 % of the ticks of four rungs); the wrists' motors (20 N·m) bound the moment in fact (a
5 N·m bound on it made the climb fall in its second move)."""
FOOT_MU, FOOT_LY, FOOT_LOAD = 0.6, 0.04, 100.0
"""A sole across a rung: friction μ, the length (m) of the line its centre of pressure may use,
and the least normal force (N) it carries while held (so the hands never carry the body)."""
FOOT_MARGIN = 5.0
"""The controller holds a sole to ``FOOT_LOAD`` plus this (N), the metrics to ``FOOT_LOAD``: the
commanded force sat on its least bound while the simulated one was up to 1.1 N below it (the
model's and the simulator's contacts differ), on 0.2 % of the ticks of four rungs (measured)."""
FOOT_LIFT, FOOT_BACK, FOOT_SINK = 0.05, 0.03, 0.003
"""A foot's path (m): lifted this far above the rung it goes to, this far behind the ladder's
rungs, and aimed this far into the rung at touch-down (it lands on the rung, not above it)."""
HAND_CLEARANCE = 0.08
"""How far (m) off the ladder's plane a hand moves between rungs."""
COM_AHEAD = 0.12
"""Where the stances put the CoM: this far (m, horizontally, towards the ladder) ahead of the
soles' middle (0.22 m without it: one hand could not hold the body while the other moved)."""
WAYPOINT_TIMES = {"sole": (0.0, 0.45, 0.7, 1.0), "hand": (0.0, 0.25, 0.75, 1.0)}
"""When (fraction of the move) a foot or a hand reaches each of its move's four configurations.
A foot descends onto its rung over the last 30 % of its move: over the last 15 %, with a 5 mm
sink, it struck the rung with up to 97 N against its load's force bound, still near zero."""
UNLOAD_S, FOOT_MOVE_S, HAND_MOVE_S, LOAD_S, HOLD_S = 0.8, 2.0, 3.5, 0.5, 1.0
"""Phase durations (s): unloading a limb, moving a foot, moving a hand, loading it, and the
holds at the start and the end (phases ``start`` and ``end``)."""
FORCE_MARGIN = 2.0
"""How far (N) inside each contact's largest force the controller holds its command: on its
bound as that was ramped down, a grasp's simulated weld passed the command by 1.0–1.4 N, on 11
ticks of one rung (measured)."""
START_SINK = 0.9e-3
"""How far (m) below the plan's first stance the simulation starts, its soles that far into their
rungs: started on the rungs' surface, the robot fell onto them, its soles carrying nothing for the
first 6 ms, and settled 1.2 mm lower (measured; below 1 mm, the start-up check of penetrations
stays quiet)."""
BOUND_TOLERANCE = 1.0
"""How far (N) a simulated force may pass its bound before it counts as outside it."""
GAINS = {"limb": 400.0, "com": 60.0, "sole pitch": 100.0, "trunk": 100.0, "posture": 50.0}
"""Proportional gains (1/s²) of the tasks; each task is critically damped (K_d = 2√K_p). The
posture is the lowest level, between configurations that the closed chain of the held limbs
does not follow exactly; at 300 (on the plan before the chain) the bound violation fraction of
one rung was 0.34, at 50 0.21 (measured)."""


@dataclass(frozen=True)
class LimbMove:
    """One planned move: ``configurations`` (q, nq) at the fractions ``times`` of the move, and
    what the references take from them (the CoM, the limb's placement, the pelvis and torso
    rotations), already shifted to the rung it starts from."""

    limb: str
    times: tuple[float, ...]
    configurations: tuple[np.ndarray, ...]
    coms: tuple[np.ndarray, ...]
    placements: tuple[pin.SE3, ...]
    trunk: tuple[tuple[np.ndarray, np.ndarray], ...]

    def segment(self, x: float) -> tuple[int, float, float, float]:
        """At fraction x of the move: the segment k (between configurations k and k + 1), the
        blend σ and its first two derivatives in x."""
        x = min(max(x, 0.0), 1.0)
        k = min(int(np.searchsorted(self.times, x, side="right")) - 1, len(self.times) - 2)
        span = self.times[k + 1] - self.times[k]
        sigma, d1, d2 = smooth((x - self.times[k]) / span)
        return k, sigma, d1 / span, d2 / span**2


def waypoints(limb: str, start: np.ndarray, end: np.ndarray, ladder: Ladder = CLIMBING_LADDER) -> tuple[np.ndarray, np.ndarray]:
    """The two positions (m) between a limb's ``start`` and ``end`` on its rungs (see the module)."""
    if limb in SOLES:
        return start + [-FOOT_BACK, 0.0, end[2] - start[2] + FOOT_LIFT], end + [0.0, 0.0, FOOT_LIFT]
    off = HAND_CLEARANCE * ladder.normal
    return start + off, end + off


@functools.cache
def plan_cycle(xml: str, name: str = "humanoid") -> dict[str, tuple[np.ndarray, ...]]:
    """The four configurations of each move of ``CYCLE`` (limb frame → q before, lifted, above,
    after) for the robot of MJCF text ``xml`` on ``CLIMBING_LADDER``, solved once per process;
    ``RuntimeError`` if a stance cannot be placed clear of the ladder.

    The configurations are solved as one chain, each from the stance its move starts from, so that the
    arms holding a rung keep the branch (the elbow's swivel about the shoulder–wrist line) they
    grasped with: solved from the IK alone, the stance after the right foot's move swung the
    held left arm 2.3 rad (wrist yaw) from the waypoint before it, in the 0.3 s of the foot's
    touch-down, and the climb lost its left foot there. The cycle closes on its first stance
    one rung up (the ladder is uniform), so a second cycle starts where the first ended."""
    robot = Robot(name, xml)
    solver = StanceSolver(robot, CLIMBING_LADDER, com_ahead=COM_AHEAD)
    first = CYCLE[0][1]
    stances = {first: solver.solve(first)}
    plan = {}
    for limb, before, after in CYCLE:
        seed, middle = stances[before], []
        for point in waypoints(limb, places(before)[limb], places(after)[limb]):
            seed = solver.solve(before, seed=seed, free={limb: point})
            middle.append(seed)
        if after == first.shifted(1):
            stances[after] = raised(stances[first], CLIMBING_LADDER.rung(1) - CLIMBING_LADDER.rung(0))
        else:
            stances[after] = solver.solve(after, seed=stances[before])
        plan[limb] = (stances[before], *middle, stances[after])
    return plan


def raised(q: np.ndarray, rise: np.ndarray) -> np.ndarray:
    """The configuration q (nq) with its floating base moved by ``rise`` (3, m)."""
    return np.concatenate([q[:3] + rise, q[3:]])


def limb_move(robot: Robot, limb: str, configurations: tuple[np.ndarray, ...], rise: np.ndarray) -> LimbMove:
    """The :class:`LimbMove` of ``limb`` through ``configurations``, raised by ``rise`` (m)."""
    data = robot.model.createData()
    shifted = tuple(raised(q, rise) for q in configurations)
    coms, placements, trunk = [], [], []
    for q in shifted:
        coms.append(pin.centerOfMass(robot.model, data, q).copy())
        pin.framesForwardKinematics(robot.model, data, q)
        placements.append(data.oMf[robot.frame_id(limb)].copy())
        trunk.append(tuple(data.oMf[robot.frame_id(f)].rotation.copy() for f in (robot.frames.pelvis, robot.frames.torso)))
    if limb in SOLES:
        placements[-1].translation[2] -= FOOT_SINK
    times = WAYPOINT_TIMES["sole" if limb in SOLES else "hand"]
    return LimbMove(limb, times, shifted, tuple(coms), tuple(placements), tuple(trunk))


class Climb(Behaviour):
    """The built-in humanoid climbs ``rungs`` rungs of ``CLIMBING_LADDER`` (see the module)."""

    name = "climb"
    scene = "climb"
    grasps = ("l_hand", "r_hand")
    grasp_torque = True

    def __init__(self, robot: Robot, rungs: int = 4):
        if not (isinstance(rungs, (int, np.integer)) and 1 <= rungs <= CLIMBING_LADDER.n_rungs - 5):
            raise ValueError(f"rungs must be an integer from 1 to {CLIMBING_LADDER.n_rungs - 5} (the ladder's height), got {rungs!r}")
        if robot.frames is None or set(LIMB_FRAMES) - set(robot.frame_names):
            raise ValueError(f"climbing is planned for the built-in humanoid (frames {LIMB_FRAMES}); {robot.name!r} lacks them")
        self.ladder, self.rungs = CLIMBING_LADDER, int(rungs)
        plan = plan_cycle(robot.xml, robot.name)
        q0 = plan[CYCLE[0][0]][0]
        robot.update(q0, np.zeros(robot.nv))
        kd = {name: 2.0 * np.sqrt(kp) for name, kp in GAINS.items()}
        self.limb_tasks = {
            f: FrameTask(f, robot.frame_placement(f).copy(), kp=GAINS["limb"], kd=kd["limb"], name=f"{f} move") for f in LIMB_FRAMES
        }
        self.com = CoMTask(robot.com.copy(), kp=GAINS["com"], kd=kd["com"])
        self.sole_pitch = {
            s: FrameTask(s, pin.SE3.Identity(), axes=("ry",), kp=GAINS["sole pitch"], kd=kd["sole pitch"], name=f"{s} pitch") for s in SOLES
        }
        self.trunk = [
            FrameTask(f, robot.frame_placement(f).copy(), axes=("rx", "ry", "rz"), kp=GAINS["trunk"], kd=kd["trunk"], name=f"{f} orientation")
            for f in (robot.frames.pelvis, robot.frames.torso)
        ]
        self.posture = PostureTask(q0[7:].copy(), kp=GAINS["posture"], kd=kd["posture"])
        contacts = [Contact(s, "line", mu=FOOT_MU, size=(0.0, FOOT_LY), f_min=FOOT_LOAD + FOOT_MARGIN, level=np.eye(3)) for s in SOLES]
        contacts += [Contact(h, "plane", size=(0.1, 0.1), grasp=True, f_max=HAND_FORCE, surface=np.eye(3)) for h in ("l_hand", "r_hand")]
        self.contact_of = {c.frame: c.name for c in contacts}
        held = tuple(c.name for c in contacts)
        # Without the sole moments' level the last level's torque norm drove each sole's twist to its
        # bound μ'·F_z, and the held right foot turned 0.6 rad on its rung during the second cycle's
        # left hand move, the right hip yaw then on its joint limit (measured).
        self.sole_moments = {c.frame: LineMomentTask(c, name=f"{c.frame} moments") for c in contacts if c.frame in SOLES}
        sole_tasks = tuple(t.name for t in (*self.sole_pitch.values(), *self.sole_moments.values()))
        rise = self.ladder.rung(1) - self.ladder.rung(0)
        self.moves: list[LimbMove] = []
        phases = [Phase("start", HOLD_S, held, tasks=sole_tasks)]
        for cycle in range(self.rungs):
            for limb, _, _ in CYCLE:
                n = len(self.moves)
                self.moves.append(limb_move(robot, limb, plan[limb], cycle * rise))
                contact = self.contact_of[limb]
                moving = HAND_MOVE_S if limb not in SOLES else FOOT_MOVE_S
                others = tuple(name for name in sole_tasks if not name.startswith(limb))
                touched = self._touched(robot, limb) if limb in SOLES else None
                phases += [
                    Phase(f"unload {limb} {n}", UNLOAD_S, held, tasks=sole_tasks, releasing=(contact,)),
                    Phase(f"move {limb} {n}", moving, tuple(c for c in held if c != contact), tasks=(self.limb_tasks[limb].name, *others),
                          ends_when=touched, earliest=WAYPOINT_TIMES["sole"][2] * moving if touched else 0.0),
                    Phase(f"load {limb} {n}", LOAD_S, held, tasks=sole_tasks, making=(contact,)),
                ]
        phases.append(Phase("end", HOLD_S, held, tasks=sole_tasks))
        levels = [list(self.limb_tasks.values()), [self.com, *self.sole_pitch.values()], list(self.sole_moments.values()),
                  [*self.trunk, self.posture]]
        optional = [t.name for t in (*self.limb_tasks.values(), *self.sole_pitch.values(), *self.sole_moments.values())]
        surfaces = {self.contact_of[sole.frame]: sole.size for sole in robot.frames.soles.values()}
        start = raised(q0, np.array([0.0, 0.0, -START_SINK]))
        super().__init__(robot, start, contacts, levels, phases, optional=optional, limits=(TorqueLimits(effort="relative"), JointLimits()),
                         ramp=LOAD_S, ramp_force=HAND_FORCE, surfaces=surfaces)
        self._start_offset: tuple[np.ndarray, np.ndarray] | None = None
        self._weight = robot.mass * float(np.linalg.norm(robot.model.gravity.linear))
        self._sole_start = {s: float(robot.frame_placement(s).translation[2]) for s in SOLES}
        self._forces: dict[str, dict[str, list[float]]] = {}
        self._limb_bodies = {f: body_of(robot, f) for f in LIMB_FRAMES}
        self._robot_bodies = set(robot.frame_names)
        self.rungs_climbed, self.grasp_lost, self._struck = 0, False, False
        self.bound_ticks = self.ticks = 0
        self._commanded: tuple[Phase, dict[str, tuple[float, float]]] | None = None
        self.checked_bounds: dict[str, tuple[float, float]] = {}
        """The bounds (f_min, f_max), N, the metrics hold each held contact's simulated force to, set
        by :meth:`bound_contacts` each tick."""

    @staticmethod
    def _touched(robot: Robot, sole: str) -> Callable[[Sensed], bool]:
        """A foot's move ends when its foot touches the scene (from its descent onto the rung
        on): made at the end of its path while still above the rung, the controller held a
        contact that was not there and the sole carried nothing for the first 30 ms of its
        load (measured)."""
        foot = body_of(robot, sole)
        return lambda sensed: foot in sensed.touching

    def bound_contacts(self, phase: Phase, s: float, abrupt: bool) -> None:
        """The ramps of :meth:`Behaviour.bound_contacts`, with three changes, and the bounds the
        metrics hold each contact's simulated force to at this tick (:func:`_metric_bounds`).

        * A sole being loaded has its least force ``FOOT_LOAD`` ramped over the whole load
          (5.3), not reached with its largest as that climbs to ``HAND_FORCE``: the simulated
          sole lagged the steeper ramp by 1–2 N.
        * A sole's unload ramps its largest force down from the robot's weight, not from
          ``HAND_FORCE``: a sole carrying 452 N started its unload above the 450 N bound.
        * Each contact's command is held ``FORCE_MARGIN`` inside its largest force.

        The metrics hold a contact being made to its own bounds (its contact conditions, the
        boundaries of 5.2.3), not to the ramp its command rises along: the ramp limits the force
        the controller adds (5.3), and a foot that touches its rung while still moving into it
        carries its impact on top, up to 34 N for the first ~30 ms of its load (measured on one
        rung, ``wbc demo climb --rungs 1``; ``contact_forces`` reports it per phase)."""
        super().bound_contacts(phase, s, abrupt)
        for name in phase.contacts:
            contact = self.contacts[name]
            f_min, f_max = contact.f_min, contact.f_max
            making = not abrupt and name in phase.making and s < self.ramp
            if making and not contact.grasp:
                f_min = min(f_min, self._f_min[name] * smooth(s / self.ramp)[0])
            if not abrupt and name in phase.releasing and not contact.grasp:
                f_max = min(self._f_max[name], self._weight * (1.0 - smooth(s / phase.duration)[0]))
                f_min = min(self._f_min[name], f_max)
            least, largest = _metric_bounds(contact, f_min, self._f_max[name] if making else f_max)
            f_max = max(f_max - FORCE_MARGIN, 0.0)
            f_min = min(f_min, f_max)
            self.checked_bounds[name] = min(least, f_max), largest
            if (f_min, f_max) != (contact.f_min, contact.f_max):
                contact.set_force_bounds(f_min, f_max)

    def _move(self, phase: Phase) -> tuple[LimbMove, str]:
        """The move ``phase`` belongs to and its stage (the holds: the first move's start, the
        last one's end)."""
        words = phase.name.split()
        if len(words) == 3:
            return self.moves[int(words[2])], words[0]
        return (self.moves[0], "unload") if phase.name == "start" else (self.moves[-1], "load")

    def references(self, phase: Phase, s: float, t: float) -> None:
        move, stage = self._move(phase)
        x = {"unload": 0.0, "move": s / phase.duration, "load": 1.0}[stage]
        k, sigma, d1, d2 = move.segment(x)
        rate = 1.0 / phase.duration if stage == "move" else 0.0
        v, a = d1 * rate, d2 * rate**2
        q_a, q_b = move.configurations[k], move.configurations[k + 1]
        self.posture.target = (1 - sigma) * q_a[7:] + sigma * q_b[7:]
        self.posture.velocity, self.posture.acceleration = v * (q_b[7:] - q_a[7:]), a * (q_b[7:] - q_a[7:])
        c_a, c_b = move.coms[k], move.coms[k + 1]
        self.com.target, self.com.velocity, self.com.acceleration = (1 - sigma) * c_a + sigma * c_b, v * (c_b - c_a), a * (c_b - c_a)
        for task, r_a, r_b in zip(self.trunk, *zip(move.trunk[k], move.trunk[k + 1])):
            turn = pin.log3(r_a.T @ r_b)
            task.target = pin.SE3(r_a @ pin.exp3(sigma * turn), np.zeros(3))
            task.velocity, task.acceleration = np.r_[np.zeros(3), v * r_a @ turn], np.r_[np.zeros(3), a * r_a @ turn]
        if stage != "move":
            self._start_offset = None
            return
        task = self.limb_tasks[move.limb]
        if self._start_offset is None:  # start from where the limb is, not where the plan put it
            actual, planned = self.robot.frame_placement(move.limb), move.placements[0]
            self._start_offset = (actual.translation - planned.translation, pin.log3(planned.rotation.T @ actual.rotation))
        p_a, p_b = move.placements[k], move.placements[k + 1]
        blend = smooth(x)
        fade, fade_d1, fade_d2 = 1.0 - blend[0], -blend[1], -blend[2]
        offset, turn_offset = self._start_offset
        turn = pin.log3(p_a.rotation.T @ p_b.rotation)
        rotation = p_a.rotation @ pin.exp3(sigma * turn) @ pin.exp3(fade * turn_offset)
        task.target = pin.SE3(rotation, (1 - sigma) * p_a.translation + sigma * p_b.translation + fade * offset)
        step = p_b.translation - p_a.translation
        task.velocity = np.r_[v * step + fade_d1 * rate * offset, v * p_a.rotation @ turn]
        task.acceleration = np.r_[a * step + fade_d2 * rate**2 * offset, a * p_a.rotation @ turn]

    def observe(self, sim, phase: Phase, t: float) -> None:
        """Record the climb's metrics: the rungs both feet rose by, and each contact's force —
        simulated, and as the phase bounds it — per phase kind (see :meth:`metrics`). The
        simulator's forces are those of the step just taken, under the previous tick's command:
        they are held to the bounds that command had (against this tick's, a force on a bound
        ramped down by 1 N a tick, as an unloading sole's is, counted outside it: 2.3 % of the
        ticks of four rungs, measured)."""
        self.ticks += 1
        points = [p for p in sim.contacts() if p.other not in self._robot_bodies]  # with the scene
        self._struck |= any(p.body not in self._limb_bodies.values() for p in points)
        rise = min(self.robot.frame_placement(s).translation[2] - self._sole_start[s] for s in SOLES)
        if not self._struck and all(self.contact_of[s] in phase.contacts for s in SOLES):
            self.rungs_climbed = max(self.rungs_climbed, int(np.floor(rise / self.ladder.rung_spacing + 0.1)))
        commanded = self._commanded
        self._commanded = phase, {name: self.checked_bounds[name] for name in phase.contacts}
        if commanded is not None:
            self.bound_ticks += self._outside(sim, points, *commanded)

    def _outside(self, sim, points: list, phase: Phase, bounds: dict[str, tuple[float, float]]) -> bool:
        """Whether a simulated contact force left the ``bounds`` (name → (f_min, f_max), N) it was
        commanded under in ``phase``; records each force per phase kind."""
        kind = " ".join(phase.name.split()[:2])
        outside = False
        for name, (f_min, f_max) in bounds.items():
            contact = self.contacts[name]
            if contact.grasp:
                value = float(np.abs(sim.grasp_force(contact.frame)).max())
                bad = value > f_max + BOUND_TOLERANCE
                self.grasp_lost |= bad and name not in phase.releasing and name not in phase.making
            else:
                value = sum(float(p.force_world[2]) for p in points if p.body == self._limb_bodies[contact.frame])
                bad = not f_min - BOUND_TOLERANCE <= value <= f_max + BOUND_TOLERANCE
            outside |= bad
            seen = self._forces.setdefault(kind, {}).setdefault(contact.frame, [np.inf, -np.inf])
            seen[:] = min(seen[0], value), max(seen[1], value)
        return outside

    def metrics(self) -> dict:
        """``rungs_climbed`` (rungs by which both feet rose, measured while both stood and until
        a body other than the feet and hands first struck the ladder or the ground),
        ``grasp_lost`` (a held grasp's simulated force passed ``HAND_FORCE`` outside its release
        and making: the hand would have slipped), ``bound_violation_fraction`` (ticks where a
        simulated grasp force component, or a sole's normal force, left the bounds the phase
        gives the command that produced it — a sole's least force ``FOOT_LOAD`` at most, a
        contact being made its own largest force (:meth:`bound_contacts`) — by more than
        ``BOUND_TOLERANCE``) and ``contact_forces`` (per phase
        kind and contact, the least and largest simulated force, N, beside its bound)."""
        bounds = {c.frame: list(_metric_bounds(c, self._f_min[name], self._f_max[name])) for name, c in self.contacts.items()}
        return {
            "rungs_climbed": self.rungs_climbed,
            "grasp_lost": self.grasp_lost,
            "bound_violation_fraction": self.bound_ticks / max(self.ticks, 1),
            "contact_forces": {
                kind: {frame: {"min_N": low, "max_N": high, "bound_N": bounds[frame]} for frame, (low, high) in forces.items()}
                for kind, forces in self._forces.items()
            },
        }


def _metric_bounds(contact: Contact, f_min: float, f_max: float) -> tuple[float, float]:
    """The bounds (N) the metrics hold a contact's simulated force to, given its phase's: the same,
    but a sole's least force ``FOOT_LOAD`` at most (the controller keeps ``FOOT_MARGIN`` above
    it) and, in :meth:`Climb.bound_contacts`, no more than its command's largest."""
    return (f_min if contact.grasp else min(f_min, FOOT_LOAD)), f_max

