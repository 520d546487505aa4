"""``fsenav bench train``: the map-level env against the rendering env, fidelity and speed.

Fidelity: each tune-split episode is run in both envs with the same seeded action choices (at
global step ``n`` both draw the same integer ``u`` and take valid action number
``u mod (valid actions)`` of their own mask: the same sequence where the masks agree), for
``decisions`` global steps or until the episode ends; the final global maps are compared by
intersection over union of the explored, obstacle and goal-category channels (median and 10th
percentile over episodes; an episode whose goal channel is empty in both envs is left out of
that channel's figures and counted). The maps then differ by perception and by the trajectories
it leads to; ``pose_*`` figures replay instead the rendering env agent's own low-level actions
in both (for ``decisions`` x 25 frames), so the poses are the same and only perception differs.

Success: the same exported checkpoint (by default the committed ``fse`` policy of the world,
the simple world's where the world has none: ``sr_checkpoint_world`` says which) drives whole
episodes, argmax over its valid actions, in each env: the first ``sr_episodes`` of the fidelity
run's episodes (named in the output), and the share that succeed in each.

Speed: env frames (low-level steps) per second of each env in a ``SubprocVecEnv`` of the same
``workers``, stepped with random valid actions for ``speed_decisions`` global steps per worker
after one warm-up step, on ``speed_houses`` houses (house generation, scene upload and layers
happen before the clock starts), in one run, and their ratio; the two envs' global steps
alternate, each timed alone, so that load from other jobs on a shared machine falls on both.
The same frames over the CPU seconds the workers spent (``*_frames_per_cpu_s``,
``cpu_speedup``) measure the envs' own cost where such load makes the wall clock unfair (a
worker waiting for a core costs wall time, not CPU time). ``sweep_ms_*``: the map-level env's
perception alone, :func:`fsenav.rl.sweep.sweep_frame` from ``sweep_frames`` random navigable
poses of the speed run's first house, in this process (median and 90th percentile of the
frames' CPU times, after one untimed call).
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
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
from fsenav.core.errors import FsenavError
from fsenav.core.geometry import Pose2D
from fsenav.eval.methods import default_checkpoint, trained_world
from fsenav.policy.checkpoint import LoadedPolicy, load_policy
from fsenav.rl.global_env import GlobalEnvConfig, GlobalPolicyEnv, load_training_episodes
from fsenav.rl.map_env import MapEnvConfig, MapLevelEnv, make_env
from fsenav.rl.sweep import sweep_frame
from fsenav.sim.houses import DEFAULT_WORLD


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
    speed_houses: int = 1
    """Houses of the speed run: one, so that after the warm-up no house is generated, no scene
    uploaded and no layer built while the clock runs (steady state, as in a long training run
    that keeps its houses in the scene cache)."""
    speed_decisions: int = 40
    """Global steps per worker of the speed run, per env."""
    seed: int = 0
    """Seed of the action choices."""
    rebuild_every_steps: int = MapEnvConfig.rebuild_every_steps
    """The map-level env's planner rebuild interval (:class:`MapEnvConfig`)."""
    rebuild_near_m: float | None = MapEnvConfig.rebuild_near_m
    """The map-level env's planner rebuilds early on obstacle changes this near the agent
    (:class:`MapEnvConfig`; None: no such check)."""
    world: str = DEFAULT_WORLD
    """House generator (:data:`fsenav.sim.houses.WORLDS`)."""
    sr_episodes: int = 4
    """Whole episodes (the fidelity run's first ones) on which the checkpoint's success rate is
    measured in each env (0: none)."""
    checkpoint: str | None = None
    """Exported policy of the SR run; None: the committed ``fse`` checkpoint of ``world`` (the
    simple world's where ``world`` has none, as for homes)."""
    sweep_frames: int = 200
    """Random poses at which the sweep alone is timed (0: not timed)."""

    def __post_init__(self) -> None:
        if self.sr_episodes < 0:
            raise FsenavError(f"TrainBenchConfig.sr_episodes must be >= 0, got {self.sr_episodes}")

    @property
    def checkpoint_path(self) -> Path:
        if self.checkpoint is not None:
            return Path(self.checkpoint)
        return default_checkpoint("fse", self.world)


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


