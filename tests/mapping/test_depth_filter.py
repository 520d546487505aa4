"""The flying-pixel filter drops mid-air readings and keeps every surface, however steep."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from fsenav.agent import AgentConfig, NavAgent
from fsenav.mapping import DepthFilterConfig, DepthFilterConfigError, remove_flying_pixels
from fsenav.mapping.depth_filter import same_surface_neighbours
from fsenav.mapping.semantic_map import OBSTACLE_CHANNEL
from fsenav.perception.segmenter import GroundTruthSegmenter
from fsenav.policy.classical import NearestFrontierSelector
from fsenav.sim.env import EnvConfig, ObjectNavEnv
from fsenav.sim.noise import DepthNoiseConfig, NoiseConfig

ON = DepthFilterConfig(enabled=True)
DATASET = Path(__file__).resolve().parents[2] / "data" / "objectnav"


def _edge_with_flying_pixel() -> np.ndarray:
    """A near wall (1 m, left) against a far one (4 m, right), one reading at 2.5 m on the edge."""
    z = np.full((9, 12), 4.0, np.float32)
    z[:, :6] = 1.0
    z[4, 6] = 2.5
    return z


def test_a_mid_air_reading_on_an_edge_is_dropped_and_both_surfaces_kept() -> None:
    z = _edge_with_flying_pixel()
    out = remove_flying_pixels(z, ON)
    assert out[4, 6] == 0.0
    expected = z.copy()
    expected[4, 6] = 0.0
    np.testing.assert_array_equal(out, expected)  # every other pixel untouched, edges included


def test_steep_surfaces_and_one_pixel_wide_objects_are_kept() -> None:
    rows = np.arange(60, dtype=np.float32)
    floor = np.repeat((0.6 * 1.25 ** (rows / 3))[:, None], 40, axis=1)  # +7.7% per row
    count = same_surface_neighbours(floor, ON.relative_tolerance)
    assert count[:, 1:-1].min() == 2 and count.min() == 1  # left and right (one at a border)
    np.testing.assert_array_equal(remove_flying_pixels(floor, ON), floor)
    leg = np.full((30, 20), 5.0, np.float32)
    leg[:, 9] = 1.2  # a chair leg one pixel wide in front of a wall
    np.testing.assert_array_equal(remove_flying_pixels(leg, ON), leg)


def test_no_reading_is_no_neighbour_and_stays_no_reading() -> None:
    z = np.zeros((5, 5), np.float32)
    z[2, 2] = 3.0  # alone among holes
    z[0, 0] = z[0, 1] = 2.0  # a pair
    out = remove_flying_pixels(z, ON)
    assert out[2, 2] == 0.0 and out[0, 0] == 2.0 and out[0, 1] == 2.0
    assert int((out > 0).sum()) == 2
    two = replace(ON, min_neighbours=2)
    assert int((remove_flying_pixels(z, two) > 0).sum()) == 0


def test_disabled_filter_returns_the_depth_unchanged() -> None:
    z = _edge_with_flying_pixel()
    np.testing.assert_array_equal(remove_flying_pixels(z, DepthFilterConfig()), z)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"relative_tolerance": 0.0}, "relative_tolerance"),
        ({"min_neighbours": 9}, "min_neighbours"),
    ],
)
def test_bad_settings_name_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(DepthFilterConfigError, match=field):
        DepthFilterConfig(**kwargs)


def _obstacle_maps(noise: NoiseConfig) -> tuple[np.ndarray, np.ndarray]:
    """Obstacle maps (filter off, filter on) of two agents fed the same frames of ``noise``."""
    env = ObjectNavEnv.from_dataset(DATASET, "val", EnvConfig(noise=noise, semantic_sensor=True))
    agents = [
        NavAgent(NearestFrontierSelector(), GroundTruthSegmenter(), AgentConfig(depth_filter=f))
        for f in (DepthFilterConfig(), ON)
    ]
    obs, _ = env.reset(options={"episode_index": 0})
    for agent in agents:
        agent.reset(seed=0)
    for _ in range(12):  # one full turn on the spot: the same views whatever the map says
        for agent in agents:
            agent.observe(obs)
        obs, *_ = env.step(3)
    env.close()
    off, on = (agent.mapper.global_map[OBSTACLE_CHANNEL] > 0 for agent in agents)
    return off, on


def test_the_filter_removes_the_false_obstacles_of_flying_pixels_in_the_map() -> None:
    """Stereo-like depth (the D455 model's flying pixels, its other errors off) draws obstacles
    in mid-air, more than two cells (10 cm) from any obstacle of the exact depth's map; the
    filter takes most of them away (22 such cells, 6 with it), and changes the exact depth's
    map not at all (the agent's 640x480 camera, every 4th pixel)."""
    flying = NoiseConfig(
        depth=replace(DepthNoiseConfig.noiseless(), edge_jump_fraction=0.1, flying_pixel_prob=0.3),
        seed=3,
    )
    clean, clean_filtered = _obstacle_maps(NoiseConfig())
    np.testing.assert_array_equal(clean_filtered, clean)
    near_clean = cv2.dilate(clean.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    noisy, noisy_filtered = _obstacle_maps(flying)
    mid_air = int((noisy & ~near_clean).sum())
    filtered = int((noisy_filtered & ~near_clean).sum())
    assert mid_air > 10
    assert filtered < mid_air / 3
