"""The mapper benchmark runs a few updates and reports the median and its settings."""

from fsenav.bench.mapper_bench import benchmark_mapper
from fsenav.core.categories import NUM_CATEGORIES


def test_benchmark_reports_the_median() -> None:
    """The benchmark helper runs a few updates and reports the median and its settings."""
    result = benchmark_mapper(num_updates=3, warmup=1)
    assert result["frame"] == "160x120" and result["local_size_cells"] == 480
    assert result["num_categories"] == NUM_CATEGORIES and float(result["mapper_ms"]) > 0.0
