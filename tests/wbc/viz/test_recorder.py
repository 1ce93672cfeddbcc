"""The meshcat recorder: the HTML it writes, atomic saving, the loopback-only server, input checks.

The robot is a small MJCF written here (one geometry of every primitive kind), so that the tests
do not depend on the robot descriptions. One meshcat server serves the whole module.
"""

from __future__ import annotations

import base64
import errno
import os
import re
import subprocess
import socket
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
import umsgpack

import wbc.viz.recorder as recorder_module
from robots.robot import Robot
from wbc.sim.scenes import SceneObject, block, ground
from wbc.viz import MeshcatRecorder, start_server

MINI_XML = """
<mujoco model="mini">
  <worldbody>
    <body name="torso" pos="0 0 1.0">
      <freejoint name="root"/>
      <geom type="box" size="0.1 0.15 0.2" rgba="0.2 0.4 0.8 1"/>
      <geom type="sphere" size="0.09" pos="0 0 0.32" rgba="0.9 0.8 0.7 1"/>
      <body name="thigh" pos="0 0.08 -0.2">
        <joint name="hip" type="hinge" axis="0 1 0" range="-1 1"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.05" rgba="0.8 0.3 0.2 1"/>
        <body name="shin" pos="0 0 -0.4">
          <joint name="knee" type="hinge" axis="0 1 0" range="-2 0"/>
          <geom type="cylinder" fromto="0 0 0 0 0 -0.35" size="0.04" rgba="0.3 0.8 0.3 1"/>
          <geom type="ellipsoid" size="0.1 0.05 0.03" pos="0.03 0 -0.38" rgba="0.5 0.5 0.5 0.5"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""
N_FRAMES = 7
SCENE = (ground(), block("step", (0.5, 0.0), 0.1), SceneObject("bar", "capsule", (0.02, 0.3), (0.4, 0, 1)))


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot("mini", MINI_XML)


def trajectory(robot: Robot) -> list[np.ndarray]:
    """N_FRAMES configurations: the base rises and turns, the hip and knee bend."""
    qs = []
    for i in range(N_FRAMES):
        q = robot.neutral()
        q[2] += 0.05 * i
        q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0, 0, 0.2 * i)).coeffs()
        q[7:9] = (0.1 * i, -0.15 * i)
        qs.append(q)
    return qs


@pytest.fixture(scope="module")
def recorder(robot: Robot):
    with MeshcatRecorder(robot, SCENE, fps=25) as rec:
        for q in trajectory(robot):
            rec.add_frame(q)
        yield rec


@pytest.fixture(scope="module")
def saved(recorder: MeshcatRecorder, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return recorder.save_html(tmp_path_factory.mktemp("html") / "motion.html")


def commands(html: str) -> list[dict]:
    """The meshcat commands embedded in a static page (base64 msgpack blobs)."""
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


# ---- the HTML file ------------------------------------------------------------------------------


def test_html_is_written_and_self_contained(saved: Path) -> None:
    html = saved.read_text(encoding="utf-8")
    assert html.lstrip().startswith("<!DOCTYPE html>")
    assert not re.search(r"<script[^>]*\bsrc\s*=", html, re.IGNORECASE), "a script is loaded from elsewhere"
    assert not re.search(r"""<link[^>]*href\s*=\s*["']?(https?:)?//""", html, re.IGNORECASE)
    assert "new MeshCat.Viewer(" in html and len(html) > 500_000, "the viewer JavaScript is not inlined"
    assert [p.name for p in saved.parent.iterdir()] == ["motion.html"], "a temporary file was left behind"


def test_html_draws_every_robot_geometry_and_scene_object(saved: Path, recorder: MeshcatRecorder) -> None:
    objects = {c["path"] for c in commands(saved.read_text()) if c["type"] == "set_object"}
    assert recorder.geometry_paths == [f"/meshcat/mini/{n}" for n in ("torso_0", "torso_1", "thigh_0", "shin_0", "shin_1")]
    expected = {
        "/meshcat/mini/torso_0/box",
        "/meshcat/mini/torso_1/sphere",
        "/meshcat/mini/thigh_0/cylinder",  # the capsule: a cylinder and two spheres
        "/meshcat/mini/thigh_0/top",
        "/meshcat/mini/thigh_0/bottom",
        "/meshcat/mini/shin_0/cylinder",
        "/meshcat/mini/shin_1/ellipsoid",
        "/meshcat/scene/ground/plane",
        "/meshcat/scene/step/box",
        "/meshcat/scene/bar/cylinder",
        "/meshcat/scene/bar/top",
        "/meshcat/scene/bar/bottom",
    }
    assert objects == expected


