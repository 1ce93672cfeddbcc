"""wbc demo: strict JSON on stdout with the metrics, progress on stderr, its recording, bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from wbc import demo
from wbc.cli import main

KEYS = {
    "fell", "steps", "distance_m", "average_speed_mps", "turned_deg", "com_rms_m", "swing_rms_m", "jump_height_m",
    "cone_violation_fraction", "torque_jump_max", "saturation_ticks", "tick_ms", "real_time_factor",
}


def _strict(text: str) -> dict:
    def refuse(constant: str) -> None:
        raise ValueError(f"non-strict JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def test_walk_prints_one_strict_json_object_and_its_progress_on_stderr(tmp_path):
    html = tmp_path / "walk.html"
    out = subprocess.run(
        [sys.executable, "-m", "wbc.cli", "demo", "walk", "--duration", "2.5", "--html", str(html), "--json"],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    result = _strict(out.stdout)
    assert KEYS <= set(result) and set(result["tick_ms"]) == {"median", "p90", "p99", "max"}
    assert result["fell"] is False and result["steps"] == 1  # rest, shift, the first swing: one step made
    assert out.stderr.count("walk: t =") == 2  # one progress line a simulated second
    assert html.stat().st_size > 100_000 and result["html"] == str(html)


def test_stand_with_a_side_push_reports_it(capsys):
    assert main(["demo", "stand", "--duration", "1.5", "--push", "100", "--push-direction", "y", "--json"]) == 0
    result = _strict(capsys.readouterr().out)
    assert result["fell"] is False and result["steps"] == 0
    assert result["pushes"] == [{"time_s": 1.0, "force_N": [0.0, 100.0, 0.0], "duration_s": 0.1, "body": "torso"}]
    assert result["swing_rms_m"] is None and result["warnings_total"] == 0


@pytest.mark.example_robot_data
def test_talos_stands_through_a_push_and_its_recording_shows_its_meshes(tmp_path, screenshot):
    html = tmp_path / "talos.html"
    out = subprocess.run(
        [sys.executable, "-m", "wbc.cli", "demo", "stand", "--robot", "talos", "--push", "60", "--duration", "2",
         "--html", str(html), "--json"],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    result = _strict(out.stdout)
    assert result["robot"] == "talos" and result["fell"] is False and result["warnings_total"] == 0
    assert result["pushes"][0]["body"] == "torso_2_link" and result["com_error_max_m"] < 0.02
    page = html.read_text()
    assert page.count("BufferGeometry") > 50  # Talos's STL meshes, drawn as triangles
    dark = screenshot(html, 4000).mean(axis=2) < 60  # Talos's black limbs; floor and sky are light
    assert dark[100:350, 300:500].sum() > 2000


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["demo", "stand", "--duration", "-1"], "--duration must be > 0"),
        (["demo", "stand", "--duration", "2", "--push", "50", "--push-time", "3"], "after the end of the run"),
        (["demo", "walk", "--find-limit"], "use it with 'wbc demo stand'"),
        (["demo", "stand", "--push", "-5"], "--push must be a force ≥ 0"),
        (["demo", "walk", "--html", "/no/such/folder/w.html"], "does not exist"),
        (["demo", "walk", "--force-law", "pid"], "use it with 'wbc demo wipe'"),
        (["demo", "walk", "--robot", "talos"], "--robot and --srdf work with 'wbc demo stand'"),
        (["demo", "stand", "--robot", "tallos"], "unknown robot 'tallos'"),
        (["demo", "walk", "--rungs", "2"], "use it with 'wbc demo climb'"),
        (["demo", "climb", "--rungs", "9"], "rungs must be an integer from 1 to 5"),
    ],
)
def test_bad_input_is_refused_before_simulating(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_the_push_limit_search_bisects_to_the_resolution(monkeypatch):
    tried = []

    def fake(name, backend, duration, force, *args, **kwargs):
        tried.append(force)
        return {"fell": force > 137.0}

    monkeypatch.setattr(demo, "demo", fake)
    assert demo.find_push_limit("x", high=400.0, resolution=10.0) == 130.0
    assert tried[0] == 400.0 and len(tried) <= 7
    assert demo.find_push_limit("y", high=100.0, resolution=10.0) == 100.0  # the ceiling, said in the docstring


def test_a_push_limit_at_the_search_ceiling_is_said(monkeypatch, capsys):
    monkeypatch.setattr(demo, "find_push_limit", lambda direction, *args, **kwargs: demo.PUSH_SEARCH_HIGH)
    assert main(["demo", "stand", "--find-limit", "--push-direction", "x", "--json"]) == 0
    result = _strict(capsys.readouterr().out)
    assert result["push_limit_N"] == {"x": demo.PUSH_SEARCH_HIGH} and "ceiling" in result["warnings"][0]


@pytest.mark.slow
def test_the_climb_climbs_four_rungs_without_losing_a_grasp(capsys):
    assert main(["demo", "climb", "--json"]) == 0
    result = _strict(capsys.readouterr().out)
    assert not result["fell"] and result["rungs_climbed"] >= 4 and not result["grasp_lost"]
    assert result["bound_violation_fraction"] <= 1e-3  # the bound; measured 0.0


@pytest.mark.slow
def test_the_standing_push_limits_front_and_side(capsys):
    assert main(["demo", "stand", "--find-limit", "--json"]) == 0
    limits = _strict(capsys.readouterr().out)["push_limit_N"]
    assert limits["x"] >= 100 and limits["y"] >= 100


def test_a_push_from_behind_leaves_the_torques_smooth_and_the_cop_inside(capsys):
    """100 N from behind: before the feet's internal forces had a task, the torques stepped by
    312 N·m between ticks and the simulated CoP reached a sole's edge on 5 % of loaded ticks."""
    assert main(["demo", "stand", "--push", "100", "--json"]) == 0
    result = _strict(capsys.readouterr().out)
    assert not result["fell"] and result["torque_jump_max"] < 20.0 and result["cone_violation_fraction"] <= 0.01


@pytest.mark.slow
def test_push_recovery_is_monotone_from_60_to_150_n(capsys):
    deviations = []
    for force in range(60, 160, 10):
        assert main(["demo", "stand", "--push", str(force), "--json"]) == 0
        result = _strict(capsys.readouterr().out)
        assert not result["fell"], force
        deviations.append(result["com_error_max_m"])
    assert all(a < b for a, b in zip(deviations, deviations[1:])), deviations


@pytest.mark.slow
def test_two_runs_of_a_falling_stand_print_identical_metrics():
    def metrics() -> dict:
        command = [sys.executable, "-m", "wbc.cli", "demo", "stand", "--push", "1000", "--json"]
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        assert done.returncode == 1  # the CLI's exit status for a fall
        result = _strict(done.stdout)
        return {k: v for k, v in result.items() if k not in ("tick_ms", "real_time_factor")}

    first, second = metrics(), metrics()
    assert first["fell"] and first == second
