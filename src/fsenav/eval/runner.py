"""Run a method over a split's episodes in parallel processes, resumably.

Results land in ``OUT/episodes.jsonl``, one JSON object per finished episode, appended and
flushed by the parent process only (workers return records, never write), so an interrupted
run keeps every finished episode and a rerun skips them. ``OUT/summary.json`` and
``OUT/results.md`` are rewritten (atomically) at the end from the whole JSONL file. Each record
also carries the episode's failure class and the facts behind it (``outcome``,
``outcome_facts``; :mod:`fsenav.eval.outcomes`), which the summary counts.

Each worker process owns one environment and one agent; episodes are handed out grouped by
scene so a worker reuses its scene caches. Every episode gets its own agent seed derived from
the run seed and the episode id, so results do not depend on which worker ran what.

Who runs the chunks is a parameter of :func:`run_evaluation` (:data:`ChunkResults`): this
module's process pool by default, Ray tasks in :mod:`fsenav.eval.ray_runner`; both call
:func:`_run_chunk` in a worker set up by :func:`_init_worker`, so the records are the same.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import time
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import torch
from tqdm import tqdm

from fsenav.agent import AgentConfig, NavAgent
from fsenav.core.errors import FsenavError
from fsenav.core.observations import CameraConfig
from fsenav.eval.methods import (
    LEARNED,
    METHODS,
    UnknownMethodError,
    default_checkpoint,
    make_agent,
    needs_semantic_sensor,
)
from fsenav.eval.outcomes import (
    EpisodeFacts,
    OutcomeConfig,
    outcome_counts,
    outcome_summary,
    record_fields,
    steps_without_progress,
    verification_summary,
)
from fsenav.eval.provenance import Provenance, run_provenance
from fsenav.eval.report import (
    floor_table,
    group_records,
    markdown_table,
    outcome_table,
    summarize,
    summarize_by,
    summarize_by_floor,
    verification_table,
)
from fsenav.io.atomic import write_json_atomic, write_text_atomic
from fsenav.sim.env import EnvConfig, ObjectNavEnv
from fsenav.sim.episodes import EpisodeFileError, load_split, read_manifest, split_dir
from fsenav.sim.houses import UNNAMED_WORLD
from fsenav.sim.noise import NoiseConfig, noise_preset
from fsenav.verification import SCORE_LADDER, Verdict
from fsenav.viz.agent_view import EpisodeRecorder

DEFAULT_DATASET_DIR = Path("data/objectnav-homes")
"""Where a bare split name (``--split val``) is looked up: the committed dataset of the default
world (:data:`fsenav.sim.houses.DEFAULT_WORLD`); ``data/objectnav`` holds the simple world's."""

EPISODES_FILE = "episodes.jsonl"
SUMMARY_FILE = "summary.json"
TABLE_FILE = "results.md"


