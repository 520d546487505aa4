"""Timing of :meth:`LocalPlanner.plan` on a 24 m local map, for ``fsenav bench agent``.

The scene is a procedural apartment (rooms with 1 m doors, furniture blocks) on a 480 x 480
grid of 5 cm cells, the goal an object ~8 m from the start. A point agent with Habitat's
kinematics (0.25 m steps, 30 deg turns, a blocked step does not move) executes the planner's
actions until it stops. Two map regimes are timed: the whole map known from the start
(``static``), and a map revealed as the agent looks around (a 79 deg, 5 m view cone each step,
no occlusion), so the obstacle mask changes between calls as a mapper's does (``revealing``).
Only the ``plan()`` calls are timed.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
from numpy.typing import NDArray

from fsenav.core.geometry import Pose2D
from fsenav.core.grid import GridSpec
from fsenav.planning.distance_field import fmm_distance
from fsenav.planning.local_planner import Action, LocalPlanner, PlannerConfig

BoolArray = NDArray[np.bool_]


def apartment_obstacles(size_cells: int, cell_m: float, seed: int) -> BoolArray:
    """(N, N) bool, True = obstacle: 4 m rooms, 0.1 m walls with 1 m doors, furniture.

    Args:
        size_cells: cells per side.
        cell_m: cell edge, metres.
        seed: seeds the door positions and furniture.
    """
    rng = np.random.default_rng(seed)
    room = max(round(4.0 / cell_m), 8)
    wall = max(round(0.1 / cell_m), 1)
    door = max(round(1.0 / cell_m), 2)
    obstacle = np.zeros((size_cells, size_cells), dtype=bool)
    for k in range(0, size_cells, room):
        obstacle[k : k + wall, :] = True
        obstacle[:, k : k + wall] = True
    for k in range(0, size_cells, room):
        for m in range(0, size_cells, room):
            a, b = (int(v) for v in rng.integers(wall + 1, room - door - 1, size=2))
            obstacle[k : k + wall, m + a : m + a + door] = False
            obstacle[k + b : k + b + door, m : m + wall] = False
            for _ in range(2):
                h, w = (int(v) for v in rng.integers(round(0.4 / cell_m), round(1.0 / cell_m), 2))
                i, j = (int(v) for v in rng.integers(wall + door, room - door - h, size=2))
                obstacle[k + i : k + i + h, m + j : m + j + w] = True
    return obstacle


def _step_point_agent(pose: Pose2D, action: Action, obstacle: BoolArray, grid: GridSpec) -> Pose2D:
    """Habitat-like kinematics of a point: 30 deg turns; a 0.25 m step that would touch an
    obstacle (or leave the grid) does not move at all (no sliding)."""
    if action in (Action.TURN_LEFT, Action.TURN_RIGHT):
        sign = 1.0 if action == Action.TURN_LEFT else -1.0
        return Pose2D(pose.x_m, pose.y_m, pose.yaw_rad + sign * math.radians(30.0))
    if action != Action.MOVE_FORWARD:
        return pose
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    for t in np.linspace(0.0, 0.25, 26):
        i, j = grid.xy_to_ij(pose.x_m + t * c, pose.y_m + t * s)
        if not grid.contains_ij(i, j) or obstacle[i, j]:
            return pose
    return Pose2D(pose.x_m + 0.25 * c, pose.y_m + 0.25 * s, pose.yaw_rad)


def _pick_goal(
    obstacle: BoolArray, start_ij: tuple[int, int], distance_cells: float, seed: int
) -> tuple[int, int]:
    """A reachable free cell whose straight-line distance from the start is ~distance_cells."""
    free = ~obstacle
    start_goal = np.zeros_like(obstacle)
    start_goal[start_ij] = True
    reach = np.isfinite(fmm_distance(free, start_goal, 1.0))
    ii, jj = np.indices(obstacle.shape)
    ring = np.abs(np.hypot(ii - start_ij[0], jj - start_ij[1]) - distance_cells) < 3.0
    candidates = np.argwhere(ring & reach & (free & np.roll(free, 8, 0) & np.roll(free, -8, 0)))
    if candidates.shape[0] == 0:
        raise RuntimeError("no reachable goal at that distance in the benchmark scene")
    rng = np.random.default_rng(seed)
    i, j = candidates[int(rng.integers(candidates.shape[0]))]
    return int(i), int(j)


def _view_cone(grid: GridSpec, pose: Pose2D, range_m: float, hfov_rad: float) -> BoolArray:
    ii, jj = np.indices((grid.size_cells, grid.size_cells))
    fi, fj = grid.xy_to_ij_float(pose.x_m, pose.y_m)
    di, dj = ii + 0.5 - fi, jj + 0.5 - fj
    bearing = np.arctan2(di, dj) - pose.yaw_rad
    off_axis = np.abs((bearing + np.pi) % (2 * np.pi) - np.pi)
    return (np.hypot(di, dj) * grid.cell_m <= range_m) & (off_axis <= 0.5 * hfov_rad)


def _run_episode(
    world: BoolArray,
    goal: BoolArray,
    grid: GridSpec,
    start: Pose2D,
    revealing: bool,
    max_steps: int,
    config: PlannerConfig,
) -> tuple[list[float], LocalPlanner, bool]:
    planner = LocalPlanner(config)
    planner.reset(grid)
    seen = np.zeros_like(world)
    pose, times_ms, stopped = start, [], False
    for _ in range(max_steps):
        if revealing:
            seen |= _view_cone(grid, pose, 5.0, math.radians(79.0))
        obstacle = world & seen if revealing else world
        t0 = time.perf_counter()
        step = planner.plan(obstacle, goal, grid, pose, stop_at_goal=True)
        times_ms.append(1e3 * (time.perf_counter() - t0))
        if step.action == Action.STOP:
            stopped = True
            break
        new_pose = _step_point_agent(pose, step.action, world, grid)
        planner.observe_step(pose, new_pose, step.action)
        pose = new_pose
    return times_ms, planner, stopped


def benchmark_planner(
    size_cells: int = 480,
    cell_m: float = 0.05,
    goal_distance_m: float = 8.0,
    max_steps: int = 200,
    seed: int = 0,
    config: PlannerConfig | None = None,
) -> dict[str, float]:
    """Median milliseconds per :meth:`LocalPlanner.plan` call along one episode.

    Args:
        size_cells: local map side, cells (480 = 24 m at 5 cm).
        cell_m: cell edge, metres.
        goal_distance_m: straight-line start-to-goal distance.
        max_steps: step budget of each episode.
        seed: scene and goal seed.
        config: planner settings (defaults if None).

    Returns:
        ``planner_ms`` (median, revealing map: the figure to report), ``planner_p90_ms``,
        ``planner_static_map_ms`` (median, map known and unchanged), ``fmm_full_ms`` (one
        uncropped march of the whole map, for scale), ``calls``, ``cache_hit_rate``,
        ``reached_goal`` (1.0 when the revealing-map episode ended with STOP).
    """
    config = config if config is not None else PlannerConfig()
    world = apartment_obstacles(size_cells, cell_m, seed)
    grid = GridSpec(size_cells, cell_m)
    start_ij = (size_cells // 2, size_cells // 2)
    world[start_ij[0] - 8 : start_ij[0] + 9, start_ij[1] - 8 : start_ij[1] + 9] = False
    gi, gj = _pick_goal(world, start_ij, goal_distance_m / cell_m, seed)
    goal = np.zeros_like(world)
    goal[gi - 2 : gi + 3, gj - 2 : gj + 3] = True
    start = Pose2D(*grid.ij_to_xy(*start_ij), 0.0)
    static_ms, _, _ = _run_episode(world, goal, grid, start, False, max_steps, config)
    reveal_ms, planner, stopped = _run_episode(world, goal, grid, start, True, max_steps, config)
    t0 = time.perf_counter()
    fmm_distance(~world, goal, cell_m)
    full_ms = 1e3 * (time.perf_counter() - t0)
    calls = len(reveal_ms)
    return {
        "planner_ms": statistics.median(reveal_ms),
        "planner_p90_ms": float(np.percentile(reveal_ms, 90)),
        "planner_static_map_ms": statistics.median(static_ms),
        "fmm_full_ms": full_ms,
        "calls": float(calls),
        "cache_hit_rate": planner.cache.hits / max(calls, 1),
        "reached_goal": 1.0 if stopped else 0.0,
    }
