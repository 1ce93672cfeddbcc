"""Experiment: haptic teleoperation of the PUMA560 through a virtual spring (Park 2006, Ch. 3.4).

The operator (:class:`wbc.teleop.ScriptedOperator`) moves a light master
(:class:`wbc.teleop.MasterDevice`, 10 kHz) over free space, a sponge (300 N/m), a book
(6,000 N/m) and a table (50,000 N/m), pressing each with the same force. A virtual spring joins
master and slave in each translational direction (Figs. 3.2, 3.5), positions scaled by
s_p = 2 and forces by s_f = 0.1:

* the slave's desired force f_d = k_vir (s_p x_m − x_s), with the master's position as it arrives
  over the channel (3.32), is tracked by force control in x, y and z — one law per direction on the
  probe tip (:class:`tasks.contact_space.ContactSpaceForceTask`, three orthogonal "contacts" at
  the tip), the tip's orientation held by motion control on the same level (3.6)–(3.7); on the
  mobile PUMA the base follows a lateral sine in the null space (3.8)–(3.15);
* the master's motors apply −s_f k_vir (s_p x_m − x_s) with the slave's position as it arrives
  (3.31): the desired force, not the measured one, is fed back.

With ``adapt`` each direction's stiffness is estimated online (:mod:`tasks.stiffness_estimator`,
(3.18)–(3.22)), its AOB redesigned for the estimate every period (:meth:`AOBController.redesign`)
and its virtual spring set by (3.29); without, the AOB keeps its nominal design (Fig. 3.3) and
k_vir its value for that stiffness. ``controller="pid"`` is the fixed-gain PI + damping law
(Fig. 3.11). The channel delays each way by ``delay`` (default 26 ms, the thesis's wireless link).

The slave loop is that of :mod:`wbc.experiments.puma_force`: 500 Hz, 1 ms MuJoCo steps, 5 ms
command dead time and 1 ms sensor lag (T_d = 6 ms), the JR3 wrist sensor (0.77 N noise,
compensated for the tool's weight, not its inertia), the velocity damping of (2.19), joint
friction on; AOB bandwidth 20 rad/s, Q = P₀ = 1e-3 and R = 5 N² (the thesis gives no Q or R for
Ch. 3: with the sensor's own 0.6 N² the Kalman estimate follows the measurement so closely that
(3.20) raised k̂_s only to 3,800 N/m on the table, which chattered, 12 N RMS). The PI law's
default design stiffness is ``PID_DESIGN_STIFFNESS``.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import robots  # noqa: E402
from robots import Robot  # noqa: E402
from tasks.aob import AOBController, AOBDesign  # noqa: E402
from tasks.contact import Contact, surface_rotation  # noqa: E402
from tasks.contact_space import ContactSpace, ContactSpaceForceTask, LinkContacts  # noqa: E402
from tasks.force import DampedForceLaw  # noqa: E402
from tasks.motion import FrameTask, PostureTask  # noqa: E402
from tasks.pid_force import PIDForceController, PIDForceDesign  # noqa: E402
from tasks.stack import Stack  # noqa: E402
from tasks.stiffness_estimator import StiffnessEstimator, virtual_spring_stiffness  # noqa: E402
from wbc.analysis.sensitivity import save_figure_atomic  # noqa: E402
from wbc.analysis.telepresence import delay_damping, felt_compliance, slave_force_response  # noqa: E402
from wbc.controller import Controller  # noqa: E402
from wbc.experiments.force_steps import _json  # noqa: E402
from wbc.experiments.puma_force import ForceLoopTiming, tool_mass  # noqa: E402
from wbc.sim import SceneObject, SensorNoise, Simulation  # noqa: E402
from wbc.sim.scenes import block, book, sponge  # noqa: E402
from wbc.sim.scenes import BOOK_STIFFNESS, SPONGE_STIFFNESS, TABLE_STIFFNESS  # noqa: E402
from wbc.teleop import DelayLine, MasterDevice, Press, ScriptedOperator, Travel  # noqa: E402

__all__ = ["AXES", "OBJECTS", "TeleopConfig", "TeleopRig", "TeleopTrace", "felt_damping", "regions", "run"]

AXES = ("x", "y", "z")
"""The teleoperated directions (world); the objects are pressed along −z."""

NORMALS = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]), "z": np.array([0.0, 0.0, -1.0])}
"""Each direction's "contact" normal: the direction in which a positive force pushes (z: down)."""

