"""The humanoid's stances on the climbing ladder, clear of the rungs and of itself.

A stance puts each sole flat on a rung's top and each palm on a rung, facing it (the hand's
x axis along the rung, as the hand grasps it, ``robots/descriptions/humanoid.xml``). It is solved
in two passes: placo's IK (the placements, each knee pulled ``KNEE_CLEARANCE`` behind the
ladder, pelvis and torso upright), then a least-squares repair in MuJoCo's geometry
(``scipy.optimize.least_squares`` within the joint limits): the same placements, plus every
pair of collision geoms — a robot geom and a rung it does not stand or hold on, or two robot
bodies that are not parent and child — kept ``CLEARANCE`` apart, by MuJoCo's own distances
(``mj_geomDistance``). The IK alone left a raised shin or thigh 2–5 cm inside the rung above.

These are the stances of the climbing behaviour of Ch. 5.4.4 (``wbc.behaviours.climb``); the
same solver places the waypoints of a limb's move (``free``: a limb off its rungs, clear of all
of them) and may hold the CoM a set distance ahead of the soles (``com_ahead``).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from robots import Robot
from robots.configurations import ARMS_FORWARD, CLIMBING_LADDER, HUMANOID_CROUCH, HUMANOID_STANCE, Ladder, InverseKinematics
from wbc.sim import Simulation, conversions
from wbc.sim.scenes import ground, ladder as ladder_objects

KNEE_CLEARANCE = 0.14
"""How far (m) the IK pass pulls each knee behind the ladder's line at the knee's height (the
shin capsule's radius is 0.05 m)."""
KNEE_HEIGHT = 0.45
"""Height (m) of a knee above its sole where that clearance is taken."""
CLEARANCE = 0.03
"""Distance (m) the repair keeps between geoms that must not touch."""
PLACEMENT_TOLERANCE = 5e-3
"""Largest distance (m) of a sole or palm from its place that a stance may have."""
WEIGHTS = {"position": 100.0, "orientation": 30.0, "palm": 3.0, "posture": 0.03, "clearance": 100.0, "com": 30.0, "range": 3.0}
"""Weights of the repair's residuals (per m, rad or unit vector)."""
LIMIT_MARGIN = 0.15
"""The repair keeps every joint this far (rad) inside its limits (at 0.02 the stances had straight
elbows and the knee and ankle limits bound as soon as a foot moved)."""
RANGE_SLACK = 0.4
"""The repair pulls every joint this far (rad) inside its limits where the placements allow it
(residual ``WEIGHTS["range"]`` × the shortfall). The climbing stances have the arms near their
reach: with it the wrists' least margins rose from 0.15 rad to 0.15–0.29 rad; with a weight of
30 a stance missed its placement (measured)."""


LIMB_FRAMES = ("l_sole", "r_sole", "l_hand", "r_hand")
"""The frames a stance places, in :class:`Stance` order (feet, then hands)."""
LIMB_BODIES = ("l_foot", "r_foot", "l_hand", "r_hand")
"""The bodies those frames are on, in the same order."""


@dataclass(frozen=True)
class Stance:
    """Rungs (indices) of the left and right soles and palms."""

    feet: tuple[int, int]
    hands: tuple[int, int]

    def shifted(self, rungs: int) -> Stance:
        """The same stance ``rungs`` higher."""
        return Stance(tuple(i + rungs for i in self.feet), tuple(i + rungs for i in self.hands))


def places(stance: Stance, ladder: Ladder = CLIMBING_LADDER) -> dict[str, np.ndarray]:
    """Where each sole frame and palm site goes (frame name → position, m)."""
    out = {}
    for side, sign, rung in (("l", 1.0, stance.feet[0]), ("r", -1.0, stance.feet[1])):
        out[f"{side}_sole"] = ladder.rung(rung) + [0.0, sign * HUMANOID_STANCE.half_width, ladder.rung_radius]
    for side, sign, rung in (("l", 1.0, stance.hands[0]), ("r", -1.0, stance.hands[1])):
        out[f"{side}_hand"] = ladder.rung(rung) + ladder.rung_radius * ladder.normal + [0.0, sign * ladder.hand_spacing / 2, 0.0]
    return out


class StanceSolver:
    """Solves :class:`Stance` s of the humanoid ``robot`` on ``ladder`` (see the module); with
    ``com_ahead`` (m) the CoM is held that far ahead (+x, towards the ladder) of the soles' middle."""

    def __init__(self, robot: Robot, ladder: Ladder = CLIMBING_LADDER, com_ahead: float | None = None):
        self.robot, self.ladder, self.com_ahead = robot, ladder, com_ahead
        self.sim = Simulation(robot, (ground(), *ladder_objects(ladder)))
        m = self.sim.model
        self.rungs = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"rung{i}") for i in range(ladder.n_rungs)]
        self.robot_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0 and m.geom_contype[g]]
        body = m.geom_bodyid
        excluded = {frozenset((int(s) >> 16, int(s) & 0xFFFF)) for s in m.exclude_signature}
        self.self_pairs = [
            (a, b)
            for i, a in enumerate(self.robot_geoms)
            for b in self.robot_geoms[i + 1 :]
            if body[a] != body[b] and m.body_parentid[body[a]] != body[b] and m.body_parentid[body[b]] != body[a]
            and frozenset((int(body[a]), int(body[b]))) not in excluded
        ]
        self._limb_geoms = {
            limb: {g for g in self.robot_geoms if m.geom_bodyid[g] == m.body(limb).id} for limb in LIMB_BODIES
        }

    def solve(self, stance: Stance, seed: np.ndarray | None = None, free: dict[str, np.ndarray] | None = None) -> np.ndarray:
        """q (nq,) of ``stance``; ``RuntimeError`` naming the placement or the geoms it cannot meet.

        ``free`` moves limbs off their rungs: sole or palm frame name → the position (m) it takes
        instead, clear of every rung (a waypoint of a limb's move)."""
        free = free or {}
        target = places(stance, self.ladder) | {f: np.asarray(p, dtype=float) for f, p in free.items()}
        q0 = self._ik(stance, target) if seed is None else seed
        resting: dict[int, set[int]] = {}
        for limb, frame, rung in zip(LIMB_BODIES, LIMB_FRAMES, (*stance.feet, *stance.hands)):
            if frame not in free:
                resting.setdefault(self.rungs[rung], set()).update(self._limb_geoms[limb])
        k = self.robot.k
        low, high = self.robot.limits.q_min + LIMIT_MARGIN, self.robot.limits.q_max - LIMIT_MARGIN
        q0 = q0.copy()
        q0[self.robot.nq - k :] = joints = np.clip(q0[self.robot.nq - k :], low, high)
        lower = np.full(self.robot.nv, -np.inf)
        upper = np.full(self.robot.nv, np.inf)
        lower[-k:], upper[-k:] = low - joints - 1e-12, high - joints + 1e-12
        apart = self._apart(resting)
        fit = least_squares(self._residuals, np.zeros(self.robot.nv), args=(q0, target, apart), bounds=(lower, upper), max_nfev=3000)
        q = pin.integrate(self.robot.model, q0, fit.x)
        self._check(stance, q, target, apart)
        return q

    def _ik(self, stance: Stance, target: dict[str, np.ndarray]) -> np.ndarray:
        ik = InverseKinematics(self.robot, seed=HUMANOID_CROUCH | ARMS_FORWARD)
        for side in "lr":
            sole = target[f"{side}_sole"]
            ik.frame(f"{side}_sole", sole)
            ik.behind(f"{side}_shin", self.ladder.x_at(sole[2] + KNEE_HEIGHT) - KNEE_CLEARANCE)
        for side in "lr":
            ik.point(f"{side}_hand", target[f"{side}_hand"])
            ik.align(f"{side}_hand", np.array([0.0, 0.0, 1.0]), -self.ladder.normal, weight=0.01)
        ik.upright("pelvis", 1e-3)
        ik.upright("torso", 1e-3)
        ik.posture()
        return ik.solve(f"climbing {stance}", tolerance=np.inf)

    def _apart(self, resting: dict[int, set[int]]) -> list[tuple[int, int]]:
        """The geom pairs that must stay apart: each robot geom and each rung but those ``resting``
        on it (rung → geoms), and the self pairs."""
        return [(g, rung) for rung in self.rungs for g in self.robot_geoms if g not in resting.get(rung, ())] + self.self_pairs

    def _residuals(self, dq: np.ndarray, q0: np.ndarray, target: dict[str, np.ndarray], apart: list[tuple[int, int]]) -> np.ndarray:
        robot, w = self.robot, WEIGHTS
        q = pin.integrate(robot.model, q0, dq)
        pin.framesForwardKinematics(robot.model, robot.data, q)
        out = []
        for frame, position in target.items():
            placement = robot.data.oMf[robot.frame_id(frame)]
            out.append(w["position"] * (placement.translation - position))
            if frame.endswith("sole"):
                out.append(w["orientation"] * pin.log3(placement.rotation))
            else:
                out.append(w["palm"] * (placement.rotation[:, 2] + self.ladder.normal))
                out.append(w["palm"] * placement.rotation[[0, 2], 0])
        out.append(w["posture"] * dq[6:])
        out.append(w["range"] * self._range_shortfall(q))
        if self.com_ahead is not None:
            soles = (target["l_sole"][0] + target["r_sole"][0]) / 2
            out.append([w["com"] * (pin.centerOfMass(robot.model, robot.data, q)[0] - soles - self.com_ahead)])
        out.append(w["clearance"] * self._overlaps(q, apart))
        return np.concatenate(out)

    def _range_shortfall(self, q: np.ndarray) -> np.ndarray:
        """max(0, RANGE_SLACK − distance to the nearer limit) of each joint at q, rad."""
        joints, limits = q[self.robot.nq - self.robot.k :], self.robot.limits
        return np.maximum(0.0, RANGE_SLACK - np.minimum(joints - limits.q_min, limits.q_max - joints))

    def _overlaps(self, q: np.ndarray, apart: list[tuple[int, int]]) -> np.ndarray:
        """max(0, CLEARANCE − distance) of each pair of ``apart`` at q."""
        m, d = self.sim.model, self.sim.data
        d.qpos[:] = conversions.qpos_from_pin(q, True)
        mujoco.mj_kinematics(m, d)
        return np.array([max(0.0, CLEARANCE - mujoco.mj_geomDistance(m, d, a, b, CLEARANCE, None)) for a, b in apart])

    def _check(self, stance: Stance, q: np.ndarray, target: dict[str, np.ndarray], apart: list[tuple[int, int]]) -> None:
        self.robot.update(q, np.zeros(self.robot.nv))
        misses = {f: float(np.linalg.norm(self.robot.frame_placement(f).translation - p)) for f, p in target.items()}
        worst = max(misses, key=misses.get)
        overlap = float(self._overlaps(q, apart).max(initial=0.0))
        if misses[worst] > PLACEMENT_TOLERANCE or overlap > CLEARANCE:
            raise RuntimeError(
                f"stance {stance}: {worst} {1e3 * misses[worst]:.1f} mm from its place (allowed "
                f"{1e3 * PLACEMENT_TOLERANCE:.0f}), geoms {1e3 * overlap:.1f} mm inside each other"
            )

