"""Experiment: force steps of the Active Observer and the PI law on the PUMA560 (Park 2006, Ch. 2.4).

``run(case)`` reproduces one of the four experiments of Ch. 2.4 in MuJoCo — the probe tip of the
simulated PUMA560 pressing on a programmable spring (the DELTA, 1,000–10,000 N/m) or on the
50,000 N/m table, the vertical force driven by the force law, the other five tip directions
motion-controlled on the same stack level — and measures each step's rise time (10–90 %),
overshoot, 2 % (and 5 %) settling time and steady-state error:

* ``known`` (Fig. 2.11): both laws designed for 2,000 N/m, eight steps between 5 and 15 N
  pressing (the thesis's −5 and −15 N), four falling and four rising, on 2,000 N/m;
* ``various`` (Fig. 2.12): each law redesigned for each stiffness 1,000–8,000 N/m;
* ``unknown`` (Fig. 2.13): both designed for 5,000 N/m, run on 1,000–9,000 N/m;
* ``rigid`` (Fig. 2.14): both designed for 10,000 N/m, eight steps on the 50,000 N/m table.

:func:`stability_boundary` checks the simulation against the sensitivity analysis (Ch. 2.3): for
one AOB design it takes the critical ratio ``r_c`` of
:func:`wbc.analysis.sensitivity.critical_ratio_from_eigenvalues` and runs the PUMA on springs
just below and just above ``r_c k_n``. Nominal 1,000 N/m: ``r_c = 7.73``; the PUMA is stable at
0.85 ``r_c`` (6,571 N/m) and loses contact in an oscillation growing at 15 Hz at 1.15 ``r_c``
(8,890 N/m); its own boundary lies between 8.4 and 8.6 (see :mod:`~wbc.experiments.puma_force`
for what the analysis's plant leaves out and the exact model of the simulated loop, 7.95).

The loop (:mod:`wbc.experiments.puma_force` has the details)
----------------------------------------------------------
* 500 Hz control (``h = 2 ms``, thesis Ch. 4.4), 1 ms MuJoCo steps, joint Coulomb and viscous
  friction on and uncompensated (the PUMA description's values).
* Command dead time 5 ms in the simulation; MuJoCo's sensors lag one step (1 ms), so the force
  path has ``T_d = 6 ms`` = 3 samples (the thesis's 3 sampling periods, Ch. 4.4.1): the AOB's
  ``dead_time``. The ZOH is modelled by the exact discretisation, not as extra delay.
* Velocity damping of (2.19) in the force-direction command, ``f* = u − k_d ϑ`` with
  ``k_d = 60 1/s`` (≈ ``2 w_n`` = 62 1/s, the damping of the PI law's critically damped
  proportional-damping loop, so both laws see the same inner damping; the thesis gives no value).
  The force sees ``60 + 1.77 = 61.77 1/s`` (1.77: the joints' viscous friction along the
  normal) and that is the AOB design's ``damping`` (and the PI law's ``plant_damping``: its own
  damping gain is ``2 w_n − 61.77 = 0.4 1/s``).
* Force from the JR3 wrist sensor, noise 0.77 N per axis (variance 0.6 N², the static variance
  of Ch. 4.4.1), compensated for the weight of the 0.3 kg below the sensor (not its inertia),
  rotated into the contact frame; the normal component is the law's measurement, the vector
  enters the dynamics as ``f̂_c`` (2.8).
* The environment's top is placed so that the run starts at rest pressing 5 N; 1 s at 5 N, then
  the square wave. DELTA damping 10 N s/m, table 100 N s/m (the scenes' defaults).
* Motion task on x, y and the three rotations: ``kp = 900 1/s², kd = 60 1/s`` (critically damped,
  ``w_n = 30 rad/s``, the thesis's motion design of Ch. 4.4.1).

Design parameters and where they come from
------------------------------------------
* Both laws: bandwidth 20 rad/s (Ch. 2.4.2), ``h = 2 ms``, the loop's ``k_d`` (above).
* AOB (:data:`AOB_PARAMETERS`): time constant ``1/20 = 50 ms`` (a first-order closed loop whose
  −3 dB bandwidth is 20 rad/s; all other poles at the origin, as :mod:`tasks.aob` designs it),
  ``T_d = 6 ms`` (3 delay states); ``Q = P_0 = 1e-3 I`` over all six states and ``R_k``
  estimated online from the last 50 samples (Ch. 4.4.1,
  :class:`tasks.noise_estimator.NoiseVarianceEstimator`; the design's ``R = 0.6 N²``, the
  static variance of Ch. 4.4.1, is only its starting value; the estimate averages 0.45 N²
  because the 3 Hz/60 Hz high-pass filter passes 73 % of white noise's variance at 500 Hz).
  The thesis chose its stochastic parameters "for the desired response" at 2,000 N/m; the same
  ``known`` run (8 steps of 2.5 s, seeds 0 and 1) with the active state's ``Q_p`` = 3e-4, 1e-3,
  3e-3, 1e-2 gave a mean 2 % settling of 1.98, 1.74, 1.41, 1.79 s. The thesis's 1e-3 is kept:
  3e-3 settles faster but lowers the critical ratio (5,000 N/m, R = 0.45 N²: 4.24 → 3.56), and
  the AOB should not get a tuning the thesis did not report.
* PI (:data:`PID_INTEGRAL_ZERO`): ``k_p = w_n²/k_s``, damping ``2 w_n`` in all
  (``w_n = 20/√(√2 − 1) = 31.1 rad/s``, :mod:`tasks.pid_force`), ``k_i = k_p w_i``. The thesis
  tuned ``k_i`` by trial and error at 2,000 N/m; ``w_i`` was tuned the same way here, on the
  ``known`` run (8 steps of 2.5 s, seeds 0 and 1), over 1.5, 1.75, 2, 2.25, 2.5, 3, 3.5, 4 and
  5 rad/s for the shortest 2 % settling: ``w_i = 2.0 rad/s`` was the only value with all 16
  steps settled (mean 2.13 s; 1.75: 1 unsettled, 2.35 s; 2.25: 5 unsettled; 2.5: 11; ≥ 3: all
  16 hunting outside 2 % — stick-slip on the joints' Coulomb friction). ``w_i`` stays fixed, so
  ``k_i ∝ 1/k_s`` (lower at harder contacts, as in the thesis).

Metrics (:func:`step_metrics`) are computed on the simulated contact's normal force (noise-free;
the JR3 reading the laws see is 0.77 N noisy, four times the 2 % band of 0.2 N), smoothed within
each hold: 22 ms centred moving average for rise, overshoot and steady-state error, 0.1 s for the
settling times (on the table the AOB's force jitters by ±0.2 N at 10–15 Hz, which would
otherwise count as "not settled"; on a 50 ms first-order lag the 0.1 s average delays the 2 %
time by ~8 ms). A step not settled by the end of its hold has ``settling_time`` None; summaries
count it as the hold time and say so. A run is ``stable`` if the force stays finite and in
contact and the detrended standard deviation of the force over the last 40 % of every hold stays
below 0.3 N (no sustained oscillation). ``response_spread_percent`` is the mean over time of the
standard deviation across steps (or stiffnesses) of the normalised responses: how tightly the
curves of a figure overlay. ``claims`` gives the thesis's claim for the case measured three
ways: ``holds`` by the 2 % settling times (None when unsettled steps leave it open),
``holds_5pct`` by the 5 % band, ``holds_by_response_overlay``.

Results (seed 0, full runs; rise / overshoot / 2 % settling / 5 % settling / mean |error|)
-----------------------------------------------------------------------------------------
* ``known``: AOB 0.15 s / 6.0 % / 1.65 s (7 of 8 settled) / 0.51 s / 0.10 N; PID 0.13 s /
  8.4 % / 2.15 s (8 of 8) / 1.73 s / 0.06 N. Both overlay tightly (0.9 % and 0.8 %): the
  thesis's "more consistent AOB" is not reproduced (the simulation has no run-to-run change
  besides the sensor noise); the AOB settles faster.
* ``various`` (per-stiffness means): AOB rise 0.14–0.16 s, overshoot 5–11 %, 5 % settling
  0.31–0.62 s at every stiffness; PID rise 0.11 → 0.59 s and overshoot 9 → 35 % from 1,000
  to 8,000 N/m, 5 % settling 1.1 → 2.9 s (the integral is too slow at hard contacts, as the thesis says). Overlay
  spread 1.2 % vs 9.0 %; 2 % settling spread left open (AOB 1.3 s at ≤ 4,000 N/m, 2.2–2.6 s
  above: a slow friction-driven hump crossing the band).
* ``unknown``: all 18 runs stable; AOB 5 % settling 0.51–2.24 s (overshoot 30 % at 1,000 N/m,
  7 % at 9,000), PID 5 % settling 2.1 to > 3 s (7 of 18 steps unsettled within 3 s,
  |error| up to 1.6 N at 1,000 N/m); overlay spread 3.4 % vs 6.7 %. The 2 % and 5 % settling
  spreads cannot be compared (PID unsettled in 15 resp. 7 of 18 steps).
* ``rigid``: the AOB settles without sustained oscillation (residual std ≤ 0.18 N) in 0.31 s to
  5 % (PID 1.32 s, after a 19 % overshoot: the thesis's fast start and slow convergence); at 2 %
  the AOB's ±0.2 N jitter makes it no faster (1.69 s, 7 of 8, vs 1.62 s). Each AOB step starts
  with a 20 ms force spike (the dead-beat design's one-sample command impulse hits a stiffer
  plant than designed).

Overrides (``run(case, **overrides)``)
-------------------------------------
``quick`` (True: fewer stiffnesses, two 1 s steps after 0.5 s; for tests), ``stiffnesses``,
``design_stiffness``, ``steps``, ``hold``, ``settle``, ``bandwidth``, ``pid_integral_zero``,
``aob_process_noise``, ``aob_measurement_noise``, ``aob_initial_covariance`` and any field of
:class:`~wbc.experiments.puma_force.LoopConfig` (``seed``, ``force_noise_std``,
``joint_friction``, ``sim_dead_time``, ``velocity_damping``, ``force_sensor``, ``backend``, ...).
Unknown names, a case or controller not listed, or a DELTA stiffness outside 1,000–10,000 N/m
raise ``ValueError`` before anything is simulated.

Cost on this project's 2-core machine (one process): ``known`` 13 s, ``rigid`` 13 s,
``various`` 33 s, ``unknown`` 36 s; ``quick`` 1–2 s; :func:`stability_boundary` 2 s.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tasks.aob import AOBDesign  # noqa: E402
from wbc.analysis.sensitivity import critical_ratio_from_eigenvalues, save_figure_atomic  # noqa: E402
from wbc.experiments.puma_force import (  # noqa: E402
    LoopConfig,
    PumaForceRig,
    Trace,
    joint_damping_along_normal,
    loop_damping,
    normal_mass,
    puma,
    simulated_critical_ratio,
    tool_mass,
)
from wbc.sim.scenes import DELTA_STIFFNESS_RANGE, TABLE_STIFFNESS  # noqa: E402

__all__ = [
    "AOB_PARAMETERS",
    "BANDWIDTH",
    "CASES",
    "CONTROLLERS",
    "PID_INTEGRAL_ZERO",
    "CaseSpec",
    "run",
    "stability_boundary",
    "step_metrics",
]

BANDWIDTH = 20.0
"""Closed-loop bandwidth of both laws [rad/s] (Ch. 2.4.2)."""

LOW_FORCE, HIGH_FORCE = 5.0, 15.0
"""The square wave's two levels [N pressing]: the thesis's −5 and −15 N (sensor sign)."""

AOB_PARAMETERS: dict[str, Any] = {
    "bandwidth": BANDWIDTH,
    "process_noise": 1e-3,
    "measurement_noise": 0.6,
    "initial_covariance": 1e-3,
}
"""AOB design parameters besides stiffness, ``h``, ``T_d`` and ``k_d`` (see the module docstring)."""

PID_INTEGRAL_ZERO = 2.0
"""PI zero ``w_i`` [rad/s] (``k_i = k_p w_i``), tuned at 2,000 N/m (see the module docstring)."""

CONTROLLERS = ("aob", "pid", "both")
"""Accepted ``controller`` arguments."""


@dataclass(frozen=True)
class CaseSpec:
    """One experiment of Ch. 2.4.

    Attributes:
        figure: the thesis figure it reproduces.
        environment: ``"delta"`` or ``"table"``.
        stiffnesses: the environment stiffnesses [N/m], one run each per controller.
        design_stiffness: the stiffness the laws are designed for [N/m]; None: each run's own.
        steps: steps per run (alternately falling 5→15 N and rising 15→5 N pressing).
        hold: time each level is held [s].
        settle: time at 5 N before the first step [s].
        description: one line (``{steps}`` stands for the number of steps run).
    """

    figure: str
    environment: str
    stiffnesses: tuple[float, ...]
    design_stiffness: float | None
    steps: int
    hold: float
    settle: float
    description: str


CASES: dict[str, CaseSpec] = {
    "known": CaseSpec(
        "2.11",
        "delta",
        (2000.0,),
        None,
        8,
        2.5,
        1.0,
        "known stiffness: both laws designed for 2,000 N/m, {steps} steps on the DELTA at 2,000 N/m",
    ),
    "various": CaseSpec(
        "2.12",
        "delta",
        tuple(float(k) for k in range(1000, 8001, 1000)),
        None,
        2,
        3.0,
        1.0,
        "various known stiffnesses: each law redesigned for each stiffness, 1,000-8,000 N/m",
    ),
    "unknown": CaseSpec(
        "2.13",
        "delta",
        tuple(float(k) for k in range(1000, 9001, 1000)),
        5000.0,
        2,
        3.0,
        1.0,
        "unknown stiffness: both laws designed for 5,000 N/m, run on 1,000-9,000 N/m",
    ),
    "rigid": CaseSpec(
        "2.14",
        "table",
        (TABLE_STIFFNESS,),
        10000.0,
        8,
        2.5,
        1.0,
        "rigid contact: both laws designed for 10,000 N/m, {steps} steps on the 50,000 N/m table",
    ),
}
"""The four experiments of Ch. 2.4 (Figs. 2.11-2.14)."""

QUICK_STIFFNESSES = {
    "known": (2000.0,),
    "various": (1000.0, 8000.0),
    "unknown": (1000.0, 9000.0),
    "rigid": (TABLE_STIFFNESS,),
}
"""Stiffnesses of a ``quick=True`` run (two 1.0 s steps after 0.5 s at 5 N)."""

SETTLING_BAND = 0.02
"""Settling band, fraction of the step (2 %)."""

SMOOTHING = 11
"""Samples (22 ms) of the centred moving average of the contact force for rise, overshoot and error."""

SETTLING_SMOOTHING = 51
"""Samples (0.1 s) of the centred moving average of the contact force for the settling times."""

OSCILLATION_LIMIT = 0.3
"""Sustained oscillation: detrended std of the force over the last 40 % of a hold above this [N]."""

_LOOP_KEYS = {f.name for f in fields(LoopConfig)}
_OVERRIDES = {
    "quick": "fewer stiffnesses, two 1 s steps (bool)",
    "stiffnesses": "environment stiffnesses [N/m]",
    "design_stiffness": "design stiffness [N/m] (None: each run's own)",
    "steps": "steps per run (int >= 1)",
    "hold": "time each level is held [s] (>= 0.2)",
    "settle": "time at 5 N before the first step [s]",
    "bandwidth": "bandwidth of both laws [rad/s]",
    "pid_integral_zero": "PI zero w_i [rad/s]",
    "aob_process_noise": "AOB Q (scalar, diagonal or matrix)",
    "aob_measurement_noise": "AOB R [N^2] (used when noise_estimation is False)",
    "aob_initial_covariance": "AOB P0",
    **{key: "LoopConfig field" for key in sorted(_LOOP_KEYS)},
}


def _json(value: Any) -> Any:
    """JSON-safe: numpy to Python, non-finite floats to None, recursively."""
    if isinstance(value, dict):
        return {str(k): _json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return _json(value.tolist())
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


# ---- metrics -----------------------------------------------------------------------------------


def _smooth(x: np.ndarray, n: int = SMOOTHING) -> np.ndarray:
    """Centred moving average over ``n`` samples (shorter windows at the ends)."""
    if n <= 1:
        return np.asarray(x, dtype=float).copy()
    kernel = np.ones(n)
    return np.convolve(x, kernel, mode="same") / np.convolve(np.ones_like(x), kernel, mode="same")


def _settling(tt: np.ndarray, s: np.ndarray, band: float) -> float | None:
    """Time after which ``|s − 1| <= band`` to the end of the window; None if outside at the end."""
    outside = np.abs(s - 1.0) > band
    if outside[-1]:
        return None
    if not outside.any():
        return 0.0
    return float(tt[np.flatnonzero(outside)[-1] + 1])


def step_metrics(
    t: np.ndarray,
    force: np.ndarray,
    start: float,
    f_from: float,
    f_to: float,
    hold: float,
    smoothing: int = SMOOTHING,
    settling_smoothing: int = SETTLING_SMOOTHING,
) -> dict:
    """Metrics of one step of ``force`` [N] from ``f_from`` to ``f_to`` at ``start`` [s], held ``hold`` s.

    The samples of ``[start, start + hold)`` are smoothed within the window (centred moving
    averages of ``smoothing`` and ``settling_smoothing`` samples; 1: none), so no sample of the
    neighbouring steps leaks in. With ``s = (f − f_from)/(f_to − f_from)``: ``rise_time`` (first
    10 % to first 90 % crossing), ``overshoot_percent`` (``100 max(s − 1, 0)``) and
    ``steady_state_error`` (mean ``f − f_to`` over the last 10 % of the hold [N], pressing
    positive) on the first smoothing; ``settling_time`` and ``settling_time_5pct``, ``settling_time_10pct`` (from
    ``start`` until ``|s − 1|`` stays within 2 %, 5 % resp. 10 %; None if outside at the end of the
    hold) on the second; ``residual_oscillation`` (detrended standard deviation of the first
    over the last 40 % of the hold [N]). Times in s; None when undefined.
    """
    if f_to == f_from:
        raise ValueError("a step needs f_to != f_from")
    window = (t >= start - 1e-9) & (t < start + hold - 1e-9)
    tt, raw = t[window] - start, np.asarray(force, dtype=float)[window]
    if tt.size < 10:
        raise ValueError(f"step at {start} s: fewer than 10 samples in its hold of {hold} s")
    y = _smooth(raw, smoothing)
    s = (y - f_from) / (f_to - f_from)
    s_settle = (_smooth(raw, settling_smoothing) - f_from) / (f_to - f_from)
    i10 = np.flatnonzero(s >= 0.1)
    i90 = np.flatnonzero(s >= 0.9)
    rise = float(tt[i90[0]] - tt[i10[0]]) if i10.size and i90.size else None
    last = tt >= 0.6 * hold
    trend = np.polyval(np.polyfit(tt[last], y[last], 1), tt[last])
    return {
        "rise_time": rise,
        "overshoot_percent": 100.0 * max(float(np.max(s)) - 1.0, 0.0),
        "settling_time": _settling(tt, s_settle, SETTLING_BAND),
        "settling_time_5pct": _settling(tt, s_settle, 0.05),
        "settling_time_10pct": _settling(tt, s_settle, 0.10),
        "steady_state_error": float(np.mean(y[tt >= 0.9 * hold]) - f_to),
        "residual_oscillation": float(np.std(y[last] - trend)),
    }


def _stats(values: Sequence[float | None]) -> dict:
    """Mean, std, min, max of the defined values and how many were undefined."""
    defined = np.array([v for v in values if v is not None and np.isfinite(v)], dtype=float)
    if defined.size == 0:
        return {"mean": None, "std": None, "min": None, "max": None, "undefined": len(values)}
    return {
        "mean": float(defined.mean()),
        "std": float(defined.std()),
        "min": float(defined.min()),
        "max": float(defined.max()),
        "undefined": len(values) - int(defined.size),
    }


# ---- the experiments ---------------------------------------------------------------------------


def _profile(steps: int, hold: float, settle: float) -> tuple[Callable[[float], float], list[float], float]:
    """Desired force: 5 N for ``settle`` s, then alternately 15 and 5 N for ``hold`` s each."""

    def desired(t: float) -> float:
        if t < settle:
            return LOW_FORCE
        return HIGH_FORCE if int((t - settle) // hold) % 2 == 0 else LOW_FORCE

    return desired, [settle + i * hold for i in range(steps)], settle + steps * hold


def _check_stiffness(environment: str, k: float) -> None:
    if environment == "delta":
        lo, hi = DELTA_STIFFNESS_RANGE
        if not (np.isfinite(k) and lo <= k <= hi):
            raise ValueError(f"stiffness {k:g} N/m is outside the DELTA's programmable range [{lo:g}, {hi:g}] N/m")
    elif not (np.isfinite(k) and k > 0):
        raise ValueError(f"table stiffness {k!r} N/m is invalid: must be finite and > 0")


def _parse(case: str, overrides: dict) -> tuple[CaseSpec, LoopConfig, dict, dict]:
    """The case, loop, AOB and PI parameters after the overrides, validated."""
    unknown = sorted(set(overrides) - set(_OVERRIDES))
    if unknown:
        allowed = ", ".join(f"{k} ({v})" for k, v in _OVERRIDES.items())
        raise ValueError(f"unknown override(s) {unknown}; allowed: {allowed}")
    spec = CASES[case]
    if overrides.get("quick", False):
        spec = replace(spec, stiffnesses=QUICK_STIFFNESSES[case], steps=2, hold=1.0, settle=0.5)
    for key in ("stiffnesses", "design_stiffness", "steps", "hold", "settle"):
        if key not in overrides:
            continue
        value = overrides[key]
        if key == "stiffnesses":
            value = (float(value),) if isinstance(value, int | float) else tuple(float(v) for v in value)
        spec = replace(spec, **{key: value})
    if not spec.stiffnesses:
        raise ValueError("stiffnesses: need at least one environment stiffness")
    for k in spec.stiffnesses:
        _check_stiffness(spec.environment, k)
    d = spec.design_stiffness
    if d is not None and not (isinstance(d, int | float) and np.isfinite(d) and d > 0):
        raise ValueError(f"design_stiffness = {d!r} N/m is invalid: must be finite and > 0")
    if not (isinstance(spec.steps, int | np.integer) and not isinstance(spec.steps, bool) and spec.steps >= 1):
        raise ValueError(f"steps = {spec.steps!r} is invalid: an integer >= 1")
    if not (isinstance(spec.hold, int | float) and np.isfinite(spec.hold) and spec.hold >= 0.2):
        raise ValueError(f"hold = {spec.hold!r} s is invalid: must be >= 0.2 s")
    if not (isinstance(spec.settle, int | float) and np.isfinite(spec.settle) and spec.settle >= 0):
        raise ValueError(f"settle = {spec.settle!r} s is invalid: must be >= 0 s")
    config = LoopConfig(**{k: v for k, v in overrides.items() if k in _LOOP_KEYS})
    bandwidth = float(overrides.get("bandwidth", BANDWIDTH))
    aob = dict(AOB_PARAMETERS, bandwidth=bandwidth)
    for key, name in (
        ("aob_process_noise", "process_noise"),
        ("aob_measurement_noise", "measurement_noise"),
        ("aob_initial_covariance", "initial_covariance"),
    ):
        if key in overrides:
            aob[name] = overrides[key]
    pid = {"bandwidth": bandwidth, "integral_zero": float(overrides.get("pid_integral_zero", PID_INTEGRAL_ZERO))}
    return spec, config, aob, pid


def _design_record(rig: PumaForceRig) -> dict:
    if rig.law == "aob":
        d = rig.aob_design()
        return {
            "stiffness": d.stiffness,
            "sample_time": d.sample_time,
            "dead_time": d.dead_time,
            "delay_states": d.plant.delay_samples,
            "damping": d.damping,
            "time_constant": d.design_time_constant,
            "process_noise": np.asarray(d.process_noise, dtype=float).tolist(),
            "measurement_noise": d.measurement_noise,
            "initial_covariance": np.asarray(d.initial_covariance, dtype=float).tolist(),
            "online_noise_estimation": rig.config.noise_estimation,
            "feedback_gain": d.feedback_gain.ravel().tolist(),
            "reference_scale": d.reference_scale,
            "critical_ratio": critical_ratio_from_eigenvalues(d),
        }
    d = rig.pid_design()
    return {
        "stiffness": d.stiffness,
        "sample_time": d.sample_time,
        "bandwidth": d.bandwidth,
        "natural_frequency": d.natural_frequency,
        "integral_zero": d.integral_zero,
        "plant_damping": d.plant_damping,
        "proportional_gain": d.proportional_gain,
        "damping_gain": d.damping_gain,
        "integral_gain": d.integral_gain,
    }


@dataclass
class _Response:
    """One run's trace and its steps (for the plot and the response spread)."""

    stiffness: float
    trace: Trace
    segments: list[tuple[float, float, float]]
    normalised: list[np.ndarray]