@dataclass(frozen=True)
class EvalConfig:
    """One evaluation run."""

    method: str
    """A name of :data:`fsenav.eval.methods.METHODS`."""
    split: str
    """A split name of ``dataset_dir`` or a folder written by ``fsenav dataset generate``."""
    out_dir: Path
    """Where the JSONL, summary and table go."""
    dataset_dir: Path = DEFAULT_DATASET_DIR
    """Dataset folder for bare split names."""
    episodes: int | None = None
    """Evaluate only the first N episodes of the split (all by default)."""
    workers: int = 2
    """Parallel worker processes."""
    seg: str = "learned"
    """Segmenter spec (``learned``, ``gt``, a checkpoint, ``module:callable``) of every
    map-based method alike, so that two runs with default settings differ only in the method
    (``gt``: ground truth, to isolate exploration from perception)."""
    video: bool = False
    """Write an MP4 per episode under ``OUT/videos``."""
    seed: int = 0
    """Run seed (each episode's agent seed derives from it and the episode id)."""
    camera: CameraConfig = field(default_factory=CameraConfig)
    """The camera the env renders and the agent reads (Habitat's 640x480 by default)."""
    checkpoint: Path | None = None
    """Policy checkpoint of fse/semexp/fse-no-frontier-map (default: the committed one of the
    dataset's world, the simple world's where it has none; the summary records the one used
    and the world it was trained in)."""
    outcomes: OutcomeConfig = field(default_factory=OutcomeConfig)
    """Thresholds of each episode's failure class (:mod:`fsenav.eval.outcomes`)."""
    agent: AgentConfig = field(default_factory=AgentConfig)
    """The settings of every map-based method's agent (mapper evidence, goal component size,
    verification before STOP); its camera is always ``camera``."""
    noise: str = "none"
    """Simulator noise preset (:data:`fsenav.sim.noise.NOISE_PRESETS`: actuation, depth, pose
    drift), seeded per episode from the run seed and the episode id."""
    elevation: bool = False
    """Give the agent the ``elevation`` observation (the env's ``elevation_sensor``), so that
    map-based agents follow storeys and stairs in multi-storey houses (Habitat's ObjectNav
    has no such sensor: off by default)."""

    @property
    def noise_config(self) -> NoiseConfig:
        """The resolved noise preset (raises UnknownNoisePresetError for an unknown name)."""
        return noise_preset(self.noise, self.seed)


def resolve_split(split: str, dataset_dir: Path) -> tuple[Path, str]:
    """``(dataset folder, split name)`` for ``--split NAME|DIR``.

    ``DIR`` may be a dataset folder holding one split, or a split folder itself
    (``DIR/<name>.json.gz``).

    Raises:
        FsenavError: nothing matches (the message says what was looked for).
    """
    path = Path(split)
    if path.is_dir():
        if (path / f"{path.name}.json.gz").exists():
            return path.parent, path.name
        splits = sorted(p.name for p in path.iterdir() if (p / f"{p.name}.json.gz").exists())
        if len(splits) == 1:
            return path, splits[0]
        raise FsenavError(
            f"{path} holds {len(splits)} splits ({', '.join(splits) or 'none'}); "
            "name the split folder itself"
        )
    if (dataset_dir / split / f"{split}.json.gz").exists():
        return dataset_dir, split
    raise FsenavError(
        f"unknown split {split!r}: no folder of that name and no {dataset_dir / split}; "
        "write one with `fsenav dataset generate`"
    )


def dataset_world(dataset_dir: Path, split: str) -> str:
    """The house generator (world) a split's scene manifest names; without one
    :data:`~fsenav.sim.houses.UNNAMED_WORLD` (such splits were written by the simple world)."""
    try:
        return read_manifest(split_dir(dataset_dir, split)).world
    except EpisodeFileError:
        return UNNAMED_WORLD


def resolve_checkpoint(config: EvalConfig, dataset_dir: Path, split: str) -> Path | None:
    """The policy checkpoint a learned method runs with: ``config.checkpoint``, else the
    committed one of the dataset's world (:func:`fsenav.eval.methods.default_checkpoint`);
    None for the other methods."""
    return world_checkpoint(config.method, config.checkpoint, dataset_dir, split)


def world_checkpoint(
    method: str, checkpoint: Path | None, dataset_dir: Path, split: str
) -> Path | None:
    """``checkpoint`` if given, else for a learned ``method`` the committed checkpoint of the
    split's world (what ``fsenav eval`` and ``fsenav demo`` run); None for the others."""
    if checkpoint is not None or method not in LEARNED:
        return checkpoint
    return default_checkpoint(method, dataset_world(dataset_dir, split))


def episode_seed(run_seed: int, episode_id: str) -> int:
    """A stable per-episode seed (CRC32 of the id, offset by the run seed)."""
    return (zlib.crc32(episode_id.encode("utf-8")) + 7919 * run_seed) % (2**31)


def read_done(path: Path) -> list[dict[str, Any]]:
    """Records already in a JSONL file; a torn last line (interrupted write) is dropped."""
    if not path.exists():
        return []
    records = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return records


