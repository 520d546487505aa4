"""Metres <-> cells for square top-down grids in the 2-D map frame.

Convention used by every map in fsenav's agent (mapper, frontiers, planner, policy input):
a cell is addressed ``(i, j)`` = (row, column); the column ``j`` grows with map ``x``
(forward at the episode start) and the row ``i`` grows with map ``y`` (left at the start).
A heading ``yaw_rad`` (counter-clockwise from ``+x`` towards ``+y``) therefore points along
``(di, dj) = (sin yaw, cos yaw)`` in cell space. Cell ``(i, j)`` covers
``[origin + j * cell, origin + (j + 1) * cell)`` in ``x`` and likewise in ``y``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class GridSpec:
    """A square grid of ``size_cells`` x ``size_cells`` cells of ``cell_m`` metres.

    Attributes:
        size_cells: cells per side.
        cell_m: cell edge length, metres.
        origin_x_m: map-frame ``x`` of the grid's corner at column 0.
        origin_y_m: map-frame ``y`` of the grid's corner at row 0.
    """

    size_cells: int
    cell_m: float
    origin_x_m: float = 0.0
    origin_y_m: float = 0.0

    @property
    def size_m(self) -> float:
        return self.size_cells * self.cell_m

    @property
    def cells_per_m(self) -> float:
        return 1.0 / self.cell_m

    @classmethod
    def centred_on(cls, x_m: float, y_m: float, size_cells: int, cell_m: float) -> GridSpec:
        """A grid whose centre cell contains ``(x_m, y_m)``."""
        half = 0.5 * size_cells * cell_m
        return cls(size_cells, cell_m, x_m - half, y_m - half)

    def xy_to_ij_float(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Continuous cell coordinates (cell centres at ``k + 0.5``)."""
        return (y_m - self.origin_y_m) / self.cell_m, (x_m - self.origin_x_m) / self.cell_m

    def xy_to_ij(self, x_m: float, y_m: float) -> tuple[int, int]:
        """The cell containing ``(x_m, y_m)`` (may be outside the grid)."""
        fi, fj = self.xy_to_ij_float(x_m, y_m)
        return math.floor(fi), math.floor(fj)

    def ij_to_xy(self, i: float, j: float) -> tuple[float, float]:
        """Map-frame metres of the centre of cell ``(i, j)``."""
        return self.origin_x_m + (j + 0.5) * self.cell_m, self.origin_y_m + (i + 0.5) * self.cell_m

    def contains_ij(self, i: int, j: int) -> bool:
        return 0 <= i < self.size_cells and 0 <= j < self.size_cells

    def xy_array_to_ij(self, xy_m: NDArray[np.floating]) -> NDArray[np.int64]:
        """Vectorised :meth:`xy_to_ij` for an (N, 2) array of ``[x, y]`` -> (N, 2) ``[i, j]``."""
        j = np.floor((xy_m[:, 0] - self.origin_x_m) / self.cell_m)
        i = np.floor((xy_m[:, 1] - self.origin_y_m) / self.cell_m)
        return np.stack([i, j], axis=1).astype(np.int64)


def yaw_to_ij_direction(yaw_rad: float) -> tuple[float, float]:
    """Unit direction ``(di, dj)`` in cell space of a map-frame heading."""
    return math.sin(yaw_rad), math.cos(yaw_rad)


def shift_cells(
    cells_ij: NDArray[np.integer], offset_ij: tuple[int, int], sign: int
) -> NDArray[np.int64]:
    """(N, 2) cells moved by ``sign * offset_ij``; rows with a negative coordinate (-1 marks
    "no cell") come out as ``(-1, -1)``, so only pass cells that lie on their own grid.

    ``sign=-1`` takes global-map cells into a local window whose cell ``(0, 0)`` is global
    cell ``offset_ij``; ``sign=+1`` takes local cells back to global ones.
    """
    cells = np.asarray(cells_ij, np.int64).reshape(-1, 2)
    missing = (cells < 0).any(axis=1, keepdims=True)
    moved = cells + sign * np.asarray(offset_ij, np.int64)
    return np.where(missing, -1, moved)


def _largest_label(mask: NDArray[np.bool_]) -> tuple[NDArray[np.int32], int]:
    """Component labels of ``mask`` (8-connected) and the largest one's label (0: none)."""
    count, cv_labels, stats, _ = cv2.connectedComponentsWithStats(
        mask.astype(np.uint8), connectivity=8
    )
    labels = np.asarray(cv_labels, dtype=np.int32)
    if count <= 1:
        return labels, 0
    return labels, 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))


def largest_component(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The largest 8-connected component of ``mask``, same shape (all False when it is empty).

    Of equally large components, the one OpenCV labels first (its two-row block scan order:
    not always the first in row-major order). The agent's goal cells depend on that choice, so
    it is kept rather than swapped for another labeller's.
    """
    labels, best = _largest_label(mask)
    return np.asarray(labels == best, dtype=bool) if best else np.zeros(mask.shape, dtype=bool)


def largest_component_cells(mask: NDArray[np.bool_]) -> NDArray[np.int64]:
    """(N, 2) ``[i, j]`` cells of :func:`largest_component`, row-major; (0, 2) when empty."""
    labels, best = _largest_label(mask)
    if not best:
        return np.zeros((0, 2), np.int64)
    return np.argwhere(labels == best).astype(np.int64)
