"""MapLevelEnv: the rendering env's contract without frames; the sweep's visibility rules; its
maps against rendered ones; ``--sim`` bad input."""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from fsenav.bench.train_bench import replay_poses
from fsenav.cli import main
from fsenav.cli.train import measured_noise
from fsenav.core.categories import EXPLORED_CHANNEL, OBSTACLE_CHANNEL, category_id, map_channel
from fsenav.core.errors import FsenavError
from fsenav.core.geometry import Pose2D
from fsenav.mapping import FrameProjection, MapperConfig, SemanticMapper
from fsenav.rl.global_env import GlobalEnvConfig, GlobalPolicyEnv, load_training_episodes
from fsenav.rl.map_env import (
    MapEnvConfig,
    MapLevelEnv,
    PerceptionNoiseConfig,
    UnknownSimError,
    make_env,
)
from fsenav.rl.sweep import SweepSamples, camera_rays, face_crossing, sweep_frame
from fsenav.rl.train import TrainError, _check_resume, saved_map_env
from fsenav.sim.navigability import NavGrid
from fsenav.sim.scene import Scene
from fsenav.sim.top_down import TopDownLayers
from fsenav.sim.toy_scenes import open_room, walled_room
from simple_world import debug_train


@pytest.fixture(scope="module")
def map_env(debug_config: GlobalEnvConfig) -> Iterator[MapLevelEnv]:
    env = MapLevelEnv(debug_config)
    yield env
    env.close()


def _rollout(env: GlobalPolicyEnv, seed: int, steps: int) -> list[tuple]:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = []
    for _ in range(steps):
        action = int(rng.choice(np.flatnonzero(env.action_masks())))
        obs, reward, term, trunc, info = env.step(action)
        trace.append((action, reward, info["frames"], float(obs["map"].sum()), term, trunc))
        if term or trunc:
            obs, _ = env.reset()
    return trace


# --------------------------------------------------------------------------- the env contract


def test_check_env_passes(debug_config: GlobalEnvConfig) -> None:
    """gymnasium's env checker accepts the map-level env."""
    env = MapLevelEnv(debug_config)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)
    env.close()


def test_same_seed_same_run(map_env: MapLevelEnv) -> None:
    """Two runs from the same seed give identical actions, rewards, frames and maps."""
    assert _rollout(map_env, 11, 6) == _rollout(map_env, 11, 6)


def test_spaces_and_masks_are_the_rendering_envs(
    map_env: MapLevelEnv, fse_env: GlobalPolicyEnv
) -> None:
    """Same observation and action spaces; the same observation keys, shapes and dtypes; masks
    of the same layout (the candidates' validity, else action 0 alone, never all False)."""
    assert map_env.observation_space == fse_env.observation_space
    assert map_env.action_space == fse_env.action_space
    obs_m, _ = map_env.reset(seed=5)
    obs_r, _ = fse_env.reset(seed=5)
    assert {k: (v.shape, v.dtype) for k, v in obs_m.items() if hasattr(v, "shape")} == {
        k: (v.shape, v.dtype) for k, v in obs_r.items() if hasattr(v, "shape")
    }
    for _ in range(6):
        mask = map_env.action_masks()
        cands = map_env.agent.global_step_context().candidates
        assert mask.dtype == np.bool_ and mask.shape == (4,) and mask.any()
        expected = cands.mask if cands.mask.any() else np.array([True, False, False, False])
        np.testing.assert_array_equal(mask, expected)
        _, _, term, trunc, info = map_env.step(int(np.flatnonzero(mask)[0]))
        assert 1 <= info["frames"] <= 25
        assert set(info["reward_terms"]) == {"distance", "coverage", "time", "success"}
        if term or trunc:
            map_env.reset()


def test_incremental_coverage_gives_the_full_maps_rewards(debug_config: GlobalEnvConfig) -> None:
    """The coverage area kept per changed block gives exactly the rewards of summing the whole
    explored channel every step (the rendering env's way)."""

    class FullCoverage(MapLevelEnv):
        def _coverage_gain(self) -> float:
            return GlobalPolicyEnv._coverage_gain(self)

    fast, full = MapLevelEnv(debug_config), FullCoverage(debug_config)
    assert _rollout(fast, 2, 8) == _rollout(full, 2, 8)


