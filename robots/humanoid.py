"""Which frames of a humanoid are its soles, pelvis, torso, head and hands: what the behaviours and
the ready-made stacks (``wbc.stacks``, ``wbc.behaviours``) need to know of a robot beyond its
dynamics.

A user gives it in a few lines::

    HumanoidFrames(
        soles={"left": Sole("left_sole_link", (0.21, 0.138)), "right": Sole("right_sole_link", (0.21, 0.138))},
        pelvis="base_link", torso="torso_2_link", head="head_2_link",
        hands={"left": "gripper_left_base_link", "right": "gripper_right_base_link"},
        arm_joints=("arm_left_1_joint", ...),
    )

or :func:`infer_names` reads it from the frame and joint names where they make it obvious (``left`` /
``l_`` with ``sole`` / ``foot``, ``pelvis`` or ``base``, ``torso`` / ``chest`` / ``trunk``, ``head``,
``hand`` / ``palm`` / ``gripper`` / ``wrist``; arm joints by ``arm`` / ``shoulder`` / ``elbow`` /
``wrist``). A sole frame is the centre of the sole's rectangle, z along the sole's normal, on the
contact surface: the frame of a plane :class:`tasks.contact.Contact`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

SIDES = ("left", "right")
SIDE_TOKENS = {"left": ("l", "left", "lf", "lleg"), "right": ("r", "right", "rf", "rleg")}
SOLE_WORDS = ("sole", "foot", "ankle")
"""Words naming a sole frame, best first."""
PELVIS_WORDS = ("pelvis", "base", "hip", "waist")
TORSO_WORDS = ("torso", "chest", "trunk", "thorax", "upper")
HAND_WORDS = ("hand", "palm", "gripper", "wrist")
ARM_WORDS = ("arm", "shoulder", "elbow", "wrist", "hand")
SOLE_SLAB = 5e-3
"""Geometry of a foot within this height (m) of its lowest point is its sole."""
CENTRE_TOLERANCE = 1e-4
"""A sole frame this close (m) to its rectangle's centre is used as it is."""
SOLE_THICKNESS = 0.01
"""Thickness (m) of a box sole put under a foot whose mesh would not rest flat."""


@dataclass(frozen=True)
class Sole:
    """A sole: its frame (at the rectangle's centre, on the contact surface) and size l_x × l_y (m)."""

    frame: str
    size: tuple[float, float]

    def __post_init__(self) -> None:
        if len(self.size) != 2 or not all(np.isfinite(s) and s > 0 for s in self.size):
            raise ValueError(f"sole {self.frame!r}: size must be two lengths > 0 m (l_x, l_y), got {self.size}")


@dataclass(frozen=True)
class HumanoidFrames:
    """The frames the humanoid behaviours use (see the module's docstring)."""

    soles: dict[str, Sole]
    pelvis: str
    torso: str
    head: str | None = None
    hands: dict[str, str] = field(default_factory=dict)
    arm_joints: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if set(self.soles) != set(SIDES):
            raise ValueError(f"soles: need exactly the sides {SIDES}, got {sorted(self.soles)}")
        unknown = set(self.hands) - set(SIDES)
        if unknown:
            raise ValueError(f"hands: sides are {SIDES}, got {sorted(unknown)}")

    def frames(self) -> list[str]:
        """Every frame named here."""
        named = [s.frame for s in self.soles.values()] + [self.pelvis, self.torso, *self.hands.values()]
        return named + ([self.head] if self.head else [])

    def check(self, robot_name: str, frame_names: Sequence[str], joint_names: Sequence[str]) -> None:
        """Raise ``ValueError`` naming each frame or joint the robot does not have."""
        missing = [f for f in self.frames() if f not in frame_names]
        missing += [j for j in self.arm_joints if j not in joint_names]
        if missing:
            raise ValueError(f"robot {robot_name!r} has no frame or joint {missing} named in its HumanoidFrames")


def _tokens(name: str) -> list[str]:
    spaced = re.sub(r"([a-z])([A-Z])", r"\1_\2", name)
    return [t for t in re.split(r"[^a-z0-9]+", spaced.lower()) if t]


