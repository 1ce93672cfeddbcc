"""Scenes: the environment a robot is simulated in, as static MuJoCo geoms.

A scene is a tuple of :class:`SceneObject`. An object with ``stiffness=None`` is *rigid*
(MuJoCo's default contact); an object with a stiffness in N/m is *compliant*: every contact of a
robot geom with it acts as a linear spring of that stiffness and the given damping along the
contact normal (see :mod:`wbc.sim.simulation` for how the MuJoCo parameters are set).

Objects of the thesis's experiments (Ch. 2.4, 4.4): the programmable DELTA environment
(1,000–10,000 N/m), a sponge (300 N/m), a book (6,000 N/m), a table (≥ 50,000 N/m) and a vertical
board at 90° to it. Humanoid scenes (Ch. 5.4): the ground, a ladder with round rungs, a window.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.configurations import CLIMBING_LADDER, LADDER, WINDOW, Ladder, Window

SPONGE_STIFFNESS = 300.0
"""N/m."""
BOOK_STIFFNESS = 6_000.0
"""N/m; the thesis's pre-estimated stiffness of the table and board at low forces (Ch. 4.4.1)."""
TABLE_STIFFNESS = 50_000.0
"""N/m; the thesis's estimate for the particle-board table (Ch. 2.4.4)."""
DELTA_STIFFNESS_RANGE = (1_000.0, 10_000.0)
"""N/m; the range the DELTA haptic device was programmed to (Ch. 2.4)."""


@dataclass(frozen=True)
class SceneObject:
    """A static geom of the environment.

    ``kind`` is a MuJoCo geom type name (``"plane"``, ``"box"``, ``"cylinder"``, ``"capsule"``);
    ``size`` follows MuJoCo (half sizes, m); ``pos`` (m) and ``quat`` (w, x, y, z) in the world.
    ``stiffness`` (N/m) and ``damping`` (N·s/m) make it compliant; ``friction`` is the Coulomb
    coefficient.
    """

    name: str
    kind: str
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)
    stiffness: float | None = None
    damping: float = 0.0
    friction: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ("plane", "box", "cylinder", "capsule", "sphere"):
            raise ValueError(
                f"scene object {self.name!r}: unknown kind {self.kind!r}; "
                "allowed: plane, box, cylinder, capsule, sphere"
            )
        if self.stiffness is not None and not (np.isfinite(self.stiffness) and self.stiffness > 0):
            raise ValueError(
                f"scene object {self.name!r}: stiffness must be a positive number of N/m "
                f"or None (rigid), got {self.stiffness}"
            )
        if not (np.isfinite(self.damping) and self.damping >= 0):
            raise ValueError(f"scene object {self.name!r}: damping must be ≥ 0 N·s/m, got {self.damping}")

    @property
    def top(self) -> float:
        """Height of the object's top face for an axis-aligned box (m)."""
        return self.pos[2] + (self.size[2] if self.kind == "box" else 0.0)


Scene = tuple[SceneObject, ...]


def ground(friction: float = 1.0) -> SceneObject:
    """The floor: a rigid plane at z = 0."""
    return SceneObject("ground", "plane", (10.0, 10.0, 0.1), rgba=(0.85, 0.85, 0.8, 1.0), friction=friction)


def block(
    name: str,
    center_xy: tuple[float, float],
    top: float,
    half_size: tuple[float, float, float] = (0.15, 0.15, 0.05),
    stiffness: float | None = None,
    damping: float = 0.0,
    rgba: tuple[float, float, float, float] = (0.6, 0.5, 0.4, 1.0),
) -> SceneObject:
    """An axis-aligned box whose top face is at height ``top`` (m)."""
    x, y = center_xy
    return SceneObject(
        name, "box", half_size, (x, y, top - half_size[2]), rgba=rgba, stiffness=stiffness, damping=damping
    )


def sponge(center_xy: tuple[float, float], top: float) -> SceneObject:
    """A sponge of 300 N/m."""
    return block("sponge", center_xy, top, (0.08, 0.06, 0.03), SPONGE_STIFFNESS, 5.0, (0.95, 0.85, 0.2, 1))


def book(center_xy: tuple[float, float], top: float) -> SceneObject:
    """A book of 6,000 N/m."""
    return block("book", center_xy, top, (0.12, 0.09, 0.02), BOOK_STIFFNESS, 20.0, (0.2, 0.3, 0.7, 1))


