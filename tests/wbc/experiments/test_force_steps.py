"""Force steps of Park 2006, Ch. 2.4, on the simulated PUMA560 (wbc/experiments/force_steps.py)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from matplotlib.figure import Figure

from tasks.aob import AOBDesign
from wbc.analysis.sensitivity import closed_loop_matrix, critical_ratio_from_eigenvalues
from wbc.experiments import force_steps
from wbc.experiments.puma_force import (
    LoopConfig,
    PumaForceRig,
    joint_damping_along_normal,
    loop_damping,
    puma,
    simulated_critical_ratio,
    simulated_loop_matrix,
)


@pytest.fixture(scope="module")
def quick_known(tmp_path_factory):
    """One quick ``known`` run of both laws, with its plot."""
    path = tmp_path_factory.mktemp("force_steps") / "known.png"
    return force_steps.run("known", "both", plot_path=str(path), quick=True), path


def test_simulation_is_stable_below_and_unstable_above_the_analysed_critical_ratio():
    result = force_steps.stability_boundary()
    design = AOBDesign(
        1000.0, 0.002, 0.006, loop_damping(LoopConfig()), bandwidth=20.0, process_noise=1e-3, measurement_noise=0.6
    )
    assert result["critical_ratio"] == pytest.approx(critical_ratio_from_eigenvalues(design), rel=1e-9)
    assert 6.0 < result["critical_ratio"] < 9.0, "r_c k_n must fall inside the DELTA's 1,000-10,000 N/m"
    below, above = result["runs"]
    assert below["verdict"] == "stable" and not below["contact_lost"]
    assert below["rms_error_last_0.5_s"] < 1.0
    assert above["verdict"] == "unstable"
    assert above["contact_lost"] or above["rms_error_last_0.5_s"] > 2.0
    assert result["agrees"]
    # the exact sampled model of the simulated loop (contact sensing) is within 5 % of the analysis
    assert result["simulated_loop_critical_ratio"]["contact"] == pytest.approx(result["critical_ratio"], rel=0.05)


def test_simulated_loop_model_reduces_to_the_analysis_without_the_loops_extras():
    robot, q0 = puma()
    kj = joint_damping_along_normal(robot, q0)
    config = LoopConfig(velocity_damping=0.0, force_sensor="contact")
    design = AOBDesign(1000.0, 0.002, config.dead_time, kj, bandwidth=20.0)
    for k_a in (2000.0, 4100.0, 6000.0):
        ours = simulated_loop_matrix(design, k_a, config, compensation=False, integrator="exact")
        ref = np.sort(np.abs(np.linalg.eigvals(closed_loop_matrix(design, k_a))))[::-1][:4]
        assert np.sort(np.abs(np.linalg.eigvals(ours)))[::-1][:4] == pytest.approx(ref, rel=1e-8)
    exact = simulated_critical_ratio(design, config, compensation=False, integrator="exact")
    assert exact == pytest.approx(critical_ratio_from_eigenvalues(design), rel=1e-6)


def test_step_metrics_of_a_first_order_step():
    t = np.arange(0.0, 1.0, 0.002)
    tau = 0.05
    force = np.where(t < 0.1, 5.0, 5.0 + 10.0 * (1.0 - np.exp(-(t - 0.1) / tau)))
    m = force_steps.step_metrics(t, force, 0.1, 5.0, 15.0, 0.9, smoothing=1, settling_smoothing=1)
    assert m["rise_time"] == pytest.approx(tau * np.log(9.0), abs=0.003)
    assert m["settling_time"] == pytest.approx(tau * np.log(50.0), abs=0.003)
    assert m["settling_time_5pct"] == pytest.approx(tau * np.log(20.0), abs=0.003)
    assert m["overshoot_percent"] == 0.0
    assert m["steady_state_error"] == pytest.approx(0.0, abs=1e-6)
    rising = force_steps.step_metrics(t, 20.0 - force, 0.1, 15.0, 5.0, 0.9, smoothing=1, settling_smoothing=1)
    assert rising["rise_time"] == pytest.approx(m["rise_time"])
    # the default smoothing (22 ms, 0.1 s centred averages) moves them by a few ms only
    smoothed = force_steps.step_metrics(t, force, 0.1, 5.0, 15.0, 0.9)
    assert smoothed["rise_time"] == pytest.approx(m["rise_time"], abs=0.004)
    assert smoothed["settling_time"] == pytest.approx(m["settling_time"], abs=0.012)
    # noise far inside the band does not unsettle it; a force stuck at the old level never settles
    noisy = force + np.random.default_rng(0).normal(0.0, 0.3, t.size)
    assert force_steps.step_metrics(t, noisy, 0.1, 5.0, 15.0, 0.9)["settling_time_5pct"] is not None
    assert force_steps.step_metrics(t, np.full_like(t, 5.0), 0.1, 5.0, 15.0, 0.9)["settling_time"] is None


def test_quick_known_run_settles_and_its_metrics_are_finite(quick_known):
    result, _ = quick_known
    assert result["case"] == "known" and result["figure"] == "2.11"
    assert result["parameters"]["loop_dead_time_s"] == pytest.approx(0.006)
    assert {r["controller"] for r in result["runs"]} == {"aob", "pid"}
    for run in result["runs"]:
        assert run["stable"] and not run["contact_lost"]
        assert len(run["steps"]) == 2
        assert [s["direction"] for s in run["steps"]] == ["falling", "rising"]
        for step in run["steps"]:
            for key in ("rise_time", "overshoot_percent", "steady_state_error", "residual_oscillation"):
                assert step[key] is not None and np.isfinite(step[key]), key
    (aob,) = [r for r in result["runs"] if r["controller"] == "aob"]
    for step in aob["steps"]:
        assert abs(step["steady_state_error"]) < 0.5  # within 5 % of the 10 N step
        assert step["settling_time_5pct"] is not None and step["settling_time_5pct"] < 1.0
        assert 0.08 < step["rise_time"] < 0.25  # a 50 ms first-order lag rises in 0.11 s
        assert step["overshoot_percent"] < 15.0
    assert aob["design"]["dead_time"] == pytest.approx(0.006)
    assert aob["design"]["delay_states"] == 3
    assert aob["design"]["time_constant"] == pytest.approx(0.05)


def test_result_is_plain_json(quick_known):
    result, _ = quick_known
    text = json.dumps(result, allow_nan=False)
    assert json.loads(text)["claims"]["aob_all_stable"] is True


@pytest.mark.filterwarnings("ignore:No artists with labels")
def test_plot_is_written_atomically(quick_known, tmp_path, monkeypatch):
    _, path = quick_known
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in path.parent.iterdir()] == [path.name], "no temporary file left behind"
    replaced = []
    real_replace = os.replace
    monkeypatch.setattr(os, "replace", lambda src, dst: (replaced.append((src, dst)), real_replace(src, dst)))
    target = tmp_path / "fig.png"
    target.write_bytes(b"old")

    def broken(self, *args, **kwargs):
        raise RuntimeError("disk full")

    responses = {"aob": []}
    spec = force_steps.CASES["known"]
    with monkeypatch.context() as m:
        m.setattr(Figure, "savefig", broken)
        with pytest.raises(RuntimeError):
            force_steps._plot(str(target), spec, responses)
    assert target.read_bytes() == b"old", "a failed write leaves the old file"
    assert [p.name for p in tmp_path.iterdir()] == ["fig.png"]
    force_steps._plot(str(target), spec, responses)
    ((src, dst),) = replaced
    assert os.path.dirname(src) == str(tmp_path) and dst == str(target) and src != dst
    assert target.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        (("sideways",), {}, "unknown case"),
        (("known", "pi"), {}, "unknown controller"),
        (("unknown",), {"stiffnesses": [500.0]}, "outside the DELTA"),
        (("various",), {"stiffnesses": [2000.0, 12000.0]}, "outside the DELTA"),
        (("known",), {"stiffnes": 2000.0}, "unknown override"),
        (("known",), {"steps": 0}, "steps"),
        (("known",), {"hold": 0.05}, "hold"),
        (("rigid",), {"stiffnesses": [-1.0]}, "table stiffness"),
        (("known",), {"force_sensor": "strain gauge"}, "force_sensor"),
    ],
)
def test_bad_input_is_a_clear_error(args, kwargs, message):
    with pytest.raises(ValueError, match=message):
        force_steps.run(*args, **kwargs)


def test_bad_rig_and_stability_arguments_are_clear_errors():
    with pytest.raises(ValueError, match="DELTA is programmable"):
        PumaForceRig("delta", 20000.0, "aob", 5000.0)
    with pytest.raises(ValueError, match="law"):
        PumaForceRig("delta", 2000.0, "lqr", 2000.0)
    with pytest.raises(ValueError, match="outside the DELTA"):
        force_steps.stability_boundary(nominal_stiffness=5000.0)
    with pytest.raises(ValueError, match="unknown LoopConfig"):
        force_steps.stability_boundary(friction=True)


def test_the_description_counts_the_steps_that_ran(quick_known):
    result, _ = quick_known
    assert "2 steps" in result["description"] and "eight" not in result["description"]
