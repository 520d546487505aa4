"""Segmentation data: poses, labels, the shard format, resumable writing, rendering houses."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from fsenav.core.categories import NUM_CATEGORIES
from fsenav.perception.seg_dataset import (
    DatasetError,
    FrameBatch,
    SegDatasetConfig,
    labels_from_instances,
    load_dataset,
    read_shard,
    sample_poses,
    shard_path,
    write_meta,
    write_shard,
)


class CorridorNav:
    """A fake navigability grid: free where |x| <= 1 m, and any z; samples at the origin."""

    def sample_navigable(self, rng: np.random.Generator) -> np.ndarray:
        return np.array([0.0, 0.0, float(rng.uniform(-5, 5))])

    def is_navigable(self, x_m: float, z_m: float) -> bool:
        return abs(x_m) <= 1.0


def test_poses_mix_walks_and_random_views_and_walks_move_like_habitat() -> None:
    """Walk poses differ by one 0.25 m forward step or one 30 degree turn, never leave the grid."""
    nav = CorridorNav()
    poses = sample_poses(nav, np.random.default_rng(0), 40, walk_fraction=0.5, walk_length=10)
    assert len(poses) == 40
    for walk in range(2):
        for (p0, h0), (p1, h1) in zip(poses[walk * 10 : walk * 10 + 9], poses[walk * 10 + 1 :],
                                      strict=False):  # fmt: skip
            step = float(np.hypot(p1[0] - p0[0], p1[2] - p0[2]))
            turned = abs(h1 - h0)
            assert (step == pytest.approx(0.25) and turned == 0) or (
                step == 0 and turned == pytest.approx(math.radians(30))
            )
            assert nav.is_navigable(p1[0], p1[2])


def test_labels_come_from_the_instance_lookup_and_unknown_ids_are_background() -> None:
    """instance -> category through the table; ids beyond it map to 0."""
    lookup = np.array([0, 3, 7], np.int32)
    ids = np.array([[0, 1], [2, 9]], np.int32)
    np.testing.assert_array_equal(labels_from_instances(ids, lookup), [[0, 3], [7, 0]])


def test_shard_round_trip(tmp_path: Path, synthetic_frames: Callable[..., FrameBatch]) -> None:
    """A written shard reads back with identical arrays and dtypes."""
    frames = synthetic_frames(3)
    path = shard_path(tmp_path, 7)
    write_shard(path, frames, 7)
    back = read_shard(path)
    for name in ("rgb", "depth_mm", "label", "position_xyz", "heading_rad"):
        np.testing.assert_array_equal(getattr(back, name), getattr(frames, name))
        assert getattr(back, name).dtype == getattr(frames, name).dtype
    assert [p.name for p in tmp_path.iterdir()] == ["shard_0000007.npz"]


def test_a_folder_resumes_only_with_the_same_settings(tmp_path: Path) -> None:
    """meta.json pins the settings: same ones pass, other ones are a DatasetError."""
    config = SegDatasetConfig(num_houses=2, frames_per_house=3)
    write_meta(tmp_path, config)
    write_meta(tmp_path, config)
    with pytest.raises(DatasetError, match="other settings"):
        write_meta(tmp_path, SegDatasetConfig(num_houses=2, frames_per_house=4))


def test_dataset_folders_concatenate_their_shards(synthetic_dataset: Path) -> None:
    """load_dataset returns every frame of every shard."""
    meta, frames = load_dataset(synthetic_dataset)
    assert len(frames) == 12 and meta["config"]["width_px"] == 64
    assert int(frames.label.max()) <= NUM_CATEGORIES


def test_empty_or_foreign_folders_are_user_errors(tmp_path: Path) -> None:
    """No meta.json, or no shard: DatasetError saying what to do."""
    with pytest.raises(DatasetError, match=r"no meta\.json"):
        load_dataset(tmp_path)
    write_meta(tmp_path, SegDatasetConfig())
    with pytest.raises(DatasetError, match="fsenav seg dataset"):
        load_dataset(tmp_path)


def test_rendered_frames_are_labelled_with_the_visible_objects_category() -> None:
    """Rendering a toy room with a bed box: shapes/dtypes match, and bed pixels carry its id."""
    from fsenav.core.categories import category_id
    from fsenav.perception.seg_dataset import render_scene_frames
    from fsenav.sim.toy_scenes import open_room

    scene = open_room(objects=(("bed", (2.0, 0.0, 1.0), (4.0, 0.6, 3.0)),))
    config = SegDatasetConfig(frames_per_house=8, width_px=32, height_px=24, walk_length=4)
    frames = render_scene_frames(scene, config, np.random.default_rng(0))
    assert frames.rgb.shape == (8, 24, 32, 3) and frames.rgb.dtype == np.uint8
    assert frames.depth_mm.shape == (8, 24, 32) and frames.depth_mm.dtype == np.uint16
    assert frames.label.dtype == np.uint8
    assert set(np.unique(frames.label).tolist()) <= {0, category_id("bed")}
    assert (frames.label == category_id("bed")).any()
    # Inside a closed room every pixel hits a surface no farther than the room's diagonal.
    assert frames.depth_mm.min() > 0 and frames.depth_mm.max() < 8000


def test_object_views_face_an_object_from_a_useful_distance() -> None:
    """Object views stand 0.8-3.5 m from the object and face it to within 20 degrees."""
    nav = CorridorNav()
    centre = np.array([[0.5, 0.0]])
    poses = sample_poses(nav, np.random.default_rng(1), 10, 0.0, 1, 1.0, centre)
    assert len(poses) == 10
    for pos, heading in poses:
        dx, dz = centre[0, 0] - pos[0], centre[0, 1] - pos[2]
        assert 0.8 <= math.hypot(dx, dz) <= 3.5
        facing = (-math.sin(heading), -math.cos(heading))
        cos_angle = (facing[0] * dx + facing[1] * dz) / math.hypot(dx, dz)
        assert cos_angle >= math.cos(math.radians(20.0)) - 1e-9


def test_close_views_stand_half_a_metre_to_one_and_a_half_from_the_object() -> None:
    """close_fraction adds views 0.5-1.5 m from an object after the other kinds, so the
    walks and farther object views drawn before them are the same poses as without."""
    nav = CorridorNav()
    centre = np.array([[0.5, 0.0]])
    without = sample_poses(nav, np.random.default_rng(2), 10, 0.2, 2, 0.4, centre)
    with_close = sample_poses(nav, np.random.default_rng(2), 10, 0.2, 2, 0.4, centre, 0.4)
    for (p0, h0), (p1, h1) in zip(without[:6], with_close[:6], strict=True):
        np.testing.assert_array_equal(p0, p1)
        assert h0 == h1
    for pos, _ in with_close[6:]:
        assert 0.5 <= math.hypot(centre[0, 0] - pos[0], centre[0, 1] - pos[2]) <= 1.5


def test_worlds_are_taken_in_turn_and_checked() -> None:
    """worlds=(simple, zoned): the split's 1st and 3rd houses are simple, the 2nd zoned; an
    unknown world or too many fractions are DatasetErrors; meta.json always names the worlds
    (the default is the homes world, as in every other command)."""
    from fsenav.perception.seg_dataset import _meta, house_world, split_house_seeds
    from fsenav.sim.houses import WORLDS

    config = SegDatasetConfig(num_houses=3, worlds=("simple", "zoned"))
    seeds = split_house_seeds("train", 3)
    assert [house_world(config, s) for s in seeds] == [
        WORLDS["simple"],
        WORLDS["zoned"],
        WORLDS["simple"],
    ]
    assert SegDatasetConfig().worlds == ("homes",)
    assert _meta(SegDatasetConfig())["config"]["worlds"] == ["homes"]
    assert "close_fraction" not in _meta(SegDatasetConfig())["config"]
    assert _meta(config)["config"]["worlds"] == ["simple", "zoned"]
    with pytest.raises(DatasetError, match="unknown world 'mars'"):
        SegDatasetConfig(worlds=("mars",))
    with pytest.raises(DatasetError, match="sum to <= 1"):
        SegDatasetConfig(walk_fraction=0.4, object_fraction=0.3, close_fraction=0.4)


def test_a_folder_made_before_worlds_was_a_setting_is_a_simple_world_folder(
    tmp_path: Path,
) -> None:
    """A meta.json without ``worlds`` (older simple-world folders) resumes with
    ``worlds=("simple",)``, not with the homes default, and reads back as simple."""
    import json

    from fsenav.perception.seg_dataset import _meta, read_meta

    simple = SegDatasetConfig(num_houses=2, frames_per_house=4, worlds=("simple",))
    legacy = _meta(simple)
    del legacy["config"]["worlds"]
    (tmp_path / "meta.json").write_text(json.dumps(legacy))
    write_meta(tmp_path, simple)
    assert read_meta(tmp_path)["config"]["worlds"] == ["simple"]
    with pytest.raises(DatasetError, match="other settings"):
        write_meta(tmp_path, SegDatasetConfig(num_houses=2, frames_per_house=4))
    assert json.loads((tmp_path / "meta.json").read_text()) == legacy
