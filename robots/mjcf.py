"""MJCF text for Pinocchio and MuJoCo from a MuJoCo model specification (``mujoco.MjSpec``).

Both read a robot from the same MJCF text (:class:`robots.Robot`), so the text must say exactly
what the specification holds: :func:`exact_xml` writes every number with 17 significant digits
(MuJoCo's writer keeps 6 by default, which moved A and b + g of Talos by 1e-7 relative), and
:func:`write_inertias` writes each body's inertia as MuJoCo computes it (Pinocchio's reader does
not derive one from a body's geoms, meshes above all, as MuJoCo does).
"""

from __future__ import annotations

import ctypes
import glob
import os
import warnings
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

FULL_PRECISION = 17
"""Significant digits that round-trip a double."""
MUJOCO_DEFAULT_PRECISION = 6


def _writer_precision() -> Callable[[int], None] | None:
    """MuJoCo's setter of the XML writer's precision (an exported, undocumented C symbol of the
    pinned MuJoCo; its own tests use it), or None where the library does not have it."""
    libraries = glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*"))
    libraries += glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco*.dylib"))
    for path in libraries:
        setter = getattr(ctypes.CDLL(path), "_mjPRIVATE__set_xml_precision", None)
        if setter is not None:
            setter.argtypes = [ctypes.c_int]
            return setter
    return None


def exact_xml(spec: mujoco.MjSpec) -> str:
    """``spec`` as MJCF text with every number at full precision (a warning where the installed
    MuJoCo cannot: the text then rounds to 6 digits)."""
    setter = _writer_precision()
    if setter is None:
        warnings.warn(
            "this MuJoCo has no XML precision setting: the robot's MJCF text keeps 6 significant digits, "
            "so Pinocchio's and MuJoCo's models may differ by ~1e-7 relative",
            stacklevel=2,
        )
        return spec.to_xml()
    setter(FULL_PRECISION)
    try:
        return spec.to_xml()
    finally:
        setter(MUJOCO_DEFAULT_PRECISION)


def write_inertias(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """Make each body's inertia explicit (mass, centre, principal axes and moments as MuJoCo
    compiles them); returns the compiled model."""
    model = spec.compile()
    for body in spec.bodies[1:]:
        i = model.body(body.name).id
        body.explicitinertial = True
        body.fullinertia = [np.nan] * 6
        body.mass, body.ipos = float(model.body_mass[i]), model.body_ipos[i].copy()
        body.iquat, body.inertia = model.body_iquat[i].copy(), model.body_inertia[i].copy()
    return model


def read_file(path: Path) -> mujoco.MjSpec:
    """The specification of an MJCF file: ``<include>`` resolved, mesh and texture folders made
    absolute (relative to the file, as MuJoCo reads them)."""
    if not path.is_file():
        raise FileNotFoundError(f"no MJCF file at {str(path)!r}")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as error:
        raise ValueError(f"{str(path)!r} is not a valid MJCF description: {error}") from None
    folder = path.resolve().parent
    spec.meshdir = str(folder / spec.meshdir)
    spec.texturedir = str(folder / spec.texturedir)
    return spec


def keyframes(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """The model's named ``<keyframe>`` poses, MuJoCo's qpos layout (nq,)."""
    return {model.key(i).name: model.key_qpos[i].copy() for i in range(model.nkey) if model.key(i).name}

