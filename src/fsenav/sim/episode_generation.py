"""ObjectNav episode generation: view points, starts, whole splits.

Generation (:func:`generate_split`), per scene: a :class:`~fsenav.sim.navigability.NavGrid`;
for each goal object its view points (navigable positions on a 0.1 m lattice within 1.0 m of
its bounding-box footprint from which it is visible, :func:`object_view_points`); start
positions sampled on the navigable floor (largest component) and kept when the geodesic
distance to the nearest view point of the category is 1-30 m and at least 1.05 times the
straight-line distance (Habitat's rejection of trivial straight-line episodes); categories
taken in turn so they stay balanced. Scene seeds of different splits come from disjoint
ranges (:data:`SPLIT_SEED_BASES`), so train and val never share a house. Houses with several
storeys go through :func:`generate_storey_episodes` (geodesics through the stairs, a drawn
share of cross-floor episodes, ``start_floor``/``goal_floor`` in the info).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from fsenav.core.categories import GOAL_CATEGORIES, canonical_category, category_id, task_id
from fsenav.core.geometry import heading_to_quaternion
from fsenav.core.habitat import HFOV_DEG
from fsenav.io.atomic import write_json_atomic
from fsenav.sim.episodes import (
    SCENES_FOLDER,
    EpisodeInfo,
    ObjectGoal,
    ObjectNavEpisode,
    ViewPoint,
    category_maps,
    goals_key,
    scene_id_for_seed,
    scene_seeds,
    split_dir,
    write_episode_file,
    write_manifest,
)
from fsenav.sim.floors import FloorStack, StackDistanceField
from fsenav.sim.gltf_io import save_scene
from fsenav.sim.houses import DEFAULT_WORLD, HouseConfig, generate_house, world_config
from fsenav.sim.navigability import NavDistanceField, NavGrid, NavGridConfig, NoNavigableTargetError
from fsenav.sim.scene import ObjectInstance, Scene


@dataclass(frozen=True)
class EpisodeGenConfig:
    """Rules of :func:`generate_scene_episodes` (ObjectNav-v1 conventions)."""

    navgrid: NavGridConfig = field(default_factory=NavGridConfig)
    """How each scene is rasterised."""
    view_point_spacing_m: float = 0.1
    """Lattice spacing of view points, metres (a multiple of the cell size): 0.1 m disks of
    success around them then cover the whole view region."""
    view_point_max_distance_m: float = 1.0
    """View points lie within this distance of the object's bounding-box footprint, metres."""
    hfov_deg: float = HFOV_DEG
    """Horizontal field of view of the camera, degrees (fixes the vertical one below)."""
    aspect_h_over_w: float = 480.0 / 640.0
    """Image height over width."""
    min_geodesic_m: float = 1.0
    """Shortest accepted start-to-goal geodesic distance, metres."""
    max_geodesic_m: float = 30.0
    """Longest accepted start-to-goal geodesic distance, metres."""
    min_geodesic_ratio: float = 1.05
    """Starts whose geodesic / Euclidean distance is below this are rejected (too easy)."""
    max_start_attempts: int = 300
    """Start positions tried per episode before its category is given up in this scene."""
    categories: tuple[str, ...] = GOAL_CATEGORIES
    """Goal categories to make episodes for."""
    cross_floor_share: float = 0.3
    """In houses with several storeys, the share of episodes drawn with the nearest goal on
    another storey than the start (an episode whose house gives no such start, e.g. for a
    category with an instance on every storey, falls back to one storey, so the measured
    share is lower: ``fsenav dataset stats`` reports it). HM3D ObjectNav's val split
    publishes no such figure that we could find (Gong et al., "Stairway to Success", 2025,
    report only that most of its episodes lie in multi-storey buildings and many need a
    floor change); 0.3 is *chosen*: enough cross-floor episodes to measure them separately on
    a 100-episode split, most episodes still on one storey as a goal category usually has
    an instance on the start's storey."""

    @property
    def vfov_half_rad(self) -> float:
        """Half the vertical field of view, radians."""
        return math.atan(self.aspect_h_over_w * math.tan(math.radians(self.hfov_deg) / 2))