def read_run_outcomes(run_dir: Path) -> dict[str, int]:
    """Episodes per outcome class of an ``fsenav eval`` folder's ``episodes.jsonl``.

    Records written before the taxonomy existed are classified from the fields they have
    (:func:`fsenav.eval.outcomes.record_outcome`); a folder without the file counts nothing.
    """
    return outcome_counts(read_done(run_dir / EPISODES_FILE))


# ----------------------------------------------------------------------------- workers

_WORKER: dict[str, Any] = {}


def _init_worker(config: EvalConfig, dataset_dir: str, split: str) -> None:
    torch.set_num_threads(1)
    _WORKER["run"] = (config, dataset_dir, split)
    env_cfg = EnvConfig(
        camera=config.camera,
        semantic_sensor=needs_semantic_sensor(config.seg),
        noise=config.noise_config,
        elevation_sensor=config.elevation,
    )
    _WORKER["env"] = ObjectNavEnv.from_dataset(dataset_dir, split, env_cfg)
    agent_cfg = replace(config.agent, camera=config.camera)
    world = dataset_world(Path(dataset_dir), split)
    _WORKER["agent"] = make_agent(config.method, config.seg, agent_cfg, config.checkpoint, world)
    _WORKER["config"] = config


def _run_one(index: int) -> dict[str, Any]:
    env, agent, config = _WORKER["env"], _WORKER["agent"], _WORKER["config"]
    obs, info = env.reset(options={"episode_index": index})
    episode = env.episode
    agent.reset(seed=episode_seed(config.seed, episode.episode_id))
    # Agents without a map (random walk) have nothing to draw beside the camera.
    recorder = _recorder(config, episode.episode_id) if hasattr(agent, "mapper") else None
    positions = [env.agent_state.position.tolist()]  # world (x, y, z), the start first
    floors = [info["floor"]] if "floor" in info else None  # storeys walked (multi-floor)
    start = time.perf_counter()
    while True:
        action = agent.act(obs)
        if recorder is not None:  # the frame the agent acted on, with the map it built from it
            recorder.add(obs["rgb"], agent, episode.object_category, info)
        obs, _, terminated, truncated, info = env.step(action)
        positions.append(env.agent_state.position.tolist())
        if floors is not None:
            floors = _walked(env, info, floors)
        if terminated or truncated:
            break
    if recorder is not None:  # a last frame showing the outcome
        recorder.add(obs["rgb"], agent, episode.object_category, info)
        recorder.close(info)
    record = _record(episode, info, terminated, time.perf_counter() - start, env.config)
    goal_floor = episode.info.goal_floor if floors is not None else None
    facts = EpisodeFacts(
        called_stop=bool(terminated),
        success=bool(info["success"]),
        distance_to_goal_m=float(info["distance_to_goal"]),
        steps=int(info["steps"]),
        max_steps=env.config.max_steps,
        # An agent without a map (random walk): "seen on the map" does not apply.
        goal_seen_on_map=agent.goal_category_seen if isinstance(agent, NavAgent) else None,
        steps_without_progress=steps_without_progress(positions, config.outcomes.stuck_radius_m),
        goal_floor=goal_floor,
        end_floor=int(info["floor"]) if goal_floor is not None else None,
    )
    record |= record_fields(facts, config.outcomes)
    if floors is not None:
        record |= floor_fields(episode, floors, int(info["floor"]))
    if isinstance(agent, NavAgent) and agent.config.verify.enabled:
        record["verdicts"] = [verdict_fields(v) for v in agent.state.verdicts]
    return record


def _walked(env: ObjectNavEnv, info: Mapping[str, Any], floors: list[int]) -> list[int]:
    """``floors`` with the env's storey appended when the agent stands on a storey's floor
    other than the last one's (stairs and landings do not count: a landing is the lower
    storey's in the env, so a look down the stairs from the landing is no change)."""
    stack = env.floors
    x_m, _, z_m = env.agent_state.position
    if stack is None or stack.on_stairs(float(x_m), float(z_m)) or info["floor"] == floors[-1]:
        return floors
    return [*floors, int(info["floor"])]


