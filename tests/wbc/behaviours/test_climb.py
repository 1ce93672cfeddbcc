"""wbc.behaviours.climb: the ladder climb of Ch. 5.4.4 — its plan, its references, and the first
move of the humanoid climbing in MuJoCo (the whole climb is the demo's slow test, tests/wbc/test_demo.py)."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from wbc.behaviours import run
from wbc.behaviours.climb import CYCLE, FORCE_MARGIN, FOOT_SINK, HAND_FORCE, SOLES, Climb
from wbc.behaviours.climb_stances import places


@pytest.fixture(scope="module")
def robot():
    return robots.load("humanoid")


@pytest.fixture(scope="module")
def climb(robot):
    return Climb(robot, rungs=1)  # plans the cycle: about a minute


def test_each_move_runs_from_its_stance_to_the_next(climb):
    for move, (limb, before, after) in zip(climb.moves, CYCLE):
        start, end = move.placements[0].translation, move.placements[-1].translation
        np.testing.assert_allclose(start, places(before)[limb], atol=5e-3)
        np.testing.assert_allclose(end + [0.0, 0.0, FOOT_SINK if limb in SOLES else 0.0], places(after)[limb], atol=5e-3)
        lifted = move.placements[1].translation
        if limb in SOLES:
            assert lifted[2] > end[2] and lifted[0] < start[0]  # up above the next rung, behind the ladder
        else:
            assert (lifted - start) @ climb.ladder.normal > 0.07  # off the ladder's plane
    for done, following in zip(climb.moves, climb.moves[1:]):
        np.testing.assert_allclose(done.configurations[-1], following.configurations[0])  # one stance hands over to the next


def test_the_plan_keeps_the_held_arms_on_their_branch_and_closes_the_cycle(robot, climb):
    arms = {h: [i for i, j in enumerate(robot.actuated_joints) if j.startswith(h[0] + "_") and j[2:].startswith(("shoulder", "elbow", "wrist"))]
            for h in ("l_hand", "r_hand")}
    for move in climb.moves:
        for hand, joints in arms.items():
            if hand == move.limb:
                continue
            steps = [np.abs(b[7:][joints] - a[7:][joints]).max() for a, b in zip(move.configurations, move.configurations[1:])]
            assert max(steps) < 1.0, f"{move.limb}'s move swings the held {hand}'s arm {max(steps):.2f} rad"  # 2.3 rad unchained
    first, last = climb.moves[0].configurations[0], climb.moves[-1].configurations[-1]
    np.testing.assert_allclose(last[:3] - first[:3], climb.ladder.rung(1) - climb.ladder.rung(0), atol=1e-9)
    np.testing.assert_allclose(last[3:], first[3:], atol=1e-9)  # the next cycle starts where this one ends


def test_the_references_move_with_their_fed_forward_velocity(climb):
    phase = next(p for p in climb.phases if p.name.startswith("move l_hand"))
    h = 1e-4
    climb.references(phase, 1.2, 0.0)
    com, com_v, hand, hand_v = climb.com.target.copy(), climb.com.velocity.copy(), climb.limb_tasks["l_hand"].target.translation.copy(), climb.limb_tasks["l_hand"].velocity[:3].copy()
    climb.references(phase, 1.2 + h, 0.0)
    np.testing.assert_allclose((climb.com.target - com) / h, com_v, atol=1e-3)
    np.testing.assert_allclose((climb.limb_tasks["l_hand"].target.translation - hand) / h, hand_v, atol=1e-3)
    assert np.linalg.norm(hand_v) > 0.05  # it is moving


def test_the_first_move_puts_the_left_foot_on_the_next_rung(robot, tmp_path, screenshot):
    climb = Climb(robot, rungs=1)  # a fresh one: the plan is cached, the references are not
    load_ends = next(i for i, p in enumerate(climb.phases) if p.name.startswith("load l_sole"))
    duration = sum(p.duration for p in climb.phases[: load_ends + 1])
    result = run(climb, duration=duration, html=tmp_path / "climb.html")
    assert not result["fell"] and not result["grasp_lost"]
    np.testing.assert_allclose(robot.frame_placement("l_sole").translation, places(CYCLE[0][2])["l_sole"], atol=0.02)
    assert result["contact_forces"]["move l_sole"]["r_sole"]["min_N"] > 0.5 * robot.mass * 9.81  # the other foot carried the body
    assert result["torque_jump_max"] < 20.0  # N·m: the 5.3 ramps, no jump at a contact change
    assert result["bound_violation_fraction"] <= 1e-3  # the bound; measured 0
    shot = screenshot(tmp_path / "climb.html", 3000).astype(int)  # in headless Chromium, the foot moving
    thighs = (shot[:, :, 2] > 110) & (shot[:, :, 2] - shot[:, :, 0] > 60)
    arrows = (shot[:, :, 0] > 150) & (shot[:, :, 1] < 70) & (shot[:, :, 2] < 70)
    assert thighs.sum() > 300 and arrows.sum() > 30, "no robot, or no force arrows, on the ladder"


def test_the_commands_keep_a_margin_inside_the_bounds_the_metrics_check(climb):
    """A contact's command stays FORCE_MARGIN inside its largest force; a contact being made is
    checked against its own bounds, not against the ramp its command rises along (5.3)."""
    unload = next(p for p in climb.phases if p.name.startswith("unload r_hand"))
    climb.bound_contacts(unload, 0.3, abrupt=False)
    hand = climb.contact_of["r_hand"]
    largest = climb.checked_bounds[hand][1]
    assert 0.0 < largest < HAND_FORCE  # ramping down
    assert climb.contacts[hand].f_max == pytest.approx(largest - FORCE_MARGIN)
    load = next(p for p in climb.phases if p.name.startswith("load l_sole"))
    climb.bound_contacts(load, 0.01, abrupt=False)
    sole = climb.contacts[climb.contact_of["l_sole"]]
    assert sole.f_max < 1.0 and sole.f_min <= sole.f_max  # the command rises from zero
    assert climb.checked_bounds[sole.name][1] == 1e4  # the sole's own largest force (the Contact default)


def test_each_held_sole_has_its_moments_driven_to_zero(climb):
    """The climb's sole-moment level: one LineMomentTask per sole, on that sole's contact."""
    assert set(climb.sole_moments) == set(SOLES)
    for frame, task in climb.sole_moments.items():
        assert task.contact is climb.contacts[climb.contact_of[frame]]


def test_bad_climbs_are_refused(robot):
    with pytest.raises(ValueError, match="rungs must be an integer from 1 to 5"):
        Climb(robot, rungs=0)