def test_html_geometry_sizes_colours_and_axes(saved: Path) -> None:
    cmds = commands(saved.read_text())
    obj = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    transform = {c["path"]: np.reshape(c["matrix"], (4, 4)).T for c in cmds if c["type"] == "set_transform"}
    capsule = obj["/meshcat/mini/thigh_0/cylinder"]["geometries"][0]
    assert capsule["type"] == "CylinderGeometry"
    assert capsule["height"] == pytest.approx(0.4) and capsule["radiusTop"] == pytest.approx(0.05)
    # meshcat's cylinder axis is y: the part is turned so that it lies along the geometry's z.
    assert transform["/meshcat/mini/thigh_0/cylinder"][:3, :3] @ [0, 1, 0] == pytest.approx([0, 0, 1])
    assert transform["/meshcat/mini/thigh_0/top"][:3, 3] == pytest.approx([0, 0, 0.2])
    box = obj["/meshcat/mini/torso_0/box"]
    assert [box["geometries"][0][k] for k in ("width", "height", "depth")] == pytest.approx([0.2, 0.3, 0.4])
    assert box["materials"][0]["color"] == 0x3366CC and not box["materials"][0]["transparent"]
    ellipsoid = obj["/meshcat/mini/shin_1/ellipsoid"]
    assert np.diag(np.reshape(ellipsoid["object"]["matrix"], (4, 4))) == pytest.approx([0.1, 0.05, 0.03, 1])
    assert ellipsoid["materials"][0]["transparent"] and ellipsoid["materials"][0]["opacity"] == 0.5
    plane = obj["/meshcat/scene/ground/plane"]["geometries"][0]
    assert (plane["width"], plane["height"]) == (20.0, 20.0)
    top = transform["/meshcat/scene/ground/plane"][2, 3] + plane["depth"] / 2
    assert top == pytest.approx(0.0), "the plane's top face is not at the plane"


def test_html_animation_has_every_frame_at_the_right_placement(saved: Path, robot: Robot) -> None:
    (animation,) = [c for c in commands(saved.read_text()) if c["type"] == "set_animation"]
    assert animation["options"] == {"play": True, "repetitions": float("inf")}
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    assert sorted(clips) == sorted(f"/meshcat/mini/{g.name}" for g in robot.visual_model.geometryObjects)
    data, geom_data = robot.model.createData(), pin.GeometryData(robot.visual_model)
    expected = []
    for q in trajectory(robot):
        pin.updateGeometryPlacements(robot.model, data, robot.visual_model, geom_data, q)
        expected.append([(M.translation.copy(), pin.Quaternion(M.rotation).coeffs().copy()) for M in geom_data.oMg])
    for i, g in enumerate(robot.visual_model.geometryObjects):
        clip = clips[f"/meshcat/mini/{g.name}"]
        assert clip["fps"] == 25
        tracks = {t["name"]: t for t in clip["tracks"]}
        assert sorted(tracks) == [".position", ".quaternion"]
        for name, track in tracks.items():
            assert [k["time"] for k in track["keys"]] == list(range(N_FRAMES)), name
        for k in range(N_FRAMES):
            position, quaternion = expected[k][i]
            assert tracks[".position"]["keys"][k]["value"] == pytest.approx(position)
            assert tracks[".quaternion"]["keys"][k]["value"] == pytest.approx(quaternion)
    assert expected[-1][0][0][2] == pytest.approx(1.0 + 0.05 * (N_FRAMES - 1)), "the base does not rise"


def test_play_once(recorder: MeshcatRecorder) -> None:
    (animation,) = [c for c in commands(recorder.html(loop=False)) if c["type"] == "set_animation"]
    assert animation["options"]["repetitions"] == 1


def test_every_robot_description_can_be_drawn(robot_variant, load_robot) -> None:
    """Every geometry of the project's robots is a primitive the recorder draws."""
    robot = load_robot(*robot_variant)
    rec = MeshcatRecorder(robot)
    rec.add_frame(robot.neutral())
    assert len(rec.geometry_paths) == robot.visual_model.ngeoms > 0


# ---- atomic saving ------------------------------------------------------------------------------


