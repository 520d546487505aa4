"""The local policy: Fast Marching from the long-term goal, then one discrete action (III.D).

Every step the planner rebuilds the traversable map of the local window (obstacles dilated by
the agent radius, minus cells blocked by past collisions; never-observed cells count as free),
marches the geodesic distance from the dilated goal (:mod:`fsenav.planning.distance_field`,
cropped and cached), walks ~0.25 m down that field from the agent to a short-term goal and turns
towards it or steps forward. Collisions (a forward step that moved less than 0.10 m) block a
small rectangle in front of the agent in a collision map kept in *global* map cells, so it
survives re-centring of the local window.

Grids follow :mod:`fsenav.core.grid`: cell ``(i, j)`` = (row, col), column ``j`` along map
``x``, row ``i`` along map ``y``; a heading ``yaw`` points along ``(di, dj) = (sin, cos)``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from enum import IntEnum

import cv2
import numpy as np
from numpy.typing import NDArray

from fsenav.core.actions import Action
from fsenav.core.geometry import Pose2D, wrap_angle
from fsenav.core.grid import GridSpec
from fsenav.core.habitat import AGENT_RADIUS_M, FORWARD_STEP_M, TURN_ANGLE_DEG
from fsenav.planning.distance_field import DistanceFieldCache, MapDistanceField, mask_digest
from fsenav.planning.errors import (
    AgentOutsideMapError,
    EmptyGoalError,
    GoalUnreachableError,
    PlannerInputError,
    PlannerNotResetError,
)

BoolArray = NDArray[np.bool_]


class PlannerCell(IntEnum):
    """Codes of :meth:`LocalPlanner.cell_codes`, one per cell of the last planned window."""

    FREE = 0
    """Traversable (observed free or never observed)."""
    OBSTACLE = 1
    """An obstacle cell of the mapper's obstacle mask."""
    INFLATION = 2
    """Within the agent radius of an obstacle: not traversable for the agent's centre."""
    COLLISION = 3
    """Blocked by a detected collision."""
    GOAL = 4
    """In the dilated goal region (and traversable)."""


def length_to_cells(length_m: float, cell_m: float) -> int:
    """Whole cells in ``length_m`` (rounded down, tolerant to float error)."""
    return math.floor(length_m / cell_m + 1e-6)