def _run_one(rig: PumaForceRig, spec: CaseSpec) -> tuple[dict, _Response]:
    desired, starts, duration = _profile(spec.steps, spec.hold, spec.settle)
    start = time.perf_counter()
    trace = rig.run(desired, duration)
    wall = time.perf_counter() - start
    finite = bool(np.all(np.isfinite(trace.contact)))
    force = np.nan_to_num(trace.contact)
    steps, segments, normalised = [], [], []
    n_hold = round(spec.hold / rig.config.sample_time)
    for i, t0 in enumerate(starts):
        f_from, f_to = desired(t0 - 1e-6), desired(t0 + 1e-6)
        metrics = step_metrics(trace.t, force, t0, f_from, f_to, spec.hold)
        steps.append(
            {
                "index": i,
                "direction": "falling" if f_to > f_from else "rising",
                "start_time": t0,
                "from_N": -f_from,
                "to_N": -f_to,
                **metrics,
            }
        )
        segments.append((t0, f_from, f_to))
        i0 = int(np.searchsorted(trace.t, t0 - 1e-9))
        normalised.append((_smooth(force[i0 : i0 + n_hold]) - f_from) / (f_to - f_from))
    after = trace.t >= spec.settle
    lost = bool(not finite or np.any(trace.contact[after] <= 0.0))
    oscillation = max(s["residual_oscillation"] for s in steps)
    sustained = bool(oscillation > OSCILLATION_LIMIT)
    record = {
        "controller": rig.law,
        "environment": rig.environment,
        "stiffness": rig.stiffness,
        "design_stiffness": rig.design_stiffness,
        "stable": bool(finite and not lost and not sustained),
        "contact_lost": lost,
        "sustained_oscillation": sustained,
        "max_residual_oscillation_N": oscillation,
        "controller_warnings": trace.warnings,
        "max_tip_position_error_m": float(np.nanmax(trace.tip_error)),
        "measured_minus_contact_std_N": float(np.nanstd((trace.measured - trace.contact)[after])),
        "mean_noise_variance_estimate_N2": float(np.nanmean(trace.noise_variance)) if rig.law == "aob" else None,
        "steps": steps,
        "summary": _step_summary(steps),
        "wall_time_s": wall,
        "design": _design_record(rig),
    }
    return record, _Response(rig.stiffness, trace, segments, normalised)


