"""The planner benchmark runs and reports what ``fsenav bench agent`` reads."""

from fsenav.bench.planner_bench import benchmark_planner


def test_benchmark_reports_medians() -> None:
    """A tiny benchmark run returns the keys ``fsenav bench agent`` reads, with sane values."""
    result = benchmark_planner(size_cells=160, goal_distance_m=3.0, max_steps=40)
    assert {"planner_ms", "planner_static_map_ms", "calls", "cache_hit_rate"} <= result.keys()
    assert result["planner_ms"] > 0.0 and result["calls"] >= 1