OBJECTS = {"sponge": SPONGE_STIFFNESS, "book": BOOK_STIFFNESS, "table": TABLE_STIFFNESS}
"""The objects pressed, in order, and their stiffness (N/m) (Ch. 3.4.1)."""

LAYOUT = {"sponge": (0.0, 0.04), "book": (0.15, 0.05), "table": (0.30, 0.09)}
"""Each object's (y offset, depth of its top below the tip's start) in m."""

SCRIPT_LIMIT_S = 120.0
"""Longest run (s) waiting for the operator's script to end; the result says if it did not."""

SETTLE_BAND = 0.2
"""The stiffness estimate has settled once it stays within ±20 % of its value at the end of the press."""


@dataclass(frozen=True)
class TeleopConfig(ForceLoopTiming):
    """Parameters of the experiment (see the module docstring); SI units; the loop's timing is
    :class:`~wbc.experiments.puma_force.ForceLoopTiming`'s.

    ``nominal_stiffness``: the AOB's (and the PI's) design stiffness, N/m, the start of the
    estimate with ``adapt`` and the fixed design without. ``force``: what the operator presses
    each object with (N); ``impact_speed``: the tip's speed when it meets them (m/s).
    ``measurement_noise`` and ``process_noise``: the AOB's R (N²) and Q (see the module
    docstring); ``stiffness_filter_hz``: the estimate's low-pass cut-off; ``operator``: keyword
    arguments of :class:`wbc.teleop.ScriptedOperator` (its hand's ``stiffness``, ``damping``).
    """

    base: str = "fixed"
    controller: str = "aob"
    adapt: bool = True
    delay: float = 0.026
    nominal_stiffness: float = 100.0
    position_scale: float = 2.0
    force_scale: float = 0.1
    force: float = 10.0
    impact_speed: float = 0.05
    travel_speed: float = 0.1
    hold: float = 1.5
    master_rate: float = 10_000.0
    base_amplitude: float = 0.20
    base_period: float = 12.0
    velocity_damping: float = 60.0
    bandwidth: float = 20.0
    force_noise_std: float = 0.77
    measurement_noise: float = 5.0
    process_noise: float = 1e-3
    stiffness_filter_hz: float = 10.0
    motion_kp: float = 900.0
    motion_kd: float = 60.0
    base_kp: float = 100.0
    base_kd: float = 20.0
    operator: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.base not in ("fixed", "mobile"):
            raise ValueError(f"base = {self.base!r} is invalid: use 'fixed' or 'mobile'")
        if self.controller not in ("aob", "pid"):
            raise ValueError(f"controller = {self.controller!r} is invalid: use 'aob' or 'pid'")
        self.check_backend()
        self.check_numbers(positive=("nominal_stiffness", "position_scale", "force_scale", "force", "impact_speed", "master_rate"))


@functools.lru_cache(maxsize=2)
def slave(base: str) -> tuple[Robot, np.ndarray]:
    """The PUMA560 with the probe (on the XR4000 base if ``base == "mobile"``) at ``probe_above``."""
    robot = robots.load("mobile_puma560" if base == "mobile" else "puma560", tool="probe")
    return robot, robot.configuration("probe_above")


