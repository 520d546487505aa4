"""The committed segmenter checkpoints load and recognise goal objects in their world's val
houses."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fsenav.core.categories import category_id
from fsenav.core.observations import CameraConfig
from fsenav.perception.segmenter import CHECKPOINTS, default_checkpoint, load_segmenter
from fsenav.sim.env import EnvConfig, ObjectNavEnv
from fsenav.sim.renderer import Renderer, RendererConfig

DATA = Path(__file__).resolve().parents[2] / "data"
DATASETS = {"simple": DATA / "objectnav", "homes": DATA / "objectnav-homes"}
CAMERA = CameraConfig(width_px=160, height_px=120)


def test_committed_weights_are_small_and_load() -> None:
    """Each shipped checkpoint exists, stays under the 10 MB limit and builds a segmenter;
    ``learned`` picks the episodes' world's, the simple world's where a world has none."""
    for path in CHECKPOINTS.values():
        assert path.stat().st_size < 10 * 2**20
        assert load_segmenter(str(path)) is not None
    assert default_checkpoint("homes") == CHECKPOINTS["homes"]
    assert default_checkpoint("zoned") == default_checkpoint("default") == CHECKPOINTS["simple"]
    assert default_checkpoint(None) == CHECKPOINTS["homes"]


@pytest.mark.parametrize("world", sorted(DATASETS))
def test_goal_objects_are_found_from_their_view_points(world: str) -> None:
    """Looking at the goal from a view point of 8 val episodes, the world's learned
    segmenter's mask of the goal category overlaps the ground truth with IoU > 0.3 on most."""
    env = ObjectNavEnv.from_dataset(
        DATASETS[world], "val", EnvConfig(camera=CAMERA, semantic_sensor=True)
    )
    segmenter = load_segmenter("learned", world=world)
    renderer = Renderer(RendererConfig(CAMERA))
    ious = []
    for index in range(0, 200, 25):
        env.reset(options={"episode_index": index})
        episode = env.episode
        goal = episode.goals[0]
        vp = max(goal.view_points, key=lambda v: v.iou)
        dx, dz = goal.position[0] - vp.position[0], goal.position[2] - vp.position[2]
        renderer.load_scene(env.scene)
        frame = renderer.render(np.asarray(vp.position), math.atan2(-dx, -dz))
        table = env.scene.instance_to_category_ids()
        truth = table[frame.instance_id] == category_id(episode.object_category)
        obs = {
            "rgb": frame.rgb,
            "depth": ((np.clip(frame.depth_m, 0.5, 5.0) - 0.5) / 4.5)[..., None].astype(np.float32),
        }
        scores = segmenter.segment(obs)[category_id(episode.object_category) - 1] > 0
        union = (truth | scores).sum()
        ious.append((truth & scores).sum() / union if union else 1.0)
    env.close()
    renderer.close()
    assert np.mean(np.asarray(ious) > 0.3) >= 0.75, ious
