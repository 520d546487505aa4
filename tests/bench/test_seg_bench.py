"""The segmenter benchmark times segment() and reports the median in milliseconds."""

from fsenav.bench.seg_bench import benchmark_segmenter


def test_benchmark_reports_inference_time() -> None:
    """benchmark_segmenter times segment() and reports the median in milliseconds."""
    report = benchmark_segmenter(width_px=32, height_px=24, num_threads=1, repeats=3, warmup=1)
    assert report["frame"] == "32x24" and report["median_ms"] > 0
    assert report["min_ms"] <= report["median_ms"] <= report["p90_ms"] + 1e-9
