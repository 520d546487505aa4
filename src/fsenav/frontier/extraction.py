"""Frontier cells and their clusters (paper III.C, "Frontier Map").

A frontier cell is an explored cell on the edge of the explored area that borders unknown
space, away from obstacles:

1. unknown pockets enclosed by explored space of at most ``max_hole_cells`` cells (gaps between
   sparse depth samples) count as explored;
2. the edge is the 1-cell-thick inner boundary of the explored mask: explored cells with an
   unknown 4-neighbour (an 8-connected chain); every explored component contributes, not only
   the largest one;
3. cells within ``obstacle_dilation_cells`` of an obstacle (a 3 x 3 dilation by default) and
   within ``border_cells`` of the map edge (where the window cuts the world, not the unknown)
   are removed;
4. the rest is split into 8-connected clusters; clusters smaller than ``min_cluster_cells`` are
   dropped. Each cluster's candidate goal is the cluster cell nearest its centroid, so the
   candidate always lies on the frontier.

All maps are (H, W) boolean arrays in the cell convention of :mod:`fsenav.core.grid`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from fsenav.core.errors import FsenavError
from fsenav.core.habitat import AGENT_RADIUS_M
from fsenav.mapping.semantic_map import DEFAULT_CELL_M, DEFAULT_VISION_RANGE_M

BoolArray = NDArray[np.bool_]

DEFAULT_TOP_K: Final[int] = 4
"""Frontier channels of the policy input (the paper's 4 x M x M frontier map)."""

RankBy = Literal["cost_utility", "nearest"]

DEFAULT_RANK_BY: Final[RankBy] = "cost_utility"
"""FSE's ranking: highest cost-utility score first."""


class FrontierInputError(FsenavError, ValueError):
    """A map or agent position given to the frontier code is malformed; the message names it."""


@dataclass(frozen=True)
class FrontierConfig:
    """Settings of frontier extraction, scoring and selection (defaults: the paper's)."""

    cell_m: float = DEFAULT_CELL_M
    """Edge of one map cell, metres (the mapper's resolution)."""
    min_cluster_cells: int = 5
    """Clusters with fewer cells are dropped (the reference drops clusters of <= 4 cells)."""
    obstacle_dilation_cells: int = 1
    """Frontier cells within this Chebyshev distance of an obstacle are removed (1: 3 x 3)."""
    border_cells: int = 2
    """Frontier cells this close to the map edge are removed (the window edge is not unknown)."""
    max_hole_cells: int = 50
    """Unknown pockets enclosed by explored cells up to this size count as explored."""
    utility_radius_m: float = DEFAULT_VISION_RANGE_M
    """Radius of the disk around a candidate whose unknown fraction is its utility (the vision
    range: what the agent could see from there)."""
    lambda_cu: float = 0.5
    """Weight of the cost in S = U - lambda * C (paper: 0.5)."""
    cost_scale_m: float = 12.0
    """C = geodesic metres / cost_scale_m (half the local window); a fixed scale keeps a
    frontier's score independent of the other frontiers."""
    agent_radius_m: float = AGENT_RADIUS_M
    """Obstacles are dilated by this radius for the geodesic cost (Habitat's agent radius)."""
    fmm_downsample: int = 2
    """The cost field is computed on cells this many times coarser (1: exact resolution)."""
    top_k: int = DEFAULT_TOP_K
    """Frontier channels handed to the policy."""
    rank_by: RankBy = DEFAULT_RANK_BY
    """``cost_utility``: highest S first (FSE); ``nearest``: lowest geodesic cost first
    (Yamauchi's classical frontier exploration)."""

    def __post_init__(self) -> None:
        checks = [
            (self.cell_m > 0, "cell_m must be > 0"),
            (self.min_cluster_cells >= 1, "min_cluster_cells must be >= 1"),
            (self.obstacle_dilation_cells >= 0, "obstacle_dilation_cells must be >= 0"),
            (self.border_cells >= 0, "border_cells must be >= 0"),
            (self.max_hole_cells >= 0, "max_hole_cells must be >= 0"),
            (self.utility_radius_m > 0, "utility_radius_m must be > 0"),
            (self.cost_scale_m > 0, "cost_scale_m must be > 0"),
            (self.agent_radius_m >= 0, "agent_radius_m must be >= 0"),
            (self.fmm_downsample >= 1, "fmm_downsample must be >= 1"),
            (self.top_k >= 1, "top_k must be >= 1"),
            (self.rank_by in ("cost_utility", "nearest"), "rank_by: cost_utility or nearest"),
        ]
        for ok, message in checks:
            if not ok:
                raise FrontierInputError(f"FrontierConfig: {message}")

    @property
    def utility_radius_cells(self) -> float:
        return self.utility_radius_m / self.cell_m

    @property
    def agent_radius_cells(self) -> float:
        return self.agent_radius_m / self.cell_m


@dataclass(frozen=True, eq=False)
class FrontierCluster:
    """One 8-connected chain of frontier cells.

    Attributes:
        cells_ij: (N, 2) int64 ``(i, j)`` of the cluster's cells, row-major order.
        candidate_ij: the cluster's goal cell: the cluster cell nearest to ``centroid_ij``.
        centroid_ij: mean ``(i, j)`` of the cells (may lie off the frontier).
    """

    cells_ij: NDArray[np.int64]
    candidate_ij: tuple[int, int]
    centroid_ij: tuple[float, float]

    @property
    def size_cells(self) -> int:
        return int(self.cells_ij.shape[0])


def _check_map(name: str, arr: object) -> BoolArray:
    if not isinstance(arr, np.ndarray):
        raise FrontierInputError(f"{name}: expected a numpy array, got {type(arr).__name__}")
    if arr.ndim != 2 or min(arr.shape) == 0:
        raise FrontierInputError(f"{name}: expected a non-empty (H, W) map, got {arr.shape}")
    if arr.dtype != np.bool_:
        raise FrontierInputError(
            f"{name}: expected a bool map, got {arr.dtype} (threshold it, e.g. map > 0.5)"
        )
    return arr


def check_maps(explored: object, obstacle: object) -> tuple[BoolArray, BoolArray]:
    """Check that both maps are boolean (H, W) arrays of one shape.

    Raises:
        FrontierInputError: naming ``explored`` or ``obstacle``.
    """
    explored_map = _check_map("explored", explored)
    obstacle_map = _check_map("obstacle", obstacle)
    if explored_map.shape != obstacle_map.shape:
        raise FrontierInputError(
            f"obstacle: shape {obstacle_map.shape} differs from explored {explored_map.shape}"
        )
    return explored_map, obstacle_map


def fill_small_holes(explored: BoolArray, max_hole_cells: int) -> BoolArray:
    """``explored`` with unknown 4-connected pockets of at most ``max_hole_cells`` cells filled.

    Pockets touching the map edge are never filled (they may continue outside the map).
    """
    if max_hole_cells == 0:
        return explored.copy()
    unknown = (~explored).astype(np.uint8)
    _, labels, stats, _ = cv2.connectedComponentsWithStats(unknown, connectivity=4)
    x, y = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP]
    w, h = stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]
    rows, cols = explored.shape
    interior = (x > 0) & (y > 0) & (x + w < cols) & (y + h < rows)
    small = (stats[:, cv2.CC_STAT_AREA] <= max_hole_cells) & interior
    small[0] = False  # label 0 is the explored area itself
    filled: BoolArray = explored | small[labels]
    return filled