@dataclass
class TeleopTrace:
    """One sample per slave period. Forces along z (N, pressing positive): ``desired`` (the slave's
    f_d), ``measured`` (the JR3), ``estimated`` (the law's estimate; NaN for the PI), ``contact``
    (the simulated contact force), ``haptic`` (the master's feedback divided by s_f); ``stiffness``
    (k̂_s of each direction, N/m) and ``k_vir`` (N/m); ``slave``, ``master`` (3, tip offset and
    s_p × master position as the slave receives it, m), ``master_velocity`` (s_p × the master's
    velocity, m/s); ``segment`` and ``phase`` (the script's segment and, in a press, ``descend``,
    ``hold`` or ``lift``); ``base_y`` (the base's lateral offset, m); ``warnings``;
    ``redesign_ms`` (the three AOB redesigns of each period, ms); ``master_saturated_steps``;
    ``script_finished`` (the operator got through the script)."""

    t: np.ndarray
    desired: np.ndarray
    measured: np.ndarray
    estimated: np.ndarray
    contact: np.ndarray
    haptic: np.ndarray
    stiffness: np.ndarray
    k_vir: np.ndarray
    slave: np.ndarray
    master: np.ndarray
    master_velocity: np.ndarray
    segment: list[str]
    phase: list[str]
    base_y: np.ndarray
    warnings: int = 0
    redesign_ms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    master_saturated_steps: int = 0
    script_finished: bool = False


