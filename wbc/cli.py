"""The ``wbc`` command line: ``wbc --help`` lists the subcommands."""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import math
import sys
from collections.abc import Sequence


def _print(result: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(_strict(result), allow_nan=False))
        return
    print(_render(_strict(result)))


def _cell(value: object) -> str:
    """One value as text: numbers to 4 significant figures, None as "—", nested values compact."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{int(value):,}" if value.is_integer() and abs(value) < 1e9 else f"{value:.4g}"
    if isinstance(value, dict):
        return ", ".join(f"{k} {_cell(v)}" for k, v in value.items()) or "—"
    if isinstance(value, list):
        if any(isinstance(v, dict | list) for v in value):
            return f"[{len(value)} items]"
        shown = ", ".join(_cell(v) for v in value[:LIST_SHOWN])
        return shown + (f", … ({len(value)} values)" if len(value) > LIST_SHOWN else "")
    return str(value)


LIST_SHOWN = 8
"""How many values of a long list a text line shows."""


def _columns(value: object) -> bool:
    """A dict of equal-length lists of scalars (a series): printed as a table, one row per index."""
    if not isinstance(value, dict) or not value:
        return False
    lists = [v for v in value.values() if isinstance(v, list)]
    return (
        len(lists) >= 2
        and len({len(v) for v in lists}) == 1
        and len(lists[0]) > 1
        and all(not isinstance(x, dict | list) for v in lists for x in v)
    )


def _is_records(value: object) -> bool:
    """A non-empty list of dicts, or a dict whose values are all dicts: printed as a table."""
    if isinstance(value, list):
        return bool(value) and all(isinstance(v, dict) for v in value)
    return isinstance(value, dict) and bool(value) and all(isinstance(v, dict) for v in value.values())


def _render(result: dict) -> str:
    """A result as text: ``key  value`` lines, aligned, and a table for each list of records
    (or mapping of names to records), their nested values compact."""
    if _is_records(result) and not any(_is_records(v) for v in result.values()):
        return _render({"": result}).lstrip(":\n")
    width = max((len(str(k)) for k in result), default=0)
    lines, tables = [], []
    for key, value in result.items():
        if _columns(value):
            series = {k: v for k, v in value.items() if isinstance(v, list)}
            constants = {k: v for k, v in value.items() if not isinstance(v, list)}
            title = f"{key}" + (f" ({_cell(constants)})" if constants else "")
            tables.append(f"{title}:\n" + _table(list(series), list(zip(*series.values()))))
        elif _is_records(value):
            rows = list(value.items()) if isinstance(value, dict) else [(None, v) for v in value]
            columns = list(dict.fromkeys(c for _, r in rows for c in r))
            headers = ([""] if isinstance(value, dict) else []) + columns
            body = [([name] if isinstance(value, dict) else []) + [r.get(c) for c in columns] for name, r in rows]
            tables.append(f"{key}:\n" + _table(headers, body))
        else:
            lines.append(f"{str(key).ljust(width)}  {_cell(value)}")
    blocks = (["\n".join(lines)] if lines else []) + tables
    return "\n\n".join(blocks)


def _table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A plain text table, columns aligned, numbers to 4 significant figures, None as "—"."""

    cells = [[_cell(v) for v in row] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) for i, h in enumerate(headers)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(headers, widths)), "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in cells]
    return "\n".join(lines)