@dataclass(frozen=True)
class PlannerConfig:
    """Settings of :class:`LocalPlanner`; defaults follow the FSE authors' code (5 cm cells)."""

    agent_radius_m: float = AGENT_RADIUS_M
    """Agent radius; obstacles are dilated by a disk of floor(radius / cell) cells (3 at 5 cm)."""
    goal_dilation_m: float = 0.5
    """Goal cells are dilated by a disk of this radius (10 cells at 5 cm)."""
    stop_distance_m: float = 0.25
    """Goal reached within this geodesic distance of the dilated goal (0.75 m from an object)."""
    short_term_goal_m: float = 0.25
    """The short-term goal lies this far (straight line) down the distance field."""
    turn_threshold_deg: float = 15.0
    """Turn instead of stepping forward when the heading error to the short-term goal exceeds."""
    turn_angle_deg: float = TURN_ANGLE_DEG
    """The simulator's turn per TURN_LEFT / TURN_RIGHT action."""
    forward_step_m: float = FORWARD_STEP_M
    """The simulator's displacement per MOVE_FORWARD action."""
    collision_threshold_m: float = 0.10
    """A MOVE_FORWARD that moved less than this is a collision."""
    collision_near_m: float = 0.10
    """The blocked rectangle starts this far in front of the agent's centre."""
    collision_depth_m: float = 0.20
    """Depth (along the heading) of the blocked rectangle at the first collision."""
    collision_half_width_m: float = 0.15
    """Half width (across the heading) of the blocked rectangle at the first collision."""
    collision_growth_m: float = 0.05
    """Depth and half width added per further consecutive collision."""
    max_collision_growth: int = 4
    """Consecutive collisions beyond this stop growing the rectangle."""
    recovery_after_collisions: int = 3
    """This many consecutive collisions trigger a recovery (turn away, then one step)."""
    recovery_turns: int = 3
    """Turns of a recovery (3 x 30 deg = 90 deg), alternately left and right."""
    clear_radius_m: float = 0.075
    """Cells within this of the agent are always traversable (3 x 3 cells at 5 cm)."""
    unknown_is_free: bool = True
    """Never-observed cells (``explored`` False) are traversable; False keeps to explored ones."""
    crop_slack_m: float = 0.2
    """Margin of the distance-field crop certificate (FMM discretisation error)."""
    crop_detour_ratio: float = 0.1
    """Assumed path detour over the straight line when sizing a first crop."""
    cache_entries: int = 4
    """Distance fields kept for reuse."""
    rebuild_every_steps: int = 1
    """Plans between two rebuilds of the traversable map (1: every plan, the agent's way). More
    lets a plan reuse the last map, and so its cached distance field, while the goal and the
    local window are unchanged, no collision was recorded and the agent's cell is traversable
    in it: obstacles seen since are ignored until the next rebuild. The map-level training env
    may use it to trade trajectory fidelity for speed."""
    rebuild_near_m: float | None = None
    """With ``rebuild_every_steps > 1``: a reused map is rebuilt all the same as soon as an
    obstacle cell within this distance (Chebyshev, metres) of the agent differs from the map's,
    so that what is new near the agent is never ignored (None: no such check)."""

    def __post_init__(self) -> None:
        if self.turn_threshold_deg < 0.5 * self.turn_angle_deg:
            raise ValueError(
                "turn_threshold_deg must be at least half of turn_angle_deg, or the agent "
                "turns back and forth around the short-term goal"
            )
        if self.recovery_after_collisions < 1:
            raise ValueError("recovery_after_collisions must be at least 1")
        if self.rebuild_every_steps < 1:
            raise ValueError("rebuild_every_steps must be at least 1")
        if self.rebuild_near_m is not None and self.rebuild_near_m < 0.0:
            raise ValueError("rebuild_near_m must be >= 0 (or None)")


@dataclass(frozen=True)
class PlanStep:
    """One decision of the local planner.

    Attributes:
        action: the Habitat action to take.
        short_term_goal_ij: the local-window cell the agent heads for (its own cell when it is
            inside the goal region).
        distance_to_goal_m: geodesic distance from the agent's cell to the dilated goal.
        reached_goal: within ``stop_distance_m`` of the dilated goal; for a frontier goal the
            caller should pick a new long-term goal.
        agent_ij: the agent's cell in the local window.
    """

    action: Action
    short_term_goal_ij: tuple[int, int]
    distance_to_goal_m: float
    reached_goal: bool
    agent_ij: tuple[int, int]


def disk_kernel(radius_cells: int) -> NDArray[np.uint8]:
    """(2r+1, 2r+1) uint8 structuring element: 1 where ``di^2 + dj^2 <= r^2``."""
    r = np.arange(-radius_cells, radius_cells + 1)
    return (r[:, None] ** 2 + r[None, :] ** 2 <= radius_cells**2).astype(np.uint8)


def dilate_mask(mask: BoolArray, radius_cells: int) -> BoolArray:
    """``mask`` dilated by a disk of ``radius_cells`` (a new array; the input is untouched).

    Only the bounding box of the True cells (plus the radius) is processed.
    """
    rows = np.flatnonzero(mask.any(axis=1))
    if radius_cells <= 0 or rows.size == 0:
        return mask.copy()
    cols = np.flatnonzero(mask.any(axis=0))
    h, w = mask.shape
    i0, i1 = max(rows[0] - radius_cells, 0), min(rows[-1] + radius_cells + 1, h)
    j0, j1 = max(cols[0] - radius_cells, 0), min(cols[-1] + radius_cells + 1, w)
    out = np.zeros_like(mask)
    patch = np.ascontiguousarray(mask[i0:i1, j0:j1]).view(np.uint8)
    out[i0:i1, j0:j1] = cv2.dilate(patch, disk_kernel(radius_cells)).astype(bool)
    return out


def _window(center_ij: tuple[int, int], radius: int, shape: tuple[int, ...]) -> tuple[slice, ...]:
    i, j = center_ij
    return (
        slice(max(i - radius, 0), min(i + radius + 1, shape[0])),
        slice(max(j - radius, 0), min(j + radius + 1, shape[1])),
    )