def test_goal_miss_noise_keeps_the_goal_off_the_map(debug_config: GlobalEnvConfig) -> None:
    """goal_miss_rate 1: the goal category never reaches the map; false positives at rate 1
    (a new spot every frame, kept for the episode) pass the 3-frame evidence rule within one
    global step."""
    miss = MapLevelEnv(debug_config, map_config=MapEnvConfig(noise=PerceptionNoiseConfig(1.0)))
    miss.reset(seed=3)
    goal = map_channel(miss.agent.state.category_id)
    for _ in range(4):
        _, _, term, trunc, _ = miss.step(0)
        assert not miss.agent.mapper.global_map[goal].any()
        if term or trunc:
            break
    fp = MapLevelEnv(debug_config, map_config=MapEnvConfig(noise=PerceptionNoiseConfig(0, 1.0)))
    fp.reset(seed=3)
    assert not fp.agent.mapper.global_map[2:18].any()  # one frame: below the evidence rule
    fp.step(0)
    assert fp.agent.mapper.global_map[2:18].any()


# --------------------------------------------------------------------------- visibility rules

FACING_X = -math.pi / 2
"""World heading that faces +x (the map frame's x is then world x, its y world -z)."""


def _sweep(
    scene: Scene, x_m: float, z_m: float, open_ids: tuple[int, ...] = ()
) -> tuple[FrameProjection, SemanticMapper]:
    """One sweep from world (x, z) facing +x, fused into a fresh 160x120-camera mapper."""
    config = GlobalEnvConfig()
    layers = TopDownLayers.from_scene(scene, NavGrid.from_scene(scene))
    mapper = SemanticMapper(MapperConfig())
    rays = camera_rays(
        config.agent.processing_intrinsics, 160, 5.0, 0.025, config.sim.camera.min_depth_m, 5.0
    )
    pose = Pose2D(0.0, 0.0, 0.0)
    frame, _ = sweep_frame(
        layers,
        (x_m, z_m),
        FACING_X,
        pose,
        rays,
        mapper.global_grid,
        mapper.config.projection,
        open_ids=open_ids,
    )
    mapper.fuse_projection(frame, pose)
    return frame, mapper


def _cells_ahead(mapper: SemanticMapper, channel: int, x0_m: float, x1_m: float) -> int:
    """Cells of ``channel`` in the band ``x0 <= x < x1`` ahead, within 0.3 m of the centre line."""
    grid = mapper.global_grid
    i0, j0 = grid.xy_to_ij(x0_m, -0.3)
    i1, j1 = grid.xy_to_ij(x1_m, 0.3)
    return int(np.count_nonzero(mapper.global_map[channel, i0 : i1 + 1, j0:j1]))


def test_a_wall_hides_what_is_behind_it() -> None:
    """From 2 m before the inner wall of a walled room (doorway far to the side): the wall's
    cells are obstacles, the floor before it is explored, nothing behind it is explored."""
    scene = walled_room(size_x_m=6.0, size_z_m=4.0, wall_x_m=3.0, gap_z_m=(0.0, 0.8))
    _, mapper = _sweep(scene, 1.0, 2.5)  # the wall's face is 2.0 m ahead
    assert _cells_ahead(mapper, OBSTACLE_CHANNEL, 1.95, 2.15) > 0
    assert _cells_ahead(mapper, EXPLORED_CHANNEL, 1.5, 1.9) > 0
    assert _cells_ahead(mapper, EXPLORED_CHANNEL, 2.3, 5.0) == 0
    assert _cells_ahead(mapper, OBSTACLE_CHANNEL, 2.3, 5.0) == 0


def test_a_low_table_does_not_hide_the_wall_behind_it() -> None:
    """A 0.4 m table 1.5 m ahead (seen: its category in the frame's evidence) does not hide the
    far wall 4 m ahead (the camera, at 0.88 m, sees over it); a 2 m cabinet in its place does."""
    low = open_room(4.5, 4.0, objects=(("dining_table", (2.0, 0.0, 1.5), (2.5, 0.4, 2.5)),))
    frame, mapper = _sweep(low, 0.5, 2.0)  # far wall's face 4.0 m ahead
    assert _cells_ahead(mapper, OBSTACLE_CHANNEL, 3.95, 4.15) > 0
    assert frame.present_categories == (category_id("dining_table") - 1,)
    tall = open_room(4.5, 4.0, objects=(("cabinet", (2.0, 0.0, 1.5), (2.5, 2.0, 2.5)),))
    _, mapper = _sweep(tall, 0.5, 2.0)
    assert _cells_ahead(mapper, OBSTACLE_CHANNEL, 1.5, 1.6) > 0
    assert _cells_ahead(mapper, OBSTACLE_CHANNEL, 3.95, 4.15) == 0