def _multicontact_text(result: dict) -> str:
    head = (
        f"multicontact {result['case']} (Figs. {result['figures']}), {result['backend']}, "
        f"{'online R_k' if result['noise_estimation'] else 'fixed R'}: "
        f"stable {'yes' if result['stable'] else 'NO'}, contact lost {'YES' if result['lost_contact'] else 'no'}"
    )
    rows = [
        [c["name"], c["stiffness_N_m"], c["tracking_rms_static_N"], c["tracking_rms_moving_N"], c["settling_s"],
         c["settling_not_reached"], c["cross_coupling_N"], c["cross_coupling_baseline_N"],
         c["noise_variance_N2"]["static"], c["noise_variance_N2"]["moving"], c["lost_contact_ticks"]]
        for c in result["contacts"]
    ]
    headers = ["contact", "k N/m", "rms still N", "rms moving N", f"settle s ({result['settling_band']:.0%})",
               "unsettled", "coupling N", "baseline N", "R still N²", "R moving N²", "lost ticks"]
    motion = result["motion"]
    rms = "—" if motion["tracking_rms"] is None else f"{motion['tracking_rms']:.3g} {motion['unit']}"
    tail = f"motion ({motion['coordinate']}) tracking RMS {rms}; designed settling {result['designed_settling_s']} s"
    return "\n".join([head, _table(headers, rows), tail])


def _teleop_text(result: dict) -> str:
    mode = "stiffness adaptation" if result["adapt"] else f"fixed design at {result['nominal_stiffness_N_m']:g} N/m"
    head = (
        f"teleop: {result['base']} base, {result['controller']} with {mode}, one-way delay {1e3 * result['delay_s']:g} ms: "
        f"stable {'yes' if result['stable'] else 'NO'}"
    )
    rows = [
        [r["name"], r["stiffness_N_m"], r.get("force_rms_N"), r.get("estimate_rms_N"), r.get("hold_force_N"),
         r.get("stiffness_estimate_N_m"), r.get("stiffness_settle_s"), r.get("position_rms_m"), r.get("stable")]
        for r in result["regions"]
    ]
    headers = ["region", "k N/m", "force rms N", "estimate rms N", "held N", "k̂ N/m", "k̂ settle s", "position rms m", "stable"]
    tail = (
        f"free-space tracking RMS {result['position_rms_m']:.3g} m; felt damping {result['felt_damping_N_s_m']:.3g} N·s/m "
        f"(delay's, predicted (3.35): {result['predicted_delay_damping_N_s_m']:.3g}); AOB redesign "
        f"{result['redesign_ms']['median']:.2g} ms median; script finished: {'yes' if result['script_finished'] else 'NO'}"
    )
    return "\n".join([head, _table(headers, rows), tail])


TEXT = {"multicontact": _multicontact_text, "teleop": _teleop_text}
"""Text renderings of results whose dict dump would not read well, by experiment name."""


def _strict(value):
    """``value`` with every non-finite float replaced by None (strict JSON has no NaN)."""
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _bench(args: argparse.Namespace) -> int:
    from wbc import bench

    if args.target == "sim":
        _print(bench.bench_sim(steps=args.steps), args.json)
        return 0
    if args.target == "threads":
        _print(bench.bench_threads(ticks=args.steps), args.json)
        return 0
    if args.target == "lexicographic":
        from wbc.bench_lexicographic import bench_lexicographic

        _print(bench_lexicographic(ticks=args.steps), args.json)
        return 0
    result = bench.bench_controller(ticks=args.steps)
    if args.peers:
        from wbc.bench_peers import peer_report

        result["peers"] = peer_report()
    _print(result, args.json)
    return 0