class TeleopRig:
    """The master, the operator, the channel and the slave (see the module docstring)."""

    def __init__(self, config: TeleopConfig | None = None):
        self.config = cfg = config or TeleopConfig()
        self.robot, self.q0 = slave(cfg.base)
        self.robot.update(self.q0, np.zeros(self.robot.nv))
        self.start = self.robot.frame_placement("probe_tip").translation.copy()
        self.contacts = {
            axis: Contact("probe_tip", "point", stiffness=cfg.nominal_stiffness, surface=surface_rotation(-NORMALS[axis]), name=axis)
            for axis in AXES
        }

    # ---- the pieces -----------------------------------------------------------------------------

    def script(self) -> list[Travel | Press]:
        """Free space → sponge → free → book → free → table → free (slave offsets from the start)."""
        cfg, out = self.config, []
        for name in OBJECTS:
            y, _ = LAYOUT[name]
            out.append(Travel((0.0, y, 0.0), cfg.travel_speed))
            out.append(Press(name, cfg.force, cfg.impact_speed, cfg.hold))
        out.append(Travel((0.0, LAYOUT["table"][0], 0.0), cfg.travel_speed))
        return out

    def scene(self) -> tuple[SceneObject, ...]:
        """The table under the tip's start, the sponge and the book on it."""
        x0, y0, z0 = self.start
        table_top = z0 - LAYOUT["table"][1]
        objects = [
            block("table", (x0 + 0.05, y0 + 0.15), table_top, (0.2, 0.35, 0.02), TABLE_STIFFNESS, 100.0, (0.55, 0.4, 0.25, 1))
        ]
        for name, make in (("sponge", sponge), ("book", book)):
            y, depth = LAYOUT[name]
            objects.append(make((x0, y0 + y), z0 - depth))
        return tuple(objects)

    def aob_design(self, stiffness: float) -> AOBDesign:
        """The AOB of one direction designed for ``stiffness`` (N/m): the loop's h, T_d and k_d."""
        cfg = self.config
        return AOBDesign(
            stiffness=stiffness,
            sample_time=cfg.sample_time,
            dead_time=cfg.dead_time,
            damping=cfg.velocity_damping,
            bandwidth=cfg.bandwidth,
            process_noise=cfg.process_noise,
            measurement_noise=cfg.measurement_noise,
            initial_covariance=1e-3,
        )

    def laws(self) -> dict[str, DampedForceLaw]:
        """One damped force law per direction, at the nominal design."""
        cfg = self.config
        if cfg.controller == "aob":
            return {a: DampedForceLaw(AOBController(self.aob_design(cfg.nominal_stiffness)), cfg.velocity_damping) for a in AXES}
        design = PIDForceDesign(
            stiffness=cfg.nominal_stiffness, sample_time=cfg.sample_time, plant_damping=cfg.velocity_damping, bandwidth=cfg.bandwidth
        )
        return {a: DampedForceLaw(PIDForceController(design), cfg.velocity_damping) for a in AXES}

    def stack(self) -> tuple[Stack, ContactSpaceForceTask, PostureTask | None]:
        """Force in x, y, z and the tip's orientation on one level; the mobile base's posture below."""
        cfg = self.config
        space = ContactSpace([LinkContacts("probe_tip", tuple(self.contacts[a] for a in AXES))])
        force = ContactSpaceForceTask(space, self.laws(), name="teleop-force")
        orientation = FrameTask("probe_tip", axes=("rx", "ry", "rz"), kp=cfg.motion_kp, kd=cfg.motion_kd, name="tip-orientation")
        orientation.target = self.robot.frame_placement("probe_tip").copy()
        if cfg.base == "fixed":
            return Stack(force + orientation, contacts=list(self.contacts.values())), force, None
        joints = ("base_x", "base_y", "base_yaw")
        base = PostureTask(joints=joints, kp=cfg.base_kp, kd=cfg.base_kd, name="base")
        base.target = np.array([self.q0[self.robot.actuated_joints.index(j)] for j in joints])
        return Stack((force + orientation) / base, contacts=list(self.contacts.values())), force, base

    # ---- the run --------------------------------------------------------------------------------

    def run(self, duration: float | None = None, progress: Callable[[str], None] | None = None) -> TeleopTrace:
        """Simulate until the script ends (+0.5 s; at most ``SCRIPT_LIMIT_S``) or ``duration`` s."""
        if duration is not None and not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration = {duration!r} s is invalid: must be finite and > 0")
        cfg, robot = self.config, self.robot
        s_p, s_f = cfg.position_scale, cfg.force_scale
        stack, force, base = self.stack()
        controller = Controller(robot, stack, backend=cfg.backend, joint_damping=True)
        objects = self.scene()
        sim = Simulation(
            robot, objects, q0=self.q0, timestep=cfg.timestep, control_period=cfg.sample_time,
            dead_time=cfg.sim_dead_time, sensor_noise=SensorNoise(cfg.force_noise_std, 0.01 * cfg.force_noise_std), seed=cfg.seed,
        )
        robot.update(self.q0, np.zeros(robot.nv))
        sim.reset(self.q0, tau=robot.g.copy())
        weight = tool_mass() * np.asarray(sim.model.opt.gravity, dtype=float)  # the probe's, on either slave
        master = MasterDevice()
        operator = ScriptedOperator(self.script(), s_p, s_f, **cfg.operator)
        to_slave = DelayLine(cfg.delay, np.zeros(3))
        to_master = DelayLine(cfg.delay, (np.zeros(3), np.full(3, virtual_spring_stiffness(cfg.nominal_stiffness))))
        estimators = {a: StiffnessEstimator(cfg.sample_time, filter_hz=cfg.stiffness_filter_hz, initial=cfg.nominal_stiffness) for a in AXES}
        k_hat = dict.fromkeys(AXES, cfg.nominal_stiffness)
        k_vir = np.full(3, virtual_spring_stiffness(cfg.nominal_stiffness))
        substeps = max(round(cfg.sample_time * cfg.master_rate), 1)
        dt_master = cfg.sample_time / substeps
        joints = ("base_x", "base_y", "base_yaw")
        base_index = [robot.actuated_joints.index(j) for j in joints] if base is not None else []
        limit = duration if duration is not None else SCRIPT_LIMIT_S
        log: dict[str, list] = {k: [] for k in ("t", "fd", "fm", "fe", "fc", "fh", "k", "kv", "xs", "xm", "vm", "seg", "phase", "by", "ms")}
        warnings, report, after_script = 0, 1.0, None
        felt = np.zeros(3)
        while sim.t < limit - 1e-9:
            t = sim.t
            q, v = sim.state()
            robot.update(q, v)
            # the master side: 10 kHz, the slave's position and spring as they arrive
            xs_at_master, kvir_at_master = to_master.receive(t)
            for _ in range(substeps):
                feedback = -s_f * kvir_at_master * (s_p * master.position - xs_at_master)
                hand = operator.force(dt_master, master.position, master.velocity, felt)
                felt = master.step(dt_master, hand, feedback)
            to_slave.send(t, master.position.copy())
            # the slave side
            x_s = robot.frame_placement("probe_tip").translation - self.start
            x_m = s_p * to_slave.receive(t)
            f_desired = k_vir * (x_m - x_s)
            f_site, _ = sim.force_torque()
            on_env = robot.frame_placement("ft_sensor").rotation @ f_site + weight
            sensed = {}
            for a in AXES:
                sensed[a] = np.array([0.0, 0.0, -float(NORMALS[a] @ on_env)])
                force.desired[a] = float(NORMALS[a] @ f_desired)
            if base is not None:
                offset, rate = self._base_reference(t)
                base.target[1] = self.q0[base_index[1]] + offset
                base.velocity = np.array([0.0, rate, 0.0])
            command = controller.tick(q, v, t, sensed=sensed)
            warnings += bool(command.warning)
            started = time.perf_counter()
            for i, a in enumerate(AXES):
                out = force.outputs[a].law
                estimate = getattr(out, "force", float("nan"))
                if cfg.adapt and cfg.controller == "aob":
                    k_hat[a] = estimators[a].update(force.desired[a], force.measured[a], estimate)
                    force.laws[a].law.redesign(self.aob_design(k_hat[a]))
                    k_vir[i] = virtual_spring_stiffness(k_hat[a])
            redesign = time.perf_counter() - started
            to_master.send(t, (x_s.copy(), k_vir.copy()))
            points = [c for c in sim.contacts() if c.other in OBJECTS and c.body == "probe"]
            log["t"].append(t)
            log["fd"].append(force.desired["z"])
            log["fm"].append(force.measured["z"])
            log["fe"].append(getattr(force.outputs["z"].law, "force", float("nan")))
            log["fc"].append(sum(c.force_contact[0] for c in points))
            log["fh"].append(float(felt[2]) / s_f)
            log["k"].append([k_hat[a] for a in AXES])
            log["kv"].append(k_vir.copy())
            log["xs"].append(x_s.copy())
            log["xm"].append(x_m.copy())
            log["vm"].append(s_p * master.velocity.copy())
            log["seg"].append(operator.segment)
            log["phase"].append(operator.phase if not operator.done else "done")
            log["by"].append(q[base_index[1]] - self.q0[base_index[1]] if base is not None else 0.0)
            log["ms"].append(1e3 * redesign)
            sim.step(command.tau)
            if operator.done and after_script is None:
                after_script = sim.t
            if duration is None and after_script is not None and sim.t >= after_script + 0.5:
                break
            if progress is not None and sim.t >= report - 1e-9:
                progress(f"teleop ({cfg.base}, {cfg.controller}{', adapting' if cfg.adapt else ''}): t = {sim.t:4.1f} s, {operator.segment}")
                report += 1.0
        arrays = {k: np.array(v) for k, v in log.items() if k not in ("seg", "phase")}
        return TeleopTrace(
            arrays["t"], arrays["fd"], arrays["fm"], arrays["fe"], arrays["fc"], arrays["fh"], arrays["k"], arrays["kv"],
            arrays["xs"], arrays["xm"], arrays["vm"], log["seg"], log["phase"], arrays["by"], warnings, arrays["ms"],
            master.saturated_steps, operator.done,
        )

    def _base_reference(self, t: float) -> tuple[float, float]:
        cfg = self.config
        w = 2 * np.pi / cfg.base_period
        return cfg.base_amplitude * np.sin(w * t), cfg.base_amplitude * w * np.cos(w * t)


