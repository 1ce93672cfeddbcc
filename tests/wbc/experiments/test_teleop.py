"""Haptic teleoperation of the simulated PUMA560 (Ch. 3.4, wbc/experiments/teleop.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wbc.experiments import teleop
from wbc.experiments.teleop import TeleopConfig, TeleopRig, regions


@pytest.fixture(scope="module")
def first_press():
    """The first 3 s: free space, then the sponge met at 5 cm/s and pressed, over the 26 ms channel."""
    return TeleopRig(TeleopConfig()).run(3.0)


def test_the_slave_follows_the_master_through_free_space_onto_the_sponge(first_press) -> None:
    trace = first_press
    free = trace.contact <= 0.0
    assert free[: trace.t.size // 5].all(), "it starts in free space"
    error = np.linalg.norm(trace.master - trace.slave, axis=1)
    assert error[free].max() < 0.005
    impact = int(np.flatnonzero(trace.contact > 0.5)[0])
    assert abs(trace.master_velocity[impact, 2]) == pytest.approx(0.05, abs=0.01)
    after = slice(impact, None)
    assert np.sqrt(np.mean((trace.contact[after] - trace.desired[after]) ** 2)) < 1.5
    assert trace.contact[-1] > 5.0 and trace.warnings == 0
    assert trace.stiffness[-1, 2] > trace.stiffness[0, 2], "pressing raises the estimate"


def test_the_haptic_force_is_the_desired_force_delayed(first_press) -> None:
    """What the operator feels is the slave's desired force, 26 ms each way later (not the measured one)."""
    trace = first_press
    i = np.flatnonzero(trace.contact > 5.0)[0]
    assert abs(trace.haptic[i] - trace.desired[i]) < 3.0
    assert np.corrcoef(trace.haptic, trace.desired)[0, 1] > np.corrcoef(trace.haptic, trace.measured)[0, 1]


def test_regions_cut_the_run_into_free_space_and_contacts(first_press) -> None:
    parts = regions(first_press)
    names = [r["name"] for r in parts]
    assert names[:2] == ["free", "sponge"] and {"book", "table"} <= set(names)
    sponge = parts[1]
    assert sponge["reached"] and sponge["stiffness_N_m"] == 300.0 and sponge["separated_ticks"] == 0
    assert not next(r for r in parts if r["name"] == "book")["reached"]
    json.dumps(teleop._json(parts), allow_nan=False)


def test_bad_settings_are_named() -> None:
    with pytest.raises(ValueError, match="base"):
        TeleopConfig(base="legged")
    with pytest.raises(ValueError, match="adapt is for the AOB"):
        teleop.run(controller="pid", adapt=True)
    with pytest.raises(ValueError, match="unknown overrides"):
        teleop.run(stiffnes=3.0)
    with pytest.raises(ValueError, match="delay"):
        TeleopConfig(delay=-0.1)


@pytest.mark.slow
def test_with_adaptation_every_transition_is_stable_and_the_estimate_settles_on_hard_contact() -> None:
    fixed = teleop.run()
    assert fixed["stable"]
    contacts = {r["name"]: r for r in fixed["regions"] if r["name"] != "free"}
    assert all(r["reached"] and r["force_rms_N"] < 3.5 for r in contacts.values())
    assert contacts["book"]["stiffness_settle_s"] <= 0.1 and contacts["table"]["stiffness_settle_s"] <= 0.1
    assert contacts["sponge"]["stiffness_estimate_N_m"] < contacts["book"]["stiffness_estimate_N_m"] < contacts["table"]["stiffness_estimate_N_m"]
    mobile = teleop.run(base="mobile")
    assert mobile["stable"] and mobile["base_motion_m"] > 0.3
    for name, region in contacts.items():
        other = next(r for r in mobile["regions"] if r["name"] == name)
        assert other["force_rms_N"] == pytest.approx(region["force_rms_N"], rel=0.2)


@pytest.mark.slow
def test_without_adaptation_a_soft_design_shakes_on_the_table() -> None:
    result = teleop.run(adapt=False, nominal_stiffness=100.0)
    table = next(r for r in result["regions"] if r["name"] == "table")
    assert not table["stable"] and not result["stable"]
