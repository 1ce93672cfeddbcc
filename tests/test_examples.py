"""The examples a new user reads first run and print what they promise."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _run(name: str, *args: str) -> str:
    result = subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_puma_hybrid_motion_force_reaches_its_force():
    out = _run("puma_hybrid_motion_force.py", "3.0")
    mean, spread = (float(x) for x in out.split("over the last second")[1].split("N")[0].split("±"))
    assert mean == pytest.approx(10.0, abs=0.2) and spread < 0.5


def test_humanoid_balance_is_pushed_recovers_and_writes_its_recording(tmp_path):
    html = tmp_path / "balance.html"
    out = _run("humanoid_balance.py", "1.5", "--html", str(html))
    largest = float(out.split("CoM moved up to")[1].split("mm")[0])
    final = float(out.split("under the push (60 N for 0.2 s at 0.5 s),")[1].split("mm")[0])
    assert 2.0 < largest < 30.0 and final < largest  # the push moved it; it came back
    assert "np.float64" not in out
    assert html.stat().st_size > 100_000 and f"recording written to {html}" in out


def test_compare_backends_prints_every_case():
    out = _run("compare_backends.py")
    for case in ("puma-hybrid-motion-force", "humanoid-double-support", "humanoid-single-support", "humanoid-ladder"):
        assert case in out


def test_a_behaviour_written_in_a_page_squats_and_waves():
    out = _run("custom_behaviour.py")
    assert out.startswith("fell: False")
    assert float(out.split("CoM tracking RMS")[1].split("mm")[0]) < 20.0


@pytest.mark.example_robot_data
def test_talos_from_its_urdf_balances_through_the_push():
    out = _run("talos_balance.py", "2.0")
    assert "32 actuated joints" in out and "'left_sole_link_centre'" in out and "'half_sitting', 'stand'" in out
    assert "fell: False" in out and "0 warnings" in out
    assert float(out.split("largest")[1].split("mm")[0]) < 20.0