def _step_summary(steps: list[dict]) -> dict:
    keys = ("rise_time", "overshoot_percent", "settling_time", "settling_time_5pct", "steady_state_error")
    summary = {key: _stats([s.get(key) for s in steps]) for key in keys}
    summary["mean_abs_steady_state_error_N"] = _stats(
        [None if s.get("steady_state_error") is None else abs(s["steady_state_error"]) for s in steps]
    )["mean"]
    return summary


def _censored(values: list[float | None], hold: float) -> list[float]:
    return [hold if v is None else float(v) for v in values]


def _controller_summary(runs: list[dict], responses: list[_Response], hold: float) -> dict:
    """A controller's steps pooled, its per-stiffness means and their spreads."""
    steps = [s for r in runs for s in r["steps"]]
    summary = _step_summary(steps)
    per_stiffness = []
    for r in runs:
        settle2 = [s["settling_time"] for s in r["steps"]]
        settle5 = [s["settling_time_5pct"] for s in r["steps"]]
        per_stiffness.append(
            {
                "stiffness": r["stiffness"],
                "stable": r["stable"],
                "mean_rise_time": _stats([s["rise_time"] for s in r["steps"]])["mean"],
                "mean_overshoot_percent": _stats([s["overshoot_percent"] for s in r["steps"]])["mean"],
                "mean_settling_time": float(np.mean(_censored(settle2, hold))),
                "mean_settling_time_5pct": float(np.mean(_censored(settle5, hold))),
                "unsettled_steps": sum(v is None for v in settle2),
                "unsettled_steps_5pct": sum(v is None for v in settle5),
                "mean_abs_steady_state_error_N": r["summary"]["mean_abs_steady_state_error_N"],
            }
        )
    m2 = np.array([p["mean_settling_time"] for p in per_stiffness])
    m5 = np.array([p["mean_settling_time_5pct"] for p in per_stiffness])
    curves = [c for resp in responses for c in resp.normalised]
    n = min(c.size for c in curves)
    stack = np.vstack([c[:n] for c in curves])
    summary.update(
        {
            "all_stable": all(r["stable"] for r in runs),
            "unsettled_steps": sum(p["unsettled_steps"] for p in per_stiffness),
            "unsettled_steps_5pct": sum(p["unsettled_steps_5pct"] for p in per_stiffness),
            "per_stiffness": per_stiffness,
            "settling_time_spread_s": float(m2.max() - m2.min()),
            "settling_time_5pct_spread_s": float(m5.max() - m5.min()),
            "settling_time_std_across_steps_s": float(np.std(_censored([s["settling_time"] for s in steps], hold))),
            "settling_time_5pct_std_across_steps_s": float(
                np.std(_censored([s["settling_time_5pct"] for s in steps], hold))
            ),
            "mean_settling_time_censored_s": float(np.mean(_censored([s["settling_time"] for s in steps], hold))),
            "mean_settling_time_5pct_censored_s": float(
                np.mean(_censored([s["settling_time_5pct"] for s in steps], hold))
            ),
            "response_spread_percent": float(100.0 * np.mean(np.std(stack, axis=0))),
            "censoring_note": "unsettled steps are counted as the hold time: spreads/means are then bounds",
        }
    )
    return summary


