"""The frontier benchmark runs on a small map and reports its medians and settings."""

from fsenav.bench.frontier_bench import benchmark_frontier


def test_benchmark_reports_medians() -> None:
    """The benchmark helper runs on a small map and reports its medians and settings."""
    result = benchmark_frontier(size_cells=160, repeats=2)
    assert result["map"] == "160x160" and float(result["frontier_ms"]) > 0.0
    assert {"extract_ms", "score_ms", "num_clusters", "num_valid"} <= result.keys()
