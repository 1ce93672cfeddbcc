"""Shared fixtures: robots are loaded once per session (each load parses its MJCF twice)."""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import robots

ROBOT_VARIANTS = [
    ("humanoid", None),
    ("puma560", None),
    ("puma560", "probe"),
    ("puma560", "twobar"),
    ("mobile_puma560", "probe"),
]
EXAMPLE_ROBOT_DATA = any(d.metadata["Name"] == "example-robot-data" for d in metadata.distributions())
"""Whether the robots of example-robot-data (Talos) can be loaded here."""
if EXAMPLE_ROBOT_DATA:
    ROBOT_VARIANTS += [("talos", None), ("talos_full", None)]  # from their URDFs (robots.urdf)
"""Every description and tool combination; a test asking for ``robot_variant`` runs on each."""

_cache: dict[tuple[str, str | None], robots.Robot] = {}


def _load(name: str, tool: str | None = "probe") -> robots.Robot:
    key = (name, tool)
    if key not in _cache:
        _cache[key] = robots.load(name, tool=tool)
    return _cache[key]


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Skip the tests marked ``example_robot_data`` where that package is not installed."""
    if EXAMPLE_ROBOT_DATA:
        return
    skip = pytest.mark.skip(reason="example-robot-data is not installed")
    for item in items:
        if item.get_closest_marker("example_robot_data"):
            item.add_marker(skip)


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "robot_variant" in metafunc.fixturenames:
        metafunc.parametrize("robot_variant", ROBOT_VARIANTS, ids=[f"{n}-{t}" for n, t in ROBOT_VARIANTS])


@pytest.fixture
def load_robot() -> Callable[..., robots.Robot]:
    """``load_robot(name, tool)``: a session-cached robot (tests must not rely on its per-tick state)."""
    return _load


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20061213)


@pytest.fixture
def random_state(rng: np.random.Generator) -> Callable[[robots.Robot], tuple[np.ndarray, np.ndarray]]:
    """``random_state(robot)``: joints uniform within limits, any base pose, velocities ~ N(0, 1)."""

    def draw(robot: robots.Robot) -> tuple[np.ndarray, np.ndarray]:
        q = robot.neutral()
        lo = np.maximum(robot.limits.q_min, -np.pi)
        hi = np.minimum(robot.limits.q_max, np.pi)
        q[robot.nq - robot.k :] = rng.uniform(lo, hi)
        if robot.floating:
            q[0:3] = rng.uniform(-1.0, 1.0, 3)
            quat = rng.normal(size=4)
            q[3:7] = quat / np.linalg.norm(quat)
        return q, rng.normal(size=robot.nv)

    return draw


@pytest.fixture
def browser() -> Callable[[str, int, Path], list[str]]:
    """``browser(url, budget_ms, png)``: the command line that opens ``url`` in headless Chromium,
    lets ``budget_ms`` of its virtual time pass and saves an 800 × 600 screenshot to ``png``; the
    test is skipped where there is no Chromium."""
    found = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome") if shutil.which(n)), None)
    if found is None:
        pytest.skip("no Chromium on this machine (apt install chromium)")

    def command(url: str, budget_ms: int, png: Path) -> list[str]:
        return [found, "--headless", "--no-sandbox", "--enable-unsafe-swiftshader", "--hide-scrollbars",
                f"--virtual-time-budget={budget_ms}", "--window-size=800,600", f"--screenshot={png}", url]

    return command


@pytest.fixture
def screenshot(tmp_path, browser) -> Callable[[Path, int], np.ndarray]:
    """``screenshot(html, budget_ms)``: the page in headless Chromium after ``budget_ms`` of its
    virtual time, as an (h, w, 3) int array (see ``browser``)."""
    from PIL import Image

    def shoot(html: Path, budget_ms: int) -> np.ndarray:
        png = tmp_path / f"shot{budget_ms}.png"
        subprocess.run(browser(html.as_uri(), budget_ms, png), check=True, capture_output=True, timeout=120)
        return np.asarray(Image.open(png).convert("RGB"), dtype=int)

    return shoot
