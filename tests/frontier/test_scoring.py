"""Cost-utility scoring, reachability, the top-k channels and their validity mask."""

import math

import numpy as np
import pytest

from fsenav.bench.frontier_bench import benchmark_maps
from fsenav.frontier.candidates import (
    compute_frontier_candidates,
    frontier_candidates,
)
from fsenav.frontier.extraction import (
    FrontierCluster,
    FrontierConfig,
    FrontierInputError,
    extract_frontiers,
)
from fsenav.frontier.scoring import (
    NoFrontierError,
    geodesic_cost_field,
    nearest_frontier,
    rank_frontiers,
    score_frontiers,
    traversable_map,
)

AGENT = (50, 10)


def _cluster(i: int, j: int) -> FrontierCluster:
    return FrontierCluster(np.array([[i, j]], dtype=np.int64), (i, j), (float(i), float(j)))


def _near_poor_far_rich() -> tuple[np.ndarray, np.ndarray, list[FrontierCluster]]:
    """Open 100x100 map: candidate A 1 m from the agent sees a little unknown, B 4 m away a lot."""
    explored = np.ones((100, 100), bool)
    explored[48:53, 30:33] = False  # 15 unknown cells at A
    explored[40:61, 80:100] = False  # a large unknown block at B
    return explored, np.zeros_like(explored), [_cluster(50, 30), _cluster(50, 90)]


def _config(**kwargs: object) -> FrontierConfig:
    base: dict[str, object] = {"utility_radius_m": 0.5, "fmm_downsample": 1}
    base.update(kwargs)
    return FrontierConfig(**base)  # type: ignore[arg-type]


def test_scores_follow_the_formula() -> None:
    """S = U - lambda * cost_m / cost_scale_m, U the unknown fraction of the 10-cell disk (only
    cells on the map count), the cost the geodesic metres to within the agent radius (4 cells)."""
    explored, obstacle, clusters = _near_poor_far_rich()
    cfg = _config(lambda_cu=0.5, cost_scale_m=12.0)
    scored = {s.candidate_ij: s for s in score_frontiers(clusters, explored, obstacle, AGENT, cfg)}
    a, b = scored[(50, 30)], scored[(50, 90)]
    disk_cells = 317  # cells with centres within 10 cells of the centre
    assert a.utility == pytest.approx(15 / disk_cells)
    assert b.utility == 1.0  # its disk, cut by the map edge, is all unknown
    assert a.cost_m == pytest.approx((20 - 4) * 0.05, abs=0.06)
    assert b.cost_m == pytest.approx((80 - 4) * 0.05, abs=0.1)
    for s in (a, b):
        assert s.score == pytest.approx(s.utility - 0.5 * s.cost_m / 12.0)


def test_ranking_follows_lambda() -> None:
    """lambda = 0 ranks by utility (far rich B first); a large lambda ranks nearest first (A)."""
    explored, obstacle, clusters = _near_poor_far_rich()
    by_utility = score_frontiers(clusters, explored, obstacle, AGENT, _config(lambda_cu=0.0))
    by_cost = score_frontiers(clusters, explored, obstacle, AGENT, _config(lambda_cu=100.0))
    assert [s.candidate_ij for s in by_utility] == [(50, 90), (50, 30)]
    assert [s.candidate_ij for s in by_cost] == [(50, 30), (50, 90)]
    assert nearest_frontier(by_utility).candidate_ij == (50, 30)
    assert [s.candidate_ij for s in rank_frontiers(by_utility, "nearest")] == [(50, 30), (50, 90)]


def test_unreachable_frontiers_are_dropped() -> None:
    """A candidate inside a closed box of walls is dropped; the reachable one stays."""
    explored, obstacle, clusters = _near_poor_far_rich()
    obstacle[35:66, 70] = obstacle[35:66, 99] = True
    obstacle[35, 70:100] = obstacle[65, 70:100] = True
    for ds in (1, 2, 3):
        scored = score_frontiers(clusters, explored, obstacle, AGENT, _config(fmm_downsample=ds))
        assert [s.candidate_ij for s in scored] == [(50, 30)]


@pytest.mark.parametrize("downsample", [1, 2, 3])
def test_diagonal_wall_blocks_at_every_resolution(downsample: int) -> None:
    """A 1-cell diagonal wall across the map separates its two sides at any cost resolution."""
    obstacle = np.eye(60, dtype=bool)[::-1].copy()  # anti-diagonal from bottom-left to top-right
    traversable = traversable_map(obstacle, (5, 5), FrontierConfig())
    field = geodesic_cost_field(traversable, (5, 5), _config(fmm_downsample=downsample))
    assert math.isfinite(field.cost_near_m(20, 20, 0))
    assert math.isinf(field.cost_near_m(50, 50, 0))


