"""``fsenav view``: pictures of a house, an episode and what the agent's sensors see."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fsenav.cli.commands import command_help
from fsenav.cli.common import (
    SubParsers,
    add_floors_argument,
    add_world_argument,
    camera_size_text,
    config_default,
    resolution,
)
from fsenav.core.errors import FsenavError
from fsenav.sim.renderer import RendererConfig

if TYPE_CHECKING:
    from fsenav.sim.episodes import ObjectNavEpisode
    from fsenav.sim.navigability import NavGrid
    from fsenav.sim.scene import Scene


def register(sub: SubParsers) -> None:
    parser = sub.add_parser(
        "view",
        help=command_help("view"),
        description=(
            "Pick a house by generator seed (--house-seed), a .glb file (--scene), or an "
            "episode of a dataset (--dataset-dir DIR --split NAME [--episode K])."
        ),
    )
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument("--house-seed", type=int, help="generate the house of this seed")
    src.add_argument("--scene", type=Path, help="a .glb scene (with its .semantic.json)")
    src.add_argument(
        "--dataset-dir", type=Path, help="dataset folder written by `fsenav dataset generate`"
    )
    add_world_argument(parser, "house generator of --house-seed")
    add_floors_argument(parser)
    parser.add_argument("--split", default="val", help="split of --dataset-dir")
    parser.add_argument("--episode", type=int, default=0, help="episode index within the split")
    camera = config_default(RendererConfig, "camera")
    parser.add_argument(
        "--size", type=resolution, default=camera_size_text(camera), help="frame WIDTHxHEIGHT"
    )
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.set_defaults(func=_view)


def _view(args: argparse.Namespace) -> int:
    from fsenav.sim.episodes import DatasetSceneLoader, load_split
    from fsenav.sim.floors import FloorStack
    from fsenav.sim.gltf_io import load_scene
    from fsenav.sim.houses import generate_house, world_config
    from fsenav.sim.navigability import NavGrid

    world = world_config(args.world, args.floors)  # a bad world or floors fails at once
    episode: ObjectNavEpisode | None = None
    if args.dataset_dir is not None:
        episodes = load_split(args.dataset_dir, args.split)
        if not 0 <= args.episode < len(episodes):
            raise FsenavError(
                f"--episode {args.episode} is outside 0..{len(episodes) - 1} of split {args.split}"
            )
        episode = episodes[args.episode]
        scene = DatasetSceneLoader(args.dataset_dir, args.split)(episode.scene_id)
    elif args.scene is not None:
        scene = load_scene(args.scene)
    else:
        scene = generate_house(args.house_seed, world)
    levels = FloorStack.from_scene(scene).levels if scene.num_floors > 1 else None
    grid = levels[0] if levels is not None else NavGrid.from_scene(scene)
    written = [
        _write_map(scene, levels or (grid,), episode, args.out),
        _write_frames(scene, grid, episode, args),
    ]
    print(json.dumps({"scene": scene.scene_id, "written": [str(p) for p in written]}))
    return 0


def _write_map(
    scene: Scene, grids: tuple[NavGrid, ...], episode: ObjectNavEpisode | None, out: Path
) -> Path:
    """``house_map.png``: the house from above (a panel per storey), its navigable cells
    tinted (each storey's ``grids``), the episode's start and goals."""
    from fsenav.viz.house_map import EpisodeOverlay, NavigableOverlay, draw_house_map

    overlay = None
    if episode is not None:
        label = (
            f"episode {episode.episode_id}: find {episode.object_category}, "
            f"geodesic {episode.info.geodesic_distance:.1f} m"
        )
        overlay = EpisodeOverlay.of(episode, label)
    nav = [NavigableOverlay.of(g) for g in grids]
    path = out / "house_map.png"
    draw_house_map(scene, path, episode=overlay, navigable=nav)
    return path


def _frame_poses(
    scene: Scene, grid: NavGrid, episode: ObjectNavEpisode | None
) -> list[tuple[NDArray[np.float64], float]]:
    if episode is not None:
        start = np.asarray(episode.start_position, np.float64)
        heading = episode.start_heading_rad
        poses = [(start, heading + k * math.pi / 2) for k in range(4)]
        goal = episode.goals[0]
        if goal.view_points:
            vp = goal.view_points[0]
            dx, dz = goal.position[0] - vp.position[0], goal.position[2] - vp.position[2]
            poses.append((np.asarray(vp.position, np.float64), math.atan2(-dx, -dz)))
        return poses
    rng = np.random.default_rng(scene.seed if scene.seed >= 0 else 0)
    point = grid.sample_navigable(rng)
    return [(point, k * math.pi / 2) for k in range(4)]


def _write_frames(
    scene: Scene, grid: NavGrid, episode: ObjectNavEpisode | None, args: argparse.Namespace
) -> Path:
    from fsenav.sim.renderer import Renderer
    from fsenav.viz.frames import save_png, sensor_panel

    width, height = args.size
    table = scene.instance_to_category_ids()
    rows = []
    camera = config_default(RendererConfig, "camera").with_size(width, height)
    with Renderer(RendererConfig(camera)) as renderer:
        renderer.load_scene(scene)
        for position, heading in _frame_poses(scene, grid, episode):
            frame = renderer.render(position, heading)
            rows.append(sensor_panel(frame.rgb, frame.depth_m, table[frame.instance_id]))
    path = args.out / "frames.png"
    save_png(path, np.concatenate(rows, axis=0))
    return path
