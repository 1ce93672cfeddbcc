"""Wiping a window (Ch. 5.4.5): the sponge on the glass under the Active Observer, in MuJoCo."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import robots
from wbc.behaviours import run
from wbc.behaviours.wipe import SPONGE, SPONGE_RADIUS, Wipe, aob_design


@pytest.fixture(scope="module")
def robot():
    return robots.load("humanoid")


def test_the_sponge_is_the_ball_the_behaviour_assumes_and_touches_no_part_of_the_robot(robot):
    model = mujoco.MjModel.from_xml_string(robot.xml)
    sponge = model.geom("r_sponge")
    assert sponge.size[0] == pytest.approx(SPONGE_RADIUS)
    site = model.site(SPONGE)
    assert sponge.bodyid[0] == site.bodyid[0]
    np.testing.assert_allclose(sponge.pos, site.pos, atol=1e-12)  # centred at the palm site
    body_geoms = (model.geom_contype == 1) | (model.geom_conaffinity == 1)
    assert sponge.contype[0] & model.geom_conaffinity[body_geoms].max() == 0
    assert sponge.conaffinity[0] & model.geom_contype[body_geoms].max() == 0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"force": -1.0}, "force must be > 0"), ({"force_law": "pd"}, "force_law must be one of"),
     ({"radius": 0.5}, "radius must be in"), ({"stiffness": 0.0}, "stiffness must be > 0")],
)
def test_bad_settings_are_refused(robot, kwargs, message):
    with pytest.raises(ValueError, match=message):
        Wipe(robot, **kwargs)


def test_the_aob_is_designed_for_the_glass_and_the_sensor():
    design = aob_design(2000.0)
    assert design.stiffness == 2000.0 and design.sample_time == 1e-3
    assert design.measurement_noise == pytest.approx(0.2**2)


@pytest.fixture(scope="module")
def standing_wipe(robot, tmp_path_factory):
    """Walk to the window, reach, press 10 N, and wipe for 2 s of the first circle, recorded."""
    html = tmp_path_factory.mktemp("wipe") / "wipe.html"
    return run(Wipe(robot), duration=8.0, html=html), html


def test_standing_at_the_window_the_sponge_holds_ten_newtons_while_wiping_a_circle(standing_wipe):
    result, _ = standing_wipe
    assert result["fell"] is False
    assert result["force_rms_standing_N"] <= 0.5
    assert result["contact_lost_ticks"] == 0
    assert result["wipe_path_rms_m"] <= 0.005


def test_the_page_shows_the_robot_wiping_behind_the_glass(standing_wipe, screenshot):
    """The recording in headless Chromium near its end: the glass tints the floor below the
    horizon, the contact-force arrows are drawn, and the robot moves between two shots."""
    _, html = standing_wipe
    shots = [screenshot(html, budget) for budget in (7000, 7900)]
    for shot in shots:
        band = shot[int(0.35 * shot.shape[0]) : int(0.55 * shot.shape[0])]
        assert ((band[:, :, 2] - band[:, :, 0]) > 25).mean() > 0.1, "no glass in front of the floor"
        assert ((shot[:, :, 0] > 150) & (shot[:, :, 1] < 70) & (shot[:, :, 2] < 70)).sum() > 30, "no force arrow"
    assert np.abs(shots[0] - shots[1]).sum(axis=2).astype(bool).mean() > 0.002, "the robot does not move"


@pytest.mark.slow
def test_the_whole_wipe_holds_the_force_while_stepping_sideways(robot):
    result = run(Wipe(robot))
    assert result["fell"] is False
    assert result["steps_while_wiping"] >= 3
    assert result["force_rms_N"] <= 0.5 and result["force_rms_stepping_N"] <= 0.5
    assert result["contact_lost_ticks"] == 0
    assert result["wipe_path_rms_m"] <= 0.005
