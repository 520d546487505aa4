"""Frontier map (paper III.C): extraction and clustering, cost-utility scoring, top-k channels,
and the pipeline of one global step with its excluded goals."""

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
from fsenav.frontier.pipeline import (
    GlobalStepFrontiers,
    exclude_disk,
    exclusion_radius_cells,
    global_step_frontiers,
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
    "GlobalStepFrontiers",
    "NoFrontierError",
    "RankBy",
    "ScoredFrontier",
    "compute_frontier_candidates",
    "exclude_disk",
    "exclusion_radius_cells",
    "extract_frontiers",
    "frontier_candidates",
    "global_step_frontiers",
    "nearest_frontier",
    "rank_frontiers",
    "score_frontiers",
]
