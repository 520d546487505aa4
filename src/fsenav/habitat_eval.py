"""Evaluate an fsenav method inside habitat-lab: its Env, its episodes, its own metrics.

``fsenav habitat-eval --config CONFIG`` runs here. The Env is habitat-lab's, built from the
config as ``habitat.Benchmark`` builds it (:func:`fsenav.adapters.habitat.open_env`), and each
episode runs as ``Benchmark.local_evaluate`` runs one
(:func:`fsenav.adapters.habitat.run_episode`); ``Benchmark.evaluate`` itself is not called
because it returns only the mean of each metric and runs every episode of the dataset,
where fsenav needs each episode's metrics and must skip the episodes of categories that are
no fsenav goal (15 of MP3D's 21). Those are counted per category in the summary.

The agent is the one ``fsenav eval`` builds (:func:`fsenav.eval.methods.make_agent`), with the
camera of the config's sensors. The output is ``fsenav eval``'s: ``OUT/episodes.jsonl`` (one
record per episode, the same fields, appended and flushed as each episode ends, so that a
rerun skips finished episodes), ``OUT/summary.json`` and ``OUT/results.md``, both written by
:func:`fsenav.eval.runner.write_summary`; ``summary.json`` adds a ``habitat`` entry (config,
habitat-lab version, camera, skipped episodes). The metrics are habitat-lab's ``success``,
``spl``, ``softspl`` and ``distance_to_goal``; the path length is summed from the ``gps``
readings the agent saw.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Mapping
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any, Final

from tqdm import tqdm

from fsenav.adapters.habitat import (
    HABITAT_SENSORS,
    EpisodeResult,
    HabitatAgentAdapter,
    HabitatConfigError,
    HabitatRun,
    check_camera,
    dataset_split,
    fsenav_goal_name,
    geodesic_distance_m,
    max_episode_steps,
    open_env,
    run_episode,
    success_distance_m,
)
from fsenav.agent import NavAgent
from fsenav.core.errors import FsenavError
from fsenav.core.habitat import MAX_EPISODE_STEPS, SUCCESS_DISTANCE_M
from fsenav.core.observations import CameraConfig
from fsenav.eval.methods import LEARNED, METHODS, UnknownMethodError, default_checkpoint, make_agent
from fsenav.eval.outcomes import EpisodeFacts, record_fields, steps_without_progress
from fsenav.eval.provenance import run_provenance
from fsenav.eval.runner import (
    EPISODES_FILE,
    EvalConfig,
    episode_seed,
    read_done,
    verdict_fields,
    write_summary,
)

DEFAULT_METHOD: Final[str] = "fse"
"""The method ``fsenav habitat-eval`` runs unless told otherwise: the paper's."""

HABITAT_METRICS: Final[dict[str, str]] = {
    "success": "success",
    "spl": "spl",
    "soft_spl": "softspl",
    "distance_to_goal": "distance_to_goal",
}
"""``episodes.jsonl`` field -> the habitat-lab measure it is read from."""


def _metric(metrics: Mapping[str, Any], key: str) -> float:
    if key not in metrics:
        raise HabitatConfigError(
            f"habitat's metrics ({', '.join(sorted(metrics))}) lack {key!r}; add its measure to "
            "habitat.task.measurements (ObjectNav's: distance_to_goal, success, spl, soft_spl)"
        )
    return float(metrics[key])


def episode_record(
    episode: Any,
    result: EpisodeResult,
    config: EvalConfig,
    success_distance: float,
    max_steps: int,
    agent: Any,
) -> dict[str, Any]:
    """One ``episodes.jsonl`` record of ``fsenav eval``'s shape from a habitat-lab episode.

    ``object_category`` is fsenav's name of the goal (``couch``), ``dataset_category`` the
    dataset's (``sofa``); ``habitat_metrics`` keeps every scalar habitat-lab reported.
    """
    metrics = result.metrics
    record: dict[str, Any] = {
        "episode_id": str(episode.episode_id),
        "scene_id": str(episode.scene_id),
        "object_category": fsenav_goal_name(str(episode.object_category)),
        "dataset_category": str(episode.object_category),
        "geodesic_distance": geodesic_distance_m(episode),
    }
    record |= {field: _metric(metrics, key) for field, key in HABITAT_METRICS.items()}
    distance = record["distance_to_goal"]
    record |= {
        "success_no_stop": float(distance < success_distance),
        "called_stop": result.called_stop,
        "steps": result.steps,
        "path_length_m": result.path_length_m,
        "seconds": round(result.seconds, 3),
        "habitat_metrics": {
            k: float(v)
            for k, v in metrics.items()
            if isinstance(v, int | float) and math.isfinite(v)
        },
    }
    collisions = metrics.get("collisions")
    if isinstance(collisions, Mapping) and "count" in collisions:
        record["collisions"] = int(collisions["count"])
    # An episode habitat ended early (its max_episode_seconds) counts as reaching its limit.
    limit = max_steps if result.called_stop or result.steps >= max_steps else result.steps
    facts = EpisodeFacts(
        called_stop=result.called_stop,
        success=bool(record["success"]),
        distance_to_goal_m=distance,
        steps=result.steps,
        max_steps=limit,
        goal_seen_on_map=agent.goal_category_seen if isinstance(agent, NavAgent) else None,
        steps_without_progress=steps_without_progress(
            result.positions_xyz, config.outcomes.stuck_radius_m
        ),
    )
    record |= record_fields(facts, config.outcomes)
    if isinstance(agent, NavAgent) and agent.config.verify.enabled:
        record["verdicts"] = [verdict_fields(v) for v in agent.state.verdicts]
    return record