def explored_box(explored: BoolArray, pad_cells: int) -> tuple[slice, slice] | None:
    """Row and column slices of the explored cells' bounding box grown by ``pad_cells``."""
    rows = np.flatnonzero(explored.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(explored.any(axis=0))
    h, w = explored.shape
    return (
        slice(max(int(rows[0]) - pad_cells, 0), min(int(rows[-1]) + pad_cells + 1, h)),
        slice(max(int(cols[0]) - pad_cells, 0), min(int(cols[-1]) + pad_cells + 1, w)),
    )


def _edge_minus_obstacles(
    explored: BoolArray, obstacle: BoolArray, config: FrontierConfig
) -> BoolArray:
    """Steps 1-3 of the module docstring except the border, on any (sub-)map."""
    known = fill_small_holes(explored, config.max_hole_cells)
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    inner = cv2.erode(known.astype(np.uint8), cross, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    edge = known & ~inner.astype(bool)
    r = config.obstacle_dilation_cells
    if r > 0:
        square = np.ones((2 * r + 1, 2 * r + 1), np.uint8)
        edge &= ~cv2.dilate(obstacle.astype(np.uint8), square).astype(bool)
    else:
        edge &= ~obstacle
    return edge


def frontier_mask(explored: BoolArray, obstacle: BoolArray, config: FrontierConfig) -> BoolArray:
    """(H, W) bool frontier cells before clustering (steps 1-3 of the module docstring).

    The work is done on the explored cells' bounding box (plus the obstacle dilation and one
    cell), where all frontier cells lie; its outer ring is unknown, as in the full map.
    """
    explored, obstacle = check_maps(explored, obstacle)
    out = np.zeros(explored.shape, dtype=bool)
    box = explored_box(explored, config.obstacle_dilation_cells + 1)
    if box is None:
        return out
    out[box] = _edge_minus_obstacles(explored[box], obstacle[box], config)
    b = config.border_cells
    if b > 0:
        out[:b, :] = out[-b:, :] = False
        out[:, :b] = out[:, -b:] = False
    return out


def cluster_frontier(
    mask: BoolArray, min_cluster_cells: int, offset_ij: tuple[int, int] = (0, 0)
) -> list[FrontierCluster]:
    """8-connected clusters of ``mask`` with at least ``min_cluster_cells`` cells.

    Every component counts (label 0 of the labelling is the background, not a cluster).
    Clusters come in the order of their first cell in row-major order; ``offset_ij`` is added
    to all cell coordinates (when ``mask`` is a crop).
    """
    n, labels = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
    ii, jj = np.nonzero(labels)
    lab = labels[ii, jj]
    ii, jj = ii + offset_ij[0], jj + offset_ij[1]
    sizes = np.bincount(lab, minlength=n)
    cent_i = np.bincount(lab, weights=ii, minlength=n) / np.maximum(sizes, 1)
    cent_j = np.bincount(lab, weights=jj, minlength=n) / np.maximum(sizes, 1)
    d2 = (ii - cent_i[lab]) ** 2 + (jj - cent_j[lab]) ** 2
    by_label = np.lexsort((d2, lab))  # per label, nearest cell to the centroid first
    firsts = by_label[np.searchsorted(lab[by_label], np.arange(1, n))]
    members = np.argsort(lab, kind="stable")
    bounds = np.searchsorted(lab[members], np.arange(1, n + 1))
    clusters = []
    for k in range(1, n):
        if sizes[k] < min_cluster_cells:
            continue
        idx = members[bounds[k - 1] : bounds[k]]
        best = firsts[k - 1]
        clusters.append(
            FrontierCluster(
                cells_ij=np.stack([ii[idx], jj[idx]], axis=1).astype(np.int64),
                candidate_ij=(int(ii[best]), int(jj[best])),
                centroid_ij=(float(cent_i[k]), float(cent_j[k])),
            )
        )
    clusters.sort(key=lambda c: (int(c.cells_ij[0, 0]), int(c.cells_ij[0, 1])))
    return clusters


def extract_frontiers(
    explored: BoolArray, obstacle: BoolArray, config: FrontierConfig | None = None
) -> list[FrontierCluster]:
    """Frontier clusters of a map (paper III.C: explored edge minus dilated obstacles).

    Args:
        explored: (H, W) bool, True = explored (e.g. ``local_map[EXPLORED_CHANNEL] > 0.5``).
        obstacle: (H, W) bool, True = obstacle.
        config: settings; ``None`` takes the defaults.

    Returns:
        Clusters of at least ``min_cluster_cells`` cells, in row-major order of their first
        cell; empty when there is no frontier. Inputs are not modified.

    Raises:
        FrontierInputError: maps that are not (H, W) bool arrays of one shape.
    """
    cfg = config if config is not None else FrontierConfig()
    mask = frontier_mask(explored, obstacle, cfg)
    box = explored_box(mask, 0)
    if box is None:
        return []
    return cluster_frontier(mask[box], cfg.min_cluster_cells, (box[0].start, box[1].start))