_FOOTPRINT_SAMPLES: Final[NDArray[np.float64]] = np.array(
    [(u, v) for u in (0.1, 0.5, 0.9) for v in (0.1, 0.5, 0.9)], dtype=np.float64
)
"""Fractions across the footprint of the 3 x 3 points whose visibility makes the ``iou``."""


def _footprint_distance(xz: NDArray[np.float64], obj: ObjectInstance) -> NDArray[np.float64]:
    """Ground-plane distance from (N, 2) points to the object's bounding-box footprint."""
    dx = np.maximum(np.maximum(obj.bbox_min[0] - xz[:, 0], 0.0), xz[:, 0] - obj.bbox_max[0])
    dz = np.maximum(np.maximum(obj.bbox_min[2] - xz[:, 1], 0.0), xz[:, 1] - obj.bbox_max[2])
    return np.asarray(np.hypot(dx, dz))


def _candidate_cells(grid: NavGrid, obj: ObjectInstance, config: EpisodeGenConfig) -> NDArray:
    """Navigable lattice cells within the view distance of the footprint: (N, 2) ``[x, z]``."""
    step = max(round(config.view_point_spacing_m / grid.cell_m), 1)
    reach = config.view_point_max_distance_m + grid.cell_m
    i0, j0 = grid.world_to_cell(obj.bbox_min[0] - reach, obj.bbox_min[2] - reach)
    i1, j1 = grid.world_to_cell(obj.bbox_max[0] + reach, obj.bbox_max[2] + reach)
    rows = np.arange(max(i0, 0), min(i1 + 1, grid.shape[0]))
    cols = np.arange(max(j0, 0), min(j1 + 1, grid.shape[1]))
    rows, cols = rows[rows % step == 0], cols[cols % step == 0]
    ii, jj = np.meshgrid(rows, cols, indexing="ij")
    ij = np.stack([ii.ravel(), jj.ravel()], axis=1)
    ij = ij[grid.navigable[ij[:, 0], ij[:, 1]]]
    xz = grid.cells_to_world(ij)
    near = _footprint_distance(xz, obj) <= config.view_point_max_distance_m
    return xz[near]


def _footprint_mask(grid: NavGrid, obj: ObjectInstance) -> NDArray[np.bool_]:
    """Cells of the object's footprint, dilated by one cell (its own rasterised outline)."""
    mask = np.zeros(grid.shape, dtype=bool)
    i0, j0 = grid.world_to_cell(obj.bbox_min[0], obj.bbox_min[2])
    i1, j1 = grid.world_to_cell(obj.bbox_max[0], obj.bbox_max[2])
    mask[max(i0 - 1, 0) : max(i1 + 2, 0), max(j0 - 1, 0) : max(j1 + 2, 0)] = True
    return mask


def object_view_points(
    grid: NavGrid, obj: ObjectInstance, config: EpisodeGenConfig = EpisodeGenConfig()
) -> list[ViewPoint]:
    """View points of one object: navigable, near it and with it in sight.

    A candidate (a navigable cell centre on the :attr:`EpisodeGenConfig.view_point_spacing_m`
    lattice within :attr:`EpisodeGenConfig.view_point_max_distance_m` of the footprint) is
    kept when at least one of 3 x 3 points across the footprint is (a) in 2-D line of sight
    on the view-blocking grid (the object's own footprint excluded) and (b) within the
    camera's vertical field of view given the object's height range. ``iou`` is the fraction
    of such points; the rotation faces the object's centre.
    """
    xz = _candidate_cells(grid, obj, config)
    if len(xz) == 0:
        return []
    lo, hi = np.asarray(obj.bbox_min), np.asarray(obj.bbox_max)
    samples = np.stack(
        [
            lo[0] + _FOOTPRINT_SAMPLES[:, 0] * (hi[0] - lo[0]),
            lo[2] + _FOOTPRINT_SAMPLES[:, 1] * (hi[2] - lo[2]),
        ],
        axis=1,
    )
    n, s = len(xz), len(samples)
    src = np.repeat(xz, s, axis=0)
    dst = np.tile(samples, (n, 1))
    sight = grid.line_of_sight_many(src, dst, ignore=_footprint_mask(grid, obj))
    dist = np.maximum(np.hypot(*(dst - src).T), 1e-6)
    reach = dist * math.tan(config.vfov_half_rad)
    cam = config.navgrid.camera_height_m
    in_fov = (hi[1] >= cam - reach) & (lo[1] <= cam + reach)
    iou = (sight & in_fov).reshape(n, s).mean(axis=1)
    centre = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[2] + hi[2])])
    points = []
    for k in np.flatnonzero(iou > 0):
        dx, dz = centre - xz[k]
        quat = heading_to_quaternion(math.atan2(-dx, -dz))
        points.append(
            ViewPoint(
                position=(float(xz[k, 0]), grid.floor_y_m, float(xz[k, 1])),
                rotation=(quat[0], quat[1], quat[2], quat[3]),
                iou=float(iou[k]),
            )
        )
    return points