def _claims(case: str, summary: dict) -> dict:
    """The thesis's claim for the case, measured."""
    aob, pid = summary.get("aob"), summary.get("pid")
    if aob is None or pid is None:
        return {"note": "the claims compare both laws: run with controller='both'"}
    across = case in ("various", "unknown")
    spread2 = "settling_time_spread_s" if across else "settling_time_std_across_steps_s"
    spread5 = "settling_time_5pct_spread_s" if across else "settling_time_5pct_std_across_steps_s"
    claims: dict[str, Any] = {
        "settling_variation_measure": spread2 if across else "std of the settling times across the steps",
        "aob_settling_variation_s": aob[spread2],
        "pid_settling_variation_s": pid[spread2],
        "pid_variation_is_lower_bound": pid["unsettled_steps"] > 0,
        "aob_variation_is_lower_bound": aob["unsettled_steps"] > 0,
        "aob_settling_variation_5pct_s": aob[spread5],
        "pid_settling_variation_5pct_s": pid[spread5],
        "aob_response_spread_percent": aob["response_spread_percent"],
        "pid_response_spread_percent": pid["response_spread_percent"],
        "aob_mean_settling_time_s": aob["mean_settling_time_censored_s"],
        "pid_mean_settling_time_s": pid["mean_settling_time_censored_s"],
        "aob_mean_settling_time_5pct_s": aob["mean_settling_time_5pct_censored_s"],
        "pid_mean_settling_time_5pct_s": pid["mean_settling_time_5pct_censored_s"],
        "aob_unsettled_steps": aob["unsettled_steps"],
        "pid_unsettled_steps": pid["unsettled_steps"],
        "aob_all_stable": aob["all_stable"],
        "pid_all_stable": pid["all_stable"],
    }
    claims["aob_settling_more_consistent"] = _smaller(aob, pid, spread2, "unsettled_steps")
    claims["aob_settling_more_consistent_5pct"] = _smaller(aob, pid, spread5, "unsettled_steps_5pct")
    claims["aob_responses_overlay_tighter"] = bool(aob["response_spread_percent"] < pid["response_spread_percent"])
    claims["aob_unsettled_steps_5pct"] = aob["unsettled_steps_5pct"]
    claims["pid_unsettled_steps_5pct"] = pid["unsettled_steps_5pct"]
    overlay = f"overlay spread AOB {aob['response_spread_percent']:.1f} % vs PID {pid['response_spread_percent']:.1f} %"
    settle = (
        f"2 % settling AOB {_range(aob, 'settling_time')} ({aob['unsettled_steps']} unsettled), "
        f"PID {_range(pid, 'settling_time')} ({pid['unsettled_steps']} unsettled); "
        f"5 % settling AOB {_range(aob, 'settling_time_5pct')} ({aob['unsettled_steps_5pct']} unsettled), "
        f"PID {_range(pid, 'settling_time_5pct')} ({pid['unsettled_steps_5pct']} unsettled)"
    )
    if case == "unknown":
        claims["thesis"] = (
            "designed for 5,000 N/m and run on 1,000-9,000 N/m the AOB stays stable and its settling "
            "times spread less than the PID's (Ch. 2.4.3)"
        )
        claims["holds"] = _and(aob["all_stable"], claims["aob_settling_more_consistent"])
        claims["holds_5pct"] = _and(aob["all_stable"], claims["aob_settling_more_consistent_5pct"])
        claims["holds_by_response_overlay"] = bool(aob["all_stable"] and claims["aob_responses_overlay_tighter"])
    elif case == "rigid":
        claims["thesis"] = (
            "on the rigid table the AOB settles without sustained oscillation; the PID converges slowly (Ch. 2.4.4)"
        )
        claims["aob_no_sustained_oscillation"] = aob["all_stable"]
        claims["aob_max_residual_oscillation_N"] = max(r["max_residual_oscillation_N"] for r in summary["_runs"]["aob"])
        claims["aob_all_steps_settled"] = aob["unsettled_steps"] == 0
        claims["aob_all_steps_settled_5pct"] = aob["unsettled_steps_5pct"] == 0
        claims["pid_slower_2pct"] = _smaller(aob, pid, "mean_settling_time_censored_s", "unsettled_steps")
        claims["pid_slower_5pct"] = _smaller(aob, pid, "mean_settling_time_5pct_censored_s", "unsettled_steps_5pct")
        claims["holds"] = _and(aob["all_stable"], claims["aob_all_steps_settled"], claims["pid_slower_2pct"])
        claims["holds_5pct"] = _and(aob["all_stable"], claims["aob_all_steps_settled_5pct"], claims["pid_slower_5pct"])
        claims["holds_by_response_overlay"] = None
    elif case == "known":
        claims["thesis"] = "at the known 2,000 N/m the AOB responds more consistently than the PID (Ch. 2.4.2)"
        claims["holds"] = claims["aob_settling_more_consistent"]
        claims["holds_5pct"] = claims["aob_settling_more_consistent_5pct"]
        claims["holds_by_response_overlay"] = claims["aob_responses_overlay_tighter"]
    else:
        claims["thesis"] = "redesigned for each stiffness the AOB responds consistently, the PID does not (Ch. 2.4.2)"
        claims["holds"] = claims["aob_settling_more_consistent"]
        claims["holds_5pct"] = claims["aob_settling_more_consistent_5pct"]
        claims["holds_by_response_overlay"] = claims["aob_responses_overlay_tighter"]
    stable = f"stable: AOB {aob['all_stable']}, PID {pid['all_stable']}"
    claims["measured"] = f"{stable}; {settle}; {overlay}"
    claims["note"] = (
        "holds: by the 2 % settling times as asked (None: left open by steps that did not settle within the "
        "hold); holds_5pct: the same by the 5 % band; holds_by_response_overlay: by how tightly the "
        "normalised responses overlay (the thesis's figures)"
    )
    return claims


