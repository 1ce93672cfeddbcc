"""wbc demo: the standing demo's metrics and its recording."""

from __future__ import annotations

import json

import numpy as np

from wbc.cli import main


def test_demo_stand_writes_its_recording_and_metrics(tmp_path, capsys):
    html = tmp_path / "stand.html"
    assert main(["demo", "stand", "--duration", "1.3", "--html", str(html), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["fell"] is False and result["push_N"] == 60.0
    assert 0.001 < result["com_error_max_m"] < 0.03
    assert result["tick_ms"]["median"] > 0
    # The feet: measured from MuJoCo's contacts over the whole run (the push is at 1 s).
    assert 0.0 < result["sole_slide_max_m"] < 0.03
    assert 0.5 < result["cop_inside_fraction"] <= 1.0
    assert 0.0 < result["posture_error_max_rad"] < 0.5
    assert result["warnings_total"] == len(result["warnings"]) == 0
    assert html.stat().st_size > 10_000 and "<html" in html.read_text()[:2000].lower()


def test_demo_rejects_bad_input(capsys):
    assert main(["demo", "stand", "--duration", "-1"]) == 2
    assert "duration" in capsys.readouterr().err


def test_the_posture_error_is_the_largest_over_the_run_not_the_last():
    """Pushed at 1 s, the joints swing and come back: a longer run's maximum can only be larger
    (the error at its end, after the recovery, would be smaller than in mid-swing at 1.2 s)."""
    from wbc import demo

    whole = demo.stand(duration=2.5, push_force=80.0)["posture_error_max_rad"]
    swing = demo.stand(duration=1.2, push_force=80.0)["posture_error_max_rad"]
    assert np.isfinite(whole) and whole >= swing > 0.0