def make_goal(obj: ObjectInstance, view_points: list[ViewPoint], scene: Scene) -> ObjectGoal:
    """Habitat's ObjectGoal of ``obj`` (room fields from the scene's rooms)."""
    room_name = next((r.room_type for r in scene.rooms if r.room_id == obj.room_id), None)
    return ObjectGoal(
        position=obj.center,
        object_id=obj.instance_id,
        object_name=f"{obj.category}_{obj.instance_id}",
        object_category=obj.category,
        view_points=tuple(view_points),
        object_name_id=category_id(obj.category),
        room_id=str(obj.room_id),
        room_name=room_name,
    )


@dataclass
class _CategoryTargets:
    """Goals of one category with their distance fields (per object, and their minimum)."""

    goals: list[ObjectGoal]
    fields: list[NavDistanceField]
    combined: NavDistanceField
    view_xz: NDArray[np.float64]

    def closest_goal(self, x: float, z: float) -> int:
        d = [f.at(x, z) for f in self.fields]
        return self.goals[int(np.argmin(d))].object_id


def _category_targets(
    scene: Scene, grid: NavGrid, config: EpisodeGenConfig
) -> dict[str, _CategoryTargets]:
    out: dict[str, _CategoryTargets] = {}
    for category in config.categories:
        goals, fields = [], []
        for obj in scene.objects_of(canonical_category(category)):
            vps = object_view_points(grid, obj, config)
            if not vps:
                continue
            xz = np.array([[vp.position[0], vp.position[2]] for vp in vps])
            try:
                fields.append(grid.distance_field_to_points(xz))
            except NoNavigableTargetError:
                continue
            goals.append(make_goal(obj, vps, scene))
        if goals:
            combined = np.minimum.reduce([f.distance_m for f in fields])
            ref = fields[0]
            view_xz = np.array(
                [[p.position[0], p.position[2]] for g in goals for p in g.view_points]
            )
            out[category] = _CategoryTargets(
                goals,
                fields,
                NavDistanceField(combined, ref.origin_x_m, ref.origin_z_m, ref.cell_m),
                view_xz,
            )
    return out


def _try_start(
    grid: NavGrid, target: _CategoryTargets, rng: np.random.Generator, config: EpisodeGenConfig
) -> tuple[NDArray[np.float64], float, float] | None:
    """A start position that passes the filters, with its geodesic and Euclidean distance."""
    for _ in range(config.max_start_attempts):
        pos = grid.sample_navigable(rng)
        geo = target.combined.at(pos[0], pos[2])
        if not config.min_geodesic_m <= geo <= config.max_geodesic_m:
            continue
        euclid = float(np.hypot(*(target.view_xz - pos[[0, 2]]).T).min())
        if euclid > 0 and geo / euclid >= config.min_geodesic_ratio:
            return pos, max(geo, euclid), euclid
    return None