def test_nothing_beyond_five_metres() -> None:
    """In an 8 m room the far wall (7.5 m ahead) is not mapped, and no cell farther than the
    5 m vision range (plus a cell) is explored."""
    _, mapper = _sweep(open_room(8.0, 4.0), 0.5, 2.0)
    assert _cells_ahead(mapper, OBSTACLE_CHANNEL, 5.1, 8.0) == 0
    ii, jj = np.nonzero(mapper.global_map[EXPLORED_CHANNEL])
    grid = mapper.global_grid
    x = grid.origin_x_m + (jj + 0.5) * grid.cell_m
    y = grid.origin_y_m + (ii + 0.5) * grid.cell_m
    assert ii.size > 1000 and float(np.hypot(x, y).max()) <= 5.0 + 0.05 * math.sqrt(2)


# --------------------------------------------------------------------------- fidelity


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.count_nonzero(a & b) / max(np.count_nonzero(a | b), 1))


def test_maps_match_the_rendered_ones_on_one_house(debug_config: GlobalEnvConfig) -> None:
    """150 low-level steps of the rendering env's agent replayed in the map-level env (same
    poses, seed 1): explored IoU >= 0.9 and obstacle IoU >= 0.8 (measured: 0.94 and 0.85; 0.67
    before faces were crossed exactly on 2.5 cm layers: the obstacle band is one or two cells
    thick, so a cell's offset costs much of it)."""
    episodes, loader = load_training_episodes(debug_config.episodes)
    render = GlobalPolicyEnv(debug_config, episodes, loader)
    sweep = MapLevelEnv(debug_config, episodes, loader)
    a, b = replay_poses(render, sweep, index=0, seed=1, frames=150)
    assert _iou(a[EXPLORED_CHANNEL] > 0, b[EXPLORED_CHANNEL] > 0) >= 0.9
    assert _iou(a[OBSTACLE_CHANNEL] > 0, b[OBSTACLE_CHANNEL] > 0) >= 0.8
    render.close()


def _episode_ends(env: GlobalPolicyEnv, seed: int, episodes: int) -> list[tuple[bool, bool, int]]:
    """(terminated, truncated, episode frames) of whole episodes with the first valid action."""
    ends = []
    env.reset(seed=seed)
    for _ in range(episodes):
        while True:
            _, _, term, trunc, info = env.step(int(np.flatnonzero(env.action_masks())[0]))
            if term or trunc:
                ends.append((term, trunc, int(info["episode_frames"])))
                env.reset()
                break
    return ends


def test_episodes_end_by_the_rendering_envs_rules(
    map_env: MapLevelEnv, fse_env: GlobalPolicyEnv
) -> None:
    """Whole debug episodes (step limit 100) in both envs end alike: truncated exactly at the
    limit, or terminated (STOP) before it, never both; and the map-level env's agent, like
    the rendering env's, reaches the goal of some episode (a STOP that ends it early)."""
    limit = map_env.config.sim.max_steps
    assert limit == fse_env.config.sim.max_steps == 100
    for env in (map_env, fse_env):
        ends = _episode_ends(env, 3, 4)
        for term, trunc, frames in ends:
            assert term != trunc
            assert frames == limit if trunc else frames < limit
        assert any(term for term, _, _ in ends)


# --------------------------------------------------------------------------- bad input