# ---- metrics -------------------------------------------------------------------------------------


def _rms(x: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean(np.square(x)))) if np.size(x) else None


def regions(trace: TeleopTrace) -> list[dict]:
    """The run cut into free-space and contact regions, in order, each measured (see :func:`run`)."""
    t, seg, phase = trace.t, np.array(trace.segment), np.array(trace.phase)
    touching = trace.contact > 0.0
    error = np.linalg.norm(trace.master - trace.slave, axis=1)
    out, start = [], 0
    bounds = []
    for name in OBJECTS:
        press = np.flatnonzero((seg == name) & (trace.contact > 0.5))
        if press.size == 0:
            bounds.append((name, None, None))
            continue
        impact = int(press[0])
        last = int(np.flatnonzero((seg == name) & touching)[-1])
        bounds.append((name, impact, last))
    for name, impact, last in bounds:
        if impact is None:
            out.append({"name": name, "stiffness_N_m": OBJECTS[name], "reached": False, "stable": None})
            continue
        out += _free_region(trace, slice(start, impact), error)
        window = slice(impact, last + 1)
        hold = np.flatnonzero(phase[window] == "hold") + impact
        end = int(hold[-1]) if hold.size else last
        k = trace.stiffness[:, 2]
        settled = k[end]
        outside = np.flatnonzero(np.abs(k[impact : end + 1] - settled) > SETTLE_BAND * settled)
        settle = float(t[impact + outside[-1] + 1] - t[impact]) if outside.size else 0.0
        loaded = slice(min(impact + round(0.1 / (t[1] - t[0])), end), end + 1)
        separated = int(np.sum(~touching[loaded]))
        wobble = float(np.std(trace.contact[hold] - trace.desired[hold])) if hold.size else None
        out.append(
            {
                "name": name,
                "stiffness_N_m": OBJECTS[name],
                "reached": True,
                "impact_s": float(t[impact]),
                "impact_speed_m_s": float(abs(trace.master_velocity[impact, 2])),
                "force_rms_N": _rms(trace.measured[window] - trace.desired[window]),
                "estimate_rms_N": _rms(trace.estimated[window] - trace.desired[window]),
                "contact_rms_N": _rms(trace.contact[window] - trace.desired[window]),
                "hold_force_N": float(np.mean(trace.contact[hold])) if hold.size else None,
                "stiffness_estimate_N_m": float(settled),
                "stiffness_settle_s": settle,
                "separated_ticks": separated,
                "oscillation_N": wobble,
                "stable": bool(separated == 0 and (wobble is None or wobble < OSCILLATION_N)),
            }
        )
        start = last + 1
    out += _free_region(trace, slice(start, t.size), error)
    return out


