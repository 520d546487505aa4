"""The frontier map the policy sees: top-k one-cell channels and their validity mask (III.C).

Turning a choice into a goal: the policy picks a valid channel ``k`` (``mask[k]`` True); the
long-term goal is ``cells_ij[k]``, the candidate cell of ``clusters[k]``, in the cells of the map
the candidates were computed on (the mapper's local window). The window can re-centre before the
goal is reached, so convert it to global cells right away
(``SemanticMapper.local_to_global_ij(*goal)``) and back when planning
(``global_to_local_ij``). When no channel is valid (``mask.any()`` False: nothing left to
explore, or nothing reachable) the host must fall back (e.g. a random explored goal); an
all-False mask is never handed to a masked policy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fsenav.frontier.extraction import (
    DEFAULT_RANK_BY,
    DEFAULT_TOP_K,
    BoolArray,
    FrontierCluster,
    FrontierConfig,
    FrontierInputError,
    RankBy,
    extract_frontiers,
)
from fsenav.frontier.scoring import ScoredFrontier, rank_frontiers, score_frontiers


@dataclass(frozen=True, eq=False)
class FrontierCandidates:
    """The ``top_k`` best frontiers as policy input.

    Attributes:
        channels: (k, H, W) float32; channel ``n`` holds a single 1.0 at ``cells_ij[n]`` when
            ``mask[n]``, and is all zeros otherwise.
        mask: (k,) bool, True = channel holds a reachable frontier (action may be chosen).
        cells_ij: (k, 2) int64 candidate cells, ``-1`` for invalid channels.
        clusters: the cluster of each channel, ``None`` for invalid ones.
        scores: (k,) float64 ``S`` of each channel, ``nan`` for invalid ones.
    """

    channels: NDArray[np.float32]
    mask: BoolArray
    cells_ij: NDArray[np.int64]
    clusters: tuple[FrontierCluster | None, ...]
    scores: NDArray[np.float64]

    @property
    def num_valid(self) -> int:
        return int(self.mask.sum())

    def goal_ij(self, k: int) -> tuple[int, int]:
        """The long-term goal cell of channel ``k``.

        Raises:
            FrontierInputError: ``k`` is out of range or its channel is invalid (masked).
        """
        if not 0 <= k < self.mask.shape[0] or not self.mask[k]:
            raise FrontierInputError(f"k: channel {k} holds no valid frontier (mask {self.mask})")
        return int(self.cells_ij[k, 0]), int(self.cells_ij[k, 1])


def frontier_candidates(
    scored: Sequence[ScoredFrontier],
    map_shape: tuple[int, int],
    top_k: int = DEFAULT_TOP_K,
    rank_by: RankBy = DEFAULT_RANK_BY,
) -> FrontierCandidates:
    """Write the ``top_k`` best scored frontiers into one-cell channels, best first.

    Args:
        scored: reachable frontiers (from :func:`~fsenav.frontier.scoring.score_frontiers`).
        map_shape: ``(H, W)`` of the map the frontiers come from.
        top_k: channels to fill; channels beyond ``len(scored)`` are invalid and empty.
        rank_by: ``cost_utility`` (highest S first) or ``nearest`` (lowest cost first).
    """
    if top_k < 1:
        raise FrontierInputError(f"top_k: must be >= 1, got {top_k}")
    best = rank_frontiers(scored, rank_by)[:top_k]
    channels = np.zeros((top_k, *map_shape), dtype=np.float32)
    mask = np.zeros(top_k, dtype=bool)
    cells = np.full((top_k, 2), -1, dtype=np.int64)
    scores = np.full(top_k, np.nan)
    clusters: list[FrontierCluster | None] = [None] * top_k
    for k, frontier in enumerate(best):
        i, j = frontier.candidate_ij
        channels[k, i, j] = 1.0
        mask[k] = True
        cells[k] = (i, j)
        scores[k] = frontier.score
        clusters[k] = frontier.cluster
    return FrontierCandidates(channels, mask, cells, tuple(clusters), scores)


def compute_frontier_candidates(
    explored: BoolArray,
    obstacle: BoolArray,
    agent_ij: tuple[float, float],
    config: FrontierConfig | None = None,
) -> FrontierCandidates:
    """Extraction, scoring and the top-k channels in one call (what a global step needs)."""
    cfg = config if config is not None else FrontierConfig()
    clusters = extract_frontiers(explored, obstacle, cfg)
    scored = score_frontiers(clusters, explored, obstacle, agent_ij, cfg)
    shape = (explored.shape[0], explored.shape[1])
    return frontier_candidates(scored, shape, cfg.top_k, cfg.rank_by)