def _compare(args: argparse.Namespace) -> int:
    from wbc.compare import compare

    reports = compare(args.cases or None)
    if args.json:
        _print({"cases": reports}, True)
        return 0
    for report in reports:
        for i, state in enumerate(report["states"]):
            violated = ", ".join(f"{k} {v:.3g}" for k, v in state["analytic_violation"].items() if v > 0)
            print(f"{report['case']} state {i}: max|Δτ|/|τ| {state['max_dtau_rel']:.1e}  max|Δq̈| {state['max_dqdd']:.1e}")
            for backend, residuals in state["residuals"].items():
                shown = ", ".join(f"{k.split(':')[0]} {v:.1e}" for k, v in residuals.items() if v == v)
                print(f"    {backend:8s} residuals: {shown}")
            active = ", ".join(state["active"]) if state["active"] else "none"
            print(f"    active in the QP: {active}; violated by the closed form: {violated or 'none'}")
        if "placo" in report:
            distances = report["placo"]["placo"]["task_acceleration_distance_to_ours"]
            shown = ", ".join(f"{task} {d:.1e}" for task, d in distances.items())
            print(f"    placo DynamicsSolver (weighted QP), |task acceleration − ours|: {shown}")
    states = [s for r in reports for s in r["states"]]
    same = [s["max_dtau_rel"] for s in states if not s["active"] and s["all_levels_met"]]
    bound = [s for s in states if s["active"]]
    print(
        f"{len(reports)} cases, {len(states)} states: where every level is met and no inequality is active ({len(same)}) "
        f"the back-ends agree to max|Δτ|/|τ| {max(same, default=0.0):.1e}; where one is active ({len(bound)}) the "
        f"closed form breaks a bound in {sum(any(v > 0 for v in s['analytic_violation'].values()) for s in bound)} of them"
    )
    return 0


def _demo(args: argparse.Namespace) -> int:
    from wbc import demo

    def progress(message: str) -> None:
        print(message, file=sys.stderr, flush=True)

    if args.find_limit:
        if args.name != "stand":
            raise ValueError("--find-limit searches the standing demo's push limit: use it with 'wbc demo stand'")
        directions = [args.push_direction] if args.push_direction else sorted(demo.DIRECTIONS)
        limits = {
            d: demo.find_push_limit(d, args.backend, args.push_duration, progress=progress, robot=args.robot, srdf=args.srdf)
            for d in directions
        }
        result = {
            "demo": "stand", "robot": args.robot, "backend": args.backend, "push_duration_s": args.push_duration, "push_limit_N": limits,
            "search_N": {"high": demo.PUSH_SEARCH_HIGH, "resolution": demo.PUSH_SEARCH_RESOLUTION},
            "warnings": [f"{d}: stood at the search's ceiling, {limit:g} N: the limit is higher" for d, limit in limits.items()
                         if limit >= demo.PUSH_SEARCH_HIGH],
        }
        _print(result, args.json)
        return 0
    result = demo.demo(
        args.name, args.backend, args.duration, args.push or 0.0, args.push_time, args.push_duration,
        args.push_direction or "x", args.abrupt, args.html, args.live, progress=progress, force_law=args.force_law,
        robot=args.robot, srdf=args.srdf, rungs=args.rungs,
    )
    _print(result, args.json)
    return 1 if result["fell"] else 0


EXPERIMENT_CASES = {
    "force-steps": ("known", ["known", "various", "unknown", "rigid"]),
    "multicontact": ("ee2", ["ee2", "links3-static", "links3-moving"]),
}


def _experiment(args: argparse.Namespace) -> int:
    if args.case is not None and args.name not in EXPERIMENT_CASES:
        raise ValueError(f"--case is for {sorted(EXPERIMENT_CASES)}, not {args.name}")
    if args.name in EXPERIMENT_CASES:
        default, cases = EXPERIMENT_CASES[args.name]
        case = default if args.case is None else args.case
        if case not in cases:
            raise ValueError(f"--case {case!r} is not a case of {args.name}: use one of {cases}")
    if args.name == "margins":
        from wbc.experiments import margins

        result = margins.run(plot_path=args.plot)
    elif args.name == "force-steps":
        from wbc.experiments import force_steps

        result = force_steps.run(
            case, controller=args.controller, plot_path=args.plot, quick=args.quick,
            progress=lambda message: print(message, file=sys.stderr, flush=True),
        )
    elif args.name == "teleop":
        from wbc.experiments import teleop

        law = "aob" if args.controller == "both" else args.controller
        overrides = {"backend": args.backend}
        if args.nominal_stiffness is not None:
            overrides["nominal_stiffness"] = args.nominal_stiffness
        result = teleop.run(
            delay=args.delay,
            base=args.base,
            controller=law,
            adapt=(law == "aob") if args.adapt is None else args.adapt,
            plot_path=args.plot,
            progress=lambda message: print(message, file=sys.stderr, flush=True),
            duration=args.duration,
            **overrides,
        )
    else:
        from wbc.experiments import multicontact

        result = multicontact.run(
            case,
            noise_estimation=not args.no_noise_estimation,
            backend=args.backend,
            plot_path=args.plot,
            progress=lambda message: print(message, file=sys.stderr, flush=True),
            duration=args.duration,
        )
    if args.name in TEXT and not args.json:
        print(TEXT[args.name](result))
        return 0
    _print(result, args.json)
    return 0