def _free_region(trace: TeleopTrace, window: slice, error: np.ndarray) -> list[dict]:
    """The free-space region over ``window`` (none if the window is empty)."""
    if error[window].size == 0:
        return []
    worst = float(np.max(error[window]))
    return [{
        "name": "free",
        "stiffness_N_m": 0.0,
        "start_s": float(trace.t[window][0]),
        "force_rms_N": _rms(trace.measured[window] - trace.desired[window]),
        "position_rms_m": _rms(error[window]),
        "position_error_max_m": worst,
        "haptic_rms_N": _rms(trace.haptic[window]),
        "stable": bool(worst < FREE_ERROR_M),
    }]


def felt_damping(trace: TeleopTrace, force_scale: float) -> float | None:
    """The damping the operator feels in free space (N·s/m, master side): the least-squares slope
    of the vertical haptic force against the master's vertical velocity, where nothing is touched
    and the master moves."""
    free = (trace.contact <= 0.0) & (np.abs(trace.master_velocity[:, 2]) > 0.01)
    if free.sum() < 10:
        return None
    v = trace.master_velocity[free, 2]
    haptic = trace.haptic[free] * force_scale  # the master-side force
    return float(-(haptic @ v) / (v @ v))


PID_DESIGN_STIFFNESS = 3000.0
"""The PI law's design stiffness by default (N/m), as the thesis tuned its PID (Fig. 3.11): "the
bandwidth maximized ensuring stability at hard contact" — of designs for 300, 1,000, 3,000 and
50,000 N/m, the softest that stays on the table (1,000: it shakes there; 50,000: too sluggish to
follow the master down to the sponge)."""

OSCILLATION_N = 2.0
"""A contact region is unstable if its force wobbles around the desired one by more (std, N) while held."""

FREE_ERROR_M = 0.02
"""A free-space region is unstable if the slave strays farther than this from the master (m)."""


