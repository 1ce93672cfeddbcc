"""The API reference builds from the docstrings (pdoc), every module importable and annotated."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

pytest.importorskip("pdoc")

KNOWN = (
    # typing.NamedTuple makes its __new__ in the collections module's namespace, where pdoc cannot
    # resolve a postponed annotation of the module defining it
    "for wbc.analytic.priorities.TaskLevel.__init__",
    # wbc.viz imports these on first use (so that `python -m wbc.viz.server` does not load
    # Pinocchio); pdoc looks for them in the module's namespace before that
    "in wbc.viz.__all__, but it does not resolve",
)
"""pdoc's warnings that are its own limits, not a broken docstring or annotation."""


def test_the_api_reference_builds_without_new_warnings(tmp_path):
    env = dict(os.environ, PDOC_ALLOW_EXEC="1")  # mujoco's glfw probe runs a subprocess on import
    out = subprocess.run(
        [sys.executable, "-m", "pdoc", "--docformat", "restructuredtext", "-o", str(tmp_path), "robots", "tasks", "wbc"],
        capture_output=True, text=True, timeout=600, env=env,
    )
    assert out.returncode == 0, out.stderr
    warnings = [line for line in out.stderr.splitlines() if line.startswith("Warn")]
    assert not [w for w in warnings if not any(k in w for k in KNOWN)]
    for page in ("tasks/contact_space.html", "wbc/experiments/teleop.html", "robots.html"):
        assert (tmp_path / page).stat().st_size > 10_000
