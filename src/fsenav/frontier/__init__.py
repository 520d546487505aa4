"""Frontier map (paper III.C): extraction and clustering, cost-utility scoring, top-k channels."""

from fsenav.frontier.candidates import (
    FrontierCandidates,
    compute_frontier_candidates,
    frontier_candidates,
)
from fsenav.frontier.extraction import (
    DEFAULT_RANK_BY,
    DEFAULT_TOP_K,
    FrontierCluster,
    FrontierConfig,
    FrontierInputError,
    RankBy,
    extract_frontiers,
)
from fsenav.frontier.scoring import (
    NoFrontierError,
    ScoredFrontier,
    nearest_frontier,
    rank_frontiers,
    score_frontiers,
)

__all__ = [
    "DEFAULT_RANK_BY",
    "DEFAULT_TOP_K",
    "FrontierCandidates",
    "FrontierCluster",
    "FrontierConfig",
    "FrontierInputError",
    "NoFrontierError",
    "RankBy",
    "ScoredFrontier",
    "compute_frontier_candidates",
    "extract_frontiers",
    "frontier_candidates",
    "nearest_frontier",
    "rank_frontiers",
    "score_frontiers",
]
