"""The ``wbc`` command line."""

from __future__ import annotations

import json

import pytest

from wbc.cli import build_parser, main


def test_help_lists_the_subcommands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    for command in ("bench", "compare", "demo", "experiment", "robots"):
        assert command in out


def test_bench_sim_prints_one_json_object(capsys):
    assert main(["bench", "sim", "--steps", "20", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["step"]["n"] == 20
    assert result["real_time_factor"] > 0
    assert result["contacts_at_end"] >= 4


def test_bad_argument_is_a_clear_error(capsys):
    assert main(["bench", "sim", "--steps", "3"]) == 2
    assert "steps must be ≥ 10" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        build_parser().parse_args(["bench", "gpu"])


def test_compare_json_reports_every_case(capsys):
    assert main(["compare", "puma-hybrid-motion-force", "--json"]) == 0
    (report,) = json.loads(capsys.readouterr().out)["cases"]
    assert report["case"] == "puma-hybrid-motion-force" and report["states"]


def test_experiment_force_steps_quick_json(capsys, tmp_path):
    figure = tmp_path / "known.png"
    assert main(["experiment", "force-steps", "--case", "known", "--quick", "--plot", str(figure), "--json"]) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    assert result["case"] == "known" and set(result["summary"]) == {"aob", "pid"}
    assert "run 1 of 2" in captured.err and "run 2 of 2" in captured.err  # progress, on stderr
    assert figure.stat().st_size > 1000


def test_compare_ends_with_a_summary_line(capsys):
    assert main(["compare"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("7 cases, 20 states: where every level is met and no inequality is active")
    agreement = float(last.split("max|Δτ|/|τ| ")[1].split(";")[0])
    assert agreement < 1e-12


def test_experiments_print_tables_in_text_mode(capsys):
    assert main(["experiment", "multicontact", "--case", "links3-static", "--duration", "1.6"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("multicontact links3-static") and "contact  k N/m" in out
    assert all(f"\n{name} " in out for name in ("link3", "table", "board"))
    assert main(["experiment", "teleop", "--duration", "1.2"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("teleop: fixed base") and "\nsponge " in out and "50,000" in out


def test_experiment_multicontact_case_belongs_to_its_experiment(capsys):
    assert main(["experiment", "multicontact", "--case", "known"]) == 2
    assert "not a case of multicontact" in capsys.readouterr().err
    assert main(["experiment", "margins", "--case", "ee2"]) == 2


def _strict_json(text: str) -> dict:
    def refuse(constant: str):
        raise ValueError(f"not strict JSON: {constant}")

    value = json.loads(text, parse_constant=refuse)
    assert isinstance(value, dict)
    return value


COMMANDS = [
    ["robots"],
    ["compare"],
    ["experiment", "margins"],
    ["experiment", "force-steps", "--quick"],
    ["experiment", "multicontact", "--case", "links3-static", "--duration", "0.6"],
    ["experiment", "teleop", "--duration", "0.6"],
    ["bench", "--steps", "20"],
    ["bench", "sim", "--steps", "20"],
    ["bench", "threads", "--steps", "25"],
    ["bench", "lexicographic", "--steps", "20"],
    ["demo", "stand", "--duration", "0.3"],
]
"""One quick run of every command."""


@pytest.mark.parametrize("argv", COMMANDS, ids=lambda argv: " ".join(argv))
def test_text_mode_prints_aligned_text_not_python_reprs(argv):
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "wbc.cli", *argv], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip()
    for python_repr in ("{'", "[{", "np.float64", "array(", "nan"):
        assert python_repr not in out.stdout, f"{python_repr!r} in the text output"


@pytest.mark.parametrize("argv", COMMANDS, ids=lambda argv: " ".join(argv))
def test_every_command_prints_one_strict_json_object(argv):
    """stdout is exactly one JSON object, with no NaN or Infinity (JavaScript's JSON.parse and
    Python with parse_constant raising reject them); anything else goes to stderr."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "wbc.cli", *argv, "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    _strict_json(out.stdout)


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.startswith("wbc 0.")


def test_bench_threads_refuses_fewer_ticks_than_its_warm_up(capsys):
    assert main(["bench", "threads", "--steps", "20"]) == 2
    assert "ticks must be > 20" in capsys.readouterr().err


def test_bench_cases_are_named_for_what_they_run(capsys):
    assert main(["bench", "--steps", "20", "--json"]) == 0
    cases = set(json.loads(capsys.readouterr().out)["cases"])
    assert "humanoid-single-support" in cases and not any("walking" in name for name in cases)
