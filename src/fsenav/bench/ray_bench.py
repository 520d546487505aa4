"""Evaluation throughput of Ray tasks against the process pool: ``fsenav bench ray``.

The same evaluation (method, episodes, seed, frame size) runs alternately with
``config.workers`` spawned processes (``fsenav eval --workers N``) and as Ray tasks on a fresh
local Ray of ``config.workers`` CPUs (``fsenav eval --ray --workers N``), pool first, so that a
load on the machine that comes and goes hits both alike; each run writes into its own temporary
folder. Figures are medians over the runs of each kind:

- ``*_episodes_per_s``: episodes over the runner's own clock (``seconds_this_run`` of the
  summary: from the first chunk handed out to the last record written), which includes
  starting the workers and building their envs and agents, but not Ray's own start;
- ``*_wall_s``: the whole call, Ray's start and stop included (a cluster that is already up
  does not pay them);
- ``ray_over_pool``: the ratio of the two episode rates.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fsenav.cluster.session import LOCAL
from fsenav.core.observations import CameraConfig
from fsenav.eval.ray_runner import run_evaluation_on_ray
from fsenav.eval.runner import DEFAULT_DATASET_DIR, EvalConfig, run_evaluation

DEFAULT_DATASET = Path(__file__).resolve().parents[3] / DEFAULT_DATASET_DIR
"""The committed dataset ``fsenav eval`` reads, in this checkout whatever the working folder."""


@dataclass(frozen=True)
class RayBenchConfig:
    """What :func:`run_ray_benchmark` evaluates, and how often."""

    method: str = "frontier"
    """Method evaluated (ground-truth segmentation)."""
    episodes: int = 20
    """First episodes of the val split per run (20: four chunks of five, one scene)."""
    repeats: int = 3
    """Runs of each kind, alternating pool, Ray, pool, Ray..."""
    workers: int = 2
    """Pool processes, and CPUs of the local Ray."""
    camera: CameraConfig = field(default_factory=CameraConfig)
    """The camera (``fsenav eval``'s: 640x480)."""
    dataset_dir: Path = DEFAULT_DATASET
    """Dataset holding the val split."""


def _one_run(config: RayBenchConfig, on_ray: bool) -> tuple[float, float]:
    """``(episodes per second of the runner's clock, wall seconds)`` of one evaluation."""
    with tempfile.TemporaryDirectory(prefix="fsenav-bench-ray-") as tmp:
        eval_config = EvalConfig(
            config.method,
            str(config.dataset_dir / "val"),
            Path(tmp),
            episodes=config.episodes,
            workers=config.workers,
            seg="gt",
            camera=config.camera,
        )
        start = time.perf_counter()
        if on_ray:
            summary = run_evaluation_on_ray(eval_config, LOCAL, progress=False)
        else:
            summary = run_evaluation(eval_config, progress=False)
        wall_s = time.perf_counter() - start
    return summary["episodes"] / summary["seconds_this_run"], wall_s


def run_ray_benchmark(config: RayBenchConfig = RayBenchConfig()) -> dict[str, Any]:
    """Run the interleaved evaluations and return one flat dict (see the module docstring)."""
    runs: dict[bool, list[tuple[float, float]]] = {False: [], True: []}
    for _ in range(config.repeats):
        for on_ray in (False, True):
            runs[on_ray].append(_one_run(config, on_ray))
    pool_rate = statistics.median(rate for rate, _ in runs[False])
    ray_rate = statistics.median(rate for rate, _ in runs[True])
    return {
        "method": config.method,
        "episodes_per_run": config.episodes,
        "runs_each": config.repeats,
        "workers": config.workers,
        "pool_episodes_per_s": pool_rate,
        "ray_episodes_per_s": ray_rate,
        "ray_over_pool": ray_rate / pool_rate,
        "pool_wall_s": statistics.median(wall for _, wall in runs[False]),
        "ray_wall_s": statistics.median(wall for _, wall in runs[True]),
        "pool_episodes_per_s_runs": [round(rate, 3) for rate, _ in runs[False]],
        "ray_episodes_per_s_runs": [round(rate, 3) for rate, _ in runs[True]],
    }