def floor_fields(episode: Any, floors: Sequence[int], end_floor: int) -> dict[str, Any]:
    """The storeys of one episode in a multi-floor house, as ``episodes.jsonl`` entries.

    ``start_floor`` / ``goal_floor`` / ``cross_floor`` come from the episode's info (absent
    in an episode that does not name its floors), ``floors_walked`` is the sequence of storeys
    whose floor the agent walked on (the start's first, one entry per change, stairs and
    landings left out: ``[0, 1]`` climbed once) and ``end_floor`` the env's storey where the
    episode ended, which the taxonomy's ``goal_on_another_floor`` compares with
    ``goal_floor``.

    Args:
        episode: the :class:`~fsenav.sim.episodes.ObjectNavEpisode`.
        floors: the storeys walked, in order.
        end_floor: the env's ``floor`` at the end.
    """
    out: dict[str, Any] = {"floors_walked": list(floors), "end_floor": end_floor}
    if episode.info.start_floor is not None and episode.info.goal_floor is not None:
        out["start_floor"] = int(episode.info.start_floor)
        out["goal_floor"] = int(episode.info.goal_floor)
        out["cross_floor"] = bool(episode.info.cross_floor)
    return out


def verdict_fields(verdict: Verdict) -> dict[str, Any]:
    """One verification before STOP as an ``episodes.jsonl`` entry (runs with ``--verify``);
    ``goal_pixels_by_score`` maps each score of :data:`fsenav.verification.SCORE_LADDER` (as
    text) to the goal pixels at it, for ``fsenav tune verify``."""
    ladder = verdict.evidence.goal_pixels_by_score
    return {
        "confirmed": verdict.confirmed,
        "component_pixels": verdict.evidence.component_pixels,
        "goal_pixels": verdict.evidence.goal_pixels,
        "goal_pixels_by_score": {f"{s:g}": n for s, n in zip(SCORE_LADDER, ladder, strict=True)},
        "views": verdict.views,
        "steps": verdict.steps,
    }


def _recorder(config: EvalConfig, episode_id: str) -> Any:
    if not config.video:
        return None

    return EpisodeRecorder(config.out_dir / "videos", episode_id)


def _record(
    episode: Any, info: dict[str, Any], stopped: bool, seconds: float, env_config: Any
) -> dict[str, Any]:
    return {
        "episode_id": episode.episode_id,
        "scene_id": episode.scene_id,
        "object_category": episode.object_category,
        "geodesic_distance": episode.info.geodesic_distance,
        "success": float(info["success"]),
        "spl": float(info["spl"]),
        "soft_spl": float(info["soft_spl"]),
        "distance_to_goal": float(info["distance_to_goal"]),
        "success_no_stop": float(info["distance_to_goal"] < env_config.success_distance_m),
        "called_stop": bool(stopped),
        "steps": int(info["steps"]),
        "path_length_m": float(info["path_length_m"]),
        "collisions": int(info["collisions"]),
        "seconds": round(seconds, 3),
    }


def _run_chunk(indices: Sequence[int]) -> list[dict[str, Any]]:
    return [_run_one(i) for i in indices]


def run_chunk_in_worker(
    config: EvalConfig, dataset_dir: str, split: str, indices: Sequence[int]
) -> list[dict[str, Any]]:
    """The records of episodes ``indices`` run by this process's env and agent.

    What a task of a long-lived worker process calls (a Ray task): the env and agent are built
    on the first call and kept for the next chunks of the same run, as a pool worker keeps
    them; a chunk of another run (config, dataset or split) builds them anew.
    """
    if _WORKER.get("run") != (config, dataset_dir, split):
        if "env" in _WORKER:
            _WORKER["env"].close()
        _init_worker(config, dataset_dir, split)
    return _run_chunk(indices)


