"""``fsenav bench train``: IoU figures in [0, 1] under their keys, positive frame rates."""

from __future__ import annotations

import math

from fsenav.bench.train_bench import TrainBenchConfig, run_train_benchmark


def test_a_tiny_train_benchmark_reports_every_figure() -> None:
    """Debug preset, one house, one episode, one decision, one worker: every IoU lies in
    [0, 1] (or is NaN for an empty goal channel), both rates are positive, the ratio is theirs."""
    config = TrainBenchConfig(
        preset="debug", houses=1, episodes_per_house=1, decisions=1, workers=1, speed_decisions=2
    )
    result = run_train_benchmark(config)
    assert result["fidelity_episodes"] == 1
    for prefix in ("", "pose_"):
        for name in ("explored", "obstacle", "goal"):
            for stat in ("median", "p10"):
                value = result[f"{prefix}iou_{name}_{stat}"]
                assert math.isnan(value) or 0.0 <= value <= 1.0
    assert result["render_frames_per_s"] > 0 and result["map_frames_per_s"] > 0
    assert math.isclose(
        result["speedup"], result["map_frames_per_s"] / result["render_frames_per_s"]
    )
