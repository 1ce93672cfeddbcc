"""A robot from a URDF (and its SRDF): one MJCF model for Pinocchio and MuJoCo, made by MuJoCo's
own URDF importer (``mujoco.MjSpec``) and completed as the controller and the simulator need it.

What the importer is given and what is added to its model:

* ``package://NAME/...`` mesh paths resolved (``package_dirs``, then the URDF's own ancestors
  named ``NAME``), path information kept and fixed links kept as bodies (their frames are used);
* passive joints (the SRDF's ``passive_joint``, ``passive=``, and every ``<mimic>`` joint, which
  the controller cannot drive) are fixed at zero, and said so in ``Robot.fixed_joints``;
* a free joint ``root_joint`` on the root link when the robot is ``floating`` (default: when its
  names show two soles, :mod:`robots.humanoid`);
* one torque motor per joint, ``|τ| ≤`` the URDF's ``effort`` (joint ``actuatorfrcrange`` and motor
  ``ctrlrange``), the URDF's ``velocity`` as the joint's velocity limit, the rotor inertia of the
  SRDF's ``rotor_params`` as armature (m·g², as Pinocchio's ``loadRotorParameters``);
* for a humanoid, each foot's collision meshes replaced by a box sole of the rectangle its mesh
  stands on, with a site at the sole's centre (a mesh foot touches the ground at a few vertices and
  slides);
* self-collision on but for the SRDF's ``disable_collisions`` pairs and MuJoCo's parent–child
  rule where the SRDF lists such pairs (its collision matrix), off otherwise (robot geoms then
  touch the scene only); ``self_collision`` True or False decides instead. (Talos with every
  pair on, no SRDF: hands 45–71 mm inside the thighs at its standing pose, and it falls at 0.7 s.)

The SRDF's ``group_state`` poses become named configurations; a humanoid also gets ``"stand"``,
solved from the first of them (:func:`robots.configurations.stand_on_soles`).
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from robots.humanoid import SOLE_THICKNESS, HumanoidFrames, infer_names, measure_soles
from robots.mjcf import exact_xml, write_inertias

IMPORTER_OPTIONS = '<mujoco><compiler strippath="false" fusestatic="false" discardvisual="false" balanceinertia="false"/></mujoco>'
"""MuJoCo's URDF extension: keep mesh paths, fixed links as bodies, visual geoms, inertias as given."""
MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass
class Srdf:
    """What this library reads of an SRDF: passive joints, named poses, collision pairs to ignore."""

    passive: list[str] = field(default_factory=list)
    poses: dict[str, dict[str, list[float]]] = field(default_factory=dict)
    disabled_collisions: list[tuple[str, str]] = field(default_factory=list)

    @classmethod
    def read(cls, path: Path) -> Srdf:
        """Parse ``path``; a missing or malformed file is a ``ValueError`` naming it."""
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as error:
            raise ValueError(f"cannot read the SRDF {str(path)!r}: {error}") from None
        srdf = cls(passive=[e.get("name") for e in root.iter("passive_joint")])
        for state in root.iter("group_state"):
            srdf.poses[state.get("name")] = {
                j.get("name"): [float(x) for x in j.get("value").split()] for j in state.iter("joint")
            }
        srdf.disabled_collisions = [(e.get("link1"), e.get("link2")) for e in root.iter("disable_collisions")]
        return srdf


@dataclass
class UrdfModel:
    """The completed model: MJCF text, the joints fixed, the frames of a humanoid, the SRDF poses."""

    xml: str
    fixed_joints: list[str]
    frames: HumanoidFrames | None
    poses: dict[str, dict[str, list[float]]]


def _resolve_packages(text: str, urdf: Path, package_dirs: Sequence[os.PathLike[str] | str]) -> str:
    def resolve(match: re.Match[str]) -> str:
        package, rest = match.group(1), match.group(2)
        candidates = []
        for d in map(Path, package_dirs):
            candidates += [d / rest] if d.name == package else [d / package / rest]
        candidates += [a / rest for a in urdf.resolve().parents if a.name == package]
        for c in candidates:
            if c.is_file():
                return str(c)
        raise ValueError(
            f"{str(urdf)!r}: cannot find package://{package}/{rest} (looked in package_dirs={list(map(str, package_dirs))} "
            f"and the URDF's ancestors named {package!r}); pass package_dirs=[folder holding {package!r}]"
        )

    return re.sub(r"package:///?([^/\"']+)/([^\"']+)", resolve, text)


def _fix_passive(root: ET.Element, passive: set[str], given: set[str]) -> list[str]:
    """Make the ``passive`` and mimic joints fixed; return their names. A ``given`` name (the
    user's) that is no joint of the URDF is an error; the SRDF may name joints of other variants."""
    unknown = given - {j.get("name") for j in root.iter("joint")}
    if unknown:
        raise ValueError(f"passive joints {sorted(unknown)} are not joints of the URDF")
    fixed = []
    for joint in root.iter("joint"):
        mimic = joint.find("mimic")
        if joint.get("type") in MOVABLE and (joint.get("name") in passive or mimic is not None):
            joint.set("type", "fixed")
            fixed.append(joint.get("name"))
        if mimic is not None:
            joint.remove(mimic)
    return fixed


