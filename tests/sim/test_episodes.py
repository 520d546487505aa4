"""ObjectNav-v1 episode files: generation filters, exact Habitat fields, round trips, errors."""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np
import pytest

from fsenav.core.errors import FsenavError
from fsenav.sim.episode_generation import (
    EpisodeGenConfig,
    generate_scene_episodes,
    generate_split,
    object_view_points,
)
from fsenav.sim.episodes import (
    SPLIT_SEED_BASES,
    DatasetSceneLoader,
    EpisodeFileError,
    UnknownSplitError,
    load_split,
    read_episode_file,
    read_manifest,
    scene_seeds,
    write_episode_file,
    write_manifest,
)
from fsenav.sim.navigability import NavGrid
from fsenav.sim.scene import Scene
from fsenav.sim.toy_scenes import walled_room

OBJECTS = (
    ("chair", (4.5, 0.0, 3.0), (5.0, 0.9, 3.5)),
    ("bed", (0.5, 0.0, 2.5), (2.5, 0.6, 3.9)),
    ("tv", (5.8, 0.5, 0.5), (5.95, 1.2, 1.5)),
)
SCENE = walled_room(6.0, 4.0, wall_x_m=3.0, gap_z_m=(0.0, 1.0), objects=OBJECTS)
GRID = NavGrid.from_scene(SCENE)

EPISODE_KEYS = {
    "episode_id",
    "scene_id",
    "start_position",
    "start_rotation",
    "info",
    "goals",
    "start_room",
    "shortest_paths",
    "object_category",
}
GOAL_KEYS = {
    "position",
    "radius",
    "object_id",
    "object_name",
    "object_name_id",
    "object_category",
    "room_id",
    "room_name",
    "view_points",
}
TOP_KEYS = {
    "episodes",
    "category_to_task_category_id",
    "category_to_scene_annotation_category_id",
    "goals_by_category",
}


def _toy_factory(house_seed: int, scene_id: str) -> Scene:
    scene = walled_room(
        6.0, 4.0, wall_x_m=3.0, gap_z_m=(0.0, 1.0), objects=OBJECTS, scene_id=scene_id
    )
    return Scene(scene_id, scene.mesh, scene.rooms, (), scene.objects, seed=house_seed)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("ds")
    generate_split("val", 2, 6, seed=0, out_dir=out, scene_factory=_toy_factory)
    return out


def test_generated_episodes_satisfy_the_filters() -> None:
    """Every episode starts navigable, 1-30 m (geodesic) from its goals' view points, with
    geodesic / euclidean >= 1.05; every view point is navigable and within 1 m of its
    object's footprint; categories alternate (balanced)."""
    config = EpisodeGenConfig()
    episodes, goals = generate_scene_episodes(SCENE, 12, np.random.default_rng(0), config)
    assert len(episodes) == 12
    counts = {c: sum(e.object_category == c for e in episodes) for c in ("chair", "bed", "tv")}
    assert set(counts.values()) == {4}
    for ep in episodes:
        x, _, z = ep.start_position
        assert GRID.is_navigable(x, z)
        vps = ep.view_point_positions()
        geo = GRID.distance_field_to_points(vps[:, [0, 2]]).at(x, z)
        assert 1.0 <= ep.info.geodesic_distance <= 30.0
        assert geo == pytest.approx(ep.info.geodesic_distance, rel=0.02)
        assert ep.info.geodesic_distance >= 1.05 * ep.info.euclidean_distance
        assert ep.info.closest_goal_object_id in {g.object_id for g in ep.goals}
    for goal_list in goals.values():
        for goal in goal_list:
            obj = SCENE.object_by_id(goal.object_id)
            assert goal.view_points
            for vp in goal.view_points:
                px, _, pz = vp.position
                assert GRID.is_navigable(px, pz)
                dx = max(obj.bbox_min[0] - px, 0.0, px - obj.bbox_max[0])
                dz = max(obj.bbox_min[2] - pz, 0.0, pz - obj.bbox_max[2])
                assert math.hypot(dx, dz) <= 1.0 + 1e-9
                assert 0.0 < vp.iou <= 1.0


def test_view_points_need_line_of_sight() -> None:
    """No view point of the bed (left half) lies behind the inner wall: those right of the
    wall are near the doorway, where the bed can be seen through it."""
    bed = SCENE.objects_of("bed")[0]
    vps = object_view_points(GRID, bed)
    right = [vp for vp in vps if vp.position[0] > 3.1]
    assert len(vps) > 50
    assert all(vp.position[2] < 1.6 for vp in right)


def test_files_round_trip_and_hold_every_habitat_field(tmp_path: Path) -> None:
    """Written then read, episodes are equal; the file holds exactly Habitat's keys at the
    top level, per episode, per goal and per view point."""
    episodes, goals = generate_scene_episodes(SCENE, 4, np.random.default_rng(1))
    path = tmp_path / "content" / "toy.json.gz"
    write_episode_file(path, episodes, goals)
    back = read_episode_file(path)
    assert [e.episode_id for e in back] == [e.episode_id for e in episodes]
    for a, b in zip(episodes, back, strict=True):
        assert a.object_category == b.object_category and a.scene_id == b.scene_id
        assert np.allclose(a.start_position, b.start_position, atol=1e-4)
        assert np.allclose(a.start_rotation, b.start_rotation, atol=1e-5)
        assert len(a.goals) == len(b.goals)
        assert np.allclose(a.view_point_positions(), b.view_point_positions(), atol=1e-4)
    raw = json.loads(gzip.decompress(path.read_bytes()))
    assert set(raw) == TOP_KEYS
    ep = raw["episodes"][0]
    assert set(ep) == EPISODE_KEYS and ep["goals"] == []
    assert set(ep["info"]) == {"geodesic_distance", "euclidean_distance", "closest_goal_object_id"}
    assert ep["scene_id"] == "toy_walled_room.glb" and len(ep["start_rotation"]) == 4
    assert raw["category_to_task_category_id"]["chair"] == 0
    assert set(raw["category_to_task_category_id"]) == set(
        raw["category_to_scene_annotation_category_id"]
    )
    key = f"toy_walled_room.glb_{ep['object_category']}"
    goal = raw["goals_by_category"][key][0]
    assert set(goal) == GOAL_KEYS
    vp = goal["view_points"][0]
    assert set(vp) == {"agent_state", "iou"} and set(vp["agent_state"]) == {"position", "rotation"}