def table(center_xy: tuple[float, float], top: float, stiffness: float = TABLE_STIFFNESS) -> SceneObject:
    """A table top of (default) 50,000 N/m, 1.0 × 1.2 m."""
    return block("table", center_xy, top, (0.5, 0.6, 0.02), stiffness, 100.0, (0.55, 0.4, 0.25, 1))


def delta_spring(center_xy: tuple[float, float], top: float, stiffness: float, damping: float = 10.0) -> SceneObject:
    """The programmable environment standing in for the DELTA haptic device (1,000–10,000 N/m)."""
    lo, hi = DELTA_STIFFNESS_RANGE
    if not lo <= stiffness <= hi:
        raise ValueError(f"DELTA stiffness must lie in [{lo:.0f}, {hi:.0f}] N/m, got {stiffness}")
    return block("delta", center_xy, top, (0.05, 0.05, 0.02), stiffness, damping, (0.3, 0.7, 0.3, 1))


def vertical_board(x: float, y_center: float, z_range: tuple[float, float], stiffness: float | None = None) -> SceneObject:
    """A vertical board whose face, normal to −x, stands at ``x`` (m), at 90° to a table (Fig. 4.2)."""
    z0, z1 = z_range
    half = (0.01, 0.5, (z1 - z0) / 2)
    return SceneObject(
        "board", "box", half, (x + half[0], y_center, (z0 + z1) / 2), rgba=(0.7, 0.6, 0.45, 1), stiffness=stiffness
    )


def ladder(spec: Ladder = LADDER) -> tuple[SceneObject, ...]:
    """A ladder in front of the robot: rungs along y from ``x = spec.distance`` (m) at the ground,
    leaning away at ``spec.incline``, rails beside.

    Rungs are cylinders of radius ``spec.rung_radius`` (graspable by a hand), ``spec.rung_spacing``
    apart (a human ladder's 0.25–0.30 m), the lowest at ``spec.first_rung``; the humanoid's
    ``"ladder"`` configuration holds the rung nearest shoulder height.
    """
    if not 0.2 <= spec.rung_spacing <= 0.35:
        raise ValueError(f"rung_spacing should be a human ladder's 0.20–0.35 m, got {spec.rung_spacing}")
    along_y = (np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0)
    rungs = tuple(
        SceneObject(f"rung{i}", "cylinder", (spec.rung_radius, spec.width / 2), tuple(spec.rung(i)), along_y, rgba=(0.75, 0.75, 0.78, 1))
        for i in range(spec.n_rungs)
    )
    length = (spec.rung_heights[-1] + 0.2) / np.sin(np.radians(spec.incline))
    lean = np.radians(90.0 - spec.incline) / 2  # half the rails' tilt from the vertical, about y
    middle = np.array([spec.distance, 0.0, 0.0]) + spec.up * length / 2
    rails = tuple(
        SceneObject(
            f"rail_{side}", "box", (0.02, 0.02, length / 2), (middle[0], sign * (spec.width / 2 + 0.02), middle[2]),
            (np.cos(lean), 0.0, np.sin(lean), 0.0), rgba=(0.6, 0.6, 0.65, 1),
        )
        for side, sign in (("left", 1), ("right", -1))
    )
    return rungs + rails


def window(spec: Window = WINDOW, length: float = 4.0, stiffness: float | None = None, damping: float = 0.0) -> SceneObject:
    """A window: a vertical glass pane whose face, normal to −x, stands at ``x = spec.distance`` (m);
    with ``stiffness`` (N/m) and ``damping`` (N·s/m) it is compliant, as the PUMA's objects."""
    z0, z1 = spec.z_range
    return SceneObject(
        "window", "box", (0.005, length / 2, (z1 - z0) / 2), (spec.distance + 0.005, 0.0, (z0 + z1) / 2),
        rgba=(0.6, 0.8, 0.95, 0.5), stiffness=stiffness, damping=damping, friction=0.3,
    )


SCENES = {
    "ground": lambda: (ground(),),
    "ladder": lambda: (ground(), *ladder()),
    "climb": lambda: (ground(), *ladder(CLIMBING_LADDER)),
    "window": lambda: (ground(), window()),
}
"""Named humanoid scenes; PUMA scenes depend on where the tool is and are built by the experiments."""


def scene(name: str) -> Scene:
    """A named scene (see ``SCENES``)."""
    if name not in SCENES:
        raise KeyError(f"unknown scene {name!r}; available: {sorted(SCENES)}")
    return SCENES[name]()