def convert(
    urdf: Path,
    srdf: Path | None = None,
    *,
    floating: bool | None = None,
    passive: Sequence[str] = (),
    package_dirs: Sequence[os.PathLike[str] | str] = (),
    self_collision: bool | None = None,
    frames: HumanoidFrames | None = None,
) -> UrdfModel:
    """The MJCF model of ``urdf`` (see the module's docstring for what is done to it)."""
    if not urdf.is_file():
        raise FileNotFoundError(f"no URDF file at {str(urdf)!r}")
    described = Srdf.read(srdf) if srdf is not None else Srdf()
    try:
        root = ET.fromstring(_resolve_packages(urdf.read_text(encoding="utf-8"), urdf, package_dirs))
    except ET.ParseError as error:
        raise ValueError(f"{str(urdf)!r} is not valid XML: {error}") from None
    if root.tag != "robot":
        raise ValueError(f"{str(urdf)!r} is not a URDF (its root element is <{root.tag}>, not <robot>)")
    fixed = _fix_passive(root, set(described.passive) | set(passive), set(passive))
    for old in root.findall("mujoco"):
        root.remove(old)
    root.insert(0, ET.fromstring(IMPORTER_OPTIONS))
    text = ET.tostring(root, encoding="unicode")

    try:
        spec = mujoco.MjSpec.from_string(text)
    except ValueError as error:
        raise ValueError(f"MuJoCo cannot import {str(urdf)!r}: {error}") from None
    joints = [j.get("name") for j in root.iter("joint") if j.get("type") in MOVABLE]
    names = infer_names([b.name for b in spec.bodies[1:]], joints) if frames is None else None
    floating = (frames is not None or names is not None) if floating is None else floating
    if floating:
        spec.worldbody.first_body().add_freejoint(name="root_joint")
    reference = pin.buildModelFromXML(text, pin.JointModelFreeFlyer()) if floating else pin.buildModelFromXML(text)
    if srdf is not None:
        pin.loadRotorParameters(reference, str(srdf), False)
    _add_motors(spec, reference)

    if frames is None and names is not None:
        frames = measure_soles(spec, names)
    if frames is not None:
        _box_soles(spec, frames)
    if self_collision is None:
        self_collision = bool(described.disabled_collisions)
    _collisions(spec, self_collision, described.disabled_collisions)
    write_inertias(spec)
    return UrdfModel(exact_xml(spec), fixed, frames, described.poses)


def _add_motors(spec: mujoco.MjSpec, reference: pin.Model) -> None:
    """A torque motor per joint with the URDF's effort and velocity limits, the SRDF's armature."""
    spec.nuser_jnt = 1
    for joint in spec.joints:
        if joint.type == mujoco.mjtJoint.mjJNT_FREE:
            continue
        iv = reference.joints[reference.getJointId(joint.name)].idx_v
        effort, speed = float(reference.effortLimit[iv]), float(reference.velocityLimit[iv])
        joint.armature = float(reference.armature[iv])
        joint.userdata = [speed if np.isfinite(speed) and speed > 0 else 0.0]
        motor = spec.add_actuator(name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.set_to_motor()
        if np.isfinite(effort) and effort > 0:
            joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
            joint.actfrcrange = [-effort, effort]
            motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            motor.ctrlrange = [-effort, effort]


def _box_soles(spec: mujoco.MjSpec, frames: HumanoidFrames) -> None:
    """Replace the collision geoms of each foot (the sole frame's body and its parent) by a massless
    box of its sole, its bottom face on the sole frame."""
    for side, sole in frames.soles.items():
        site = next((s for s in spec.sites if s.name == sole.frame), None)
        body = site.parent if site is not None else spec.body(sole.frame)
        centre = np.asarray(site.pos) if site is not None else np.zeros(3)
        for foot in (body, body.parent):
            for geom in list(foot.geoms):
                if geom.contype or geom.conaffinity:
                    spec.delete(geom)
        lx, ly = sole.size
        body.add_geom(
            name=f"{side}_sole_box",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[lx / 2, ly / 2, SOLE_THICKNESS / 2],
            pos=(centre + [0.0, 0.0, SOLE_THICKNESS / 2]).tolist(),
            density=0.0,
            rgba=[0.3, 0.3, 0.3, 1.0],
        )


def _collisions(spec: mujoco.MjSpec, self_collision: bool, disabled: list[tuple[str, str]]) -> None:
    """Self-collision off (robot geoms collide with the scene only), or on but for ``disabled``."""
    bodies = {b.name for b in spec.bodies}
    for geom in spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = (1, 1) if self_collision else (0, 1)
    if self_collision:
        for a, b in disabled:
            if a in bodies and b in bodies:
                spec.add_exclude(bodyname1=a, bodyname2=b)
