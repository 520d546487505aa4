"""ObjectNavEnv keeps the gymnasium contract and Habitat's observations and metrics."""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator
from dataclasses import replace

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from fsenav.core.geometry import heading_to_quaternion
from fsenav.core.observations import CameraConfig
from fsenav.sim.env import EnvConfig, ObjectNavEnv
from fsenav.sim.episode_generation import generate_scene_episodes
from fsenav.sim.kinematics import Action, ActuationNoiseConfig
from fsenav.sim.noise import DepthNoiseConfig
from fsenav.sim.oracle import oracle_action
from fsenav.sim.scene import Scene
from fsenav.sim.toy_scenes import walled_room

OBJECTS = (
    ("chair", (4.5, 0.0, 3.0), (5.0, 0.9, 3.5)),
    ("bed", (0.5, 0.0, 2.5), (2.5, 0.6, 3.9)),
    ("tv", (5.8, 0.5, 0.5), (5.95, 1.2, 1.5)),
)
SCENE = walled_room(6.0, 4.0, wall_x_m=3.0, gap_z_m=(0.0, 1.0), objects=OBJECTS)
EPISODES, _ = generate_scene_episodes(SCENE, 6, np.random.default_rng(0))
SMALL = EnvConfig(camera=CameraConfig(width_px=64, height_px=48), semantic_sensor=True)


def _load(scene_id: str) -> Scene:
    return SCENE


@pytest.fixture(scope="module")
def env() -> Iterator[ObjectNavEnv]:
    e = ObjectNavEnv(EPISODES, _load, SMALL)
    yield e
    e.close()


def _oracle_action(env: ObjectNavEnv, info: dict) -> Action:
    """The simulator's shortest-path follower on the episode's goal field."""
    return oracle_action(
        env.agent_state,
        env.goal_distance_field,
        env.navgrid,
        env.config.kinematics,
        env.config.success_distance_m,
    )


def test_check_env_passes() -> None:
    """gymnasium's env checker accepts the env (Dict of images, noise on)."""
    cfg = EnvConfig(
        camera=CameraConfig(width_px=32, height_px=24),
        semantic_sensor=True,
        actuation_noise=ActuationNoiseConfig(),
        depth_noise=DepthNoiseConfig(),
    )
    e = ObjectNavEnv(EPISODES, _load, cfg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(e, skip_render_check=True)
    e.close()


def test_observations_have_habitat_shapes_and_types(env: ObjectNavEnv) -> None:
    """rgb uint8 (H,W,3), depth float32 (H,W,1) in [0, 1], objectgoal int64 (1,), gps float32
    (2,) zero at the start, compass float32 (1,), semantic int32 (H,W,1) category ids."""
    obs, info = env.reset(seed=0)
    assert obs["rgb"].shape == (48, 64, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (48, 64, 1) and obs["depth"].dtype == np.float32
    assert obs["depth"].min() >= 0.0 and obs["depth"].max() <= 1.0
    assert obs["objectgoal"].dtype == np.int64 and obs["objectgoal"].shape == (1,)
    assert obs["objectgoal"][0] == env.episode.goal_task_id
    assert obs["gps"].dtype == np.float32 and np.allclose(obs["gps"], 0.0)
    assert obs["compass"].dtype == np.float32 and obs["compass"][0] == pytest.approx(0.0)
    assert obs["semantic"].dtype == np.int32 and obs["semantic"].shape == (48, 64, 1)
    assert env.observation_space.contains(obs)
    assert info["distance_to_goal"] == pytest.approx(env.episode.info.geodesic_distance, rel=0.03)


def test_same_seed_same_observations() -> None:
    """With actuation and depth noise on, the same seed and actions give identical
    observations; another seed gives different ones."""
    cfg = EnvConfig(
        camera=CameraConfig(width_px=32, height_px=24),
        actuation_noise=ActuationNoiseConfig(),
        depth_noise=DepthNoiseConfig(),
    )
    actions = [1, 1, 2, 1, 3, 1, 1]

    def run(seed: int) -> list[np.ndarray]:
        e = ObjectNavEnv(EPISODES, _load, cfg)
        obs, _ = e.reset(seed=seed)
        out = [obs["depth"].copy()]
        for a in actions:
            obs, *_ = e.step(a)
            out += [obs["depth"].copy(), obs["gps"].copy()]
        e.close()
        return out

    a, b, c = run(7), run(7), run(8)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))


def test_gps_and_compass_follow_the_pose(env: ObjectNavEnv) -> None:
    """Four forward steps in open space read gps ~[1, 0]; a left turn reads compass +30 deg,
    then a step forward moves gps to the left (negative right component)."""
    facing_plus_x = heading_to_quaternion(-math.pi / 2)
    start = replace(
        EPISODES[0],
        episode_id="gps",
        start_position=(0.5, 0.0, 1.5),
        start_rotation=(facing_plus_x[0], facing_plus_x[1], facing_plus_x[2], facing_plus_x[3]),
    )
    obs, _ = env.reset(options={"episode": start})
    for _ in range(4):
        obs, _, _, _, info = env.step(Action.MOVE_FORWARD)
    assert not info["collided"]
    assert obs["gps"] == pytest.approx([1.0, 0.0], abs=1e-5)
    assert env.agent_state.position == pytest.approx([1.5, 0.0, 1.5], abs=1e-9)
    obs, *_ = env.step(Action.TURN_LEFT)
    assert obs["compass"][0] == pytest.approx(math.radians(30.0), abs=1e-6)
    obs, *_ = env.step(Action.MOVE_FORWARD)
    assert obs["gps"][0] == pytest.approx(1.0 + 0.25 * math.cos(math.radians(30)), abs=1e-5)
    assert obs["gps"][1] == pytest.approx(-0.25 * math.sin(math.radians(30)), abs=1e-5)


@pytest.mark.parametrize("index", range(len(EPISODES)))
def test_oracle_succeeds_with_spl_near_one(env: ObjectNavEnv, index: int) -> None:
    """A greedy oracle on the geodesic field that calls STOP within 0.1 m gets success 1 and
    SPL >= 0.8 (30-degree turns lengthen the path slightly); terminated, not truncated."""
    _, info = env.reset(options={"episode_index": index})
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(_oracle_action(env, info))
    assert terminated and not truncated
    assert info["success"] == 1.0
    assert info["spl"] >= 0.8
    assert info["soft_spl"] >= 0.8


def test_early_stop_fails_with_spl_zero(env: ObjectNavEnv) -> None:
    """STOP at the start (>= 1 m from the goal) gives success 0 and SPL 0 and ends the
    episode; stepping again needs a reset."""
    env.reset(options={"episode_index": 0})
    env.step(Action.MOVE_FORWARD)
    _, _, terminated, truncated, info = env.step(Action.STOP)
    assert terminated and not truncated
    assert info["success"] == 0.0 and info["spl"] == 0.0
    with pytest.raises(RuntimeError):
        env.step(Action.MOVE_FORWARD)


def test_truncated_at_max_steps() -> None:
    """Without STOP the episode is truncated (not terminated) after max_steps actions, with
    success 0 even next to the goal."""
    e = ObjectNavEnv(
        EPISODES, _load, EnvConfig(camera=CameraConfig(width_px=16, height_px=12), max_steps=3)
    )
    e.reset(seed=0)
    flags = [e.step(Action.TURN_LEFT)[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]
    e.close()
