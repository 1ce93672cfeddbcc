"""Standing through pushes and jumping in MuJoCo under the HQP (Ch. 5.4.1, 5.4.3)."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from wbc.behaviours import Push, run
from wbc.controller import Controller
from wbc.behaviours.jump import Jump
from wbc.behaviours.stand import Stand


@pytest.fixture(scope="module")
def robot():
    return robots.load("humanoid")


@pytest.mark.parametrize("force", [(100.0, 0.0, 0.0), (0.0, 100.0, 0.0)], ids=["front", "side"])
def test_standing_survives_a_100_newton_push(robot, force):
    result = run(Stand(robot, 2.5), pushes=[Push(1.0, force, 0.1)])
    assert result["fell"] is False
    assert result["pushes"] == [{"time_s": 1.0, "force_N": list(force), "duration_s": 0.1, "body": "torso"}]


def test_a_push_that_topples_the_robot_is_reported_as_a_fall(robot):
    result = run(Stand(robot, 2.5), pushes=[Push(1.0, (900.0, 0.0, 0.0), 0.1)])
    assert result["fell"] is True and 1.0 < result["fell_at_s"] < 2.5


def test_the_jump_leaves_the_ground_lands_and_stands(robot, monkeypatch):
    airborne = []  # (t, tau) of every tick without a contact
    tick = Controller.tick

    def recording(self, q, v, t=0.0, *args, **kwargs):
        command = tick(self, q, v, t, *args, **kwargs)
        if not self.stack.contacts:
            airborne.append(command.tau.copy())
        return command

    monkeypatch.setattr(Controller, "tick", recording)
    result = run(Jump(robot))
    steps = np.abs(np.diff(airborne, axis=0)).max(axis=1)
    assert len(airborne) > 100 and steps.max() < 20.0  # N·m; the arms chattered at ±88 N·m before their hold
    assert result["fell"] is False
    assert result["jump_height_m"] >= 0.08
    assert result["torque_jump_max"] < 250.0  # 447 N·m at landing before the feet's internal forces had a task
    assert result["phase_overruns"] == []
    assert result["simulated_s"] >= 2.0 + 2.0  # landing, then 2 s standing


def test_the_recording_draws_the_push_and_the_contact_forces_while_they_act(robot, tmp_path):
    import base64
    import re

    import umsgpack

    html = tmp_path / "pushed.html"
    run(Stand(robot, 1.3), pushes=[Push(1.0, (100.0, 0.0, 0.0), 0.1)], html=html)
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html.read_text())
    (animation,) = [c for c in map(lambda b: umsgpack.unpackb(base64.b64decode(b)), blobs) if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    assert {"/meshcat/overlay/push:0", "/meshcat/overlay/force:l_foot", "/meshcat/overlay/force:r_foot"} <= set(clips)
    scale = next(t for t in clips["/meshcat/overlay/push:0"]["tracks"] if t["name"] == ".scale")
    shown = [k["time"] for k in scale["keys"] if k["value"][1] > 0.1]  # frames at 50 fps
    assert min(shown) == 50 and max(shown) <= 55  # from 1.0 s, for 0.1 s
