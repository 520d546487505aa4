"""The global policy's reward (paper III.D.3, "Reward Shaping").

Per low-level step ``t``, summed over the low-level steps of one global step::

    r_t = r_d + r_e + lambda_t (+ success_bonus on a successful STOP)
    r_d = alpha_d * (d_{t-1} - d_t)           d: geodesic distance to the goal, metres
    r_e = alpha_e * (C_t - C_{t-1})           C: smooth coverage, square metres
    C   = sum_i A_i / sqrt(n_i)               over the cells i of a coarse grid

``A_i`` is the explored area of coarse cell ``i`` (explored map cells x cell area, m2) and
``n_i`` the number of low-level steps at which cell ``i`` was observed: its centre lay in the
camera's view (within ``view_range_m`` and the horizontal field of view) while part of it was
explored (cells with ``A_i > 0`` and ``n_i = 0``, explored only at their edge, count as
``n_i = 1``). Observing an already explored cell again lowers ``C``: re-scanning is penalised,
new area is rewarded (after Ramakrishnan et al. 2021's smooth coverage).

Frames: the coarse grid tiles the mapper's *global* map, so counts stay attached to the same
world squares whatever the local window does (the reference code keeps them in local-window
coordinates and does not shift them when the window re-centres). Occlusion is ignored for
``n_i`` (a known simplification; ``A_i`` comes from the real explored map).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fsenav.core.errors import FsenavError
from fsenav.core.habitat import HFOV_DEG


class RewardConfigError(FsenavError, ValueError):
    """An inconsistent :class:`RewardConfig`."""


@dataclass(frozen=True)
class RewardConfig:
    """Scale factors of the reward (defaults: this project's training runs)."""

    alpha_d: float = 1.0
    """Reward per metre of geodesic distance to the goal gained (per m)."""
    alpha_e: float = 0.05
    """Reward per square metre of smooth coverage gained (per m2): ~20 m2 of new floor, the
    size of a room, is worth one metre of progress to the goal."""
    time_penalty: float = -0.001
    """``lambda_t`` per low-level step (paper: -0.001)."""
    success_bonus: float = 2.5
    """Added on a successful STOP. The paper names no bonus; without one an episode that ends
    1 m short earns almost the return of a success, while SR is the metric (Habitat's
    navigation rewards use 2.5)."""
    coverage_cell_m: float = 1.0
    """Edge of a coarse coverage cell, metres (a multiple of the map cell)."""
    view_range_m: float = 5.0
    """A coarse cell counts as observed when its centre is within this distance..."""
    hfov_deg: float = HFOV_DEG
    """... and within this horizontal field of view of the heading (or holds the agent)."""

    def __post_init__(self) -> None:
        if self.coverage_cell_m <= 0 or self.view_range_m <= 0:
            raise RewardConfigError("coverage_cell_m and view_range_m must be > 0")


@dataclass(frozen=True)
class StepReward:
    """The terms of one low-level step (their sum is :attr:`total`)."""

    distance: float
    coverage: float
    time: float
    success: float

    @property
    def total(self) -> float:
        return self.distance + self.coverage + self.time + self.success


def smooth_coverage(area_m2: NDArray[np.floating], counts: NDArray[np.integer]) -> float:
    """``sum_i A_i / sqrt(max(n_i, 1))`` (m2), cells with ``A_i = 0`` contributing nothing.

    Args:
        area_m2: (Gi, Gj) explored area per coarse cell, m2.
        counts: (Gi, Gj) observation counts.
    """
    return float(np.sum(area_m2 / np.sqrt(np.maximum(counts, 1))))


class CoverageTracker:
    """Smooth coverage over a coarse grid of the global map, with per-cell observation counts.

    Args:
        global_size_cells: ``G``, cells per side of the mapper's global map.
        map_cell_m: edge of a map cell, metres.
        origin_xy_m: map-frame ``(x, y)`` of the global map's corner (``GridSpec`` origin).
        config: the reward settings (coarse cell size, view cone).
    """

    def __init__(
        self,
        global_size_cells: int,
        map_cell_m: float,
        origin_xy_m: tuple[float, float],
        config: RewardConfig,
    ) -> None:
        ratio = config.coverage_cell_m / map_cell_m
        self.block_cells = round(ratio)
        if abs(ratio - self.block_cells) > 1e-6 or global_size_cells % self.block_cells:
            raise RewardConfigError(
                f"coverage_cell_m {config.coverage_cell_m} must be a multiple of the map cell "
                f"{map_cell_m} that divides the global map ({global_size_cells} cells)"
            )
        self.config = config
        self.map_cell_m = map_cell_m
        n = global_size_cells // self.block_cells
        centres = origin_xy_m[0] + (np.arange(n) + 0.5) * config.coverage_cell_m
        # Row i runs along map-frame y, column j along x (GridSpec convention).
        self._cx = np.broadcast_to(centres[None, :], (n, n))
        self._cy = np.broadcast_to(
            origin_xy_m[1] + (np.arange(n)[:, None] + 0.5) * config.coverage_cell_m, (n, n)
        )
        self._origin = origin_xy_m
        self.counts = np.zeros((n, n), np.int64)
        self.value_m2 = 0.0

    def reset(self) -> None:
        """Zero counts and coverage (a new episode)."""
        self.counts.fill(0)
        self.value_m2 = 0.0

    def explored_area_m2(self, explored: NDArray[np.floating]) -> NDArray[np.float64]:
        """(n, n) explored area per coarse cell from the (G, G) global explored channel."""
        b, n = self.block_cells, self.counts.shape[0]
        blocks = (explored > 0).reshape(n, b, n, b).sum(axis=(1, 3))
        return blocks.astype(np.float64) * self.map_cell_m**2

    def in_view(self, x_m: float, y_m: float, yaw_rad: float) -> NDArray[np.bool_]:
        """(n, n) bool: coarse cells whose centre is in the view cone, or that hold the agent."""
        dx, dy = self._cx - x_m, self._cy - y_m
        dist = np.hypot(dx, dy)
        bearing = np.arctan2(dy, dx) - yaw_rad
        bearing = (bearing + math.pi) % (2.0 * math.pi) - math.pi
        half = math.radians(self.config.hfov_deg) / 2.0
        seen = (dist <= self.config.view_range_m) & (np.abs(bearing) <= half)
        size = self.config.coverage_cell_m
        i = math.floor((y_m - self._origin[1]) / size)
        j = math.floor((x_m - self._origin[0]) / size)
        if 0 <= i < seen.shape[0] and 0 <= j < seen.shape[1]:
            seen[i, j] = True
        return seen

    def update(
        self, explored: NDArray[np.floating], x_m: float, y_m: float, yaw_rad: float
    ) -> float:
        """Count this step's observed cells and return the coverage gain ``C_t - C_{t-1}`` (m2).

        Args:
            explored: (G, G) the mapper's global explored channel after this step's update.
            x_m, y_m, yaw_rad: the agent's map-frame pose.
        """
        return self.update_with_area(self.explored_area_m2(explored), x_m, y_m, yaw_rad)

    def update_with_area(
        self, area: NDArray[np.float64], x_m: float, y_m: float, yaw_rad: float
    ) -> float:
        """:meth:`update` given the (n, n) explored area per coarse cell (m2), for a host that
        keeps it up to date itself (the map-level env, from the cells each frame changed)."""
        self.counts += self.in_view(x_m, y_m, yaw_rad) & (area > 0)
        value = smooth_coverage(area, self.counts)
        gain = value - self.value_m2
        self.value_m2 = value
        return gain


def step_reward(
    config: RewardConfig,
    prev_distance_m: float,
    distance_m: float,
    coverage_gain_m2: float,
    success: bool,
) -> StepReward:
    """The reward terms of one low-level step (a non-finite distance gives ``r_d = 0``)."""
    delta = prev_distance_m - distance_m
    r_d = config.alpha_d * delta if math.isfinite(delta) else 0.0
    return StepReward(
        distance=r_d,
        coverage=config.alpha_e * coverage_gain_m2,
        time=config.time_penalty,
        success=config.success_bonus if success else 0.0,
    )