# ----------------------------------------------------------------------------- parent


def _pending_chunks(episodes: Sequence[Any], done_ids: set[str]) -> list[list[int]]:
    """Indices of episodes still to run, one chunk per scene (scene caches stay warm)."""
    by_scene: dict[str, list[int]] = {}
    for index, ep in enumerate(episodes):
        if ep.episode_id not in done_ids:
            by_scene.setdefault(ep.scene_id, []).append(index)
    chunks = []
    for indices in by_scene.values():
        chunks += [indices[k : k + 5] for k in range(0, len(indices), 5)]
    return chunks


ChunkResults = Callable[[EvalConfig, Path, str, list[list[int]]], Iterator[list[dict[str, Any]]]]
"""``(config, dataset folder, split, chunks of episode indices) -> each chunk's records``, in
the order the chunks finish: who runs the episodes of :func:`run_evaluation`."""


def pool_results(
    config: EvalConfig, dataset_dir: Path, split: str, chunks: list[list[int]]
) -> Iterator[list[dict[str, Any]]]:
    """:data:`ChunkResults` of ``config.workers`` spawned processes (1: this process)."""
    init_args = (config, str(dataset_dir), split)
    if config.workers <= 1:
        _init_worker(*init_args)
        for chunk in chunks:
            yield _run_chunk(chunk)
        _WORKER["env"].close()
        return
    ctx = mp.get_context("spawn")
    with ctx.Pool(config.workers, initializer=_init_worker, initargs=init_args) as pool:
        yield from pool.imap_unordered(_run_chunk, chunks)


def run_evaluation(
    config: EvalConfig, progress: bool = True, results: ChunkResults = pool_results
) -> dict[str, Any]:
    """Evaluate ``config.method`` and write the JSONL, summary and table; returns the summary.

    ``results`` runs the pending chunks (:func:`pool_results`: local processes); whatever runs
    them, this process alone appends their records to ``OUT/episodes.jsonl``.
    """
    if config.method not in METHODS:
        raise UnknownMethodError(f"unknown method {config.method!r}; known: {', '.join(METHODS)}")
    noise_preset(config.noise)  # an unknown preset fails here, not in every worker
    dataset_dir, split = resolve_split(config.split, config.dataset_dir)
    config = replace(
        config,
        checkpoint=resolve_checkpoint(config, dataset_dir, split),
        agent=replace(config.agent, camera=config.camera),  # the summary records what ran
    )
    episodes = load_split(dataset_dir, split)
    if config.episodes is not None:
        episodes = episodes[: config.episodes]
    wanted = {ep.episode_id for ep in episodes}
    config.out_dir.mkdir(parents=True, exist_ok=True)
    jsonl = config.out_dir / EPISODES_FILE
    done = [r for r in read_done(jsonl) if r.get("episode_id") in wanted]
    chunks = _pending_chunks(episodes, {r["episode_id"] for r in done})
    start = time.perf_counter()
    bar = tqdm(
        total=len(episodes), initial=len(done), desc=config.method, unit="ep", disable=not progress
    )
    with open(jsonl, "a", encoding="utf-8") as out:
        for records in results(config, dataset_dir, split, chunks):
            for rec in records:
                out.write(json.dumps(rec) + "\n")
                done.append(rec)
            out.flush()
            os.fsync(out.fileno())
            bar.update(len(records))
            bar.set_postfix(SR=f"{sum(r['success'] for r in done) / len(done):.2f}")
    bar.close()
    provenance = run_provenance(
        config.method, config.seg, config.checkpoint, dataset_world(dataset_dir, split)
    )
    seconds = time.perf_counter() - start
    return write_summary(config, split, done, seconds, provenance=provenance)


