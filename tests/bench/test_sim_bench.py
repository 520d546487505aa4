"""Simulator benchmarks: env steps and rendering report positive rates under their keys."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from fsenav.bench.render_bench import benchmark_render, synthetic_benchmark_scene
from fsenav.bench.sim_bench import benchmark_env_steps
from fsenav.core.observations import CameraConfig
from fsenav.sim.env import EnvConfig, ObjectNavEnv
from fsenav.sim.episode_generation import generate_scene_episodes
from fsenav.sim.renderer import RendererConfig
from fsenav.sim.toy_scenes import walled_room

SCENE = walled_room(
    6.0,
    4.0,
    wall_x_m=3.0,
    gap_z_m=(0.0, 1.0),
    objects=(("chair", (4.5, 0.0, 3.0), (5.0, 0.9, 3.5)),),
)
EPISODES, _ = generate_scene_episodes(SCENE, 2, np.random.default_rng(0))


@pytest.fixture(scope="module")
def env() -> Iterator[ObjectNavEnv]:
    e = ObjectNavEnv(
        EPISODES, lambda _: SCENE, EnvConfig(camera=CameraConfig(width_px=64, height_px=48))
    )
    yield e
    e.close()


def test_benchmark_reports_steps_per_second(env: ObjectNavEnv) -> None:
    """benchmark_env_steps returns a positive rate under the resolution's key."""
    out = benchmark_env_steps(env, num_steps=10)
    assert out["env_steps_per_s_64x48"] > 0 and out["steps"] == 10


def test_benchmark_reports_fps() -> None:
    """benchmark_render returns a positive median frame rate for the given size."""
    scene = synthetic_benchmark_scene(rooms_per_side=1)
    result = benchmark_render(
        scene, RendererConfig(CameraConfig(width_px=64, height_px=48)), frames=5
    )
    assert result["frames"] == 5 and result["width_px"] == 64
    assert float(result["fps_median"]) > 0.0
    assert result["triangles"] == scene.mesh.num_triangles
