"""`fsenav bench ray` with a tiny budget: one run of each kind, one flat dict of figures."""

from __future__ import annotations

import ray

from fsenav.bench.ray_bench import RayBenchConfig, run_ray_benchmark
from fsenav.core.observations import CameraConfig


def test_one_pool_run_and_one_ray_run_give_rates_and_their_ratio() -> None:
    """Two random-walk episodes at 64x48, each way: positive rates, their ratio, one rate per
    run, and the local Ray it started is stopped again."""
    config = RayBenchConfig(
        method="random-walk", episodes=2, repeats=1, camera=CameraConfig(width_px=64, height_px=48)
    )
    result = run_ray_benchmark(config)
    assert result["episodes_per_run"] == 2 and result["runs_each"] == 1
    assert len(result["pool_episodes_per_s_runs"]) == len(result["ray_episodes_per_s_runs"]) == 1
    assert result["pool_episodes_per_s"] > 0 and result["ray_episodes_per_s"] > 0
    ratio = result["ray_episodes_per_s"] / result["pool_episodes_per_s"]
    assert result["ray_over_pool"] == ratio
    assert result["ray_wall_s"] > 0 and not ray.is_initialized()