def _disk_in_window(
    center_ij: tuple[int, int], radius_m: float, cell_m: float, window: tuple[slice, ...]
) -> BoolArray:
    """Cells of ``window`` whose centres lie within ``radius_m`` of cell ``center_ij``'s."""
    ii = np.arange(window[0].start, window[0].stop)[:, None] - center_ij[0]
    jj = np.arange(window[1].start, window[1].stop)[None, :] - center_ij[1]
    return (ii * ii + jj * jj) * cell_m * cell_m <= radius_m * radius_m + 1e-9


def _global_indices(local_grid: GridSpec, global_grid: GridSpec) -> tuple[NDArray[np.int64], ...]:
    """Global row of every local row and global column of every local column."""
    centres = (np.arange(local_grid.size_cells) + 0.5) * local_grid.cell_m
    rows = np.floor((local_grid.origin_y_m + centres - global_grid.origin_y_m) / global_grid.cell_m)
    cols = np.floor((local_grid.origin_x_m + centres - global_grid.origin_x_m) / global_grid.cell_m)
    return rows.astype(np.int64), cols.astype(np.int64)


def _padded_window(mask: BoolArray, center_ij: tuple[int, int], radius: int) -> BoolArray:
    """The (2r+1, 2r+1) cells of ``mask`` around ``center_ij``, False outside the grid."""
    size = 2 * radius + 1
    out = np.zeros((size, size), dtype=bool)
    i0, j0 = center_ij[0] - radius, center_ij[1] - radius
    a0, a1 = max(i0, 0), min(i0 + size, mask.shape[0])
    b0, b1 = max(j0, 0), min(j0 + size, mask.shape[1])
    out[a0 - i0 : a1 - i0, b0 - j0 : b1 - j0] = mask[a0:a1, b0:b1]
    return out


