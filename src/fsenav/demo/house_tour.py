"""A guided tour of a generated house: the oracle walks from room to room, the camera records.

It shows the embedded simulator end to end — house generation, navigability, collisions,
rendering — and writes what a person wants to look at: a video of the RGB / depth /
semantic frames, the top-down map with the path walked, and a few stills.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from fsenav.core.observations import CameraConfig
from fsenav.io.atomic import write_json_atomic
from fsenav.sim.houses import DEFAULT_WORLD, generate_house, world_config
from fsenav.sim.kinematics import Action, AgentState, step_agent
from fsenav.sim.navigability import NavGrid, NoNavigableTargetError
from fsenav.sim.oracle import oracle_action
from fsenav.sim.renderer import Renderer, RendererConfig
from fsenav.sim.scene import Scene
from fsenav.viz.frames import save_png, sensor_panel
from fsenav.viz.house_map import EpisodeOverlay, NavigableOverlay, draw_house_map
from fsenav.viz.video import write_mp4


@dataclass(frozen=True)
class TourConfig:
    """What the tour does."""

    house_seed: int = 1_000_000
    """Generator seed of the house (the first house of the val split's seed range)."""
    world: str = DEFAULT_WORLD
    """House generator (:data:`fsenav.sim.houses.WORLDS`) of the house."""
    camera: CameraConfig = field(default_factory=CameraConfig)
    """The camera of the frames (Habitat's 640x480 by default)."""
    max_steps: int = 400
    """Step budget of the whole tour."""
    room_reach_m: float = 0.5
    """A room's centre counts as reached within this geodesic distance."""
    stills: int = 4
    """Evenly spaced frames also saved as PNG."""


def _room_waypoints(scene: Scene, grid: NavGrid) -> list[tuple[str, NDArray[np.float64]]]:
    points = []
    for room in scene.rooms:
        try:
            i, j = grid.snap_to_navigable(*room.center_xz, max_dist_m=1.5)
        except NoNavigableTargetError:
            continue
        x, z = grid.cell_to_world(i, j)
        points.append((room.room_type, np.array([x, grid.floor_y_m, z])))
    return points


def _walk(
    scene: Scene, grid: NavGrid, config: TourConfig, renderer: Renderer
) -> tuple[list[NDArray[np.uint8]], list[NDArray[np.float64]], list[str]]:
    waypoints = _room_waypoints(scene, grid)
    state = AgentState(waypoints[0][1].copy(), 0.0)
    table = scene.instance_to_category_ids()
    frames: list[NDArray[np.uint8]] = []
    path = [state.position.copy()]
    visited = [waypoints[0][0]]
    # One distance field per room centre, computed once; each leg goes to the nearest left.
    remaining = [
        (room, grid.distance_field_to_points(p[None, [0, 2]])) for room, p in waypoints[1:]
    ]
    bar = tqdm(total=config.max_steps, desc="tour", unit="step")
    while remaining and len(frames) < config.max_steps:
        dists = [f.at(state.position[0], state.position[2]) for _, f in remaining]
        k = int(np.argmin(dists))
        room_type, field = remaining.pop(k)
        if not math.isfinite(dists[k]):
            continue
        while len(frames) < config.max_steps:
            action = oracle_action(state, field, grid, stop_distance_m=config.room_reach_m)
            if action == Action.STOP:
                visited.append(room_type)
                break
            state = step_agent(state, action, grid).state
            frame = renderer.render(state.position, state.heading_rad)
            frames.append(sensor_panel(frame.rgb, frame.depth_m, table[frame.instance_id]))
            path.append(state.position.copy())
            bar.update(1)
    bar.close()
    return frames, path, visited


def record_tour(out_dir: Path, config: TourConfig = TourConfig()) -> dict[str, Any]:
    """Generate the house, walk the tour, and write ``tour.mp4``, ``tour_map.png``, stills.

    Returns:
        A summary (also written to ``out_dir/tour.json``).
    """
    scene = generate_house(config.house_seed, world_config(config.world))
    grid = NavGrid.from_scene(scene)
    with Renderer(RendererConfig(config.camera)) as r:
        r.load_scene(scene)
        frames, path, visited = _walk(scene, grid, config, r)
    out_dir.mkdir(parents=True, exist_ok=True)
    path_xz = np.asarray(path)[:, [0, 2]]
    overlay = EpisodeOverlay(
        start_xyz=(float(path[0][0]), float(path[0][1]), float(path[0][2])),
        start_heading_rad=0.0,
        path_xz=path_xz,
        label=f"tour through {len(visited)} rooms, {len(frames)} steps",
    )
    nav = NavigableOverlay.of(grid)
    draw_house_map(scene, out_dir / "tour_map.png", episode=overlay, navigable=nav)
    small = [f[::2, ::2] for f in frames]
    write_mp4(out_dir / "tour.mp4", small, fps=10)
    for idx in np.linspace(0, len(frames) - 1, config.stills).astype(int) if frames else []:
        save_png(out_dir / f"tour_step_{idx:03d}.png", frames[idx])
    walked = (
        float(np.sum(np.linalg.norm(np.diff(path_xz, axis=0), axis=1))) if len(path) > 1 else 0.0
    )
    summary = {
        "scene_id": scene.scene_id,
        "world": config.world,
        "rooms": len(scene.rooms),
        "objects": len(scene.objects),
        "rooms_visited": visited,
        "steps": len(frames),
        "walked_m": round(walked, 2),
        "outputs": sorted(p.name for p in out_dir.iterdir() if p.name.startswith("tour")),
    }
    write_json_atomic(out_dir / "tour.json", summary)
    return json.loads(json.dumps(summary))
