"""The walking plan: footsteps from a list of moves, the contact timeline, the ZMP reference, the
CoM trajectory that realises it (``wbc.behaviours.lipm``), and the swing-foot trajectories.

The gait of Ch. 5.4.2 (Figs. 5.6–5.7): in double support the ZMP, hence the CoM, moves toward
the foot that will support next; in single support the free foot travels to its next placement
while the CoM already moves on toward it.

Footsteps come from *moves* of a walking frame (x, y, yaw on the ground): each step advances the
frame by one move (dx, dy m and dyaw rad in the frame's own axes) and puts the swinging foot
``half_width`` m beside it. ``straight``, ``sideways`` and ``turn`` make the usual lists of moves.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field

import numpy as np

from robots.humanoid import SIDES
from wbc.behaviours.lipm import CoMTrajectory, com_from_zmp

PLAN_DT = 0.005
"""Sampling period (s) of the ZMP reference and the CoM plan (the CoM is exact between samples)."""


@dataclass(frozen=True)
class Move:
    """One step of the walking frame, in its own axes: dx, dy (m), dyaw (rad); ``pause`` (s)
    lengthens the double support after the step (standing still on both feet)."""

    dx: float = 0.0
    dy: float = 0.0
    dyaw: float = 0.0
    pause: float = 0.0


def straight(distance: float, step_length: float = 0.3) -> list[Move]:
    """Moves covering ``distance`` m forward (negative: backward) in equal steps ≤ ``step_length``
    m, then one step that brings the trailing foot beside the leading one."""
    n = max(1, int(np.ceil(abs(distance) / step_length - 1e-9)))
    return [Move(dx=distance / n) for _ in range(n)] + [Move()]


def sideways(distance: float, step: float = 0.1) -> list[Move]:
    """Moves covering ``distance`` m to the left (negative: right): the leading foot steps out,
    the other follows, ``step`` m at most per pair."""
    n = max(1, int(np.ceil(abs(distance) / step - 1e-9)))
    return [move for _ in range(n) for move in (Move(dy=distance / n), Move())]


def turn(angle: float, per_step: float = np.radians(18.0), forward: float = 0.0) -> list[Move]:
    """Moves turning by ``angle`` rad (positive: left), ≤ ``per_step`` rad a step pair, advancing
    ``forward`` m per pair (0: on the spot)."""
    n = max(1, int(np.ceil(abs(angle) / per_step - 1e-9)))
    return [move for _ in range(n) for move in (Move(dx=forward, dyaw=angle / n), Move())]


@dataclass(frozen=True)
class Footstep:
    """A sole placement on the ground: ``side`` "left" | "right", centre (x, y) m, ``yaw`` rad."""

    side: str
    x: float
    y: float
    yaw: float
    pause: float = 0.0

    @property
    def position(self) -> np.ndarray:
        return np.array([self.x, self.y])


def footsteps(moves: list[Move], half_width: float, start: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> list[Footstep]:
    """The two initial soles (left, right) and one footstep per step of ``moves``.

    The feet alternate; a move to the left (dy > 0 or dyaw > 0) is taken by the left foot and
    one to the right by the right foot, so that the feet never cross: when the other foot is
    next, a step in place is inserted first.
    """
    x, y, yaw = start
    frame = np.array([x, y, yaw], dtype=float)

    def placed(side: str, pause: float = 0.0) -> Footstep:
        sign = 1.0 if side == "left" else -1.0
        c, s = np.cos(frame[2]), np.sin(frame[2])
        return Footstep(side, frame[0] - s * sign * half_width, frame[1] + c * sign * half_width, float(frame[2]), pause)

    steps = [placed("left"), placed("right")]
    side = None
    for move in moves:
        leftward = move.dy > 1e-12 or move.dyaw > 1e-12
        rightward = move.dy < -1e-12 or move.dyaw < -1e-12
        wanted = "left" if leftward else "right" if rightward else None
        if side is None:
            side = wanted or "right"
        elif wanted is not None and side != wanted:
            steps.append(placed(side))
            side = wanted
        c, s = np.cos(frame[2]), np.sin(frame[2])
        frame += (c * move.dx - s * move.dy, s * move.dx + c * move.dy, move.dyaw)
        steps.append(placed(side, move.pause))
        side = "left" if side == "right" else "right"
    return steps


def blend(a: float, b: float, s: float, T: float) -> tuple[float, float, float]:
    """Minimum-jerk from a to b over T s, at s s: (value, rate, acceleration)."""
    sigma, dsigma, ddsigma = smooth(s / T)
    return a + (b - a) * sigma, (b - a) * dsigma / T, (b - a) * ddsigma / T**2


def smooth(s: float) -> tuple[float, float, float]:
    """The minimum-jerk blend σ(s) = 10s³ − 15s⁴ + 6s⁵ on [0, 1] and its first two derivatives
    in s (σ' and σ'' vanish at both ends); s is clamped to [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 - 60 * s**3 + 30 * s**4, 60 * s - 180 * s**2 + 120 * s**3


@dataclass(frozen=True)
class Stride:
    """One timed stretch of the gait: ``support`` the sides in contact; in single support
    ``swing`` moves from ``lift`` to ``land``. Times in s from the start of the plan."""

    name: str
    start: float
    duration: float
    support: tuple[str, ...]
    swing: str | None = None
    lift: Footstep | None = None
    land: Footstep | None = None

    @property
    def end(self) -> float:
        return self.start + self.duration


@dataclass
class WalkPlan:
    """Footsteps, the timeline of supports and the CoM trajectory of a walk.

    ``single`` and ``double`` are the single- and double-support durations (s), ``settle`` the
    double support at the start (the first weight shift) and at the end (back to the middle),
    ``rest`` (s) the quiet standing before it (the preview controller sees the first shift
    coming and starts the CoM smoothly: without it the first CoM jerk asks for a ZMP beyond the
    feet);
    ``step_height`` (m) the swing foot's highest point above the ground; ``com_height`` (m) the
    height of the planned CoM.
    """

    steps: list[Footstep]
    com_height: float
    single: float = 0.5
    double: float = 0.15
    settle: float = 0.8
    step_height: float = 0.06
    rest: float = 1.0
    strides: list[Stride] = field(init=False)
    com: CoMTrajectory = field(init=False)

    def __post_init__(self) -> None:
        if not (self.single > 0 and self.double > 0 and self.settle > 0 and self.rest > 0 and self.step_height >= 0):
            raise ValueError("single, double, settle and rest must be > 0 s and step_height ≥ 0 m")
        feet = {"left": self.steps[0], "right": self.steps[1]}
        strides, t = [Stride("rest", 0.0, self.rest, SIDES)], self.rest
        strides.append(Stride("shift", t, self.settle, SIDES))
        t += self.settle
        for i, step in enumerate(self.steps[2:]):
            stance = "left" if step.side == "right" else "right"
            strides.append(Stride(f"step {i + 1}: {step.side} swing", t, self.single, (stance,), step.side, feet[step.side], step))
            t += self.single
            feet[step.side] = step
            last = i == len(self.steps) - 3
            strides.append(Stride(f"step {i + 1}: double support", t, (self.settle if last else self.double) + step.pause, SIDES))
            t += strides[-1].duration
        self.strides = strides
        # Where the feet are during each stride (before its swing lands), for look-ups by time.
        self._ends = [stride.end for stride in strides]
        self._feet_during: list[dict[str, Footstep]] = []
        feet = {"left": self.steps[0], "right": self.steps[1]}
        for stride in strides:
            self._feet_during.append(dict(feet))
            if stride.swing is not None:
                feet[stride.swing] = stride.land
        self._feet_after = feet
        self.com = com_from_zmp(self._zmp_reference(), PLAN_DT, self.com_height)

    @property
    def duration(self) -> float:
        return self.strides[-1].end

    def _index(self, t: float) -> int:
        """Index of the stride under way at time t s (len(strides) after the end)."""
        return bisect.bisect_right(self._ends, t)

    def stride_at(self, t: float) -> Stride:
        """The stride under way at time t s (the last one after the end)."""
        return self.strides[min(self._index(t), len(self.strides) - 1)]

    def feet_at(self, t: float) -> dict[str, Footstep]:
        """Where each foot is (or was last placed) at time t s; a swinging foot's last placement."""
        i = self._index(t)
        return dict(self._feet_during[i] if i < len(self.strides) else self._feet_after)

    def _zmp_reference(self) -> np.ndarray:
        """ZMP samples: at the middle of the feet, on the support foot in single support, moving
        (minimum-jerk) from one support to the next in double support."""
        n = int(round(self.duration / PLAN_DT)) + 1
        zmp = np.empty((n, 2))
        for k in range(n):
            t = k * PLAN_DT
            index = min(self._index(t), len(self.strides) - 1)
            stride, feet = self.strides[index], self.feet_at(t)
            middle = (feet["left"].position + feet["right"].position) / 2
            if stride.swing is not None:
                zmp[k] = feet[stride.support[0]].position
                continue
            before = self.strides[index - 1] if index > 0 else None
            after = self.strides[index + 1] if index + 1 < len(self.strides) else None
            start = feet[before.support[0]].position if before is not None and before.swing else middle
            goal = feet[after.support[0]].position if after is not None and after.swing else middle
            zmp[k] = start + smooth((t - stride.start) / stride.duration)[0] * (goal - start)
        return zmp

    def swing_at(self, stride: Stride, t: float) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
        """The swing sole at time t s of ``stride``: position (3,) m, yaw rad, linear and yaw
        velocity (4,) and acceleration (4,) (x, y, z, yaw) — minimum-jerk in x, y and yaw, a
        bump 64 h s³(1 − s)³ in z (zero velocity and acceleration at lift-off and landing)."""
        T = stride.duration
        s = min(max((t - stride.start) / T, 0.0), 1.0)
        sigma, dsigma, ddsigma = smooth(s)
        a, b = stride.lift, stride.land
        dyaw = np.arctan2(np.sin(b.yaw - a.yaw), np.cos(b.yaw - a.yaw))
        delta = np.array([b.x - a.x, b.y - a.y, dyaw])
        planar = np.array([a.x, a.y, a.yaw]) + sigma * delta
        h = self.step_height
        z = 64 * h * s**3 * (1 - s) ** 3
        dz = 64 * h * (3 * s**2 * (1 - s) ** 3 - 3 * s**3 * (1 - s) ** 2) / T
        ddz = 64 * h * (6 * s * (1 - s) ** 3 - 18 * s**2 * (1 - s) ** 2 + 6 * s**3 * (1 - s)) / T**2
        velocity = np.array([*(dsigma / T * delta[:2]), dz, dsigma / T * delta[2]])
        acceleration = np.array([*(ddsigma / T**2 * delta[:2]), ddz, ddsigma / T**2 * delta[2]])
        return np.array([planar[0], planar[1], z]), float(planar[2]), velocity, acceleration

    def heading_at(self, t: float) -> float:
        """Yaw (rad) for the pelvis and chest: the mean of the two feet's yaws, the swinging foot's
        taken along its trajectory."""
        stride = self.stride_at(t)
        feet = self.feet_at(t)
        yaws = {side: feet[side].yaw for side in SIDES}
        if stride.swing is not None:
            yaws[stride.swing] = self.swing_at(stride, t)[1]
        a, b = yaws["left"], yaws["right"]
        return float(a + np.arctan2(np.sin(b - a), np.cos(b - a)) / 2)
