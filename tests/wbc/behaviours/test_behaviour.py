"""wbc.behaviours.behaviour: phases, the schedule, stacks per phase and the 5.3 force ramps."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from wbc.behaviours.behaviour import TRANSITION_SUPPORT, Behaviour, Phase, Schedule, Sensed
from wbc.behaviours.body import HumanoidTasks


@pytest.fixture(scope="module")
def robot():
    return robots.load("humanoid")


def _behaviour(robot, phases):
    q0 = robot.configuration("stand")
    body = HumanoidTasks(robot, q0)
    return Behaviour(
        robot, q0, list(body.contacts.values()),
        [[body.com, body.soles["right"]], [*body.orientations], [body.posture]], phases, optional=["right-sole"],
    )


def test_a_phase_stack_holds_its_contacts_and_its_optional_tasks_only(robot):
    b = _behaviour(robot, [Phase("both", 0.5, ("contact:l_sole", "contact:r_sole")),
                           Phase("left", 0.5, ("contact:l_sole",), tasks=("right-sole",))])
    both, left = (b.stack(p) for p in b.phases)
    assert [c.name for c in both.contacts] == ["contact:l_sole", "contact:r_sole"]
    assert [t.name for t in both.levels[0].tasks] == ["com"]
    assert [t.name for t in left.levels[0].tasks] == ["com", "right-sole"] and len(left.contacts) == 1
    assert b.stack(b.phases[1]) is left  # built once
    assert b.duration == pytest.approx(1.0)


def test_releasing_drives_the_force_bound_to_zero_and_making_ramps_it_up(robot):
    both = ("contact:l_sole", "contact:r_sole")
    b = _behaviour(robot, [Phase("shift", 0.4, both, releasing=("contact:r_sole",), making=("contact:l_sole",))])
    phase, right, left = b.phases[0], b.contacts["contact:r_sole"], b.contacts["contact:l_sole"]
    nominal, size = right.f_max, right.size
    bounds = []
    for s in np.linspace(0.0, 0.4, 41):
        b.bound_contacts(phase, s, abrupt=False)
        bounds.append((right.f_max, left.f_max))
    bounds = np.array(bounds)
    assert bounds[0, 0] == pytest.approx(b.ramp_force) and bounds[-1, 0] == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.diff(bounds[:, 0]) <= 1e-9)  # monotone down
    assert bounds[0, 1] == pytest.approx(0.0) and bounds[-1, 1] == pytest.approx(nominal)  # up, then the nominal bound
    assert right.size == pytest.approx((size[0] * TRANSITION_SUPPORT, size[1] * TRANSITION_SUPPORT))
    b.bound_contacts(phase, 0.2, abrupt=True)  # abrupt: the nominal bounds throughout
    assert right.f_max == nominal and right.size == size


def test_a_contact_released_and_made_again_gets_its_least_force_back(robot):
    q0 = robot.configuration("stand")
    body = HumanoidTasks(robot, q0)
    right = body.contacts["right"]
    right.set_force_bounds(50.0, right.f_max)
    both = tuple(c.name for c in body.contacts.values())
    off, on = Phase("off", 0.4, both, releasing=(right.name,)), Phase("on", 0.4, both, making=(right.name,))
    b = Behaviour(robot, q0, list(body.contacts.values()), [[body.com], [body.posture]], [off, on])
    b.bound_contacts(off, 0.4, abrupt=False)
    assert right.f_min == right.f_max == pytest.approx(0.0, abs=1e-9)  # released: no force at all
    b.bound_contacts(on, 0.01, abrupt=False)
    assert 0.0 < right.f_min == right.f_max < 50.0  # ramping up: the least force follows the bound
    b.bound_contacts(on, 0.3, abrupt=False)
    assert right.f_min == pytest.approx(50.0)  # made: its own least force again


def test_the_schedule_runs_timed_phases_and_waits_for_an_entry_condition(robot):
    touched = {"now": False}
    b = _behaviour(robot, [
        Phase("a", 0.2, ("contact:l_sole", "contact:r_sole")),
        Phase("air", 0.1, (), ends_when=lambda sensed: touched["now"], earliest=0.05),
        Phase("b", 0.5, ("contact:l_sole", "contact:r_sole")),
    ])
    schedule = Schedule(b)
    names = []
    for k in range(600):
        t = k * 1e-3
        touched["now"] = t >= 0.21 and (t < 0.22 or t >= 0.35)  # touching too early, then late
        names.append(schedule.advance(Sensed(t, robot, frozenset()))[0].name)
    assert names.index("air") == 200
    assert names.index("b") == 350  # the early touch (within `earliest`) was ignored
    assert schedule.overruns == ["air"]  # it lasted 0.15 s, beyond its 0.1 s
    assert [name for name, _ in schedule.log] == ["a", "air", "b"]


def test_bad_phases_are_refused(robot):
    with pytest.raises(ValueError, match="duration"):
        Phase("x", 0.0, ())
    with pytest.raises(ValueError, match="does not hold"):
        Phase("x", 1.0, ("contact:l_sole",), releasing=("contact:r_sole",))
    with pytest.raises(ValueError, match="unknown contacts"):
        _behaviour(robot, [Phase("x", 1.0, ("contact:hand",))])
