"""``fsenav bench train``: IoU figures in [0, 1] under their keys, positive frame rates."""

from __future__ import annotations

import math
from pathlib import Path

from fsenav.bench.train_bench import TrainBenchConfig, run_train_benchmark, success_rates
from fsenav.policy.architecture import build_policy
from fsenav.policy.checkpoint import export_policy
from fsenav.policy.networks import PolicyNetConfig
from simple_world import debug_env


def test_a_tiny_train_benchmark_reports_every_figure() -> None:
    """Debug preset, one house, one episode, one decision, one worker: every IoU lies in
    [0, 1] (or is NaN for an empty goal channel), both rates (per wall and per CPU second) are
    positive, each ratio is theirs; the sweep's time is a median under its 90th percentile."""
    config = TrainBenchConfig(
        preset="debug",
        houses=1,
        episodes_per_house=1,
        decisions=1,
        workers=1,
        speed_decisions=2,
        sr_episodes=0,
        sweep_frames=5,
        world="simple",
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
    assert result["render_frames_per_cpu_s"] > 0 and result["map_frames_per_cpu_s"] > 0
    assert math.isclose(
        result["cpu_speedup"], result["map_frames_per_cpu_s"] / result["render_frames_per_cpu_s"]
    )
    assert "render_sr" not in result  # sr_episodes=0: no SR run
    assert result["sweep_frames"] == 5
    assert 0.0 <= result["sweep_ms_median"] <= result["sweep_ms_p90"]


def test_the_same_checkpoint_runs_whole_episodes_in_both_envs(tmp_path: Path) -> None:
    """An untrained debug-sized fse policy, exported, drives 2 whole debug episodes in each env:
    the episodes are named, each env reports one 0/1 outcome per episode and their mean; the
    checkpoint's world is unknown (not a committed one)."""
    env = debug_env()
    net = PolicyNetConfig.preset("debug")
    io = env.io
    path = tmp_path / "policy.pt"
    export_policy(build_policy(io.observation_space(), io.action_space(), net), io, net, path)
    config = TrainBenchConfig(preset="debug", sr_episodes=2, checkpoint=str(path), world="simple")
    result = success_rates(config, env)
    assert result["sr_checkpoint"] == "policy.pt" and len(result["sr_episodes"]) == 2
    assert result["sr_checkpoint_world"] is None  # not a committed checkpoint
    for name in ("render", "map"):
        outcomes = result[f"{name}_success"]
        assert len(outcomes) == 2 and set(outcomes) <= {0, 1}
        assert result[f"{name}_sr"] == sum(outcomes) / 2