def generate_scene_episodes(
    scene: Scene,
    num_episodes: int,
    rng: np.random.Generator,
    config: EpisodeGenConfig = EpisodeGenConfig(),
    grid: NavGrid | None = None,
) -> tuple[list[ObjectNavEpisode], dict[str, list[ObjectGoal]]]:
    """Episodes and Habitat's goal table of one scene (see the module docstring for rules).

    Categories are visited round-robin in a random order; a category whose goals admit no
    valid start after :attr:`EpisodeGenConfig.max_start_attempts` tries is dropped, so a scene
    can yield fewer episodes than asked.

    Returns:
        ``(episodes, goals_by_category)``, ids ``<scene>_<k:03d>``.
    """
    if scene.stairs:
        return generate_storey_episodes(scene, num_episodes, rng, config)
    grid = grid if grid is not None else NavGrid.from_scene(scene, config.navgrid)
    targets = _category_targets(scene, grid, config)

    def draw(category: str) -> _DrawnStart | None:
        found = _try_start(grid, targets[category], rng, config)
        if found is None:
            return None
        pos, geo, euclid = found
        info = EpisodeInfo(geo, euclid, targets[category].closest_goal(pos[0], pos[2]))
        return pos, info, tuple(targets[category].goals)

    goals = {c: t.goals for c, t in targets.items()}
    return _round_robin_episodes(scene, goals, num_episodes, rng, draw)


_DrawnStart = tuple[NDArray[np.float64], EpisodeInfo, tuple[ObjectGoal, ...]]
"""A drawn start: its position, the episode's info and the category's goals."""


def _round_robin_episodes(
    scene: Scene,
    goals: dict[str, list[ObjectGoal]],
    num_episodes: int,
    rng: np.random.Generator,
    draw: Callable[[str], _DrawnStart | None],
) -> tuple[list[ObjectNavEpisode], dict[str, list[ObjectGoal]]]:
    """Categories of ``goals`` in a random order, taken in turn; ``draw(category)`` gives a
    start (None drops the category), then a random heading. The random draws' order is the
    one every committed split was made with, so it must not change."""
    scene_file = f"{scene.scene_id}.glb"
    goals_by_category = {goals_key(scene_file, c): g for c, g in goals.items()}
    order = [str(c) for c in rng.permutation(sorted(goals))]
    episodes: list[ObjectNavEpisode] = []
    turn = 0
    while order and len(episodes) < num_episodes:
        category = order[turn % len(order)]
        drawn = draw(category)
        if drawn is None:
            order.remove(category)
            continue
        turn += 1
        pos, info, category_goals = drawn
        quat = heading_to_quaternion(float(rng.uniform(-math.pi, math.pi)))
        episodes.append(
            ObjectNavEpisode(
                episode_id=f"{scene.scene_id}_{len(episodes):03d}",
                scene_id=scene_file,
                start_position=(float(pos[0]), float(pos[1]), float(pos[2])),
                start_rotation=(quat[0], quat[1], quat[2], quat[3]),
                info=info,
                object_category=category,
                goals=category_goals,
            )
        )
    return episodes, goals_by_category


# --------------------------------------------------------------------------------------------
# Houses with several storeys
# --------------------------------------------------------------------------------------------


def _object_level(stack: FloorStack, obj: ObjectInstance) -> int:
    """The storey an object stands on (the floor nearest the bottom of its box)."""
    heights = np.asarray(stack.scene.floor_heights_m)
    return int(np.argmin(np.abs(heights - obj.bbox_min[1])))


def _storey_view_points(
    stack: FloorStack, obj: ObjectInstance, config: EpisodeGenConfig
) -> list[ViewPoint]:
    """:func:`object_view_points` on the object's storey, none on the stairs."""
    grid = stack.levels[_object_level(stack, obj)]
    y = grid.floor_y_m
    local = replace(
        obj,
        bbox_min=(obj.bbox_min[0], obj.bbox_min[1] - y, obj.bbox_min[2]),
        bbox_max=(obj.bbox_max[0], obj.bbox_max[1] - y, obj.bbox_max[2]),
    )
    return [
        vp
        for vp in object_view_points(grid, local, config)
        if not stack.on_stairs(vp.position[0], vp.position[2])
    ]


