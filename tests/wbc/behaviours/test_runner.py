"""The runner's live view: the run starts once a browser has the viewer open (or after a wait)."""

from __future__ import annotations

import re
import subprocess

import numpy as np
import pytest

import robots
from wbc.behaviours import Stand, run
from wbc.behaviours import runner


@pytest.fixture(scope="module")
def robot():
    return robots.load("humanoid")


def test_a_live_run_without_a_browser_waits_then_says_it_starts_anyway(robot, monkeypatch):
    monkeypatch.setattr(runner, "LIVE_WAIT_S", 0.3)
    messages: list[str] = []
    result = run(Stand(robot, duration=0.05), duration=0.05, live=True, progress=messages.append)
    assert not result["fell"]
    assert re.search(r"live view at http://127\.0\.0\.1:\d+/static/ \(127\.0\.0\.1 only\): waiting up to 0\.3 s", messages[0])
    assert messages[1] == "live view: no browser opened it within 0.3 s; the run starts anyway"


def test_a_live_run_starts_when_a_browser_opens_it(robot, browser, tmp_path):
    """The browser is opened from the progress line that gives the URL, as a user would; the
    simulation's first progress line comes only after the connection."""
    messages: list[str] = []
    chromium: list[subprocess.Popen] = []

    def progress(message: str) -> None:
        messages.append(message)
        found = re.search(r"(http://127\.0\.0\.1:\d+/static/)", message)
        if found and not chromium:
            command = browser(found.group(1), 3000, tmp_path / "live.png")
            chromium.append(subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))

    try:
        run(Stand(robot, duration=1.0), duration=1.0, live=True, progress=progress)
    finally:
        for process in chromium:
            process.kill()
    assert messages[1] == "live view: a browser is connected; the run starts"
    assert messages[2].startswith("stand: t =  1.0 s")


def test_the_startup_checks_name_penetrations_and_a_surface_the_foot_has_not(robot):
    from wbc.behaviours.behaviour import Behaviour, Phase
    from wbc.behaviours.body import HumanoidTasks
    from wbc.behaviours.runner import startup_checks
    from wbc.sim import Simulation, scene

    q0 = robot.configuration("stand")
    body = HumanoidTasks(robot, q0)
    both = tuple(c.name for c in body.contacts.values())
    fine = Behaviour(robot, q0, list(body.contacts.values()), [[body.com]], [Phase("stand", 1.0, both)], surfaces=body.surfaces)
    assert startup_checks(fine, Simulation(robot, scene("ground"), q0=q0)) == []
    sunk = q0.copy()
    sunk[2] -= 0.02
    said = startup_checks(fine, Simulation(robot, scene("ground"), q0=sunk))
    assert said and all(s.startswith("initial state: penetration ") for s in said) and any("19." in s or "20." in s for s in said)
    wide = Behaviour(robot, q0, list(body.contacts.values()), [[body.com]], [Phase("stand", 1.0, both)],
                     surfaces={name: (0.30, 0.11) for name in both})
    said = startup_checks(wide, Simulation(robot, scene("ground"), q0=q0))
    assert len(said) == 2 and "declared surface 0.300 × 0.110 m, but its collision geometry stands on 0.250 × 0.110 m" in said[0]


def test_a_phase_that_holds_a_grasp_contact_closes_that_grasp_and_the_next_opens_it(robot):
    from tasks.contact import Contact
    from wbc.behaviours.behaviour import Behaviour, Phase
    from wbc.behaviours.body import HumanoidTasks
    from wbc.sim import Simulation

    q0 = robot.configuration("stand")
    body = HumanoidTasks(robot, q0)
    grip = Contact("l_hand", "point", grasp=True, f_max=200.0)
    soles = tuple(c.name for c in body.contacts.values())
    phases = [Phase("hold", 0.1, (*soles, grip.name)), Phase("free", 0.1, soles)]

    class Holding(Behaviour):
        grasps = ("l_hand",)

    holding = Holding(robot, q0, [*body.contacts.values(), grip], [[body.com], [body.posture]], phases)
    sim = Simulation(robot, (), q0=q0, grasps=holding.grasps)
    runner.hold_grasps(sim, holding, phases[0])
    assert sim.holding("l_hand")
    where = sim.data.mocap_pos[0].copy()
    runner.hold_grasps(sim, holding, phases[0])  # already closed: left where it closed
    np.testing.assert_array_equal(sim.data.mocap_pos[0], where)
    runner.hold_grasps(sim, holding, phases[1])
    assert not sim.holding("l_hand")


def test_the_control_loop_runs_with_the_heap_frozen_and_unfreezes_it(robot, monkeypatch):
    """During the loop, what was alive before it is out of the collector's passes (a full
    collection inside a tick cost 65 ms in the climb); afterwards the heap is as it was."""
    import gc

    from wbc.controller import Controller

    frozen = []
    tick = Controller.tick

    def counting(self, *args, **kwargs):
        frozen.append(gc.get_freeze_count())
        return tick(self, *args, **kwargs)

    monkeypatch.setattr(Controller, "tick", counting)
    before = gc.get_freeze_count()
    run(Stand(robot, duration=0.02), duration=0.02)
    assert frozen and min(frozen) > before
    assert gc.get_freeze_count() == before