def _range(summary: dict, key: str) -> str:
    stats = summary[key]
    if stats["mean"] is None:
        return "none settled"
    return f"{stats['min']:.2f}-{stats['max']:.2f} s (mean {stats['mean']:.2f})"


def _and(*values: bool | None) -> bool | None:
    """Three-valued and: False if any is False, None if any is None, else True."""
    if any(v is False for v in values):
        return False
    if any(v is None for v in values):
        return None
    return True


def _smaller(aob: dict, pid: dict, key: str, censored: str) -> bool | None:
    """Whether the AOB's ``key`` is below the PID's; None when censoring (unsettled steps) leaves it open.

    A censored variation is a lower bound only loosely, so the answer is given when neither law
    has unsettled steps, or when only the PID has and its (bound) already exceeds the AOB's.
    """
    if aob[censored] == 0 and pid[censored] == 0:
        return bool(aob[key] < pid[key])
    if aob[censored] == 0 and pid[key] > aob[key]:
        return True
    return None


def run(
    case: str,
    controller: str = "both",
    plot_path: str | None = None,
    progress: Callable[[str], None] | None = None,
    **overrides: Any,
) -> dict:
    """Run one experiment of Ch. 2.4 on the simulated PUMA560 and measure its step responses.

    Args:
        case: ``"known"`` (Fig. 2.11), ``"various"`` (2.12), ``"unknown"`` (2.13) or ``"rigid"`` (2.14).
        controller: ``"aob"``, ``"pid"`` or ``"both"``.
        plot_path: if given, the step responses are plotted there (PID and AOB side by side, the
            thesis's (a)/(b) panels), written atomically; the format follows the extension.
        progress: receives a line as each run (law, stiffness) starts.
        **overrides: see the module docstring (``quick=True`` for a short run).

    Returns:
        A JSON-serialisable dict (non-finite numbers as None): ``case``, ``figure``,
        ``description``, ``controllers``, ``parameters``, ``runs`` (per controller and stiffness:
        each step's metrics, a summary, the design), ``summary`` (per controller, the spreads),
        ``claims`` (the thesis's claim, measured) and ``wall_time_s``.

    Raises:
        ValueError: an unknown case, controller or override, or a stiffness outside the DELTA's range.
    """
    if case not in CASES:
        raise ValueError(f"unknown case {case!r}; choose one of {sorted(CASES)}")
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; choose one of {list(CONTROLLERS)}")
    spec, config, aob, pid = _parse(case, overrides)
    laws = ["pid", "aob"] if controller == "both" else [controller]
    start = time.perf_counter()
    runs: list[dict] = []
    responses: dict[str, list[_Response]] = {law: [] for law in laws}
    total, done = len(laws) * len(spec.stiffnesses), 0
    for law in laws:
        for k in spec.stiffnesses:
            done += 1
            if progress is not None:
                progress(f"force-steps {case}: run {done} of {total}, {law.upper()} on {k:g} N/m")
            rig = PumaForceRig(
                spec.environment,
                k,
                law,
                spec.design_stiffness or k,
                config=config,
                f0=LOW_FORCE,
                aob_parameters=dict(aob),
                pid_parameters=dict(pid),
            )
            record, response = _run_one(rig, spec)
            runs.append(record)
            responses[law].append(response)
    summary = {
        law: _controller_summary([r for r in runs if r["controller"] == law], responses[law], spec.hold) for law in laws
    }
    claims = _claims(case, {**summary, "_runs": {law: [r for r in runs if r["controller"] == law] for law in laws}})
    robot, q0 = puma()
    result = {
        "case": case,
        "figure": spec.figure,
        "description": spec.description.format(steps=spec.steps),
        "controllers": laws,
        "parameters": {
            "environment": spec.environment,
            "stiffnesses": list(spec.stiffnesses),
            "design_stiffness": spec.design_stiffness,
            "levels_N": [-LOW_FORCE, -HIGH_FORCE],
            "steps": spec.steps,
            "hold_s": spec.hold,
            "settle_s": spec.settle,
            "loop": {f.name: getattr(config, f.name) for f in fields(LoopConfig)},
            "loop_dead_time_s": config.dead_time,
            "loop_damping_per_s": loop_damping(config),
            "joint_damping_along_normal_per_s": joint_damping_along_normal(robot, q0),
            "normal_mass_kg": normal_mass(robot, q0),
            "tool_mass_below_sensor_kg": tool_mass(),
            "aob": aob,
            "pid": pid,
            "metrics_signal": (
                f"simulated contact normal force, centred moving average within each hold: {SMOOTHING} samples "
                f"(rise, overshoot, error), {SETTLING_SMOOTHING} samples (settling)"
            ),
        },
        "runs": runs,
        "summary": summary,
        "claims": claims,
        "wall_time_s": time.perf_counter() - start,
    }
    if plot_path is not None:
        _plot(plot_path, spec, responses)
    return _json(result)


