"""Robots: the :class:`Robot` model (a Pinocchio wrapper) and the robot descriptions.

``robots.load(name)`` builds a robot from its MJCF description::

    >>> import robots
    >>> humanoid = robots.load("humanoid")
    >>> puma = robots.load("puma560", tool="twobar")
"""

from __future__ import annotations

import difflib
import os
from pathlib import Path

from robots.descriptions import Part, compose
from robots.robot import JointLimits, Robot, checked_vector

__all__ = ["JointLimits", "Robot", "ROBOTS", "TOOLS", "checked_vector", "load"]

TOOLS = {"probe": "puma560_probe.xml", "twobar": "puma560_twobar.xml"}
"""PUMA560 tools, mounted on the wrist flange: the round probe (Ch. 2–3), the two-bar tool (Fig. 4.2)."""

ROBOTS: dict[str, list[Part]] = {
    "humanoid": [Part("humanoid.xml")],
    "puma560": [Part("puma560.xml")],
    "mobile_puma560": [Part("xr4000_base.xml"), Part("puma560.xml", "arm_mount")],
}
"""Robot names and the description parts they are composed of."""


def load(name: str | os.PathLike[str], tool: str | None = "probe") -> Robot:
    """Build the robot ``name`` (see ``ROBOTS``); PUMA-based robots carry ``tool`` (see ``TOOLS``).

    ``tool=None`` gives the bare arm. An unknown robot or tool name raises ``KeyError`` listing the
    available ones. ``name`` may instead be the path of an MJCF file (``.xml``): its ``<include>``
    files are resolved and its mesh and texture paths made absolute (relative to the file, as
    MuJoCo reads them) and each body's inertia written out as MuJoCo computes it, so that Pinocchio
    and the simulator read the same model from its text; ``tool`` does not apply to it.
    """
    if str(name).endswith(".xml") or Path(name).is_file():
        return _from_mjcf_file(Path(name))
    name = str(name)
    if name not in ROBOTS:
        close = difflib.get_close_matches(name, ROBOTS, n=3, cutoff=0.3)
        raise KeyError(f"unknown robot {name!r}; available: {sorted(ROBOTS)} (closest: {close})")
    parts = list(ROBOTS[name])
    if name == "humanoid":
        tool = None
    elif tool is not None:
        if tool not in TOOLS:
            raise KeyError(f"unknown tool {tool!r} for {name!r}; available: {sorted(TOOLS)} or None")
        parts.append(Part(TOOLS[tool], "flange"))
    from robots.configurations import solvers_for

    return Robot(name, compose(parts), configurations=solvers_for(name, tool))


def _from_mjcf_file(path: Path) -> Robot:
    """The robot of an MJCF file: ``<include>`` resolved, asset paths made absolute, each body's
    inertia MuJoCo's (from its geoms where the file gives none) written out explicitly."""
    import mujoco

    if not path.is_file():
        raise FileNotFoundError(f"no MJCF file at {str(path)!r}")
    if path.suffix.lower() == ".urdf":
        raise ValueError(f"{str(path)!r}: URDF is not read yet; give an MJCF (.xml) description")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as error:
        raise ValueError(f"{str(path)!r} is not a valid MJCF description: {error}") from None
    folder = path.resolve().parent
    spec.meshdir = str(folder / spec.meshdir)
    spec.texturedir = str(folder / spec.texturedir)
    # Pinocchio's MJCF reader does not compute a body's inertia from its (mesh) geoms as MuJoCo
    # does: write MuJoCo's as each body's explicit <inertial>, so that both read the same model.
    model = spec.compile()
    for body in spec.bodies[1:]:
        i = model.body(body.name).id
        body.explicitinertial = True
        body.mass, body.ipos = float(model.body_mass[i]), model.body_ipos[i].copy()
        body.iquat, body.inertia = model.body_iquat[i].copy(), model.body_inertia[i].copy()
    return Robot(spec.modelname or path.stem, spec.to_xml())
