"""Agent speed: mapper, frontier extraction + scoring, planner, and whole ``act()`` calls.

Component figures come from each component's own benchmark (medians over synthetic inputs at
the agent's processing sizes: 160x120 processed frames, a 480x480 local map, 16 categories).
``agent_steps_per_s`` times complete :meth:`NavAgent.act` calls with ground-truth
semantics on committed val episodes at Habitat's 640x480, rendering excluded (with
``elevation`` and a multi-storey dataset: the floor-aware agent's storeys and stairs too).
``agent_step_cpu_ms`` is the median CPU time of the process per call: on a machine whose
cores are busy with other work the wall-clock figures include the waits for a core, the CPU
time much less so.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fsenav.agent import NavAgent
from fsenav.bench.frontier_bench import benchmark_frontier
from fsenav.bench.mapper_bench import benchmark_mapper
from fsenav.bench.planner_bench import benchmark_planner
from fsenav.eval.runner import DEFAULT_DATASET_DIR
from fsenav.perception.segmenter import GroundTruthSegmenter
from fsenav.policy.classical import NearestFrontierSelector
from fsenav.sim.env import EnvConfig, ObjectNavEnv

DEFAULT_DATASET = Path(__file__).resolve().parents[3] / DEFAULT_DATASET_DIR
"""The committed dataset ``fsenav eval`` reads, in this checkout whatever the working folder."""


@dataclass(frozen=True)
class AgentBenchConfig:
    """How much :func:`run_agent_benchmark` measures."""

    episodes: int = 4
    """Val episodes whose ``act()`` calls are timed."""
    max_steps: int = 150
    """Steps per episode at most."""
    dataset_dir: Path = DEFAULT_DATASET
    """Dataset holding the val split (``data/objectnav-homes-2floors``: two-storey houses)."""
    elevation: bool = False
    """Give the agent the ``elevation`` observation, so that it follows storeys and maps
    stairs (the env's ``elevation_sensor``)."""


def _agent_step_times(config: AgentBenchConfig) -> tuple[list[float], list[float]]:
    """Wall and CPU seconds of each ``act()`` call (CPU: the process's, all threads)."""
    env_config = EnvConfig(semantic_sensor=True, elevation_sensor=config.elevation)
    env = ObjectNavEnv.from_dataset(config.dataset_dir, "val", env_config)
    agent = NavAgent(NearestFrontierSelector(), GroundTruthSegmenter())
    times: list[float] = []
    cpu: list[float] = []
    for index in range(config.episodes):
        obs, _ = env.reset(options={"episode_index": index * 20})
        agent.reset(seed=index)
        for _ in range(config.max_steps):
            t0, c0 = time.perf_counter(), time.process_time()
            action = agent.act(obs)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    env.close()
    return times, cpu


def run_agent_benchmark(config: AgentBenchConfig = AgentBenchConfig()) -> dict[str, Any]:
    """Measure the agent and return one flat dict of medians (see the module docstring)."""
    mapper = benchmark_mapper()
    frontier = benchmark_frontier()
    planner = benchmark_planner()
    times, cpu = _agent_step_times(config)
    median = statistics.median(times)
    return {
        "mapper_ms": mapper["mapper_ms"],
        "frontier_ms": frontier["frontier_ms"],
        "planner_ms": planner["planner_ms"],
        "agent_step_ms": 1e3 * median,
        "agent_step_p90_ms": 1e3 * sorted(times)[int(0.9 * (len(times) - 1))],
        "agent_steps_per_s": 1.0 / median,
        "agent_step_cpu_ms": 1e3 * statistics.median(cpu),
        "agent_steps_timed": len(times),
    }