def _plot(path: str, spec: CaseSpec, responses: dict[str, list[_Response]]) -> None:
    """The thesis's figure: every step mirrored to a falling −5 → −15 N step, PID (a) and AOB (b)."""
    laws = [law for law in ("pid", "aob") if law in responses]
    fig, axes = plt.subplots(1, len(laws), figsize=(6.0 * len(laws), 4.2), sharey=True, squeeze=False)
    cmap = plt.get_cmap("viridis")
    by_stiffness = len(spec.stiffnesses) > 1
    for ax, law in zip(axes[0], laws, strict=True):
        for j, response in enumerate(responses[law]):
            trace = response.trace
            force = np.nan_to_num(trace.contact)
            for i, (t0, f_from, f_to) in enumerate(response.segments):
                window = (trace.t >= t0 - 0.05) & (trace.t < t0 + spec.hold)
                s = (_smooth(force[window]) - f_from) / (f_to - f_from)
                if by_stiffness:
                    color = cmap(j / max(len(responses[law]) - 1, 1))
                    label = f"{response.stiffness:g} N/m" if i == 0 else None
                else:
                    color = cmap(i / max(len(response.segments) - 1, 1))
                    label = f"step {i + 1} ({'falling' if f_to > f_from else 'rising'})"
                ax.plot(
                    trace.t[window] - t0, -(LOW_FORCE + (HIGH_FORCE - LOW_FORCE) * s), lw=1.0, color=color, label=label
                )
        ax.axhline(-HIGH_FORCE, color="k", ls="--", lw=0.8)
        ax.set_xlabel("time after the step [s]")
        ax.set_title(f"({'a' if law == 'pid' else 'b'}) {'PID' if law == 'pid' else 'AOB'}")
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize=7, ncol=2)
    axes[0][0].set_ylabel("contact force [N] (rising steps mirrored)")
    fig.suptitle(f"Fig. {spec.figure} (simulated PUMA560): {spec.description.format(steps=spec.steps)}", fontsize=9)
    fig.tight_layout()
    save_figure_atomic(fig, path)
    plt.close(fig)