def _side(tokens: list[str]) -> str | None:
    for side, words in SIDE_TOKENS.items():
        if any(t in words for t in tokens):
            return side
    return None


def _first(names: Sequence[str], words: Sequence[str], side: str | None = None, last: bool = False) -> str | None:
    """The first (or ``last``) name containing the earliest possible of ``words`` (on ``side``)."""
    for word in words:
        hits = [n for n in names if any(t.startswith(word) for t in _tokens(n)) and (side is None or _side(_tokens(n)) == side)]
        if hits:
            return hits[-1] if last else hits[0]
    return None


def infer_names(body_names: Sequence[str], joint_names: Sequence[str]) -> dict[str, object] | None:
    """The frame names a humanoid's names make obvious (see the module), or None when no two soles
    or no pelvis and torso are found. ``body_names`` in the model's tree order."""
    soles = {side: _first(body_names, SOLE_WORDS, side, last=True) for side in SIDES}
    pelvis = _first(body_names, PELVIS_WORDS) or (body_names[0] if body_names else None)
    torso = _first(body_names, TORSO_WORDS, last=True)
    if None in soles.values() or pelvis is None or torso is None:
        return None
    hands = {side: h for side in SIDES if (h := _first(body_names, HAND_WORDS, side)) is not None}
    arms = tuple(j for j in joint_names if any(t.startswith(ARM_WORDS) for t in _tokens(j)))
    return {"soles": soles, "pelvis": pelvis, "torso": torso, "head": _first(body_names, ("head",), last=True), "hands": hands, "arm_joints": arms}


def sole_rectangle(model: mujoco.MjModel, data: mujoco.MjData, sole_body: int) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """The rectangle a foot stands on, in the frame of body ``sole_body``: the bounding box (x, y)
    of the collision geometry of that body and its parent within ``SOLE_SLAB`` of the lowest point
    along the body's z. Returns (lower corner (x, y, z), upper corner (x, y, z), the geoms), m;
    ``data`` must hold the model's kinematics (``mj_kinematics``)."""
    bodies = {sole_body, int(model.body_parentid[sole_body])}
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] in bodies and (model.geom_contype[g] or model.geom_conaffinity[g])]
    if not geoms:
        raise ValueError(f"body {model.body(sole_body).name!r}: no collision geometry to find its sole from")
    R, p = data.xmat[sole_body].reshape(3, 3), data.xpos[sole_body]
    points = []
    for g in geoms:
        local = _geom_points(model, g)
        world = data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T
        points.append((world - p) @ R)
    points = np.vstack(points)
    slab = points[points[:, 2] < points[:, 2].min() + SOLE_SLAB]
    low, high = slab.min(axis=0), slab.max(axis=0)
    low[2] = high[2] = points[:, 2].min()
    return low, high, geoms


def measure_soles(spec: mujoco.MjSpec, names: dict) -> HumanoidFrames:
    """The frames of :func:`infer_names`, each sole measured from its foot's collision geometry
    (:func:`sole_rectangle`); where the sole frame is off its rectangle's centre (by more than
    ``CENTRE_TOLERANCE``) a site ``<frame>_centre`` is added to ``spec`` there and used."""
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    soles = {}
    for side, body_name in names["soles"].items():
        body = model.body(body_name).id
        low, high, _ = sole_rectangle(model, data, body)
        centre = (low + high) / 2
        frame = body_name
        if np.linalg.norm(centre) > CENTRE_TOLERANCE:
            frame = f"{body_name}_centre"
            spec.body(body_name).add_site(name=frame, pos=centre.tolist())
        soles[side] = Sole(frame, (float(high[0] - low[0]), float(high[1] - low[1])))
    return HumanoidFrames(soles, names["pelvis"], names["torso"], names["head"], names["hands"], names["arm_joints"])


def _geom_points(model: mujoco.MjModel, g: int) -> np.ndarray:
    """Points of geom ``g`` in its own frame: a mesh's vertices, a box's corners, else its bounding box."""
    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[g]
        start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        return model.mesh_vert[start : start + count].astype(float)
    half = model.geom_size[g] if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX else model.geom_aabb[g, 3:]
    return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