def test_unknown_sim_is_a_one_line_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--sim moon``: exit 2 and one line naming the choices; make_env refuses it too."""
    assert main(["train", "--method", "fse", "--out", str(tmp_path), "--sim", "moon"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "expected one of: map, render" in err[0]
    with pytest.raises(UnknownSimError, match="map, render"):
        make_env(GlobalEnvConfig.preset("debug"), "moon")


def test_resuming_a_run_of_the_other_world_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A run saved with --sim render (or before --sim existed) cannot resume with --sim map:
    TrainError, and from the CLI exit 2 with one line naming the saved world."""
    ck = tmp_path / "checkpoints"
    ck.mkdir()
    (ck / "latest.zip").write_bytes(b"")
    (ck / "state.json").write_text(json.dumps({"frames_done": 0}))
    saved = debug_train("fse", out_dir=str(tmp_path)).to_json()
    del saved["sim"]
    (tmp_path / "config.json").write_text(json.dumps(saved))
    with pytest.raises(TrainError, match="trained with --sim render, not 'map'"):
        _check_resume(debug_train("fse", out_dir=str(tmp_path), sim="map"))
    assert _check_resume(debug_train("fse", out_dir=str(tmp_path)))
    args = ["train", "--method", "fse", "--preset", "debug", "--out", str(tmp_path)]
    assert main([*args, "--resume", "--sim", "map"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "resume with --sim render" in err[0]


def test_a_resumed_run_keeps_its_saved_map_env(tmp_path: Path) -> None:
    """The MapEnvConfig saved in OUT/config.json is what a resume uses (rebuild every 3 plans
    saved, the default asked: 3); one saved without the near check keeps none; a run saved
    without a MapEnvConfig gets the defaults; a saved one that is not a MapEnvConfig is a
    TrainError naming the file."""
    config = debug_train(
        "fse",
        out_dir=str(tmp_path),
        sim="map",
        map_env=MapEnvConfig(rebuild_every_steps=3),
    )
    saved = config.to_json()
    assert saved["map_env"]["rebuild_every_steps"] == 3
    (tmp_path / "config.json").write_text(json.dumps(saved))
    asked = replace(config, map_env=MapEnvConfig())
    assert saved_map_env(asked) == MapEnvConfig(rebuild_every_steps=3)
    assert saved_map_env(asked).see_through_categories == ("bookshelf",)  # a JSON list back
    del saved["map_env"]["rebuild_near_m"]  # saved before the near check existed: none
    (tmp_path / "config.json").write_text(json.dumps(saved))
    assert saved_map_env(asked) == MapEnvConfig(rebuild_every_steps=3, rebuild_near_m=None)
    del saved["map_env"]
    (tmp_path / "config.json").write_text(json.dumps(saved))
    assert saved_map_env(asked) == MapEnvConfig()
    saved["map_env"] = {"step_cells": 2.0}
    (tmp_path / "config.json").write_text(json.dumps(saved))
    with pytest.raises(TrainError, match=r"config\.json: map_env is not a MapEnvConfig"):
        saved_map_env(asked)


def test_map_env_config_rejects_steps_that_skip_layer_cells() -> None:
    """A ray step longer than one layer cell (0.6 map cells on 2.5 cm layers) would step over
    thin walls: a one-line FsenavError naming the bound 0.5."""
    with pytest.raises(FsenavError, match=r"\(0, 1 / layer_subcells = 0.5\] map cells, got 0.6"):
        MapEnvConfig(step_cells=0.6)
    assert MapEnvConfig(step_cells=1.0, layer_subcells=1).step_cells == 1.0
    with pytest.raises(FsenavError, match="unknown category 'shelf'"):
        MapEnvConfig(see_through_categories=("shelf",))


def test_layers_hold_face_lines_and_bases() -> None:
    """A cabinet on [2.0, 2.5] x [1.5, 2.5] (2 m tall) and a crown hovering on [1.0, 1.6] m over
    [3.0, 3.4] x [1.0, 1.4]: the cell on the cabinet's x = 2.0 face holds that face's line
    (x = d / nx = 2.0 exactly), the cabinet's inside no face and base 0, the crown base 1.0
    and top 1.6; 2 layer cells per NavGrid cell make 2.5 cm cells."""
    scene = open_room(
        4.5,
        4.0,
        objects=(
            ("cabinet", (2.0, 0.0, 1.5), (2.5, 2.0, 2.5)),
            ("potted_plant", (3.0, 1.0, 1.0), (3.4, 1.6, 1.4)),
        ),
    )
    navgrid = NavGrid.from_scene(scene)
    layers = TopDownLayers.from_scene(scene, navgrid, subcells=2)
    assert layers.cell_m == pytest.approx(0.025) and layers.shape == (
        2 * navgrid.shape[0],
        2 * navgrid.shape[1],
    )
    i, j, _ = layers.cells_of(np.array([2.001, 2.25, 3.2]), np.array([2.0, 2.0, 1.2]))
    nx, nz, d = layers.face_line[:, i[0], j[0]]
    assert abs(nx) == pytest.approx(1.0) and nz == pytest.approx(0.0, abs=1e-6)
    assert d / nx == pytest.approx(2.0, abs=1e-6)
    assert np.isnan(layers.face_line[:, i[1], j[1]]).all()
    assert (layers.top_m[i[1], j[1]], layers.base_m[i[1], j[1]]) == (2.0, 0.0)
    assert layers.base_m[i[2], j[2]] == pytest.approx(1.0)
    assert layers.top_m[i[2], j[2]] == pytest.approx(1.6)
    packed = layers.packed  # the sweep reads each cell's fields side by side
    np.testing.assert_array_equal(packed[..., 0], layers.top_m)
    np.testing.assert_array_equal(packed[..., 1], layers.base_m)
    np.testing.assert_array_equal(packed[..., 2], layers.category)
    np.testing.assert_array_equal(packed[..., 3], layers.in_house)
    np.testing.assert_array_equal(packed[..., 4:7], np.moveaxis(layers.face_line, 0, -1))


def test_the_underside_of_a_crown_above_the_camera_is_seen() -> None:
    """A crown hovering on [1.0, 1.6] m, 1.0-1.5 m ahead of the 0.88 m camera: its underside is
    in the obstacle band across its footprint (its far half too, not only the face nearest),
    and the far wall 3.5 m ahead is still seen under it."""
    scene = open_room(4.5, 4.0, objects=(("potted_plant", (2.0, 1.0, 1.6), (2.5, 1.6, 2.4)),))
    _, mapper = _sweep(scene, 1.0, 2.0)
    assert _cells_ahead(mapper, OBSTACLE_CHANNEL, 1.3, 1.5) > 0
    assert _cells_ahead(mapper, OBSTACLE_CHANNEL, 3.45, 3.6) > 0


def test_a_face_crossing_moves_the_sample_onto_the_wall() -> None:
    """The wall x = 3.0 of a walled room, on 2.5 cm layer cells: a ray from x = 1.0 along +x
    crosses it at exactly 2.0 m from the sample in the face's cell; a ray at 60 deg crosses the
    line 4 m away, outside that cell, and the sample keeps its own range; no face, no move."""
    scene = walled_room(size_x_m=6.0, size_z_m=4.0, wall_x_m=3.0, gap_z_m=(0.0, 0.8))
    layers = TopDownLayers.from_scene(scene, NavGrid.from_scene(scene), subcells=2)
    faced = np.argwhere(~np.isnan(layers.face_line[0]))
    x_face = layers.origin_x_m + (faced[:, 1] + 0.5) * layers.cell_m
    z_face = layers.origin_z_m + (faced[:, 0] + 0.5) * layers.cell_m
    on_wall = faced[(np.abs(x_face - 3.0) < 0.05) & (np.abs(z_face - 2.5) < 0.02)][0]
    li, lj = float(on_wall[0]), float(on_wall[1])
    nx, nz, d = (float(v) for v in layers.face_line[:, int(li), int(lj)])
    inv = 1.0 / layers.cell_m
    z0 = layers.origin_z_m + (li + 0.5) * layers.cell_m
    args = (layers.origin_x_m, layers.origin_z_m, inv)
    assert face_crossing(nx, nz, d, 1.0, z0, 1.0, 0.0, li, lj, *args, 1.99) == pytest.approx(
        2.0, abs=1e-6
    )
    c, s60 = math.cos(math.pi / 3), math.sin(math.pi / 3)
    assert face_crossing(nx, nz, d, 1.0, z0 - 3.4, c, s60, li, lj, *args, 1.99) == 1.99
    assert face_crossing(nx, nz, d, 4.0, z0, 1.0, 0.0, li, lj, *args, 1.99) == 1.99  # behind


def test_a_see_through_shelf_shows_its_depth_and_hides_nothing() -> None:
    """A 1.8 m bookshelf 1.5-1.85 m ahead: see-through, its far half (1.7-1.85 m) holds
    obstacle cells and the wall 4 m ahead is still mapped; solid (no see-through ids), only
    its face is: nothing past 1.6 m and no wall."""
    shelf = open_room(4.5, 4.0, objects=(("bookshelf", (2.0, 0.0, 1.5), (2.35, 1.8, 2.5)),))
    _, mapper = _sweep(shelf, 0.5, 2.0, open_ids=(category_id("bookshelf"),))
    assert _cells_ahead(mapper, OBSTACLE_CHANNEL, 1.7, 1.85) > 0
    assert _cells_ahead(mapper, OBSTACLE_CHANNEL, 3.95, 4.15) > 0
    _, mapper = _sweep(shelf, 0.5, 2.0)
    assert _cells_ahead(mapper, OBSTACLE_CHANNEL, 1.6, 5.0) == 0


def _sweep_at(
    layers: TopDownLayers,
    world_xz_m: tuple[float, float],
    heading_rad: float,
    open_ids: tuple,
    cut_rays: bool,
) -> tuple[FrameProjection, SweepSamples]:
    config = GlobalEnvConfig()
    mapper = SemanticMapper(MapperConfig())
    rays = camera_rays(
        config.agent.processing_intrinsics, 160, 5.0, 0.025, config.sim.camera.min_depth_m, 5.0
    )
    return sweep_frame(
        layers,
        world_xz_m,
        heading_rad,
        Pose2D(0.0, 0.0, 0.0),
        rays,
        mapper.global_grid,
        mapper.config.projection,
        open_ids=open_ids,
        cut_rays=cut_rays,
    )


def test_the_wall_cut_changes_no_evidence() -> None:
    """Sweeping each ray only to a few samples past its first wall gives exactly the evidence
    (obstacle, explored, categories, floor samples) of sweeping on, from 8 headings in a walled
    room (a doorway) and a 7 m room holding a crown, a see-through shelf and a low table; and
    the cut does cut (fewer samples swept in every frame that faces a wall)."""
    objects = (
        ("potted_plant", (2.0, 1.0, 1.6), (2.5, 1.6, 2.4)),
        ("bookshelf", (4.0, 0.0, 0.5), (4.35, 1.8, 1.5)),
        ("dining_table", (0.3, 0.0, 2.8), (1.1, 0.4, 3.6)),
    )
    houses = (
        walled_room(size_x_m=6.0, size_z_m=4.0, wall_x_m=3.0, gap_z_m=(0.0, 0.8)),
        open_room(7.0, 4.0, objects=objects),
    )
    open_ids = (category_id("bookshelf"),)
    saved: list[float] = []
    for house in houses:
        layers = TopDownLayers.from_scene(house, NavGrid.from_scene(house), subcells=2)
        for heading in np.arange(8) * (math.pi / 4):
            fast, fast_samples = _sweep_at(layers, (1.2, 2.0), float(heading), open_ids, True)
            full, full_samples = _sweep_at(layers, (1.2, 2.0), float(heading), open_ids, False)
            assert fast.box == full.box
            np.testing.assert_array_equal(fast.obstacle, full.obstacle)
            np.testing.assert_array_equal(fast.explored, full.explored)
            np.testing.assert_array_equal(fast.categories, full.categories)
            assert fast.present_categories == full.present_categories
            np.testing.assert_array_equal(fast_samples.floor_cells, full_samples.floor_cells)
            assert fast_samples.swept <= full_samples.swept
            saved.append(1.0 - fast_samples.swept / full_samples.swept)
    assert len(saved) == 16
    assert max(saved) > 0.1


def test_the_map_envs_planner_keeps_its_rebuild_settings_across_resets(
    debug_config: GlobalEnvConfig,
) -> None:
    """The agent's planner, after resets, has MapEnvConfig's rebuild interval and near check
    (not the agent's default); the rendering env's planner rebuilds every plan."""
    env = MapLevelEnv(
        debug_config, map_config=MapEnvConfig(rebuild_every_steps=7, rebuild_near_m=0.3)
    )
    try:
        for seed in (0, 1):
            env.reset(seed=seed)
            assert env.agent.planner.config.rebuild_every_steps == 7
            assert env.agent.planner.config.rebuild_near_m == 0.3
    finally:
        env.close()
    render = GlobalPolicyEnv(debug_config)
    try:
        render.reset(seed=0)
        assert render.agent.planner.config.rebuild_every_steps == 1
        assert render.agent.planner.config.rebuild_near_m is None
    finally:
        render.close()


def test_perception_noise_rates_come_from_a_seg_eval_output(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The last line of ``fsenav seg eval --json`` gives the map env's noise rates; a file
    without them, a missing file, or the rendering world: exit 2 and one line each."""
    report = tmp_path / "seg.json"
    rates = {"goal_miss_rate": 0.25, "false_positive_rate": 0.125}
    report.write_text("progress\n" + json.dumps({"miou": 0.5, "perception_noise": rates}) + "\n")
    assert measured_noise(report) == PerceptionNoiseConfig(0.25, 0.125)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"miou": 0.5}))
    args = ["train", "--method", "fse", "--preset", "debug", "--out", str(tmp_path / "run")]
    for flags, expected in (
        (["--sim", "map", "--perception-noise", str(bad)], "with perception_noise rates"),
        (["--sim", "map", "--perception-noise", str(tmp_path / "none.json")], "No such file"),
        (["--sim", "render", "--perception-noise", str(report)], "only the map-level world"),
    ):
        assert main([*args, *flags]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and expected in err[0]
    assert not (tmp_path / "run").exists()