def _robots(args: argparse.Namespace) -> int:
    import robots

    result = {}
    for name in sorted(robots.ROBOTS) + sorted(robots.EXAMPLE_ROBOTS):
        try:
            r = robots.load(name)
        except KeyError as missing:  # example-robot-data not installed
            result[name] = {"available": False, "why": str(missing).strip("'\"")}
            continue
        result[name] = {
            "available": True,
            "floating_base": r.floating,
            "actuated_joints": r.k,
            "mass_kg": round(r.mass, 3),
            "configurations": r.configuration_names,
            "soles": {side: sole.frame for side, sole in r.frames.soles.items()} if r.frames else None,
        }
    _print(result, args.json)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``wbc`` command."""
    parser = argparse.ArgumentParser(
        prog="wbc", description="Whole-body control of robots in contact (J. Park, 2006)."
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {importlib.metadata.version('wbc')}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    bench = sub.add_parser("bench", help="time the hot paths: the controller tick per phase, or a simulation step")
    bench.add_argument(
        "target",
        nargs="?",
        choices=["controller", "sim", "threads", "lexicographic"],
        default="controller",
        help="what to time (threads: default threading on a loaded machine vs one thread; lexicographic: our "
        "cascade vs DAQP's whole hierarchy in one call)",
    )
    bench.add_argument("--steps", type=int, default=300, help="number of timed ticks or steps (default 300)")
    bench.add_argument("--peers", action="store_true", help="controller: also time TSID and placo (bench extra)")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.set_defaults(run=_bench)

    compare_cmd = sub.add_parser("compare", help="analytic vs HQP back-ends on the same stacks and states")
    compare_cmd.add_argument("cases", nargs="*", help="case names (default: all)")
    compare_cmd.add_argument("--json", action="store_true", help="print one JSON object")
    compare_cmd.set_defaults(run=_compare)

    demo = sub.add_parser("demo", help="run a humanoid behaviour in MuJoCo, record it for Meshcat, print its metrics")
    demo.add_argument(
        "name", choices=["stand", "walk", "jump", "wipe", "climb"],
        help="stand: balance on both feet, pushed; walk: 3.3 m straight then a 90° turn; "
        "jump: squat, thrust, flight, landing; wipe: walk to a window, wipe it at 10 N while stepping sideways; "
        "climb: climb a 55° ladder one limb at a time",
    )
    demo.add_argument("--backend", choices=["hqp", "analytic"], default="hqp", help="the whole-body back-end (default hqp)")
    demo.add_argument("--html", metavar="FILE", help="write a self-contained Meshcat HTML recording (atomically)")
    demo.add_argument("--live", action="store_true", help="show it live in Meshcat (served on 127.0.0.1); the run starts once a browser has opened the printed URL, or after 60 s")
    demo.add_argument("--duration", type=float, default=None, help="simulated time, s (default: the behaviour's length + 1 s; stand 3 s)")
    demo.add_argument("--push", type=float, default=None, help="push the torso with this force, N (default: no push)")
    demo.add_argument("--push-time", type=float, default=None, help="when the push starts, s (default: stand 1 s, walk and wipe mid-way, jump 0.5 s)")
    demo.add_argument("--push-duration", type=float, default=0.1, help="how long the push lasts, s (default 0.1)")
    demo.add_argument("--push-direction", choices=["x", "y"], default=None, help="x: from behind, y: from the right side (default x; --find-limit: both)")
    demo.add_argument("--find-limit", action="store_true", help="stand: search the largest push survived (bisection, 10 N)")
    demo.add_argument("--abrupt", action="store_true", help="switch contacts at once, without the force ramps of Ch. 5.3")
    demo.add_argument("--force-law", choices=["aob", "pid"], default="aob", help="wipe: the force controller (default aob, the Active Observer)")
    demo.add_argument("--rungs", type=int, default=None, help="climb: how many rungs to climb (default 4)")
    demo.add_argument("--robot", default="humanoid", metavar="NAME_OR_FILE",
                      help="stand: the robot, a name (humanoid, talos, talos_full) or a .urdf / .xml file (default humanoid)")
    demo.add_argument("--srdf", metavar="FILE", default=None, help="stand: the SRDF of a --robot URDF (poses, passive joints, rotors)")
    demo.add_argument("--json", action="store_true", help="print one strict-JSON object on stdout (progress goes to stderr)")
    demo.set_defaults(run=_demo)

    experiment = sub.add_parser("experiment", help="reproduce the thesis's analyses and experiments")
    experiment.add_argument(
        "name", choices=["margins", "force-steps", "multicontact", "teleop"],
        help="margins: AOB gain/phase margins against the stiffness ratio and the critical ratio (Figs. 2.6–2.8); "
        "force-steps: the PUMA560 force-step experiments in MuJoCo (Figs. 2.11–2.14); "
        "multicontact: multi-link multi-contact force control on the PUMA560 (Figs. 4.5–4.14); "
        "teleop: haptic teleoperation of the PUMA560 through a virtual spring (Figs. 3.11–3.22)",
    )
    experiment.add_argument("--case", default=None,
                            help="force-steps: known | various | unknown | rigid (Ch. 2.4.2–2.4.4, default known); "
                            "multicontact: ee2 | links3-static | links3-moving (Ch. 4.4.1–4.4.2, default ee2)")
    experiment.add_argument("--no-noise-estimation", action="store_true",
                            help="multicontact: keep the AOB's R at the static 0.6 N² instead of estimating it online (Ch. 4.3)")
    experiment.add_argument("--backend", choices=["hqp", "analytic"], default="hqp", help="multicontact, teleop: the back-end (default hqp)")
    experiment.add_argument("--duration", type=float, default=None, help="multicontact, teleop: simulated time, s (default: the case's; the operator's script)")
    experiment.add_argument("--controller", choices=["aob", "pid", "both"], default="both",
                            help="force-steps: the law (default both); teleop: aob (default) or pid")
    experiment.add_argument("--delay", type=float, default=0.026, help="teleop: one-way delay of the channel, s (default 0.026)")
    experiment.add_argument("--base", choices=["fixed", "mobile"], default="fixed", help="teleop: the PUMA fixed or on its mobile base (default fixed)")
    experiment.add_argument("--adapt", action=argparse.BooleanOptionalAction, default=None,
                            help="teleop: online stiffness estimation and AOB redesign (default on for aob, off for pid)")
    experiment.add_argument("--nominal-stiffness", type=float, default=None,
                            help="teleop: the force law's design stiffness, N/m (default: aob 100, the estimate's start; pid 3,000)")
    experiment.add_argument("--quick", action="store_true", help="force-steps: fewer, shorter steps")
    experiment.add_argument("--plot", metavar="FILE", help="write the figure (PNG, written atomically)")
    experiment.add_argument("--json", action="store_true", help="print one JSON object")
    experiment.set_defaults(run=_experiment)

    robots_cmd = sub.add_parser("robots", help="list the robot descriptions and their facts")
    robots_cmd.add_argument("--json", action="store_true", help="print one JSON object")
    robots_cmd.set_defaults(run=_robots)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``wbc`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, KeyError) as error:
        print(f"wbc {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