@functools.lru_cache(maxsize=8)
def _sight_samples(radius: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Window indices of 2r+1 samples on the segment from the centre to each cell.

    Not ``skimage.draw.line``: Bresenham visits one cell per step of the major axis, while
    rounding both coordinates of 2r+1 samples also visits the cells where the segment crosses
    a cell corner region (the sets differ for 72 of the 121 cells at r = 5), and the planner's
    actions depend on this exact rule.
    """
    offsets = np.arange(-radius, radius + 1)
    t = np.linspace(0.0, 1.0, 2 * radius + 1)
    si = np.rint(offsets[:, None, None] * t[None, None, :]).astype(np.int64) + radius
    sj = np.rint(offsets[None, :, None] * t[None, None, :]).astype(np.int64) + radius
    bi, bj = np.broadcast_arrays(si, sj)
    return bi.copy(), bj.copy()


def _line_of_sight(free: BoolArray, radius: int) -> BoolArray:
    """(2r+1, 2r+1) bool: the straight segment from the centre cell to each cell crosses only
    ``free`` cells (sampled at 2r+1 points, each rounded to its nearest cell)."""
    si, sj = _sight_samples(radius)
    return np.asarray(free[si, sj].all(axis=-1), dtype=bool)


def _check_mask(name: str, mask: BoolArray | None, size_cells: int) -> None:
    if mask is None:
        return
    if mask.dtype != np.bool_ or mask.shape != (size_cells, size_cells):
        raise PlannerInputError(
            f"{name} must be a ({size_cells}, {size_cells}) bool array matching the local "
            f"grid, got {mask.dtype} shape {mask.shape}"
        )


@dataclass
class _Maps:
    """The masks of the last plan, kept for :meth:`LocalPlanner.cell_codes`."""

    obstacle: BoolArray
    inflated: BoolArray
    collision: BoolArray
    goal: BoolArray
    traversable: BoolArray


@dataclass
class _Recovery:
    """Queued recovery actions and the side the next recovery turns to."""

    queue: list[Action] = field(default_factory=list)
    turn_left_next: bool = True


class LocalPlanner:
    """Fast Marching local policy with collision memory (see the module docstring).

    Args:
        config: the planner's settings.
    """

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config if config is not None else PlannerConfig()
        self._cache = DistanceFieldCache(
            max_entries=self.config.cache_entries,
            slack_m=self.config.crop_slack_m,
            detour_ratio=self.config.crop_detour_ratio,
        )
        self._global_grid: GridSpec | None = None
        self._collision = np.zeros((0, 0), dtype=bool)
        self._consecutive_collisions = 0
        self._recovery = _Recovery()
        self._goal_memo: tuple[bytes, int, BoolArray] | None = None
        self._last: _Maps | None = None
        self._reuse_key: tuple[bytes, GridSpec] | None = None
        self._reuse_age = 0

    @property
    def cache(self) -> DistanceFieldCache:
        """The distance-field cache (its ``hits`` and ``marches`` counters)."""
        return self._cache

    @property
    def collision_map(self) -> BoolArray:
        """(G, G) bool in global map cells, True = blocked by a collision (a copy)."""
        return self._collision.copy()

    def reset(self, global_grid: GridSpec) -> None:
        """Start an episode: clear the collision map (sized to ``global_grid``) and caches."""
        self._global_grid = global_grid
        n = global_grid.size_cells
        self._collision = np.zeros((n, n), dtype=bool)
        self._consecutive_collisions = 0
        self._recovery = _Recovery()
        self._cache.clear()
        self._goal_memo = None
        self._last = None
        self._reuse_key = None

    def _require_grid(self) -> GridSpec:
        if self._global_grid is None:
            raise PlannerNotResetError("call LocalPlanner.reset(global_grid) first")
        return self._global_grid

    # ------------------------------------------------------------------ planning

    def plan(
        self,
        obstacle: BoolArray,
        goal: BoolArray,
        local_grid: GridSpec,
        pose: Pose2D,
        stop_at_goal: bool,
        explored: BoolArray | None = None,
    ) -> PlanStep:
        """Choose the next action towards ``goal``.

        Args:
            obstacle: (L, L) bool, True = obstacle, in ``local_grid`` cells.
            goal: (L, L) bool, True = goal cell (object cells or a frontier cell).
            local_grid: the window's grid (same cell size as the global grid).
            pose: the agent's map-frame pose.
            stop_at_goal: True for an object goal (STOP once reached); False for a frontier.
            explored: (L, L) bool, True = observed; only read when ``unknown_is_free`` is off.

        Returns:
            The action and what it was derived from.

        Raises:
            EmptyGoalError: ``goal`` has no True cell.
            GoalUnreachableError: no traversable path from the agent to the goal.
            AgentOutsideMapError: ``pose`` is outside ``local_grid``.
            PlannerInputError: wrong shapes or dtypes, or a cell size unlike the global grid's.
            PlannerNotResetError: :meth:`reset` was never called.
        """
        self._check_plan_inputs(obstacle, goal, local_grid, explored)
        agent_ij = local_grid.xy_to_ij(pose.x_m, pose.y_m)
        if not local_grid.contains_ij(*agent_ij):
            raise AgentOutsideMapError(f"pose {pose} lies outside the local grid {local_grid}")
        if not goal.any():
            raise EmptyGoalError("the goal mask is empty")
        maps = self._maps_for(obstacle, goal, local_grid, agent_ij, explored)
        dist = self._cache.field_near(
            maps.traversable, maps.goal, local_grid.cell_m, agent_ij, self._read_radius(local_grid)
        )
        distance_m = dist.at(*agent_ij)
        if not math.isfinite(distance_m):
            raise GoalUnreachableError(agent_ij)
        reached = distance_m <= self.config.stop_distance_m + 1e-6
        stg_ij = self._short_term_goal(dist, maps.traversable, agent_ij, local_grid.cell_m)
        if reached and stop_at_goal:
            self._recovery.queue.clear()
            action = Action.STOP
        else:
            action = self._next_action(stg_ij, agent_ij, pose, local_grid, maps.traversable, dist)
        return PlanStep(action, stg_ij, distance_m, reached, agent_ij)

    def _maps_for(
        self,
        obstacle: BoolArray,
        goal: BoolArray,
        local_grid: GridSpec,
        agent_ij: tuple[int, int],
        explored: BoolArray | None,
    ) -> _Maps:
        """The last plan's maps when ``rebuild_every_steps`` lets them be reused, else new."""
        every = self.config.rebuild_every_steps
        if every > 1:
            key = (mask_digest(goal), local_grid)
            last = self._last
            if (
                last is not None
                and key == self._reuse_key
                and self._reuse_age + 1 < every
                and bool(last.traversable[agent_ij])
                and self._unchanged_near(last.obstacle, obstacle, agent_ij, local_grid.cell_m)
            ):
                self._reuse_age += 1
                return last
            self._reuse_key, self._reuse_age = key, 0
        maps = self._build_maps(obstacle, goal, local_grid, agent_ij, explored)
        self._last = maps
        return maps

    def _unchanged_near(
        self, built: BoolArray, obstacle: BoolArray, agent_ij: tuple[int, int], cell_m: float
    ) -> bool:
        """Whether ``obstacle`` equals the reused map's ``built`` within ``rebuild_near_m``
        of the agent (True when that check is off)."""
        near_m = self.config.rebuild_near_m
        if near_m is None:
            return True
        win = _window(agent_ij, length_to_cells(near_m, cell_m), obstacle.shape)
        return bool(np.array_equal(built[win], obstacle[win]))

    def _check_plan_inputs(
        self,
        obstacle: BoolArray,
        goal: BoolArray,
        local_grid: GridSpec,
        explored: BoolArray | None,
    ) -> None:
        global_grid = self._require_grid()
        if not math.isclose(local_grid.cell_m, global_grid.cell_m):
            raise PlannerInputError(
                f"local cell {local_grid.cell_m} m differs from global cell {global_grid.cell_m} m"
            )
        for name, mask in (("obstacle", obstacle), ("goal", goal), ("explored", explored)):
            _check_mask(name, mask, local_grid.size_cells)

    def _read_radius(self, grid: GridSpec) -> int:
        """Cells around the agent that the descent may read."""
        return length_to_cells(self.config.short_term_goal_m, grid.cell_m) + 2

    def _dilated_goal(self, goal: BoolArray, cell_m: float) -> BoolArray:
        radius = length_to_cells(self.config.goal_dilation_m, cell_m)
        key = mask_digest(goal)
        if self._goal_memo is not None and self._goal_memo[:2] == (key, radius):
            return self._goal_memo[2]
        dilated = dilate_mask(goal, radius)
        dilated.setflags(write=False)
        self._goal_memo = (key, radius, dilated)
        return dilated

    def _build_maps(
        self,
        obstacle: BoolArray,
        goal: BoolArray,
        local_grid: GridSpec,
        agent_ij: tuple[int, int],
        explored: BoolArray | None,
    ) -> _Maps:
        cell_m = local_grid.cell_m
        inflated = dilate_mask(obstacle, length_to_cells(self.config.agent_radius_m, cell_m))
        collision = self._collision_in_window(local_grid)
        blocked = inflated | collision
        if not self.config.unknown_is_free and explored is not None:
            blocked |= ~explored
        traversable = ~blocked
        if blocked[agent_ij]:
            self._escape_inflation(traversable, obstacle, collision, agent_ij, cell_m)
        near = _window(
            agent_ij, length_to_cells(self.config.clear_radius_m, cell_m) + 1, goal.shape
        )
        traversable[near] |= _disk_in_window(agent_ij, self.config.clear_radius_m, cell_m, near)
        goal_region = self._dilated_goal(goal, cell_m)
        return _Maps(obstacle.copy(), inflated, collision, goal_region, traversable)

    def _escape_inflation(
        self,
        traversable: BoolArray,
        obstacle: BoolArray,
        collision: BoolArray,
        agent_ij: tuple[int, int],
        cell_m: float,
    ) -> None:
        """An agent inside the inflation band (noisy map, drift) may leave it: free the band
        within one agent radius plus a cell, except true obstacle and collision cells."""
        radius_m = self.config.agent_radius_m + cell_m
        win = _window(agent_ij, length_to_cells(radius_m, cell_m) + 1, traversable.shape)
        free = _disk_in_window(agent_ij, radius_m, cell_m, win) & ~obstacle[win] & ~collision[win]
        traversable[win] |= free

    def _collision_in_window(self, local_grid: GridSpec) -> BoolArray:
        """The global collision map resampled to ``local_grid`` (False outside the global map)."""
        n = local_grid.size_cells
        if not self._collision.any():
            return np.zeros((n, n), dtype=bool)
        rows, cols = _global_indices(local_grid, self._require_grid())
        g = self._collision.shape[0]
        row_ok = (rows >= 0) & (rows < g)
        col_ok = (cols >= 0) & (cols < g)
        out = self._collision[np.ix_(np.clip(rows, 0, g - 1), np.clip(cols, 0, g - 1))]
        return out & row_ok[:, None] & col_ok[None, :]

    def _short_term_goal(
        self,
        dist: MapDistanceField,
        traversable: BoolArray,
        agent_ij: tuple[int, int],
        cell_m: float,
    ) -> tuple[int, int]:
        """The cell within ``short_term_goal_m`` of the agent that lies farthest down the field
        and is in straight line of sight over traversable cells (the agent's own cell when no
        such cell is lower than it). Ties go to the first cell in raster order."""
        reach = self.config.short_term_goal_m / cell_m
        r = math.ceil(reach - 1e-6)
        values = dist.window(agent_ij, r)
        offsets = np.arange(-r, r + 1)
        di, dj = offsets[:, None], offsets[None, :]
        candidate = (di * di + dj * dj <= reach * reach + 1e-6) & np.isfinite(values)
        candidate &= _line_of_sight(_padded_window(traversable, agent_ij, r), r)
        values = np.where(candidate, values, np.inf)
        best = int(np.argmin(values))
        if not values.flat[best] < values[r, r]:
            return agent_ij
        return agent_ij[0] + best // (2 * r + 1) - r, agent_ij[1] + best % (2 * r + 1) - r

    def _next_action(
        self,
        stg_ij: tuple[int, int],
        agent_ij: tuple[int, int],
        pose: Pose2D,
        local_grid: GridSpec,
        traversable: BoolArray,
        dist: MapDistanceField,
    ) -> Action:
        while self._recovery.queue:
            queued = self._recovery.queue.pop(0)
            if queued != Action.MOVE_FORWARD or self._forward_is_free(
                pose, local_grid, traversable
            ):
                return queued
        if stg_ij == agent_ij:
            return Action.TURN_LEFT
        return self._action_towards(stg_ij, pose, local_grid, dist)

    def _action_towards(
        self, stg_ij: tuple[int, int], pose: Pose2D, grid: GridSpec, dist: MapDistanceField
    ) -> Action:
        fi, fj = grid.xy_to_ij_float(pose.x_m, pose.y_m)
        bearing = math.atan2(stg_ij[0] + 0.5 - fi, stg_ij[1] + 0.5 - fj)
        error_deg = math.degrees(wrap_angle(bearing - pose.yaw_rad))
        threshold = self.config.turn_threshold_deg
        if abs(error_deg) > 180.0 - threshold:
            return self._turn_towards_lower_side(pose, grid, dist, error_deg)
        if error_deg > threshold:
            return Action.TURN_LEFT
        if error_deg < -threshold:
            return Action.TURN_RIGHT
        return Action.MOVE_FORWARD

    def _turn_towards_lower_side(
        self, pose: Pose2D, grid: GridSpec, dist: MapDistanceField, error_deg: float
    ) -> Action:
        """Short-term goal (nearly) behind: a whole-cell STG cannot tell which way is shorter,
        so turn to the side whose cell one short-term-goal length away is nearer the goal."""
        side_m = self.config.short_term_goal_m
        left_yaw = pose.yaw_rad + 0.5 * math.pi
        dx, dy = side_m * math.cos(left_yaw), side_m * math.sin(left_yaw)
        left = dist.at(*grid.xy_to_ij(pose.x_m + dx, pose.y_m + dy))
        right = dist.at(*grid.xy_to_ij(pose.x_m - dx, pose.y_m - dy))
        if left < right or (left == right and error_deg > 0.0):
            return Action.TURN_LEFT
        return Action.TURN_RIGHT

    def _forward_is_free(self, pose: Pose2D, grid: GridSpec, traversable: BoolArray) -> bool:
        """Whether every cell under a forward step from ``pose`` is traversable."""
        steps = np.linspace(
            0.0,
            self.config.forward_step_m,
            2 * length_to_cells(self.config.forward_step_m, grid.cell_m) + 2,
        )
        xy = np.stack(
            [pose.x_m + steps * math.cos(pose.yaw_rad), pose.y_m + steps * math.sin(pose.yaw_rad)],
            axis=1,
        )
        ij = grid.xy_array_to_ij(xy)
        n = grid.size_cells
        if (ij < 0).any() or (ij >= n).any():
            return False
        return bool(traversable[ij[:, 0], ij[:, 1]].all())

    # ------------------------------------------------------------------ collisions

    def observe_step(self, prev_pose: Pose2D, pose: Pose2D, last_action: int) -> bool:
        """Record the outcome of the last action; True when it was a collision.

        A collision is a MOVE_FORWARD that moved less than ``collision_threshold_m``; it blocks
        a rectangle in front of ``pose`` in the global collision map, larger after each further
        consecutive collision, and every ``recovery_after_collisions`` of them queue a recovery.

        Args:
            prev_pose: map-frame pose before the action.
            pose: map-frame pose after it.
            last_action: the Habitat action id that was taken.
        """
        global_grid = self._require_grid()
        if last_action != Action.MOVE_FORWARD:
            return False
        moved_m = math.hypot(pose.x_m - prev_pose.x_m, pose.y_m - prev_pose.y_m)
        if moved_m >= self.config.collision_threshold_m:
            self._consecutive_collisions = 0
            return False
        self._consecutive_collisions += 1
        self._reuse_key = None  # the next plan rebuilds its map with the new blocked cells
        growth = min(self._consecutive_collisions - 1, self.config.max_collision_growth)
        self._mark_blocked(pose, growth, global_grid)
        if self._consecutive_collisions % self.config.recovery_after_collisions == 0:
            self._queue_recovery()
        return True

    def _mark_blocked(self, pose: Pose2D, growth: int, grid: GridSpec) -> None:
        """Block the rectangle ahead of ``pose`` (grown ``growth`` times) in global cells."""
        cfg = self.config
        extra_m = growth * cfg.collision_growth_m
        half = 0.5 * grid.cell_m
        ahead = np.arange(
            cfg.collision_near_m,
            cfg.collision_near_m + cfg.collision_depth_m + extra_m + 1e-9,
            half,
        )
        side_m = cfg.collision_half_width_m + extra_m
        across = np.arange(-side_m, side_m + 1e-9, half)
        a, s = np.meshgrid(ahead, across, indexing="ij")
        c, n = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
        x = pose.x_m + a * c - s * n
        y = pose.y_m + a * n + s * c
        ij = grid.xy_array_to_ij(np.stack([x.ravel(), y.ravel()], axis=1))
        size = grid.size_cells
        ok = (ij >= 0).all(axis=1) & (ij < size).all(axis=1)
        self._collision[ij[ok, 0], ij[ok, 1]] = True

    def _queue_recovery(self) -> None:
        turn = Action.TURN_LEFT if self._recovery.turn_left_next else Action.TURN_RIGHT
        self._recovery.turn_left_next = not self._recovery.turn_left_next
        self._recovery.queue = [turn] * self.config.recovery_turns + [Action.MOVE_FORWARD]

    # ------------------------------------------------------------------ inspection

    def cell_codes(self) -> NDArray[np.uint8]:
        """(L, L) :class:`PlannerCell` codes of the last planned window (for visualisation).

        Raises:
            PlannerNotResetError: nothing was planned since :meth:`reset`.
        """
        if self._last is None:
            raise PlannerNotResetError("no plan since reset")
        maps = self._last
        codes = np.full(maps.obstacle.shape, PlannerCell.FREE, dtype=np.uint8)
        codes[maps.goal & maps.traversable] = PlannerCell.GOAL
        codes[maps.inflated & ~maps.traversable] = PlannerCell.INFLATION
        codes[maps.collision & ~maps.traversable] = PlannerCell.COLLISION
        codes[maps.obstacle & ~maps.traversable] = PlannerCell.OBSTACLE
        return codes