@dataclass
class _StoreyTargets:
    """Goals of one category across storeys, with per-goal and combined distance fields."""

    goals: list[ObjectGoal]
    levels: list[int]
    fields: list[StackDistanceField]
    combined: StackDistanceField
    view_xz: NDArray[np.float64]

    def closest(self, pos: NDArray[np.float64]) -> int:
        d = [f.at(float(pos[0]), float(pos[1]), float(pos[2])) for f in self.fields]
        return int(np.argmin(d))


def _storey_targets(
    scene: Scene, stack: FloorStack, config: EpisodeGenConfig
) -> dict[str, _StoreyTargets]:
    out: dict[str, _StoreyTargets] = {}
    for category in config.categories:
        goals, levels, fields = [], [], []
        for obj in scene.objects_of(canonical_category(category)):
            vps = _storey_view_points(stack, obj, config)
            if not vps:
                continue
            try:
                fields.append(stack.distance_field_to_points(np.array([vp.position for vp in vps])))
            except NoNavigableTargetError:
                continue
            goals.append(make_goal(obj, vps, scene))
            levels.append(_object_level(stack, obj))
        if goals:
            combined = StackDistanceField(
                tuple(
                    NavDistanceField(
                        np.minimum.reduce([f.levels[k].distance_m for f in fields]),
                        g.origin_x_m,
                        g.origin_z_m,
                        g.cell_m,
                    )
                    for k, g in enumerate(stack.levels)
                ),
                stack,
            )
            view_xz = np.array(
                [[p.position[0], p.position[2]] for g in goals for p in g.view_points]
            )
            out[category] = _StoreyTargets(goals, levels, fields, combined, view_xz)
    return out


def _storey_start(
    stack: FloorStack,
    target: _StoreyTargets,
    rng: np.random.Generator,
    config: EpisodeGenConfig,
    cross: bool,
) -> tuple[NDArray[np.float64], float, float, int] | None:
    """A start off the stairs passing the filters whose nearest goal is (``cross``) or is not
    on another storey; with its geodesic and Euclidean distance and the nearest goal."""
    areas = np.array([g.navigable_area_m2 for g in stack.levels])
    for _ in range(config.max_start_attempts):
        level = int(rng.choice(len(areas), p=areas / areas.sum()))
        pos = stack.levels[level].sample_navigable(rng)
        if stack.on_stairs(pos[0], pos[2]):
            continue
        geo = target.combined.at(pos[0], pos[1], pos[2])
        if not config.min_geodesic_m <= geo <= config.max_geodesic_m:
            continue
        k = target.closest(pos)
        if (target.levels[k] != level) != cross:
            continue
        euclid = float(np.hypot(*(target.view_xz - pos[[0, 2]]).T).min())
        if euclid > 0 and geo / euclid >= config.min_geodesic_ratio:
            return pos, max(geo, euclid), euclid, k
    return None


def generate_storey_episodes(
    scene: Scene,
    num_episodes: int,
    rng: np.random.Generator,
    config: EpisodeGenConfig = EpisodeGenConfig(),
) -> tuple[list[ObjectNavEpisode], dict[str, list[ObjectGoal]]]:
    """:func:`generate_scene_episodes` for a house with several storeys.

    The same rules with geodesics through the stairs (:class:`~fsenav.sim.floors.FloorStack`);
    starts are drawn on every storey (in proportion to its navigable area, never on the
    stairs) and each episode is drawn cross-floor (its nearest goal on another storey) with
    probability :attr:`EpisodeGenConfig.cross_floor_share`, falling back to the other kind
    when the house gives no such start. ``info`` records ``start_floor`` and ``goal_floor``.
    """
    stack = FloorStack.from_scene(scene, config.navgrid)
    targets = _storey_targets(scene, stack, config)

    def draw(category: str) -> _DrawnStart | None:
        cross = bool(rng.random() < config.cross_floor_share)
        target = targets[category]
        found = _storey_start(stack, target, rng, config, cross)
        if found is None:
            found = _storey_start(stack, target, rng, config, not cross)
        if found is None:
            return None
        pos, geo, euclid, k = found
        start_floor = stack.level_at(float(pos[0]), float(pos[1]), float(pos[2]))
        info = EpisodeInfo(
            geo,
            euclid,
            target.goals[k].object_id,
            start_floor=start_floor,
            goal_floor=target.levels[k],
        )
        return pos, info, tuple(target.goals)

    goals = {c: t.goals for c, t in targets.items()}
    return _round_robin_episodes(scene, goals, num_episodes, rng, draw)