def failure_counts(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """How episodes ended: STOP at the wrong place, time-outs, and path length over geodesic.

    ``path_over_geodesic`` is the mean of ``path_length_m / geodesic_distance`` over successful
    episodes (1 = the shortest path; what SPL penalises), None when none succeeded.
    """
    wrong = sum(1 for r in records if r["called_stop"] and not r["success"])
    timeouts = sum(1 for r in records if not r["called_stop"])
    ratios = [r["path_length_m"] / r["geodesic_distance"] for r in records if r["success"]]
    return {
        "wrong_stops": wrong,
        "timeouts": timeouts,
        "path_over_geodesic": sum(ratios) / len(ratios) if ratios else None,
    }


def write_summary(
    config: EvalConfig,
    split: str,
    records: list[dict[str, Any]],
    seconds: float,
    extra: Mapping[str, Any] | None = None,
    provenance: Provenance | None = None,
) -> dict[str, Any]:
    """Write ``summary.json`` and ``results.md`` for ``records``; returns the summary.

    ``extra`` adds entries to the summary (a host's own facts: ``fsenav habitat-eval`` writes
    its config and the episodes it skipped there). ``provenance`` (where the policy and
    segmenter were trained, the episodes' world) goes in both files, so that a figure of the
    simple world's checkpoints on homes episodes says so.
    """
    records = sorted(records, key=lambda r: r["episode_id"])
    summary = summarize(records)
    summary["method"] = config.method
    summary["split"] = split
    summary["seg"] = config.seg if config.method != "random-walk" else "-"  # it sees no pixels
    summary["per_category"] = summarize_by(records, "object_category")
    by_floor = summarize_by_floor(records)
    if by_floor is not None:
        summary["by_floor"] = by_floor
    summary.update(failure_counts(records))
    summary["outcomes"] = outcome_summary(records)
    by_category = group_records(records, "object_category")
    summary["outcomes_per_category"] = {c: outcome_summary(r) for c, r in by_category.items()}
    verification = verification_summary(records)
    if verification is not None:
        summary["verification"] = verification
    summary["seconds_this_run"] = round(seconds, 1)
    summary["config"] = {k: str(v) if isinstance(v, Path) else v for k, v in asdict(config).items()}
    summary["noise_model"] = asdict(config.noise_config)  # the preset's parameters
    if provenance is not None:
        summary["provenance"] = provenance.as_dict()
    if extra is not None:
        summary.update(extra)
    write_json_atomic(config.out_dir / SUMMARY_FILE, summary)
    noise = f", noise: {config.noise}" if config.noise != "none" else ""
    title = (
        f"# {config.method} on {split} ({len(records)} episodes, segmentation: {config.seg}"
        f"{noise})\n\n"
    )
    if provenance is not None:
        title += provenance.text() + "\n\n"
    table = markdown_table({config.method: summary}, extra_columns=("success_no_stop",))
    per_cat = markdown_table(summary["per_category"], first_column="category")
    outcomes = outcome_table({config.method: outcome_counts(records)})
    outcomes_per_cat = outcome_table(
        {c: outcome_counts(r) for c, r in by_category.items()}, first_column="category"
    )
    note = (
        "\nSR, SPL, SoftSPL and DTG follow Habitat (success = STOP within 0.1 m of a goal view "
        "point), with 95% intervals (Wilson for SR, normal for the rest). `success_no_stop` is "
        "the reference code's looser count (within 0.1 m at the end, STOP not required). "
        "Outcomes: one class per episode, the first that holds in column order "
        "(`fsenav.eval.outcomes`).\n"
    )
    text = (
        title + table + "\n## Per category\n\n" + per_cat + "\n## Outcomes\n\n" + outcomes
        + "\n## Outcomes per category\n\n" + outcomes_per_cat
    )  # fmt: skip
    if by_floor is not None:
        text += "\n## Same- and cross-floor episodes\n\n" + floor_table(
            {config.method: summary}, "method"
        )
    if verification is not None:
        text += "\n## Verification before STOP\n\n" + verification_table({config.method: summary})
    write_text_atomic(config.out_dir / TABLE_FILE, text + note)
    return summary
