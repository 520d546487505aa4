"""The agent demo: one ObjectNav episode of the embedded world, recorded as a person wants it.

It runs a method of :mod:`fsenav.eval.methods` on an episode of the committed val split at
Habitat's 640x480 and writes, under the output folder:

* ``<episode>.mp4``: RGB beside the semantic map (trajectory, frontier candidates, goal);
* ``<episode>_frames/``: stills; ``<episode>_map.png``: the final semantic map;
* ``house_map.png``: the house from above with the path walked, start and goals;
* ``<episode>_steps.jsonl``: the per-step log (:mod:`fsenav.viz.step_log`);
* ``metrics.json``: Habitat's metrics of the episode and what was run.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from fsenav.agent import AgentConfig, NavAgent
from fsenav.core.errors import FsenavError
from fsenav.core.observations import CameraConfig
from fsenav.eval.methods import make_agent, needs_semantic_sensor
from fsenav.eval.provenance import Provenance, run_provenance
from fsenav.eval.runner import (
    DEFAULT_DATASET_DIR,
    dataset_world,
    episode_seed,
    resolve_split,
    world_checkpoint,
)
from fsenav.io.atomic import write_json_atomic
from fsenav.sim.env import EnvConfig, ObjectNavEnv
from fsenav.sim.noise import noise_preset
from fsenav.viz.agent_view import EpisodeRecorder
from fsenav.viz.house_map import EpisodeOverlay, NavigableOverlay, draw_house_map
from fsenav.viz.step_log import StepLog


@dataclass(frozen=True)
class AgentDemoConfig:
    """What the agent demo runs."""

    method: str = "fse"
    """A method of :data:`fsenav.eval.methods.METHODS` (default: the trained FSE policy)."""
    seg: str = "learned"
    """Segmenter spec (``gt``, ``learned``, ...; default: the committed RGB-D segmenter)."""
    split: str = "val"
    """Split name of ``dataset_dir``, or a dataset folder."""
    dataset_dir: Path = DEFAULT_DATASET_DIR
    """Dataset folder for bare split names."""
    checkpoint: Path | None = None
    """Policy checkpoint of fse/semexp/fse-no-frontier-map (default: the committed one of the
    dataset's world, the simple world's where it has none, as ``fsenav eval``)."""
    episode: int = 45
    """Index of the episode within the split."""
    camera: CameraConfig = field(default_factory=CameraConfig)
    """The camera the env renders and the agent reads (Habitat's 640x480 by default)."""
    seed: int = 0
    """Run seed (as in ``fsenav eval``)."""
    agent: AgentConfig = field(default_factory=AgentConfig)
    """The agent's settings (as ``fsenav eval``'s); its camera is always ``camera``."""
    noise: str = "none"
    """Simulator noise preset (:data:`fsenav.sim.noise.NOISE_PRESETS`), seeded per episode
    from the run seed (as in ``fsenav eval``)."""


def _house_map(env: ObjectNavEnv, path_xyz: list[np.ndarray], out: Path, label: str) -> Path:
    overlay = EpisodeOverlay.of(env.episode, label, np.asarray(path_xyz))
    nav = NavigableOverlay.of(env.navgrid)
    path = out / "house_map.png"
    draw_house_map(env.scene, path, episode=overlay, navigable=nav)
    return path


def demo_provenance(config: AgentDemoConfig) -> Provenance:
    """Where the demo's policy and segmenter were trained, and the world of its episode."""
    dataset_dir, split = resolve_split(config.split, config.dataset_dir)
    checkpoint = world_checkpoint(config.method, config.checkpoint, dataset_dir, split)
    return run_provenance(config.method, config.seg, checkpoint, dataset_world(dataset_dir, split))


def run_agent_demo(out_dir: Path, config: AgentDemoConfig = AgentDemoConfig()) -> dict[str, Any]:
    """Run and record one episode; returns (and writes) its metrics."""
    dataset_dir, split = resolve_split(config.split, config.dataset_dir)
    checkpoint = world_checkpoint(config.method, config.checkpoint, dataset_dir, split)
    config = replace(
        config, checkpoint=checkpoint, agent=replace(config.agent, camera=config.camera)
    )
    world = dataset_world(dataset_dir, split)
    provenance = run_provenance(config.method, config.seg, checkpoint, world)
    env_cfg = EnvConfig(
        camera=config.camera,
        semantic_sensor=needs_semantic_sensor(config.seg),
        noise=noise_preset(config.noise, config.seed),
    )
    env = ObjectNavEnv.from_dataset(dataset_dir, split, env_cfg)
    if not 0 <= config.episode < len(env.episodes):
        raise FsenavError(f"--episode {config.episode} is outside 0..{len(env.episodes) - 1}")
    agent = make_agent(config.method, config.seg, config.agent, config.checkpoint, world)
    if not isinstance(agent, NavAgent):
        raise FsenavError(f"the demo draws the agent's map: {config.method!r} has none")
    obs, info = env.reset(options={"episode_index": config.episode})
    episode = env.episode
    agent.reset(seed=episode_seed(config.seed, episode.episode_id))
    recorder = EpisodeRecorder(out_dir, episode.episode_id)
    log = StepLog(out_dir / f"{episode.episode_id}_steps.jsonl")
    path = [env.agent_state.position.copy()]
    start = time.perf_counter()
    with tqdm(
        total=env.config.max_steps,
        desc=f"{config.method}: find {episode.object_category}",
        unit="step",
    ) as bar:
        while True:
            action = agent.act(obs)
            log.add(agent, obs, action, distance_to_goal_m=round(info["distance_to_goal"], 4))
            recorder.add(obs["rgb"], agent, episode.object_category, info)
            obs, _, terminated, truncated, info = env.step(action)
            path.append(env.agent_state.position.copy())
            bar.update(1)
            if terminated or truncated:
                break
    seconds = time.perf_counter() - start
    recorder.add(obs["rgb"], agent, episode.object_category, info)  # the outcome
    recorded = recorder.close(info)
    step_log = log.close()
    outcome = "success" if info["success"] else "failure"
    label = f"{config.method}: find {episode.object_category} -> {outcome}, SPL {info['spl']:.2f}"
    house = _house_map(env, path, out_dir, label)
    env.close()
    metrics = {
        "episode_id": episode.episode_id,
        "object_category": episode.object_category,
        **{
            k: info[k]
            for k in ("success", "spl", "soft_spl", "distance_to_goal", "steps", "collisions")
        },
        "path_length_m": info["path_length_m"],
        "geodesic_distance_m": episode.info.geodesic_distance,
        "seconds": round(seconds, 1),
        "video": str(recorded.video) if recorded.video else None,
        "final_map": str(recorded.final_map) if recorded.final_map else None,
        "house_map": str(house),
        "step_log": str(step_log),
        "provenance": provenance.as_dict(),
        "config": {k: str(v) if isinstance(v, Path) else v for k, v in asdict(config).items()},
    }
    write_json_atomic(out_dir / "metrics.json", metrics)
    return metrics