class _HalfWriter:
    """Stands in for the file object: writes half the text, then fails as a full disk would."""

    def __init__(self, file):
        self._file = file

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._file.close()

    def write(self, text: str) -> int:
        self._file.write(text[: len(text) // 2])
        self._file.flush()
        raise OSError(errno.ENOSPC, "No space left on device")


def _fail(*args, **kwargs):
    raise OSError(errno.EIO, "injected failure")


@pytest.mark.parametrize("failing", ["write", "fsync", "replace"])
@pytest.mark.parametrize("existing", [False, True])
def test_failed_save_leaves_target_untouched(
    recorder: MeshcatRecorder, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, failing: str, existing: bool
) -> None:
    target = tmp_path / "motion.html"
    if existing:
        target.write_text("previous animation")
    html = recorder.html()  # the server's answer first, so that only the write is patched
    monkeypatch.setattr(recorder, "html", lambda loop=True: html)
    if failing == "write":
        real_fdopen = os.fdopen
        monkeypatch.setattr(recorder_module.os, "fdopen", lambda *a, **k: _HalfWriter(real_fdopen(*a, **k)))
    else:
        monkeypatch.setattr(recorder_module.os, failing, _fail)
    with pytest.raises(OSError):
        recorder.save_html(target)
    monkeypatch.undo()
    if existing:
        assert target.read_text() == "previous animation"
        assert [p.name for p in tmp_path.iterdir()] == ["motion.html"], "a temporary file was left behind"
    else:
        assert list(tmp_path.iterdir()) == [], "a file was left behind"


def test_save_replaces_an_existing_file(recorder: MeshcatRecorder, tmp_path: Path) -> None:
    target = tmp_path / "motion.html"
    target.write_text("previous animation")
    recorder.save_html(target)
    assert "new MeshCat.Viewer(" in target.read_text()
    assert [p.name for p in tmp_path.iterdir()] == ["motion.html"]


def test_save_without_frames_raises_and_writes_nothing(robot: Robot, tmp_path: Path) -> None:
    rec = MeshcatRecorder(robot)
    with pytest.raises(RuntimeError, match="no frames"):
        rec.save_html(tmp_path / "empty.html")
    assert list(tmp_path.iterdir()) == []


# ---- the server listens on 127.0.0.1 only -------------------------------------------------------


def listening_tcp() -> dict[str, tuple[str, int]]:
    """Every listening TCP socket (IPv4 and IPv6) of this network namespace: inode -> (address, port)."""
    found = {}
    for table, family in (("tcp", socket.AF_INET), ("tcp6", socket.AF_INET6)):
        with open(f"/proc/net/{table}") as f:
            next(f)
            for line in f:
                fields = line.split()
                local, state, inode = fields[1], fields[3], fields[9]
                if state != "0A":  # LISTEN
                    continue
                address, port = local.split(":")
                raw = bytes.fromhex(address)
                # /proc prints each 32-bit word of the address in host (little-endian) order.
                raw = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
                found[inode] = (socket.inet_ntop(family, raw), int(port, 16))
    return found


def listening_sockets(pid: int) -> set[tuple[str, int]]:
    """(address, port) of every listening TCP socket of process ``pid``."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except FileNotFoundError:  # closed meanwhile (e.g. the descriptor listdir used)
            continue
        if target.startswith("socket:["):
            inodes.add(target[len("socket:[") : -1])
    return {endpoint for inode, endpoint in listening_tcp().items() if inode in inodes}


needs_proc = pytest.mark.skipif(not os.path.exists("/proc/net/tcp"), reason="needs Linux /proc/net/tcp")


@needs_proc
def test_socket_listing_sees_a_wildcard_binding() -> None:
    """The check below can fail: a socket on all interfaces is reported as 0.0.0.0."""
    with socket.socket() as s:
        s.bind(("0.0.0.0", 0))
        s.listen()
        assert ("0.0.0.0", s.getsockname()[1]) in listening_sockets(os.getpid())


@needs_proc
def test_server_listens_on_loopback_only() -> None:
    with start_server() as server:
        zmq_port = int(server.zmq_url.rsplit(":", 1)[1])
        web_port = int(re.fullmatch(r"http://127\.0\.0\.1:(\d+)/static/", server.web_url).group(1))
        sockets = listening_sockets(server.pid)
        assert {port for _, port in sockets} >= {zmq_port, web_port}
        assert {address for address, _ in sockets} == {"127.0.0.1"}, sockets
        assert server.zmq_url.startswith("tcp://127.0.0.1:")
    assert not server.running


@needs_proc
def test_live_viewer_is_on_loopback_and_closes(robot: Robot) -> None:
    rec = MeshcatRecorder(robot)
    url = rec.live()
    port = int(re.fullmatch(r"http://127\.0\.0\.1:(\d+)/static/", url).group(1))
    rec.add_frame(trajectory(robot)[1])
    assert rec.n_frames == 1
    rec.close()
    assert port not in {port for _, port in listening_tcp().values()}, "the server outlived close()"


@needs_proc
def test_the_live_viewer_waits_for_a_browser(load_robot, browser, tmp_path) -> None:
    """No browser: the wait times out and the viewer still takes frames; a headless Chromium
    opening the URL ends the wait, and it shows the whole robot, standing, its head in view."""
    from PIL import Image

    robot = load_robot("humanoid")
    stand = robot.configuration("stand")
    rec = MeshcatRecorder(robot)
    with pytest.raises(ValueError, match="q must have shape"):
        rec.live(np.zeros(3))
    url = rec.live(stand)
    assert rec.wait_for_viewer(0.3) is False
    rec.add_frame(stand)
    png = tmp_path / "live.png"
    chromium = subprocess.Popen(browser(url, 4000, png), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert rec.wait_for_viewer(60.0) is True
        rec.add_frame(stand)
        chromium.wait(timeout=120)
    finally:
        chromium.kill()
        rec.close()
    shot = np.asarray(Image.open(png).convert("RGB"), dtype=int)
    warm = np.flatnonzero(((shot[:, :, 0] - shot[:, :, 2]) > 30).any(axis=1))  # skin, arms: not the sky
    assert warm.size > 50, "no robot drawn"
    assert warm[0] > 10, "the camera cuts off the top of the robot"
    with pytest.raises(RuntimeError, match="live"):
        MeshcatRecorder(robot).wait_for_viewer(1.0)


def test_meshes_are_drawn_as_their_triangles(tmp_path) -> None:
    """A mesh geom (an OBJ tetrahedron, scaled ×2 in the MJCF) is drawn with the vertices the
    loader read: 4 of them, scaled, and its 4 triangles (issue 10: meshes were refused)."""
    mesh = tmp_path / "tet.obj"
    mesh.write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    xml = (
        f'<mujoco><asset><mesh name="tet" file="{mesh}" scale="2 2 2"/></asset><worldbody><body name="link">'
        '<joint name="hinge" type="hinge" axis="0 1 0"/><geom type="mesh" mesh="tet" mass="1"/></body></worldbody>'
        '<actuator><motor joint="hinge"/></actuator></mujoco>'
    )
    robot = Robot("meshy", xml)
    with MeshcatRecorder(robot) as rec:
        rec.add_frame(robot.neutral())
        page = rec.html()
    (drawn,) = [c for c in commands(page) if c.get("type") == "set_object" and c["path"].startswith("/meshcat/meshy/")]
    geometry = drawn["object"]["geometries"][0]
    assert geometry["type"] == "BufferGeometry"
    vertices = np.frombuffer(geometry["data"]["attributes"]["position"]["array"].data, dtype=np.float32).reshape(-1, 3)
    assert vertices.shape == (4, 3) and vertices.max() == pytest.approx(0.2)
    assert np.frombuffer(geometry["data"]["index"]["array"].data, dtype=np.uint32).size == 12


# ---- bad input ----------------------------------------------------------------------------------


def test_wrong_size_q_raises_naming_q(robot: Robot) -> None:
    rec = MeshcatRecorder(robot)
    with pytest.raises(ValueError, match=r"^q must have shape \(9,\), got \(8,\)"):
        rec.add_frame(np.zeros(8))
    assert rec.n_frames == 0


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_q_raises_naming_q(robot: Robot, bad: float) -> None:
    rec = MeshcatRecorder(robot)
    q = robot.neutral()
    q[8] = bad
    with pytest.raises(ValueError, match=r"^q has non-finite entries at indices \[8\]"):
        rec.add_frame(q)
    assert rec.n_frames == 0


def test_unnormalised_base_quaternion_raises_naming_q(robot: Robot) -> None:
    q = robot.neutral()
    q[3:7] = (0, 0, 0, 2)
    with pytest.raises(ValueError, match=r"^q holds a quaternion that is not of unit norm"):
        MeshcatRecorder(robot).add_frame(q)


@pytest.mark.parametrize("fps", [0, -1, np.nan, np.inf])
def test_bad_fps_raises_naming_fps(robot: Robot, fps: float) -> None:
    with pytest.raises(ValueError, match="^fps must be a positive number"):
        MeshcatRecorder(robot, fps=fps)


def test_unsupported_shape_raises_naming_the_geometry() -> None:
    with pytest.raises(ValueError, match=r"geometry 'floor_0': cannot draw a Halfspace"):
        recorder_module.geometry_parts(coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0), "floor_0")
