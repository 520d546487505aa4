"""The committed val splits (data/objectnav; data/objectnav-large, data/objectnav-zoned and
data/objectnav-homes for the large, zoned and homes worlds) match the houses their manifests
regenerate."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from fsenav.sim.episode_generation import generate_split
from fsenav.sim.episodes import (
    DatasetSceneLoader,
    load_split,
    read_manifest,
    scene_seeds,
)
from fsenav.sim.navigability import NavGrid

DATASET = Path(__file__).resolve().parents[2] / "data" / "objectnav"
LARGE = Path(__file__).resolve().parents[2] / "data" / "objectnav-large"
ZONED = Path(__file__).resolve().parents[2] / "data" / "objectnav-zoned"
HOMES = Path(__file__).resolve().parents[2] / "data" / "objectnav-homes"


def test_split_has_ten_houses_and_two_hundred_balanced_episodes() -> None:
    """10 val houses x 20 episodes, every goal category present, house seeds of the val range."""
    episodes = load_split(DATASET, "val")
    manifest = read_manifest(DATASET / "val")
    assert len(episodes) == 200
    assert sorted(manifest.scene_seeds.values()) == scene_seeds("val", 10, 0)
    counts = {
        c: sum(e.object_category == c for e in episodes)
        for c in {e.object_category for e in episodes}
    }
    assert len(counts) == 6 and min(counts.values()) >= 20


def test_goals_and_starts_agree_with_regenerated_houses() -> None:
    """For two houses: every goal object exists with its category, every start is navigable."""
    episodes = load_split(DATASET, "val")
    loader = DatasetSceneLoader(DATASET, "val")
    for scene_id in sorted({e.scene_id for e in episodes})[:2]:
        scene = loader(scene_id)
        grid = NavGrid.from_scene(scene)
        for ep in (e for e in episodes if e.scene_id == scene_id):
            assert grid.is_navigable(ep.start_position[0], ep.start_position[2])
            for goal in ep.goals:
                assert scene.object_by_id(goal.object_id).category == ep.object_category


def test_regeneration_reproduces_the_committed_files(tmp_path: Path) -> None:
    """Running the documented command again for the first house (in the simple world, which
    made it: no longer the default) gives the same episodes."""
    generate_split("val", 1, 20, 0, tmp_path, world="simple")
    name = "content/house_1000000.json.gz"
    fresh = json.loads(gzip.decompress((tmp_path / "val" / name).read_bytes()))
    committed = json.loads(gzip.decompress((DATASET / "val" / name).read_bytes()))
    assert fresh["episodes"] == committed["episodes"]
    np.testing.assert_equal(fresh["goals_by_category"], committed["goals_by_category"])


@pytest.mark.parametrize(
    ("folder", "world"), [(LARGE, "large"), (ZONED, "zoned"), (HOMES, "homes")]
)
def test_world_split_regenerates_its_houses(tmp_path: Path, folder: Path, world: str) -> None:
    """A large, zoned or homes world's val split says so in its manifest, holds 200 episodes
    over the same val seeds, its first house regenerates with 8+ rooms, and the documented
    command gives the committed episodes again."""
    manifest = read_manifest(folder / "val")
    assert manifest.world == world
    assert sorted(manifest.scene_seeds.values()) == scene_seeds("val", 10, 0)
    episodes = load_split(folder, "val")
    assert len(episodes) == 200
    scene = DatasetSceneLoader(folder, "val")("house_1000000")
    assert len(scene.rooms) >= 8
    generate_split("val", 1, 20, 0, tmp_path, world=world)
    name = "content/house_1000000.json.gz"
    fresh = json.loads(gzip.decompress((tmp_path / "val" / name).read_bytes()))
    committed = json.loads(gzip.decompress((folder / "val" / name).read_bytes()))
    assert fresh["episodes"] == committed["episodes"]