def run(
    delay: float = 0.026,
    base: str = "fixed",
    controller: str = "aob",
    adapt: bool = True,
    plot_path: str | None = None,
    progress: Callable[[str], None] | None = None,
    duration: float | None = None,
    **overrides: Any,
) -> dict:
    """One teleoperation run of Ch. 3.4 and its measurements.

    Args:
        delay: one-way delay of the channel (s).
        base: ``"fixed"`` or ``"mobile"`` (the base following its lateral sine).
        controller: ``"aob"`` or ``"pid"``.
        adapt: estimate the stiffness online (AOB only).
        plot_path: if given, the figure (written atomically).
        progress: receives a line per simulated second.
        duration: simulated time (s); default: until the operator's script ends, + 0.5 s.
        **overrides: :class:`TeleopConfig` fields (``nominal_stiffness``, ``force``, ...); the PI
            law's ``nominal_stiffness`` defaults to ``PID_DESIGN_STIFFNESS``.

    Returns:
        A JSON-safe dict: ``stable`` (every region), ``regions`` (free-space and contact, in order:
        ``name``, ``stiffness_N_m``, ``force_rms_N`` — the measured force against the desired —,
        for contacts also ``estimate_rms_N``, ``contact_rms_N``, ``hold_force_N``,
        ``stiffness_estimate_N_m`` and ``stiffness_settle_s`` (after the impact, until k̂_s stays
        within 20 % of its value at the end of the hold), ``impact_speed_m_s``,
        ``separated_ticks``, ``oscillation_N``; for free space ``position_rms_m``,
        ``haptic_rms_N``), ``position_rms_m`` (free space, |s_p x_m − x_s|), ``delay_s``,
        ``felt_damping_N_s_m`` against ``predicted_delay_damping_N_s_m`` (3.35), ``redesign_ms``,
        ``base_motion_m``, the parameters and the wall time.
    """
    unknown = sorted(set(overrides) - {f.name for f in fields(TeleopConfig)})
    if unknown:
        raise ValueError(f"unknown overrides {unknown}; allowed: {sorted(f.name for f in fields(TeleopConfig))}")
    if adapt and controller == "pid":
        raise ValueError("adapt is for the AOB: the PI law has fixed gains (use adapt=False with controller='pid')")
    if controller == "pid":
        overrides.setdefault("nominal_stiffness", PID_DESIGN_STIFFNESS)
    config = TeleopConfig(base=base, controller=controller, adapt=adapt, delay=delay, **overrides)
    started = time.perf_counter()
    rig = TeleopRig(config)
    trace = rig.run(duration, progress=progress)
    parts = regions(trace)
    free = [r for r in parts if r["name"] == "free"]
    free_mask = trace.contact <= 0.0
    k_vir_free = float(np.median(trace.k_vir[free_mask, 2])) if free_mask.any() else None
    result = {
        "stable": bool(all(r["stable"] is not False for r in parts) and trace.warnings == 0),
        "regions": parts,
        "position_rms_m": _rms(np.linalg.norm(trace.master - trace.slave, axis=1)[free_mask]),
        "delay_s": delay,
        "base": base,
        "controller": controller,
        "adapt": adapt,
        "nominal_stiffness_N_m": config.nominal_stiffness,
        "felt_damping_N_s_m": felt_damping(trace, config.force_scale),
        "predicted_delay_damping_N_s_m": None if k_vir_free is None else delay_damping(delay, k_vir_free, config.position_scale, config.force_scale),
        "k_vir_free_N_m": k_vir_free,
        "redesign_ms": {"median": float(np.median(trace.redesign_ms)), "p99": float(np.percentile(trace.redesign_ms, 99))},
        "base_motion_m": float(np.ptp(trace.base_y)),
        "master_saturated_steps": trace.master_saturated_steps,
        "script_finished": trace.script_finished,
        "warnings": trace.warnings,
        "duration_s": round(trace.t.size * config.sample_time, 9),
        "parameters": {f.name: getattr(config, f.name) for f in fields(TeleopConfig)},
        "wall_time_s": time.perf_counter() - started,
    }
    if free:
        result["free_regions_stable"] = all(r["stable"] for r in free)
    if plot_path is not None:
        _plot(plot_path, rig, trace, result)
    return _json(result)


