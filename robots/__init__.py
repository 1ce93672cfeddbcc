"""Robots: the :class:`Robot` model (a Pinocchio wrapper) and the robot descriptions.

``robots.load`` builds a robot from a built-in description, a URDF (with its SRDF), an MJCF file
or an ``example-robot-data`` name::

    >>> import robots
    >>> humanoid = robots.load("humanoid")
    >>> puma = robots.load("puma560", tool="twobar")
    >>> talos = robots.load("talos")  # needs example-robot-data
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path

import numpy as np

from robots import mjcf
from robots.descriptions import Part, compose
from robots.humanoid import HumanoidFrames, Sole, infer_names, measure_soles
from robots.robot import JointLimits, Robot, checked_vector, q_from_mujoco

__all__ = [
    "EXAMPLE_ROBOTS", "HUMANOID_FRAMES", "HumanoidFrames", "JointLimits", "Robot", "ROBOTS", "Sole", "TOOLS",
    "checked_vector", "example_robot_data", "load",
]

TOOLS = {"probe": "puma560_probe.xml", "twobar": "puma560_twobar.xml"}
"""PUMA560 tools, mounted on the wrist flange: the round probe (Ch. 2–3), the two-bar tool (Fig. 4.2)."""

ROBOTS: dict[str, list[Part]] = {
    "humanoid": [Part("humanoid.xml")],
    "puma560": [Part("puma560.xml")],
    "mobile_puma560": [Part("xr4000_base.xml"), Part("puma560.xml", "arm_mount")],
}
"""Robot names and the description parts they are composed of."""

HUMANOID_FRAMES = HumanoidFrames(
    soles={"left": Sole("l_sole", (0.25, 0.11)), "right": Sole("r_sole", (0.25, 0.11))},
    pelvis="pelvis",
    torso="torso",
    head="head",
    hands={"left": "l_hand", "right": "r_hand"},
    arm_joints=tuple(
        f"{side}_{joint}" for side in "lr"
        for joint in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw", "wrist_pitch", "wrist_roll")
    ),
)
"""The built-in humanoid's frames (its soles are its foot collision boxes, 0.25 × 0.11 m)."""


EXAMPLE_ROBOTS = {
    "talos": ("talos_data/robots/talos_reduced.urdf", "talos_data/srdf/talos.srdf"),
    "talos_full": ("talos_data/robots/talos_full_v2.urdf", "talos_data/srdf/talos.srdf"),
}
"""Robots of the ``example-robot-data`` package loadable by name (URDF, SRDF under its ``robots``
folder): Talos with its grippers fixed (``talos``, 32 joints) and with them (``talos_full``, whose
passive finger joints are fixed as the SRDF says)."""