# ---- simulation against the sensitivity analysis ---------------------------------------------------

STABILITY_NOMINAL = 1000.0
"""Nominal stiffness of :func:`stability_boundary` [N/m]: ``r_c k_n`` ≈ 7,700 N/m, within the DELTA's range."""


def stability_boundary(
    nominal_stiffness: float = STABILITY_NOMINAL,
    ratios: Sequence[float] = (0.85, 1.15),
    duration: float = 3.0,
    **loop: Any,
) -> dict:
    """Run the PUMA on springs of ``ratio · r_c · k_n`` for an AOB design of ``k_n`` (Ch. 2.3 vs MuJoCo).

    The design is the experiments' (:data:`AOB_PARAMETERS`, the loop's ``h``, ``T_d``, ``k_d``)
    for ``nominal_stiffness``, with the constant ``R = 0.6 N²`` (no online estimation, so the
    Kalman gain is the analysis's). ``r_c`` is :func:`critical_ratio_from_eigenvalues` of it. The
    loop is the experiments' with what the analysis's plant (2.24) does not have taken out:
    the environment is a pure spring (no damping), the joints' Coulomb friction is off and the
    force is measured at the contact (``force_sensor="contact"``: the JR3 would add the tool's
    inertia, ``f + m_tool ϑ̇``); ``**loop`` overrides any :class:`LoopConfig` field. Each run
    starts at rest at 10 N, steps to 12 N at 0.2 s and lasts ``duration`` s.

    A run is ``unstable`` when the contact is lost or the force error's RMS over the last 0.5 s
    exceeds 2 N and three times that over [0.5, 1.0] s (growing); ``stable`` when the contact is
    kept and the last RMS is below 1 N; otherwise ``undecided``.

    Returns:
        JSON-serialisable dict: the design, ``critical_ratio`` (the analysis), the critical ratio
        of the exact sampled model of the simulated loop (:func:`simulated_critical_ratio`) for
        the contact measurement and for the JR3, the runs, and ``agrees`` (stable below 1,
        unstable above).
    """
    if not (np.isfinite(nominal_stiffness) and nominal_stiffness > 0):
        raise ValueError(f"nominal_stiffness = {nominal_stiffness!r} N/m is invalid: must be finite and > 0")
    if not (np.isfinite(duration) and duration >= 1.5):
        raise ValueError(f"duration = {duration!r} s is invalid: must be >= 1.5 s")
    unknown = sorted(set(loop) - _LOOP_KEYS)
    if unknown:
        raise ValueError(f"unknown LoopConfig field(s) {unknown}; allowed: {sorted(_LOOP_KEYS)}")
    settings = {
        "joint_friction": False,
        "environment_damping": 0.0,
        "noise_estimation": False,
        "force_sensor": "contact",
    }
    config = LoopConfig(**{**settings, **loop})
    template = PumaForceRig(
        "delta", 5000.0, "aob", nominal_stiffness, config=config, f0=10.0, aob_parameters=dict(AOB_PARAMETERS)
    )
    design: AOBDesign = template.aob_design()
    r_c = critical_ratio_from_eigenvalues(design)
    lo, hi = DELTA_STIFFNESS_RANGE
    for ratio in ratios:
        k = ratio * r_c * nominal_stiffness
        if not lo <= k <= hi:
            raise ValueError(
                f"{ratio:g} r_c k_n = {k:.0f} N/m is outside the DELTA's range [{lo:g}, {hi:g}] N/m "
                f"(r_c = {r_c:.3f} at k_n = {nominal_stiffness:g} N/m): choose another nominal stiffness"
            )
    runs = []
    for ratio in ratios:
        k = ratio * r_c * nominal_stiffness
        rig = replace(template, stiffness=k)
        start = time.perf_counter()
        trace = rig.run(lambda t: 10.0 if t < 0.2 else 12.0, duration)
        wall = time.perf_counter() - start
        error = trace.contact - trace.desired
        finite = bool(np.all(np.isfinite(error)))

        def rms(a: float, b: float, error: np.ndarray = error, t: np.ndarray = trace.t) -> float:
            window = (t >= a) & (t < b)
            x = error[window]
            return float(np.sqrt(np.mean((x - x.mean()) ** 2)))

        early, late = (rms(0.5, 1.0), rms(duration - 0.5, duration)) if finite else (np.inf, np.inf)
        lost = bool(not finite or np.any(trace.contact[trace.t >= 0.2] <= 0.0))
        if lost or (late > 2.0 and late > 3.0 * early):
            verdict = "unstable"
        elif late < 1.0:
            verdict = "stable"
        else:
            verdict = "undecided"
        runs.append(
            {
                "ratio_to_critical": ratio,
                "stiffness_ratio": ratio * r_c,
                "stiffness": k,
                "verdict": verdict,
                "contact_lost": lost,
                "rms_error_0.5_1.0_s": early,
                "rms_error_last_0.5_s": late,
                "max_force_N": float(np.nanmax(trace.contact)),
                "min_force_after_step_N": float(np.nanmin(trace.contact[trace.t >= 0.2])),
                "wall_time_s": wall,
            }
        )
    expected = ["stable" if r < 1.0 else "unstable" for r in ratios]
    return _json(
        {
            "nominal_stiffness": nominal_stiffness,
            "design": {
                "dead_time": design.dead_time,
                "damping": design.damping,
                "time_constant": design.design_time_constant,
                "process_noise": AOB_PARAMETERS["process_noise"],
                "measurement_noise": design.measurement_noise,
                "initial_covariance": AOB_PARAMETERS["initial_covariance"],
            },
            "loop": {f.name: getattr(config, f.name) for f in fields(LoopConfig)},
            "critical_ratio": r_c,
            "critical_stiffness": r_c * nominal_stiffness,
            "simulated_loop_critical_ratio": {
                "contact": simulated_critical_ratio(design, config, "contact"),
                "jr3": simulated_critical_ratio(design, config, "jr3"),
            },
            "runs": runs,
            "agrees": [r["verdict"] for r in runs] == expected,
        }
    )