@dataclass(frozen=True)
class SplitSummary:
    """What :func:`generate_split` wrote.

    Attributes:
        split: the split's name.
        folder: ``DIR/<split>``.
        scene_ids: the houses, in order.
        num_episodes: episodes written.
        episodes_per_category: counts by goal category.
        seconds: wall time of the whole run.
    """

    split: str
    folder: Path
    scene_ids: tuple[str, ...]
    num_episodes: int
    episodes_per_category: dict[str, int]
    seconds: float


ProgressFn = Callable[[int, int, str], None]
"""``progress(done, total, scene_id)`` after each scene."""


def generate_split(
    split: str,
    num_scenes: int,
    episodes_per_scene: int,
    seed: int,
    out_dir: Path | str,
    save_glb: bool = False,
    config: EpisodeGenConfig = EpisodeGenConfig(),
    progress: ProgressFn | None = None,
    scene_factory: Callable[[int, str], Scene] | None = None,
    world: str = DEFAULT_WORLD,
    floors: int = 1,
) -> SplitSummary:
    """Generate a split's houses and ObjectNav-v1 episode files under ``out_dir``.

    Args:
        split: one of :data:`SPLIT_SEED_BASES` (fixes the houses' seed range).
        num_scenes: houses to generate.
        episodes_per_scene: episodes asked per house (fewer if the house cannot give them).
        seed: picks the block of house seeds within the split (:func:`scene_seeds`).
        out_dir: the dataset folder ``DIR``.
        save_glb: also write ``DIR/scenes/<scene>.glb`` (else houses are regenerated).
        config: the episode rules.
        progress: called after each scene.
        scene_factory: ``(house_seed, scene_id) -> Scene``; defaults to
            :func:`fsenav.sim.houses.generate_house` (tests pass hand-made scenes).
        world: the :data:`fsenav.sim.houses.WORLDS` entry the houses come from (recorded in
            the manifest).
        floors: storeys of each house (recorded in the manifest when above 1).

    Raises:
        UnknownWorldError: ``world`` is not known.
        UnknownSplitError: ``split`` is not known.
        UnknownCategoryError: a category in ``config`` is not a goal category.
    """
    t0 = time.perf_counter()
    seeds = scene_seeds(split, num_scenes, seed)
    for c in config.categories:
        task_id(c)
    folder = split_dir(out_dir, split)
    house_config = world_config(world, floors)
    factory = scene_factory or partial(_default_scene_factory, house_config)
    ids: list[str] = []
    counts = dict.fromkeys(config.categories, 0)
    total = 0
    for k, house_seed in enumerate(seeds):
        scene_id = scene_id_for_seed(house_seed)
        scene = factory(house_seed, scene_id)
        rng = np.random.default_rng([house_seed, 0x0E715])
        episodes, goals = generate_scene_episodes(scene, episodes_per_scene, rng, config)
        write_episode_file(folder / "content" / f"{scene_id}.json.gz", episodes, goals)
        if save_glb:
            _save_glb(scene, Path(out_dir) / SCENES_FOLDER / f"{scene_id}.glb")
        ids.append(scene_id)
        total += len(episodes)
        for ep in episodes:
            counts[ep.object_category] += 1
        if progress is not None:
            progress(k + 1, len(seeds), scene_id)
    write_manifest(folder, dict(zip(ids, seeds, strict=True)), split, seed, world, floors)
    write_json_atomic(folder / f"{split}.json.gz", {"episodes": [], **category_maps()}, None)
    return SplitSummary(split, folder, tuple(ids), total, counts, time.perf_counter() - t0)


def _default_scene_factory(config: HouseConfig, house_seed: int, scene_id: str) -> Scene:
    scene: Scene = generate_house(house_seed, config, scene_id=scene_id)
    return scene


def _save_glb(scene: Scene, path: Path) -> None:
    save_scene(scene, path)
