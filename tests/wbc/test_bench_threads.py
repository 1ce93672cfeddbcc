"""wbc.bench.bench_threads: the report's shape (the figure itself is a benchmark, not a test)."""

from __future__ import annotations

import math

from wbc.bench import bench_threads


def test_threads_benchmark_reports_both_modes_and_their_ratio():
    report = bench_threads(ticks=40, rounds=1)
    assert set(report["tick"]) == {"default", "single"}
    assert all(s["n"] == 20 for s in report["tick"].values())  # 40 ticks less 20 of warm-up
    assert math.isfinite(report["ratio_default_over_single"]) and report["ratio_default_over_single"] > 0
