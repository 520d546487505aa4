"""``fsenav bench train``: the map-level env against the rendering env, fidelity and speed.

Fidelity: each tune-split episode is run in both envs with the same seeded action choices (at
global step ``n`` both draw the same integer ``u`` and take valid action number
``u mod (valid actions)`` of their own mask: the same sequence where the masks agree), for
``decisions`` global steps or until the episode ends; the final global maps are compared by
intersection over union of the explored, obstacle and goal-category channels (median and 10th
percentile over episodes; an episode whose goal channel is empty in both envs is left out of
that channel's figures and counted).

Speed: env frames (low-level steps) per second of each env in a ``SubprocVecEnv`` of the same
``workers``, stepped with random valid actions for ``speed_decisions`` global steps per worker
after one warm-up step (house generation and scene layers excluded), in one run, and their
ratio.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.vec_env import SubprocVecEnv

from fsenav.core.categories import (
    EXPLORED_CHANNEL,
    OBSTACLE_CHANNEL,
    category_id,
    goal_category_name,
    map_channel,
)
from fsenav.rl.global_env import GlobalEnvConfig, GlobalPolicyEnv, load_training_episodes
from fsenav.rl.map_env import MapEnvConfig, MapLevelEnv, make_env


@dataclass(frozen=True)
class TrainBenchConfig:
    """Budget of ``fsenav bench train`` (defaults: a few minutes on a 2-core machine)."""

    preset: str = "cpu"
    """Env preset of both envs (:meth:`GlobalEnvConfig.preset`)."""
    split: str = "tune"
    """Episodes' split (houses generated in memory)."""
    houses: int = 3
    """Houses of the fidelity run."""
    episodes_per_house: int = 2
    """Episodes per house."""
    decisions: int = 8
    """Global steps per fidelity episode (at most; fewer when it ends)."""
    workers: int = 2
    """``SubprocVecEnv`` workers of the speed run (as training uses)."""
    speed_decisions: int = 12
    """Global steps per worker of the speed run, per env."""
    seed: int = 0
    """Seed of the action choices."""
    world: str = "default"
    """House generator."""


def _iou(a: NDArray[np.bool_], b: NDArray[np.bool_]) -> float | None:
    union = int(np.count_nonzero(a | b))
    return None if union == 0 else int(np.count_nonzero(a & b)) / union


def _replay(env: GlobalPolicyEnv, index: int, seed: int, decisions: int) -> NDArray[np.float32]:
    env.reset(seed=seed, options={"episode_index": index})
    rng = np.random.default_rng([seed, index])
    for _ in range(decisions):
        valid = np.flatnonzero(env.action_masks())
        _, _, terminated, truncated, _ = env.step(int(valid[int(rng.integers(2**31)) % valid.size]))
        if terminated or truncated:
            break
    return env.agent.mapper.global_map.copy()


def fidelity(config: TrainBenchConfig, env_config: GlobalEnvConfig) -> dict[str, Any]:
    """IoU figures of the final maps (module docstring)."""
    episodes, loader = load_training_episodes(env_config.episodes)
    render = GlobalPolicyEnv(env_config, episodes, loader)
    sweep = MapLevelEnv(env_config, episodes, loader, MapEnvConfig())
    scores: dict[str, list[float]] = {"explored": [], "obstacle": [], "goal": []}
    try:
        for k, episode in enumerate(episodes):
            a = _replay(render, k, config.seed, config.decisions)
            b = _replay(sweep, k, config.seed, config.decisions)
            goal = map_channel(category_id(goal_category_name(episode.goal_task_id)))
            for name, ch in (("explored", EXPLORED_CHANNEL), ("obstacle", OBSTACLE_CHANNEL)):
                value = _iou(a[ch] > 0, b[ch] > 0)
                scores[name].append(1.0 if value is None else value)
            value = _iou(a[goal] > 0, b[goal] > 0)
            if value is not None:
                scores["goal"].append(value)
    finally:
        render.close()
        sweep.close()
    out: dict[str, Any] = {"fidelity_episodes": len(episodes)}
    for name, values in scores.items():
        arr = np.asarray(values, np.float64)
        out[f"iou_{name}_median"] = float(np.median(arr)) if arr.size else float("nan")
        out[f"iou_{name}_p10"] = float(np.percentile(arr, 10)) if arr.size else float("nan")
    out["iou_goal_episodes"] = len(scores["goal"])
    return out


def frames_per_second(
    env_config: GlobalEnvConfig, sim: str, workers: int, decisions: int, seed: int
) -> float:
    """Env frames/s of ``workers`` ``SubprocVecEnv`` workers of world ``sim``."""
    venv = SubprocVecEnv([partial(make_env, env_config, sim) for _ in range(workers)])
    try:
        venv.seed(seed)
        venv.reset()
        rng = np.random.default_rng(seed)

        def step() -> int:
            masks = venv.env_method("action_masks")
            actions = np.array([int(rng.choice(np.flatnonzero(m))) for m in masks])
            _, _, _, infos = venv.step(actions)
            return sum(int(info.get("frames", 0)) for info in infos)

        step()  # warm-up: scene layers, caches
        start = time.perf_counter()
        frames = sum(step() for _ in range(decisions))
        return frames / (time.perf_counter() - start)
    finally:
        venv.close()


def run_train_benchmark(config: TrainBenchConfig) -> dict[str, Any]:
    """Fidelity and speed of the map-level env against the rendering env (one JSON object)."""
    base = GlobalEnvConfig.preset(config.preset)  # type: ignore[arg-type]
    env_config = replace(
        base,
        episodes=replace(
            base.episodes,
            split=config.split,
            num_scenes=config.houses,
            episodes_per_scene=config.episodes_per_house,
            world=config.world,
        ),
    )
    result: dict[str, Any] = {"preset": config.preset, "split": config.split}
    result.update(fidelity(config, env_config))
    fps = {
        sim: frames_per_second(env_config, sim, config.workers, config.speed_decisions, config.seed)
        for sim in ("render", "map")
    }
    result["workers"] = config.workers
    result["render_frames_per_s"] = fps["render"]
    result["map_frames_per_s"] = fps["map"]
    result["speedup"] = fps["map"] / fps["render"]
    return result