def load(
    name: str | os.PathLike[str],
    tool: str | None = "probe",
    *,
    srdf: str | os.PathLike[str] | None = None,
    frames: HumanoidFrames | None = None,
    floating: bool | None = None,
    passive: Sequence[str] = (),
    package_dirs: Sequence[str | os.PathLike[str]] = (),
    self_collision: bool | None = None,
) -> Robot:
    """Build a robot: by name (``ROBOTS``; PUMA-based ones carry ``tool``, see ``TOOLS``), by an
    ``example-robot-data`` name (``EXAMPLE_ROBOTS``, when that package is installed), or from a file.

    An unknown name raises ``KeyError`` listing the available ones; ``tool=None`` gives the bare
    arm. A file is MJCF (``.xml``: ``<include>`` resolved, mesh and texture paths made absolute,
    each body's inertia written as MuJoCo computes it; its ``<keyframe>`` poses become named
    configurations) or URDF (``.urdf``, with its ``srdf``: see :mod:`robots.urdf` for the passive
    joints, ``floating``, motors, soles and ``self_collision``). ``frames`` names a humanoid's
    soles, pelvis, torso and hands (default: inferred from the names, :mod:`robots.humanoid`); a
    humanoid gets the configuration ``"stand"`` (:func:`robots.configurations.stand_on_soles`).
    """
    if isinstance(name, str) and name in EXAMPLE_ROBOTS:
        urdf, default_srdf = (example_robot_data() / p for p in EXAMPLE_ROBOTS[name])
        return _from_urdf_file(urdf, Path(srdf) if srdf else default_srdf, frames, floating, passive, package_dirs, self_collision, name)
    path = Path(name)
    if path.suffix.lower() == ".urdf":
        return _from_urdf_file(path, Path(srdf) if srdf else None, frames, floating, passive, package_dirs, self_collision, path.stem)
    if path.suffix.lower() == ".xml" or path.is_file():
        return _from_mjcf_file(path, frames)
    name = str(name)
    if name not in ROBOTS:
        known = sorted(ROBOTS) + sorted(EXAMPLE_ROBOTS)
        close = difflib.get_close_matches(name, known, n=3, cutoff=0.3)
        raise KeyError(f"unknown robot {name!r}; available: {known}, or a .xml / .urdf file (closest: {close})")
    parts = list(ROBOTS[name])
    if name == "humanoid":
        tool = None
    elif tool is not None:
        if tool not in TOOLS:
            raise KeyError(f"unknown tool {tool!r} for {name!r}; available: {sorted(TOOLS)} or None")
        parts.append(Part(TOOLS[tool], "flange"))
    from robots.configurations import solvers_for

    built_in = HUMANOID_FRAMES if name == "humanoid" else None
    return Robot(name, compose(parts), configurations=solvers_for(name, tool), frames=frames or built_in)


def example_robot_data() -> Path:
    """The ``robots`` folder of the installed ``example-robot-data`` package."""
    try:
        folder = Path(metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots"))
    except metadata.PackageNotFoundError:
        raise KeyError("the robots of example-robot-data need that package: pip install example-robot-data==6.0.0") from None
    if not folder.is_dir():
        raise FileNotFoundError(f"example-robot-data is installed but has no robots folder at {str(folder)!r}")
    return folder


def _named_poses(robot_poses: dict[str, np.ndarray], frames: HumanoidFrames | None) -> dict[str, Callable[[Robot], np.ndarray]]:
    """Solvers of the file's poses and, for a humanoid, of ``"stand"`` seeded by the first pose."""
    from robots.configurations import stand_on_soles

    solvers = {name: (lambda robot, q=q: q.copy()) for name, q in robot_poses.items()}
    if frames is not None and "stand" not in solvers:
        seed = next(iter(robot_poses.values()), None)
        solvers["stand"] = lambda robot: stand_on_soles(robot, seed)
    return solvers


def _from_urdf_file(
    urdf: Path,
    srdf: Path | None,
    frames: HumanoidFrames | None,
    floating: bool | None,
    passive: Sequence[str],
    package_dirs: Sequence[str | os.PathLike[str]],
    self_collision: bool | None,
    name: str,
) -> Robot:
    """The robot of a URDF (see :func:`load` and :mod:`robots.urdf`)."""
    from robots.urdf import convert

    model = convert(urdf, srdf, floating=floating, passive=passive, package_dirs=package_dirs, self_collision=self_collision, frames=frames)
    robot = Robot(name, model.xml, frames=model.frames, fixed_joints=model.fixed_joints)
    poses = {pose: robot.q_from_joint_values(values) for pose, values in model.poses.items()}
    robot.add_configurations(_named_poses(poses, model.frames))
    return robot


def _from_mjcf_file(path: Path, frames: HumanoidFrames | None) -> Robot:
    """The robot of an MJCF file (see :func:`load`)."""
    spec = mjcf.read_file(path)
    model = mjcf.write_inertias(spec)
    if frames is None:
        names = infer_names([b.name for b in spec.bodies[1:]], [j.name for j in spec.joints])
        frames = measure_soles(spec, names) if names is not None else None
    robot = Robot(spec.modelname or path.stem, mjcf.exact_xml(spec), frames=frames)
    poses = {key: q_from_mujoco(checked_vector(f"keyframe {key!r}", qpos, robot.nq), robot.floating) for key, qpos in mjcf.keyframes(model).items()}
    robot.add_configurations(_named_poses(poses, frames))
    return robot