def test_half_resolution_cost_matches_full_resolution() -> None:
    """Around a wall with a door, the half-resolution cost is within 2 cells of the exact one."""
    obstacle = np.zeros((120, 120), bool)
    obstacle[:, 60] = True
    obstacle[90:100, 60] = False  # door
    costs = []
    for ds in (1, 2):
        cfg = _config(fmm_downsample=ds)
        field = geodesic_cost_field(traversable_map(obstacle, (20, 20), cfg), (20, 20), cfg)
        costs.append(field.cost_near_m(20, 100, 0))
    assert costs[0] > (70 + 40) * 0.05  # the detour through the door
    assert costs[1] == pytest.approx(costs[0], abs=2 * 0.05)


def test_agent_next_to_a_wall_still_reaches_frontiers() -> None:
    """An agent closer to a wall than its radius is not walled in by the dilation."""
    explored, obstacle, clusters = _near_poor_far_rich()
    obstacle[52, :] = True  # 2 cells beside the agent's row
    scored = score_frontiers(clusters, explored, obstacle, AGENT, _config())
    assert len(scored) == 2


def test_validity_mask_matches_valid_clusters_and_extra_channels_are_empty() -> None:
    """Two reachable frontiers fill channels 0 and 1 (one cell each, best first); channels 2-3
    are all zero, masked out, with cells -1 and no goal."""
    explored, obstacle, clusters = _near_poor_far_rich()
    scored = score_frontiers(clusters, explored, obstacle, AGENT, _config(lambda_cu=0.0))
    cands = frontier_candidates(scored, (100, 100))
    assert cands.mask.tolist() == [True, True, False, False]
    assert cands.num_valid == 2
    assert cands.channels.shape == (4, 100, 100) and cands.channels.dtype == np.float32
    assert cands.channels.reshape(4, -1).sum(axis=1).tolist() == [1.0, 1.0, 0.0, 0.0]
    assert cands.channels[0, 50, 90] == 1.0 and cands.channels[1, 50, 30] == 1.0
    assert cands.cells_ij.tolist() == [[50, 90], [50, 30], [-1, -1], [-1, -1]]
    assert cands.goal_ij(0) == (50, 90)
    assert cands.clusters[2] is None and math.isnan(cands.scores[3])
    with pytest.raises(FrontierInputError):
        cands.goal_ij(2)
    nearest = frontier_candidates(scored, (100, 100), top_k=1, rank_by="nearest")
    assert nearest.cells_ij.tolist() == [[50, 30]]


def test_no_frontier_gives_an_all_invalid_mask() -> None:
    """A closed explored room yields no candidates: mask all False, channels empty."""
    explored = np.zeros((40, 40), bool)
    explored[5:35, 5:35] = True
    obstacle = np.zeros_like(explored)
    obstacle[5, 5:35] = obstacle[34, 5:35] = obstacle[5:35, 5] = obstacle[5:35, 34] = True
    cands = compute_frontier_candidates(explored, obstacle, (20, 20))
    assert not cands.mask.any() and not cands.channels.any()
    with pytest.raises(NoFrontierError):
        nearest_frontier([])


def test_pipeline_on_a_corridor_ranks_the_nearer_end_first_under_large_lambda() -> None:
    """In a corridor open at both ends, with lambda large, the end nearer the agent comes first."""
    explored = np.zeros((40, 120), bool)
    explored[10:22, 5:115] = True
    obstacle = np.zeros_like(explored)
    obstacle[10, 5:115] = obstacle[21, 5:115] = True
    cfg = FrontierConfig(lambda_cu=100.0)
    clusters = extract_frontiers(explored, obstacle, cfg)
    cands = compute_frontier_candidates(explored, obstacle, (15.5, 30.5), cfg)
    assert len(clusters) == 2 and cands.mask.tolist() == [True, True, False, False]
    assert cands.cells_ij[0, 1] == 5 and cands.cells_ij[1, 1] == 114


def test_bad_agent_position_is_rejected() -> None:
    """An agent outside the map or a NaN position raises naming agent_ij."""
    explored, obstacle, clusters = _near_poor_far_rich()
    for agent in [(100, 5), (math.nan, 3.0), "here"]:
        with pytest.raises(FrontierInputError, match="agent_ij"):
            score_frontiers(clusters, explored, obstacle, agent, _config())  # type: ignore[arg-type]


def test_narrow_band_march_gives_the_full_march_costs() -> None:
    """Marching only as far as the targets need gives exactly the costs of a full march."""
    explored, obstacle, agent = benchmark_maps(160, seed=3)
    cfg = FrontierConfig()
    targets = [c.candidate_ij for c in extract_frontiers(explored, obstacle, cfg)]
    traversable = traversable_map(obstacle, agent, cfg)
    full = geodesic_cost_field(traversable, agent, cfg)
    narrow = geodesic_cost_field(traversable, agent, cfg, targets, reach_cells=4)
    assert len(targets) >= 3
    for i, j in targets:
        assert narrow.cost_near_m(i, j, 4) == full.cost_near_m(i, j, 4)
