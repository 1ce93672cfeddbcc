"""The recorder's overlays: arrows that come and go with the frames, static paths, the camera focus;
and the walking demo's page opened in a real browser."""

from __future__ import annotations

import base64
import re

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

import robots
from wbc.viz import MeshcatRecorder
from wbc.viz.recorder import HIDDEN


def _commands(html: str) -> list[dict]:
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


@pytest.fixture(scope="module")
def page(tmp_path_factory) -> str:
    robot = robots.load("humanoid")
    q = robot.configuration("stand")
    with MeshcatRecorder(robot, fps=10) as rec:
        for i in range(4):
            moved = q.copy()
            moved[0] = 2.0 + 0.1 * i
            arrows = {"force": (np.array([2.0, 0.1, 0.0]), np.array([0.0, 0.0, 0.7]))} if i in (1, 2) else {}
            rec.add_frame(moved, arrows)
        rec.style_arrow("force", (0.0, 0.0, 1.0, 1.0))
        rec.add_path("com", np.array([[2.0, 0.0, 0.9], [2.3, 0.0, 0.9]]))
        return rec.save_html(tmp_path_factory.mktemp("overlay") / "o.html").read_text()


def test_arrows_appear_only_in_their_frames_pointing_along_their_vector(page):
    (animation,) = [c for c in _commands(page) if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    tracks = {t["name"]: [k["value"] for k in t["keys"]] for t in clips["/meshcat/overlay/force"]["tracks"]}
    assert tracks[".scale"] == [[HIDDEN] * 3, [1.0, 0.7, 1.0], [1.0, 0.7, 1.0], [HIDDEN] * 3]
    x, y, z, w = tracks[".quaternion"][1]
    assert pin.Quaternion(w, x, y, z).matrix() @ [0, 1, 0] == pytest.approx([0, 0, 1])  # the arrow's y onto +z
    assert tracks[".position"][1] == pytest.approx([2.0, 0.1, 0.0])
    objects = {c["path"]: c["object"] for c in _commands(page) if c["type"] == "set_object"}
    assert objects["/meshcat/overlay/force/shaft"]["materials"][0]["color"] == 0x0000FF
    assert objects["/meshcat/overlay/com"]["object"]["type"] == "Line"


def test_the_scene_is_shifted_so_that_the_motion_is_in_the_middle(page):
    roots = [np.reshape(c["matrix"], (4, 4)).T for c in _commands(page) if c["type"] == "set_transform" and c["path"] == "/meshcat"]
    assert len(roots) == 1 and roots[0][0, 3] < -1.9  # the robot walked around x = 2.1 m


def test_bad_overlays_are_refused(load_robot):
    robot = load_robot("humanoid")
    rec = MeshcatRecorder(robot)
    with pytest.raises(ValueError, match="arrow 'a'"):
        rec.add_frame(robot.configuration("stand"), {"a": (np.zeros(3), np.array([np.nan, 0, 0]))})
    with pytest.raises(ValueError, match="path 'p'"):
        rec.add_path("p", np.zeros((1, 3)))
    assert rec.n_frames == 0


def test_the_walking_page_shows_the_robot_walking_with_its_force_arrows(tmp_path, screenshot):
    """The demo's page in headless Chromium: two screenshots a second apart differ (the robot
    walks), and the red of the contact-force arrows is on them."""
    from wbc.behaviours import Walk, run, straight

    html = tmp_path / "walk.html"
    run(Walk(robots.load("humanoid"), straight(0.6, 0.3)), html=html)
    shots = [screenshot(html, budget) for budget in (1500, 2500)]
    assert np.abs(shots[0] - shots[1]).sum(axis=2).astype(bool).mean() > 0.002, "the robot does not move"
    red = [((s[:, :, 0] > 150) & (s[:, :, 1] < 70) & (s[:, :, 2] < 70)).sum() for s in shots]
    assert min(red) > 100, f"no force arrow drawn (red pixels: {red})"