def _plot(path: str, rig: TeleopRig, trace: TeleopTrace, result: dict) -> None:
    """Figs. 3.12–3.17 from the run, and the felt compliance of (3.27)/(3.33) per object."""
    cfg = rig.config
    fig, axes = plt.subplots(5, 1, figsize=(10.0, 13.0))
    ax = axes[0]
    ax.plot(trace.t, trace.measured, color="0.7", lw=0.4, label="measured (JR3)")
    ax.plot(trace.t, trace.estimated, lw=0.9, label="estimated (AOB)")
    ax.plot(trace.t, trace.desired, "k--", lw=0.8, label="desired (virtual spring)")
    ax.set_ylabel("force z [N]")
    for r in result["regions"]:
        if r["name"] != "free" and r.get("reached"):
            ax.annotate(r["name"], (r["impact_s"], 12.0), fontsize=8)
    ax.legend(fontsize=7, ncol=3)
    ax = axes[1]
    ax.plot(trace.t, trace.haptic, lw=0.9, label="haptic / s_f")
    ax.plot(trace.t, trace.desired, "k--", lw=0.8, label="desired")
    ax.plot(trace.t, trace.measured, color="0.7", lw=0.4, label="measured")
    ax.set_ylabel("force z [N]")
    ax.legend(fontsize=7, ncol=3)
    ax = axes[2]
    ax.semilogy(trace.t, trace.stiffness[:, 2], lw=0.9, label="k̂_s (z)")
    ax.semilogy(trace.t, trace.k_vir[:, 2], lw=0.9, label="k_vir (z)")
    ax.set_ylabel("stiffness [N/m]")
    ax.legend(fontsize=7)
    ax = axes[3]
    ax.plot(trace.t, trace.slave[:, 2], lw=0.9, label="slave z")
    ax.plot(trace.t, trace.master[:, 2], "--", lw=0.9, label="s_p × master z (as received)")
    ax.plot(trace.t, trace.slave[:, 1], lw=0.9, label="slave y")
    if cfg.base == "mobile":
        ax.plot(trace.t, trace.base_y, lw=0.9, label="base y")
    ax.set_ylabel("position [m]")
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=7, ncol=2)
    for a in axes[:4]:
        a.grid(True, alpha=0.4)
    ax = axes[4]
    omega = np.logspace(-1, 2.5, 200)
    for name, k in OBJECTS.items():
        estimate = next((r["stiffness_estimate_N_m"] for r in result["regions"] if r["name"] == name and r.get("reached")), k)
        design = rig.aob_design(estimate)
        k_vir = virtual_spring_stiffness(estimate)
        g = slave_force_response(design, omega)
        for delay, style in ((0.0, "-"), (cfg.delay, "--")):
            c = felt_compliance(omega, g, k, k_vir, cfg.position_scale, cfg.force_scale, delay=delay)
            ax.loglog(omega, np.abs(c), style, lw=0.9, label=f"{name}, T_d = {1e3 * delay:.0f} ms")
        ax.axhline(1.0 / (cfg.position_scale * cfg.force_scale * k), color="0.6", lw=0.6)
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("|X_m/F_h| [m/N]")
    ax.set_title("felt compliance (3.27)/(3.33); grey: the scaled environment 1/(s_p s_f k_s)", fontsize=8)
    ax.legend(fontsize=6, ncol=3)
    ax.grid(True, which="both", alpha=0.3)
    mode = f"{result['controller']}{' + stiffness adaptation' if result['adapt'] else f' at {cfg.nominal_stiffness:g} N/m'}"
    fig.suptitle(f"Teleoperation (simulated PUMA560, {cfg.base} base, {mode}, one-way delay {1e3 * cfg.delay:.0f} ms)", fontsize=9)
    fig.tight_layout()
    save_figure_atomic(fig, path)
    plt.close(fig)
