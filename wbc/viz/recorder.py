"""Record a robot's motion and replay it in meshcat: a self-contained HTML file, or a live viewer.

:class:`MeshcatRecorder` draws every visual geometry of a :class:`robots.Robot` (primitives only:
box, sphere, ellipsoid, cylinder, capsule) in its MJCF colour, and the static objects of a
:data:`wbc.sim.scenes.Scene`. ``add_frame(q)`` stores the world placement of every geometry at
configuration ``q`` (one Pinocchio pass, no meshcat traffic unless a live viewer is open);
``save_html(path)`` builds a meshcat ``Animation`` from the stored frames and writes one HTML file
that plays it, with the viewer's JavaScript inlined (it opens offline, from ``file://``)::

    with MeshcatRecorder(robot, scene, fps=50) as rec:
        for q in trajectory:
            rec.add_frame(q)
        rec.save_html("motion.html")

Meshcat paths: robot geometry ``i`` is the node ``/meshcat/<robot.name>/<geometry name>`` (the
Pinocchio name, e.g. ``torso_0``) and scene object ``o`` is ``/meshcat/scene/<o.name>``; the
primitives a shape is drawn with are its children (a capsule is a cylinder and two spheres).
Lengths are in m, as in the models.

Overlays: ``add_frame(q, arrows={name: (origin, vector)})`` draws arrows (a contact force, a push)
that appear, move and vanish with the frames, as nodes ``/meshcat/overlay/<name>``; ``add_path``
draws a static polyline (a CoM or foot path). The camera looks at the middle of the whole
recorded motion (the scene is shifted so that this point is meshcat's orbit target).

The HTML is produced by a meshcat server (see :mod:`wbc.viz.server`), started on first need and
listening on 127.0.0.1 only; ``close()`` (or leaving the ``with`` block) ends it.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import secrets
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import coal
import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import zmq
from meshcat.animation import Animation, AnimationClip, AnimationTrack
from meshcat.path import Path as MeshcatPath

from wbc.viz.server import VIEWERS, MeshcatServer, start_server

if TYPE_CHECKING:
    from robots.robot import Robot
    from wbc.sim.scenes import Scene, SceneObject

PLANE_THICKNESS = 0.01
"""Thickness (m) of the box a scene plane is drawn as; its top face is the plane."""
INFINITE_PLANE_HALF_SIZE = 10.0
"""Half size (m) drawn for a MuJoCo plane of size 0 (infinite) along an axis."""
CAMERA_DIRECTION = np.array([0.6, -1.0, 0.45]) / np.linalg.norm([0.6, -1.0, 0.45])
"""Unit vector, world frame, from the focus to the camera: in front of the robot (which faces
+x), to its right and above, so that a walk along x is seen from the side."""
CAMERA_DISTANCE = 1.8
"""Camera distance from the world origin in units of the robot's reach (m per m)."""
REPLY_TIMEOUT = 60.0
"""Longest wait (s) for the meshcat server to answer one command before giving up."""

VIEWER_POLL_S = 0.1
"""How often (s) :meth:`MeshcatRecorder.wait_for_viewer` asks the server whether a browser came."""

Part = tuple[str, mg.Geometry, np.ndarray]
"""One meshcat primitive of a shape: child name, geometry, 4×4 placement in the shape's frame."""

ARROW_RADIUS = 0.012
"""Radius (m) of an arrow's shaft; its head is twice as wide and 0.08 m long."""
ARROW_RGBA = (0.85, 0.1, 0.1, 1.0)
"""Default arrow colour: red, as the thesis draws contact forces."""
HIDDEN = 1e-6
"""Scale of an arrow absent from a frame (three.js needs an invertible matrix)."""

_IDENTITY = np.eye(4)
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
"""Rotation by +90° about x: takes meshcat's cylinder axis (y) to the models' axis (z)."""


