"""Simulator speed: house generation, rendering at two sizes, env steps at 640x480.

``stress_*`` figures render the dense synthetic scene of the renderer's own benchmark
(~26k triangles), a harder case than the generated houses (3k-9k triangles).

With ``floors`` above 1 (homes houses of several storeys) ``scene_gen_s`` times those houses
and ``floor_stack_s`` adds the time to build their storeys' navigable grids joined by the
stairs (:class:`~fsenav.sim.floors.FloorStack`, what every env and episode generator builds
once per house).

Every figure is a median over repeated timings (machines here are noisy), measured on
generated houses of the ``val`` split's seed range.
"""

from __future__ import annotations

import math
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fsenav.bench.render_bench import benchmark_render, synthetic_benchmark_scene
from fsenav.core.observations import CameraConfig
from fsenav.sim.env import EnvConfig, ObjectNavEnv
from fsenav.sim.episode_generation import generate_split
from fsenav.sim.episodes import DatasetSceneLoader, load_split, scene_seeds
from fsenav.sim.floors import FloorStack
from fsenav.sim.houses import DEFAULT_WORLD, HouseConfig, generate_house, world_config
from fsenav.sim.renderer import RendererConfig


@dataclass(frozen=True)
class SimBenchConfig:
    """How much :func:`run_sim_benchmark` measures."""

    houses: int = 5
    """Generated houses timed for ``scene_gen_s`` (the first also hosts the other timings)."""
    frames: int = 200
    """Frames timed per resolution."""
    env_steps: int = 300
    """``env.step`` calls timed at 640x480."""
    seed: int = 0
    """Seed block of the val split's houses."""
    world: str = DEFAULT_WORLD
    """The house generator (:data:`fsenav.sim.houses.WORLDS`) whose houses are measured."""
    floors: int = 1
    """Storeys of the measured houses (:attr:`fsenav.sim.houses.HouseConfig.floors`)."""


def _median_generation_s(seeds: list[int], config: HouseConfig) -> float:
    times = []
    for s in seeds:
        t0 = time.perf_counter()
        generate_house(s, config)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _median_floor_stack_s(seeds: list[int], config: HouseConfig) -> float:
    times = []
    for s in seeds:
        scene = generate_house(s, config)
        t0 = time.perf_counter()
        FloorStack.from_scene(scene)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _random_step_times_s(env: ObjectNavEnv, num_steps: int, seed: int) -> list[float]:
    """Seconds of each :meth:`ObjectNavEnv.step` under random motion (resets not timed).

    Actions are drawn forward 60 %, left 20 %, right 20 % from a seeded generator (no STOP, so
    episodes end only by truncation).
    """
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    times = []
    for _ in range(num_steps):
        action = int(rng.choice([1, 2, 3], p=[0.6, 0.2, 0.2]))
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        times.append(time.perf_counter() - t0)
        if terminated or truncated:
            env.reset()
    return times


def benchmark_env_steps(env: ObjectNavEnv, num_steps: int = 200, seed: int = 0) -> dict[str, Any]:
    """Mean rate of :meth:`ObjectNavEnv.step` under random motion (see
    :func:`_random_step_times_s`).

    Returns:
        ``{"env_steps_per_s_<W>x<H>": float, "env_step_ms": float, "steps": int}``.
    """
    elapsed = 0.0
    for seconds in _random_step_times_s(env, num_steps, seed):
        elapsed += seconds
    cam = env.config.camera
    rate = num_steps / elapsed if elapsed > 0 else math.inf
    return {
        f"env_steps_per_s_{cam.width_px}x{cam.height_px}": rate,
        "env_step_ms": 1000.0 * elapsed / max(num_steps, 1),
        "steps": num_steps,
    }


def _env_step_rate(config: SimBenchConfig) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        generate_split(
            "val", 1, 5, config.seed, Path(tmp), world=config.world, floors=config.floors
        )
        env = ObjectNavEnv(
            load_split(tmp, "val"), DatasetSceneLoader(tmp, "val"), EnvConfig(semantic_sensor=True)
        )
        times = _random_step_times_s(env, config.env_steps, config.seed)
        env.close()
    median = statistics.median(times)
    return {"env_steps_per_s_640x480": 1.0 / median, "env_step_ms_640x480": 1e3 * median}


def run_sim_benchmark(config: SimBenchConfig = SimBenchConfig()) -> dict[str, Any]:
    """Measure the simulator and return one flat dict of figures (see the module docstring)."""
    seeds = scene_seeds("val", config.houses, config.seed)
    houses = world_config(config.world, config.floors)
    result: dict[str, Any] = {"scene_gen_s": _median_generation_s(seeds, houses)}
    if config.floors > 1:
        result["floor_stack_s"] = _median_floor_stack_s(seeds, houses)
    scene = generate_house(seeds[0], houses)
    result["triangles"] = scene.mesh.num_triangles
    for width, height in ((640, 480), (160, 120)):
        camera = CameraConfig(width_px=width, height_px=height)
        r = benchmark_render(scene, RendererConfig(camera), config.frames)
        result[f"render_fps_{width}x{height}"] = r["fps_median"]
        result[f"render_ms_{width}x{height}"] = r["ms_per_frame_median"]
        result["gl_renderer"] = r["gl_renderer"]

    stress = synthetic_benchmark_scene()
    result["stress_triangles"] = stress.mesh.num_triangles
    for width, height in ((640, 480), (160, 120)):
        camera = CameraConfig(width_px=width, height_px=height)
        r = benchmark_render(stress, RendererConfig(camera), config.frames)
        result[f"stress_render_fps_{width}x{height}"] = r["fps_median"]
    result.update(_env_step_rate(config))
    return result