def _split_name(config_path: Path, run: HabitatRun) -> str:
    return f"{Path(config_path).stem}:{dataset_split(run.config)}"


def habitat_summary(config_path: Path, run: HabitatRun) -> dict[str, Any]:
    """The ``habitat`` entry of ``summary.json``: what ran and what was skipped."""
    return {
        "config": str(config_path),
        "habitat_lab_version": run.version,
        "camera": asdict(run.camera),
        "actions": {str(k): v for k, v in run.actions.items()},
        "episodes_of_fsenav_goals": len(run.episodes),
        "skipped_episodes": sum(run.skipped.values()),
        "skipped_by_category": dict(sorted(run.skipped.items())),
        "not_fsenav_goals": list(run.goals.not_goals),
        "goal_ids": {str(k): v for k, v in sorted(run.goals.ids.items())},
    }


def check_config(config: EvalConfig) -> None:
    """Refuse what habitat-eval cannot run, in one line.

    Raises:
        UnknownMethodError: the method is not known.
        FsenavError: ``seg="gt"`` (habitat's semantic sensor gives instance ids, not fsenav
            categories) or a simulator noise preset (habitat's sensors are the config's).
    """
    if config.method not in METHODS:
        raise UnknownMethodError(f"unknown method {config.method!r}; known: {', '.join(METHODS)}")
    if config.seg == "gt":
        raise FsenavError(
            "--seg gt needs fsenav's category ids in the semantic frame; habitat's semantic "
            "sensor gives scene instance ids: use learned, FILE.pt or module:fn"
        )
    if config.noise != "none":
        raise FsenavError("--noise is fsenav's simulator's; habitat's sensors are the config's")


def run_habitat_evaluation(
    config_path: Path,
    config: EvalConfig,
    agent_camera: CameraConfig | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Evaluate ``config.method`` on the episodes of a habitat-lab config; returns the summary.

    Args:
        config_path: a habitat-lab config (a file, or a path habitat-lab resolves in its own
            config folder such as ``benchmark/nav/objectnav/objectnav_hm3d.yaml``).
        config: method, segmenter, checkpoint, agent settings, seed, ``episodes`` (the first N
            episodes of fsenav goals) and ``out_dir``; its split and camera are replaced by
            the config's.
        agent_camera: a camera the agent must have; refused unless it equals the config's
            sensors' (None: build the agent with the config's camera).
        progress: show a progress bar.

    Raises:
        HabitatMissingError: habitat-lab or habitat-sim is not installed.
        HabitatConfigError: the config is unreadable, its RGB and depth sensors differ, or
            ``agent_camera`` differs from them.
    """
    check_config(config)
    run = open_env(config_path)
    try:
        if agent_camera is not None:
            check_camera(agent_camera, run.camera)
        return _evaluate(config_path, config, run, progress)
    finally:
        run.env.close()


def _evaluate(
    config_path: Path, config: EvalConfig, run: HabitatRun, progress: bool
) -> dict[str, Any]:
    checkpoint = config.checkpoint
    if checkpoint is None and config.method in LEARNED:
        checkpoint = default_checkpoint(config.method)
    config = replace(
        config,
        split=_split_name(config_path, run),
        camera=run.camera,
        agent=replace(config.agent, camera=run.camera),
        checkpoint=checkpoint,
        workers=1,
    )
    agent = make_agent(config.method, config.seg, config.agent, config.checkpoint)
    adapter = HabitatAgentAdapter(
        agent,
        run.categories,
        other_categories=True,
        action_names=run.actions,
        sensors=HABITAT_SENSORS,
    )
    episodes = run.episodes[: config.episodes] if config.episodes is not None else run.episodes
    wanted = {str(ep.episode_id) for ep in episodes}
    config.out_dir.mkdir(parents=True, exist_ok=True)
    jsonl = config.out_dir / EPISODES_FILE
    done = [r for r in read_done(jsonl) if r.get("episode_id") in wanted]
    finished = {r["episode_id"] for r in done}
    success_distance = success_distance_m(run.config, SUCCESS_DISTANCE_M)
    max_steps = max_episode_steps(run.config, MAX_EPISODE_STEPS)
    start = time.perf_counter()
    bar = tqdm(
        total=len(episodes), initial=len(done), desc=config.method, unit="ep", disable=not progress
    )
    with open(jsonl, "a", encoding="utf-8") as out:
        for episode in episodes:
            episode_id = str(episode.episode_id)
            if episode_id in finished:
                continue
            seed = episode_seed(config.seed, episode_id)
            result = run_episode(run.env, adapter, episode, seed=seed)
            record = episode_record(episode, result, config, success_distance, max_steps, agent)
            out.write(json.dumps(record) + "\n")
            out.flush()
            os.fsync(out.fileno())
            done.append(record)
            bar.update(1)
            bar.set_postfix(SR=f"{sum(r['success'] for r in done) / len(done):.2f}")
    bar.close()
    extra = {"habitat": habitat_summary(config_path, run)}
    provenance = run_provenance(config.method, config.seg, config.checkpoint, None)
    seconds = time.perf_counter() - start
    return write_summary(config, config.split, done, seconds, extra, provenance)