def _translation(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _round_parts(kind: str, radius: float, half_length: float) -> list[Part]:
    """A cylinder or capsule of ``radius`` and ``half_length`` (m) along its local z axis."""
    parts: list[Part] = [("cylinder", mg.Cylinder(2 * half_length, radius), _Y_TO_Z)]
    if kind == "capsule":
        parts.append(("top", mg.Sphere(radius), _translation(0, 0, half_length)))
        parts.append(("bottom", mg.Sphere(radius), _translation(0, 0, -half_length)))
    return parts


def geometry_parts(shape: coal.CollisionGeometry, name: str) -> list[Part]:
    """The meshcat primitives drawing a coal shape, or the triangles of a mesh; other shapes raise
    ``ValueError``."""
    if isinstance(shape, coal.Box):
        return [("box", mg.Box(2 * np.asarray(shape.halfSide)), _IDENTITY)]
    if isinstance(shape, coal.Sphere):
        return [("sphere", mg.Sphere(shape.radius), _IDENTITY)]
    if isinstance(shape, coal.Ellipsoid):
        # meshcat scales a unit sphere by the object's own matrix: its node must keep the identity.
        return [("ellipsoid", mg.Ellipsoid(np.asarray(shape.radii)), _IDENTITY)]
    if isinstance(shape, coal.Capsule):
        return _round_parts("capsule", shape.radius, shape.halfLength)
    if isinstance(shape, coal.Cylinder):
        return _round_parts("cylinder", shape.radius, shape.halfLength)
    if isinstance(shape, coal.BVHModelBase) and shape.num_tris > 0:
        # a mesh (STL, OBJ, DAE...), as the loader read it: its vertices already scaled
        vertices = np.asarray(shape.vertices(), dtype=float)
        faces = np.array([[t[0], t[1], t[2]] for t in (shape.tri_indices(i) for i in range(shape.num_tris))], dtype=np.uint32)
        return [("mesh", mg.TriangularMeshGeometry(vertices, faces), _IDENTITY)]
    raise ValueError(
        f"geometry {name!r}: cannot draw a {type(shape).__name__}; "
        "supported: Box, Sphere, Ellipsoid, Cylinder, Capsule and triangle meshes"
    )


def scene_parts(obj: SceneObject) -> list[Part]:
    """The meshcat primitives drawing a scene object (MuJoCo half sizes, m); a plane is a thin box."""
    size = obj.size
    if obj.kind == "plane":
        half_x, half_y = (s if s > 0 else INFINITE_PLANE_HALF_SIZE for s in size[:2])
        box = mg.Box([2 * half_x, 2 * half_y, PLANE_THICKNESS])
        return [("plane", box, _translation(0, 0, -PLANE_THICKNESS / 2))]
    if obj.kind == "box":
        return [("box", mg.Box([2 * s for s in size[:3]]), _IDENTITY)]
    if obj.kind == "sphere":
        return [("sphere", mg.Sphere(size[0]), _IDENTITY)]
    return _round_parts(obj.kind, size[0], size[1])


def _material(rgba: np.ndarray | tuple[float, ...]) -> mg.MeshPhongMaterial:
    """A Phong material of colour ``rgba`` (components in [0, 1]); alpha < 1 is transparent."""
    r, g, b, a = (float(np.clip(c, 0.0, 1.0)) for c in rgba)
    color = (round(255 * r) << 16) | (round(255 * g) << 8) | round(255 * b)
    return mg.MeshPhongMaterial(color=color, opacity=a)


class MeshcatRecorder:
    """Records configurations of ``robot`` among the static ``scene`` and plays them in meshcat.

    ``fps`` (frames/s, > 0) is the playback rate: frame ``i`` is shown at ``i / fps`` s. The
    recorder computes placements with its own Pinocchio data; ``robot.data`` is left alone.
    """

    def __init__(self, robot: Robot, scene: Scene = (), fps: float = 50.0):
        if not (math.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be a positive number of frames per second, got {fps!r}")
        if robot.name == "scene":
            raise ValueError("robot name 'scene' is reserved for the scene objects' meshcat node")
        self.robot_name = robot.name
        self.fps = float(fps)
        self._model = robot.model
        self._data = robot.model.createData()
        self._geom_model = robot.visual_model
        self._geom_data = pin.GeometryData(robot.visual_model)
        self._geometries = [
            (g.name, geometry_parts(g.geometry, g.name), _material(g.meshColor))
            for g in robot.visual_model.geometryObjects
        ]
        self._scene = [(obj, scene_parts(obj), _material(obj.rgba)) for obj in scene]
        self._frames: list[np.ndarray] = []
        self._arrows: list[dict[str, tuple[np.ndarray, np.ndarray]]] = []
        self._arrow_colors: dict[str, tuple[float, ...]] = {}
        self._paths: dict[str, tuple[np.ndarray, tuple[float, ...]]] = {}
        self._drawn_arrows: set[str] = set()
        self._server: MeshcatServer | None = None
        self._vis: meshcat.Visualizer | None = None
        self._live = False

    # ---- recording ------------------------------------------------------------------------------

    @property
    def geometry_paths(self) -> list[str]:
        """Meshcat paths of the robot's geometry nodes, in Pinocchio's geometry order."""
        return [f"/meshcat/{self.robot_name}/{name}" for name, _, _ in self._geometries]

    @property
    def n_frames(self) -> int:
        """Number of frames recorded so far."""
        return len(self._frames)

    @property
    def duration(self) -> float:
        """Playback length (s) of the recorded frames: (n_frames - 1) / fps, 0 if fewer than two."""
        return max(self.n_frames - 1, 0) / self.fps

    def add_frame(self, q: np.ndarray, arrows: dict[str, tuple[np.ndarray, np.ndarray]] | None = None) -> None:
        """Record the robot at configuration ``q`` (Pinocchio layout, (nq,), rad and m), with
        ``arrows`` shown in this frame only: name → (origin (3,), vector (3,)), both in m as drawn
        (scale a force to a length first).

        A wrong size, a non-finite entry or a base quaternion that is not of unit norm raises
        ``ValueError`` naming ``q``. With a live viewer open, the viewer moves to ``q`` too.
        """
        q = self._checked(q)
        checked = {}
        for name, (origin, vector) in (arrows or {}).items():
            origin, vector = np.asarray(origin, dtype=float), np.asarray(vector, dtype=float)
            if origin.shape != (3,) or vector.shape != (3,) or not np.all(np.isfinite([*origin, *vector])):
                raise ValueError(f"arrow {name!r} needs a finite origin and vector of shape (3,), m")
            checked[name] = (origin, vector)
        self._frames.append(self._placements(q))
        self._arrows.append(checked)
        if self._vis is not None and self._live:
            with self._talking():
                self._show(self._vis, self._frames[-1])
                self._show_arrows(self._vis, checked)

    def style_arrow(self, name: str, rgba: tuple[float, float, float, float]) -> None:
        """Draw the arrows named ``name`` in colour ``rgba`` (each in [0, 1]) instead of red."""
        self._arrow_colors[name] = tuple(float(c) for c in rgba)

    def add_path(self, name: str, points: np.ndarray, rgba: tuple[float, float, float, float] = (0.1, 0.7, 0.1, 1.0)) -> None:
        """Draw the polyline through ``points`` ((n ≥ 2, 3), m, world) as the static node
        ``/meshcat/overlay/<name>``; a second call with the same name replaces it."""
        points = np.asarray(points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 3 or len(points) < 2 or not np.all(np.isfinite(points)):
            raise ValueError(f"path {name!r}: points must be a finite (n ≥ 2, 3) array of m, got shape {points.shape}")
        self._paths[name] = (points, tuple(float(c) for c in rgba))

    def _checked(self, q: np.ndarray) -> np.ndarray:
        """``q`` as a configuration of the model; a wrong size, a non-finite entry or a base
        quaternion not of unit norm raises ``ValueError`` naming ``q``."""
        nq = self._model.nq
        q = np.asarray(q, dtype=float)
        if q.shape != (nq,):
            raise ValueError(f"q must have shape ({nq},), got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError(f"q has non-finite entries at indices {np.flatnonzero(~np.isfinite(q)).tolist()}")
        if not pin.isNormalized(self._model, q, 1e-6):
            raise ValueError("q holds a quaternion that is not of unit norm (normalize it, e.g. pin.normalize)")
        return q

    def _placements(self, q: np.ndarray) -> np.ndarray:
        """World placements of the robot's geometries at ``q``: (n_geometries, 4, 4), m."""
        pin.updateGeometryPlacements(self._model, self._data, self._geom_model, self._geom_data, q)
        return np.array([placement.homogeneous for placement in self._geom_data.oMg])

    def clear(self) -> None:
        """Forget the recorded frames (and their arrows)."""
        self._frames.clear()
        self._arrows.clear()

    # ---- output ---------------------------------------------------------------------------------

    def animation(self) -> Animation:
        """The recorded frames as a meshcat ``Animation`` (one position and quaternion track per geometry)."""
        if not self._frames:
            raise RuntimeError("no frames recorded: call add_frame(q) first")
        frames = np.stack(self._frames)
        times = list(range(len(frames)))
        positions = frames[:, :, :3, 3]
        # three.js quaternions are (x, y, z, w), which is Eigen's coefficient order.
        quaternions = np.array([[pin.Quaternion(T[:3, :3]).coeffs() for T in frame] for frame in frames])
        animation = Animation(default_framerate=self.fps)
        for i, (name, _, _) in enumerate(self._geometries):
            tracks = {
                "position": AnimationTrack("position", "vector3", times, positions[:, i].tolist()),
                "quaternion": AnimationTrack("quaternion", "quaternion", times, quaternions[:, i].tolist()),
            }
            path = MeshcatPath(("meshcat", self.robot_name, name))
            animation.clips[path] = AnimationClip(tracks, fps=self.fps)
        for name in self._arrow_names():
            transforms = [_arrow_pose(arrows.get(name)) for arrows in self._arrows]
            tracks = {
                key: AnimationTrack(key, kind, times, [pose[i] for pose in transforms])
                for i, (key, kind) in enumerate((("position", "vector3"), ("quaternion", "quaternion"), ("scale", "vector3")))
            }
            animation.clips[MeshcatPath(("meshcat", "overlay", name))] = AnimationClip(tracks, fps=self.fps)
        return animation

    def _arrow_names(self) -> list[str]:
        return sorted({name for arrows in self._arrows for name in arrows})

    def _focus(self) -> np.ndarray:
        """The middle (m, world) of the box holding every recorded geometry origin."""
        origins = np.concatenate([frame[:, :3, 3] for frame in self._frames]) if self._frames else np.zeros((1, 3))
        return (origins.min(axis=0) + origins.max(axis=0)) / 2 * np.array([1.0, 1.0, 0.0])

    def html(self, loop: bool = True) -> str:
        """The self-contained HTML page playing the recording; ``loop=False`` plays it once.

        The page shows the first frame, then plays the animation (the viewer's "Animations"
        controls pause and scrub it).
        """
        animation = self.animation()
        vis = self._visualizer()
        with self._talking():
            self._show(vis, self._frames[0])
            self._draw_overlays(vis)
            focus = self._focus()
            vis.set_transform(pin.SE3(np.eye(3), -focus).homogeneous)
            _aim_camera(vis, np.concatenate([frame[:, :3, 3] for frame in self._frames]) - focus)
            vis.set_animation(animation, play=True, repetitions=math.inf if loop else 1)
            return vis.static_html()

    def save_html(self, path: str | os.PathLike[str], loop: bool = True) -> Path:
        """Write :meth:`html` to ``path`` atomically and return the path.

        The page is written to a temporary file in the same folder, then renamed over ``path``: an
        error at any point leaves ``path`` as it was (absent, or the previous file).
        """
        path = Path(path)
        _write_atomically(path, self.html(loop))
        return path

    def live(self, q: np.ndarray | None = None) -> str:
        """Open the interactive viewer and return its URL (http://127.0.0.1:…/static/).

        The viewer shows the configuration ``q`` — by default the latest recorded frame, or the
        model's neutral configuration if there is none yet — with the camera framing it, and
        follows every later ``add_frame``. Open the URL in a browser on this machine.
        """
        vis = self._visualizer()
        if q is not None:
            frame = self._placements(self._checked(q))
        elif self._frames:
            frame = self._frames[-1]
        else:
            frame = self._placements(pin.neutral(self._model))
        with self._talking():
            self._show(vis, frame)
            _aim_camera(vis, frame[:, :3, 3])
        self._live = True
        return vis.url()

    def wait_for_viewer(self, timeout: float) -> bool:
        """Block until a browser has the live viewer (:meth:`live`) open, at most ``timeout`` s;
        True if one connected. A run started only then is seen from its first frame."""
        if not self._live:
            raise RuntimeError("wait_for_viewer needs the live viewer: call live() first")
        if not (np.isfinite(timeout) and timeout > 0):
            raise ValueError(f"timeout = {timeout!r} s is invalid: must be finite and > 0")
        socket = self._vis.window.zmq_socket
        deadline = time.monotonic() + timeout
        with self._talking():
            while True:
                socket.send(VIEWERS)
                if int(socket.recv()) > 0:
                    return True
                if time.monotonic() >= deadline:
                    return False
                time.sleep(VIEWER_POLL_S)

    # ---- the meshcat server ---------------------------------------------------------------------

    def _visualizer(self) -> meshcat.Visualizer:
        """The connected visualizer with the robot and scene drawn; starts the server on first use."""
        if self._vis is not None:
            return self._vis
        self._server = start_server()
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL on connecting
            vis = meshcat.Visualizer(zmq_url=self._server.zmq_url)
        socket = vis.window.zmq_socket
        socket.setsockopt(zmq.RCVTIMEO, int(REPLY_TIMEOUT * 1000))
        socket.setsockopt(zmq.SNDTIMEO, int(REPLY_TIMEOUT * 1000))
        self._vis = vis
        with self._talking():
            for name, parts, material in self._geometries:
                self._draw(vis[self.robot_name][name], parts, material)
            for obj, parts, material in self._scene:
                node = vis["scene"][obj.name]
                w, x, y, z = obj.quat
                rotation = pin.Quaternion(w, x, y, z).normalized().matrix()
                node.set_transform(pin.SE3(rotation, np.asarray(obj.pos, dtype=float)).homogeneous)
                self._draw(node, parts, material)
        return vis

    @staticmethod
    def _draw(node: meshcat.Visualizer, parts: list[Part], material: mg.Material) -> None:
        for child, geometry, placement in parts:
            node[child].set_object(geometry, material)
            if not np.array_equal(placement, _IDENTITY):
                node[child].set_transform(placement)

    def _draw_overlays(self, vis: meshcat.Visualizer) -> None:
        """Create every arrow node (hidden) and draw the paths."""
        for name in self._arrow_names():
            self._create_arrow(vis, name)
        for name, (points, rgba) in self._paths.items():
            material = mg.LineBasicMaterial(color=_material(rgba).color, linewidth=3)
            vis["overlay"][name].set_object(mg.Line(mg.PointsGeometry(points.T), material))

    def _create_arrow(self, vis: meshcat.Visualizer, name: str) -> None:
        if name in self._drawn_arrows:
            return
        # Drawn over everything (no depth test, in three.js's later, transparent pass): a contact
        # force rises from the sole through the leg, which would hide it.
        plain = _material(self._arrow_colors.get(name, ARROW_RGBA))
        material = mg.MeshPhongMaterial(color=plain.color, opacity=plain.opacity, transparent=True, depthTest=False)
        node = vis["overlay"][name]
        node["shaft"].set_object(mg.Cylinder(1.0, ARROW_RADIUS), material)
        node["shaft"].set_transform(_translation(0.0, 0.5, 0.0))
        node["head"].set_object(mg.Cylinder(0.08, radiusTop=0.0, radiusBottom=2 * ARROW_RADIUS), material)
        node["head"].set_transform(_translation(0.0, 1.0, 0.0))
        node.set_transform(np.diag([HIDDEN, HIDDEN, HIDDEN, 1.0]))
        self._drawn_arrows.add(name)

    def _show_arrows(self, vis: meshcat.Visualizer, arrows: dict[str, tuple[np.ndarray, np.ndarray]]) -> None:
        """Live view: place the arrows of one frame, hide the others."""
        for name in set(arrows) | self._drawn_arrows:
            self._create_arrow(vis, name)
            position, quaternion, scale = _arrow_pose(arrows.get(name))
            x, y, z, w = quaternion
            T = pin.SE3(pin.Quaternion(w, x, y, z).matrix(), np.array(position)).homogeneous
            T[:3, :3] = T[:3, :3] @ np.diag(scale)
            vis["overlay"][name].set_transform(T)

    def _show(self, vis: meshcat.Visualizer, frame: np.ndarray) -> None:
        """Place the robot's geometry nodes at one frame ((n_geometries, 4, 4) placements, m)."""
        for (name, _, _), placement in zip(self._geometries, frame, strict=True):
            vis[self.robot_name][name].set_transform(placement)

    @contextlib.contextmanager
    def _talking(self) -> Iterator[None]:
        """Turn a meshcat server that stopped answering into a ``RuntimeError`` that says so."""
        try:
            yield
        except zmq.Again:
            server = self._server
            self.close()
            raise RuntimeError(
                f"the meshcat server {server} did not answer within {REPLY_TIMEOUT} s; it was closed"
            ) from None

    def close(self) -> None:
        """Disconnect from and end the meshcat server, if one was started. Idempotent."""
        if self._vis is not None:
            self._vis.window.zmq_socket.close(linger=0)
            self._vis = None
            self._drawn_arrows.clear()
        if self._server is not None:
            self._server.close()
            self._server = None
        self._live = False

    def __enter__(self) -> MeshcatRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return (
            f"MeshcatRecorder({self.robot_name!r}, {len(self._geometries)} geometries, "
            f"{len(self._scene)} scene objects, {self.n_frames} frames at {self.fps:g} fps)"
        )


def _aim_camera(vis: meshcat.Visualizer, points: np.ndarray) -> None:
    """Place meshcat's default camera so that it frames ``points`` ((n, 3) m, as drawn).

    meshcat 0.3.2's orbit controls always look at the drawn origin (there is no command to move
    their target), so the camera goes ``CAMERA_DISTANCE`` times the reach (the farthest point
    from the origin, at least 0.5 m) along ``CAMERA_DIRECTION``. meshcat takes the position in
    its y-up camera frame, where world (x, y, z) is (x, z, -y).
    """
    reach = max(0.5, *np.linalg.norm(points, axis=1))
    x, y, z = CAMERA_DISTANCE * reach * CAMERA_DIRECTION
    vis["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])


def _arrow_pose(arrow: tuple[np.ndarray, np.ndarray] | None) -> tuple[list[float], list[float], list[float]]:
    """(position, quaternion (x, y, z, w), scale) of an arrow node whose unit arrow points along
    its y axis: placed at the origin, turned onto the vector and stretched to its length."""
    if arrow is None or np.linalg.norm(arrow[1]) < 1e-9:
        return [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [HIDDEN] * 3
    origin, vector = arrow
    length = float(np.linalg.norm(vector))
    rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), vector / length)
    return origin.tolist(), rotation.coeffs().tolist(), [1.0, length, 1.0]


def _write_atomically(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` via a temporary file in the same folder and a rename."""
    temporary = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    # O_EXCL: never reuse someone's file; mode 0o666 is then reduced by the umask, as for open().
    descriptor = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(descriptor, "w", encoding="utf-8") as file:
            file.write(text)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