def replay_poses(
    render: GlobalPolicyEnv, sweep: MapLevelEnv, index: int, seed: int, frames: int
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Both agents' maps after the same ``frames`` low-level actions, those of the rendering
    env's agent (its goals sampled at random): the same poses, so only perception differs."""
    obs_r, _ = render.sim.reset(seed=seed, options={"episode_index": index})
    obs_m, _ = sweep.sim.reset(seed=seed, options={"episode_index": index})
    render.agent.reset(seed=seed)
    sweep.agent.reset(seed=seed)
    render._perceive(obs_r)
    sweep._perceive(obs_m)
    for _ in range(frames):
        action = render.agent.decide()
        sweep.agent.decide()
        obs_r, _, terminated, truncated, _ = render.sim.step(action)
        obs_m, *_ = sweep.sim.step(action)
        render._perceive(obs_r)
        sweep._perceive(obs_m)
        if terminated or truncated:
            break
    return render.agent.mapper.global_map.copy(), sweep.agent.mapper.global_map.copy()


def _channel_ious(
    a: NDArray[np.float32], b: NDArray[np.float32], goal: int, scores: dict[str, list[float]]
) -> None:
    for name, ch in (("explored", EXPLORED_CHANNEL), ("obstacle", OBSTACLE_CHANNEL)):
        value = _iou(a[ch] > 0, b[ch] > 0)
        scores[name].append(1.0 if value is None else value)
    value = _iou(a[goal] > 0, b[goal] > 0)
    if value is not None:
        scores["goal"].append(value)


def _summary(prefix: str, scores: dict[str, list[float]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, values in scores.items():
        arr = np.asarray(values, np.float64)
        out[f"{prefix}iou_{name}_median"] = float(np.median(arr)) if arr.size else float("nan")
        out[f"{prefix}iou_{name}_p10"] = float(np.percentile(arr, 10)) if arr.size else float("nan")
    out[f"{prefix}iou_goal_episodes"] = len(scores["goal"])
    return out


def fidelity(config: TrainBenchConfig, env_config: GlobalEnvConfig) -> dict[str, Any]:
    """IoU figures of the final maps (module docstring): ``iou_*`` for the same global action
    choices (each env's own trajectory), ``pose_iou_*`` for the same low-level actions (the
    same poses: the sweep's perception alone)."""
    episodes, loader = load_training_episodes(env_config.episodes)
    render = GlobalPolicyEnv(env_config, episodes, loader)
    sweep = MapLevelEnv(env_config, episodes, loader, _map_config(config))
    actions: dict[str, list[float]] = {"explored": [], "obstacle": [], "goal": []}
    poses: dict[str, list[float]] = {"explored": [], "obstacle": [], "goal": []}
    frames = config.decisions * env_config.global_step_interval
    try:
        for k, episode in enumerate(episodes):
            goal = map_channel(category_id(goal_category_name(episode.goal_task_id)))
            a = _replay(render, k, config.seed, config.decisions)
            b = _replay(sweep, k, config.seed, config.decisions)
            _channel_ious(a, b, goal, actions)
            _channel_ious(*replay_poses(render, sweep, k, config.seed, frames), goal, poses)
    finally:
        render.close()
        sweep.close()
    return {
        "fidelity_episodes": len(episodes),
        **_summary("", actions),
        **_summary("pose_", poses),
    }


def run_policy(env: GlobalPolicyEnv, policy: LoadedPolicy, index: int, seed: int) -> bool:
    """One whole episode (number ``index``) driven by ``policy`` (argmax over the env's mask);
    whether it succeeded."""
    obs, _ = env.reset(seed=seed, options={"episode_index": index})
    while True:
        action, _ = policy.policy.predict(obs, deterministic=True, action_masks=env.action_masks())
        obs, _, terminated, truncated, info = env.step(int(np.asarray(action).reshape(-1)[0]))
        if terminated or truncated:
            return bool(info["success"])


def success_rates(config: TrainBenchConfig, env_config: GlobalEnvConfig) -> dict[str, Any]:
    """The checkpoint's success rate in both envs on the same episodes (module docstring)."""
    if config.sr_episodes == 0:
        return {}
    policy = load_policy(config.checkpoint_path, (env_config.method,))
    episodes, loader = load_training_episodes(env_config.episodes)
    chosen = list(range(min(config.sr_episodes, len(episodes))))
    out: dict[str, Any] = {
        "sr_checkpoint": config.checkpoint_path.name,
        "sr_checkpoint_world": trained_world(config.checkpoint_path),  # None: not a committed one
        "sr_episodes": [f"{episodes[k].scene_name}/{episodes[k].episode_id}" for k in chosen],
    }
    envs: dict[str, GlobalPolicyEnv] = {
        "render": GlobalPolicyEnv(env_config, episodes, loader),
        "map": MapLevelEnv(env_config, episodes, loader, _map_config(config)),
    }
    for name, env in envs.items():
        try:
            wins = [run_policy(env, policy, k, config.seed) for k in chosen]
        finally:
            env.close()
        out[f"{name}_success"] = [int(w) for w in wins]
        out[f"{name}_sr"] = sum(wins) / len(wins)
    return out


def _map_config(config: TrainBenchConfig) -> MapEnvConfig:
    return MapEnvConfig(
        rebuild_every_steps=config.rebuild_every_steps, rebuild_near_m=config.rebuild_near_m
    )


def _venv(
    env_config: GlobalEnvConfig, sim: str, workers: int, map_config: MapEnvConfig | None
) -> SubprocVecEnv:
    make = partial(make_env, env_config, sim, map_config=map_config)
    return SubprocVecEnv([make for _ in range(workers)])


def _timed_step(venv: SubprocVecEnv, rng: np.random.Generator) -> tuple[int, float, float]:
    """One step of every worker with random valid actions: (env frames, wall seconds, CPU
    seconds of the workers)."""
    cpu = workers_cpu_s(venv)
    start = time.perf_counter()
    masks = venv.env_method("action_masks")
    actions = np.array([int(rng.choice(np.flatnonzero(m))) for m in masks])
    _, _, _, infos = venv.step(actions)
    wall = time.perf_counter() - start
    frames = sum(int(info.get("frames", 0)) for info in infos)
    return frames, wall, workers_cpu_s(venv) - cpu


def workers_cpu_s(venv: SubprocVecEnv) -> float:
    """CPU seconds (user + system) the worker processes of ``venv`` have used so far, from
    Linux's ``/proc/PID/stat`` (clock ticks, 10 ms); NaN where it cannot be read."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0.0
    for process in venv.processes:
        try:
            stat = Path(f"/proc/{process.pid}/stat").read_text(encoding="ascii")
        except OSError:
            return math.nan
        fields = stat.rsplit(")", 1)[1].split()  # after the command name: field 3 on
        total += (int(fields[11]) + int(fields[12])) / tick  # fields 14, 15: utime, stime
    return total


@dataclass(frozen=True)
class EnvSpeed:
    """Env frames per second of one world's workers (:func:`frames_per_second`)."""

    frames_per_s: float
    """Frames over the wall seconds of their steps."""
    frames_per_cpu_s: float
    """Frames over the CPU seconds the workers spent in those steps: what the env's own work
    costs, however much other jobs on a shared machine slow the wall clock (NaN without
    ``/proc``)."""


def frames_per_second(
    env_config: GlobalEnvConfig,
    sims: tuple[str, ...],
    workers: int,
    decisions: int,
    seed: int,
    map_config: MapEnvConfig | None = None,
) -> dict[str, EnvSpeed]:
    """Env frames/s of ``workers`` ``SubprocVecEnv`` workers of each world in ``sims``.

    The worlds' global steps alternate (one step of each in turn, each timed alone while the
    others' workers wait), so that a machine shared with other jobs slows them alike: their
    ratio holds where their absolute rates do not. The workers' CPU seconds are counted
    too, a rate that other jobs' load hardly moves.
    """
    venvs = {sim: _venv(env_config, sim, workers, map_config) for sim in sims}
    try:
        rngs = {}
        for sim, venv in venvs.items():
            venv.seed(seed)
            venv.reset()
            rngs[sim] = np.random.default_rng(seed)
            _timed_step(venv, rngs[sim])  # warm-up: scene layers, caches
        totals = {sim: np.zeros(3) for sim in sims}
        for _ in range(decisions):
            for sim, venv in venvs.items():
                totals[sim] += _timed_step(venv, rngs[sim])
        return {
            sim: EnvSpeed(float(f / wall), float(f / cpu) if cpu > 0 else math.nan)
            for sim, (f, wall, cpu) in totals.items()
        }
    finally:
        for venv in venvs.values():
            venv.close()


def sweep_timing(env_config: GlobalEnvConfig, frames: int, seed: int) -> dict[str, float]:
    """CPU milliseconds of one sweep (median, 90th percentile) from ``frames`` random poses
    (navigable cell, uniform heading) of the first episode's house."""
    env = MapLevelEnv(env_config)
    try:
        env.reset(seed=seed)
        layers, navgrid = env.layers(), env.sim.navgrid
        rng = np.random.default_rng(seed)
        cells = np.argwhere(navgrid.navigable)
        mapper = env.agent.mapper
        times = []
        for k in range(frames + 1):
            ci, cj = cells[rng.integers(len(cells))]
            x = navgrid.origin_x_m + (cj + rng.random()) * navgrid.cell_m
            z = navgrid.origin_z_m + (ci + rng.random()) * navgrid.cell_m
            start = time.process_time()
            sweep_frame(
                layers, (float(x), float(z)), float(rng.uniform(-math.pi, math.pi)),
                Pose2D(0.0, 0.0, 0.0), env.rays, mapper.global_grid, mapper.config.projection,
                env_config.mapper.num_categories, open_ids=env.see_through_ids,
            )  # fmt: skip
            if k:  # the first call loads the compiled code
                times.append(1000.0 * (time.process_time() - start))
        return {
            "sweep_ms_median": float(np.median(times)),
            "sweep_ms_p90": float(np.percentile(times, 90)),
        }
    finally:
        env.close()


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
    result.update(success_rates(config, env_config))
    speed_config = replace(
        env_config, episodes=replace(env_config.episodes, num_scenes=config.speed_houses)
    )
    fps = frames_per_second(
        speed_config,
        ("render", "map"),
        config.workers,
        config.speed_decisions,
        config.seed,
        _map_config(config),
    )
    result["workers"] = config.workers
    result["rebuild_every_steps"] = config.rebuild_every_steps
    result["rebuild_near_m"] = config.rebuild_near_m
    result["render_frames_per_s"] = fps["render"].frames_per_s
    result["map_frames_per_s"] = fps["map"].frames_per_s
    result["speedup"] = fps["map"].frames_per_s / fps["render"].frames_per_s
    result["render_frames_per_cpu_s"] = fps["render"].frames_per_cpu_s
    result["map_frames_per_cpu_s"] = fps["map"].frames_per_cpu_s
    result["cpu_speedup"] = fps["map"].frames_per_cpu_s / fps["render"].frames_per_cpu_s
    if config.sweep_frames > 0:
        result["sweep_frames"] = config.sweep_frames
        result.update(sweep_timing(speed_config, config.sweep_frames, config.seed))
    return result
