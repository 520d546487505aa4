"""One global step's frontiers: extract, score, drop excluded goals, keep the top-k candidates.

What a goal selector sees at each global step (paper III.C) comes from the local window of
the semantic map: its frontier clusters (:mod:`fsenav.frontier.extraction`), their
cost-utility scores (:mod:`fsenav.frontier.scoring`) and the top-k candidate channels
(:mod:`fsenav.frontier.candidates`). :func:`global_step_frontiers` chains the three and drops
every frontier whose goal cell lies in an *exclusion mask*: a global-map mask of the disks
(:func:`exclude_disk`) around exploration goals that were reached or found unreachable.

Why exclusions: the camera cannot see the floor closer than ~1.4 m (its vertical field of
view), so a frontier the agent has just reached often stays a frontier; without the mask the
agent would pick it again forever. The mask is kept in *global* cells so that it stays put
when the local window re-centres.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from fsenav.core.grid import shift_cells
from fsenav.frontier.candidates import FrontierCandidates, frontier_candidates
from fsenav.frontier.extraction import BoolArray, FrontierConfig, extract_frontiers
from fsenav.frontier.scoring import ScoredFrontier, score_frontiers


@dataclass(frozen=True, eq=False)
class GlobalStepFrontiers:
    """The frontiers of one global step (local-window cells unless named global).

    Attributes:
        frontiers: every reachable, not excluded frontier, ranked by the config's ``rank_by``.
        candidates: the top-k of ``frontiers`` by cost-utility, as channels + validity mask.
        candidates_global_ij: (k, 2) int64 global cells of the candidates (-1 = none), which
            stay put when the local window re-centres.
    """

    frontiers: list[ScoredFrontier]
    candidates: FrontierCandidates
    candidates_global_ij: NDArray[np.int64]


def global_step_frontiers(
    explored: BoolArray,
    obstacle: BoolArray,
    agent_local_ij: tuple[float, float],
    local_offset_ij: tuple[int, int],
    excluded_global: BoolArray,
    config: FrontierConfig,
) -> GlobalStepFrontiers:
    """Extract, score and rank the frontiers of the local window, without the excluded ones.

    Args:
        explored: (L, L) bool local window, True = observed.
        obstacle: (L, L) bool local window, True = obstacle.
        agent_local_ij: the agent's continuous local cell coordinates.
        local_offset_ij: global cell of local cell (0, 0).
        excluded_global: (G, G) bool global-map mask; a frontier whose goal cell
            (``candidate_ij``) is True there is dropped before ranking (the window must lie
            inside the global map).
        config: extraction and scoring settings; ``top_k`` channels are filled.
    """
    oi, oj = local_offset_ij
    clusters = extract_frontiers(explored, obstacle, config)
    frontiers = [
        f
        for f in score_frontiers(clusters, explored, obstacle, agent_local_ij, config)
        if not excluded_global[f.candidate_ij[0] + oi, f.candidate_ij[1] + oj]
    ]
    candidates = frontier_candidates(frontiers, explored.shape, config.top_k, "cost_utility")
    candidates_global = shift_cells(candidates.cells_ij, local_offset_ij, +1)
    return GlobalStepFrontiers(frontiers, candidates, candidates_global)


def exclusion_radius_cells(radius_m: float, cell_m: float) -> int:
    """Radius of the exclusion disk in cells: ``radius_m / cell_m`` rounded, at least 1."""
    return max(1, round(radius_m / cell_m))


def exclude_disk(excluded_global: BoolArray, cell_ij: tuple[int, int], radius_cells: int) -> None:
    """Mark the disk of ``radius_cells`` around global cell ``cell_ij`` excluded (in place).

    The disk is the filled circle OpenCV rasterises (cells with centres within about
    ``radius_cells`` of the centre), clipped at the map edge.
    """
    r = radius_cells
    disk = cv2.circle(np.zeros((2 * r + 1, 2 * r + 1), np.uint8), (r, r), r, 1, -1) > 0
    i, j = int(cell_ij[0]), int(cell_ij[1])
    g_i, g_j = excluded_global.shape
    i0, i1, j0, j1 = max(i - r, 0), min(i + r + 1, g_i), max(j - r, 0), min(j + r + 1, g_j)
    excluded_global[i0:i1, j0:j1] |= disk[i0 - i + r : i1 - i + r, j0 - j + r : j1 - j + r]