def test_split_layout_manifest_and_load(dataset: Path) -> None:
    """A split folder has the top-level file, one content file per scene and a manifest of
    seeds from the split's range; load_split returns every episode with goals filled."""
    folder = dataset / "val"
    assert (folder / "val.json.gz").exists()
    top = json.loads(gzip.decompress((folder / "val.json.gz").read_bytes()))
    assert top["episodes"] == []
    manifest = read_manifest(folder)
    assert list(manifest.scene_seeds.values()) == [1_000_000, 1_000_001]
    for scene in manifest.scene_seeds:
        assert (folder / "content" / f"{scene}.json.gz").exists()
    episodes = load_split(dataset, "val")
    assert len(episodes) == 12 and all(ep.goals for ep in episodes)
    assert len({ep.episode_id for ep in episodes}) == 12
    assert not list(folder.rglob(".*tmp"))  # no leftover temporary files


def test_train_and_val_seeds_are_disjoint() -> None:
    """House seeds of different splits never overlap, whatever the seed block."""
    ranges = {
        s: set(scene_seeds(s, 10_000, 0)) | set(scene_seeds(s, 50, 99)) for s in SPLIT_SEED_BASES
    }
    names = list(ranges)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            assert not ranges[a] & ranges[b]
    assert not set(scene_seeds("train", 100, 0)) & set(scene_seeds("train", 100, 1))


def test_unknown_split_is_a_typed_error(dataset: Path) -> None:
    """An unknown split name, for generation or loading, raises UnknownSplitError."""
    with pytest.raises(UnknownSplitError, match="unknown split"):
        scene_seeds("nope", 1)
    with pytest.raises(UnknownSplitError, match="no split 'train'"):
        load_split(dataset, "train")


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        (b"not gzip at all", "not a gzipped JSON"),
        (gzip.compress(b"{ broken json", mtime=0), "not a gzipped JSON"),
        (gzip.compress(b'{"no_episodes": []}', mtime=0), "missing field 'episodes'"),
        (
            gzip.compress(json.dumps({"episodes": [{"episode_id": "0"}]}).encode(), mtime=0),
            "episodes[0]: missing field 'scene_id'",
        ),
    ],
    ids=["not-gzip", "broken-json", "no-episodes", "no-scene-id"],  # stable across workers
)
def test_malformed_file_is_a_one_line_error(tmp_path: Path, content: bytes, needle: str) -> None:
    """Malformed episode files raise EpisodeFileError (an FsenavError) naming file and field."""
    path = tmp_path / "bad.json.gz"
    path.write_bytes(content)
    with pytest.raises(EpisodeFileError) as info:
        read_episode_file(path)
    message = str(info.value)
    assert isinstance(info.value, FsenavError) and "\n" not in message
    assert str(path) in message and needle in message


def test_unknown_category_in_file_names_the_field(tmp_path: Path) -> None:
    """An episode whose object_category is not a known category is rejected by name."""
    episodes, goals = generate_scene_episodes(SCENE, 1, np.random.default_rng(2))
    path = tmp_path / "e.json.gz"
    write_episode_file(path, episodes, goals)
    raw = json.loads(gzip.decompress(path.read_bytes()))
    raw["episodes"][0]["object_category"] = "unicorn"
    path.write_bytes(gzip.compress(json.dumps(raw).encode()))
    with pytest.raises(EpisodeFileError, match=r"episodes\[0\]\.object_category.*unicorn"):
        read_episode_file(path)


def test_scene_loader_regenerates_from_manifest_or_fails(dataset: Path) -> None:
    """Without a .glb and without a seed, a scene is an UnknownSceneError (FsenavError)."""
    loader = DatasetSceneLoader(dataset, "val")
    with pytest.raises(FsenavError, match="no generator seed"):
        loader("house_9999999.glb")


def test_manifest_records_the_world_and_the_loader_uses_it(tmp_path: Path) -> None:
    """A split of the ``large`` world says so in its manifest and its scenes regenerate
    with the large settings; a manifest written under the simple world's old name carries
    no ``world`` key (as before) and reads back as that name, and one written without a
    world names the default world, homes."""
    from fsenav.sim.houses import generate_house, world_config

    seeds = {"house_1000000": 1_000_000}
    write_manifest(tmp_path / "val", seeds, "val", 0, world="large")
    assert read_manifest(tmp_path / "val").world == "large"
    loaded = DatasetSceneLoader(tmp_path, "val")("house_1000000")
    expected = generate_house(1_000_000, world_config("large"))
    assert len(loaded.rooms) == len(expected.rooms) and loaded.objects == expected.objects
    write_manifest(tmp_path / "train", seeds, "train", 0, world="default")
    doc = json.loads((tmp_path / "train" / "scenes.json").read_text())
    assert "world" not in doc and read_manifest(tmp_path / "train").world == "default"
    write_manifest(tmp_path / "tune", seeds, "tune", 0)
    assert read_manifest(tmp_path / "tune").world == "homes"
