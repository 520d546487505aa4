"""The classical goal selectors on a tiny hand-made map."""

from __future__ import annotations

import numpy as np
import pytest

from fsenav.core.grid import GridSpec
from fsenav.frontier import FrontierConfig, extract_frontiers, frontier_candidates, score_frontiers
from fsenav.policy.base import GlobalStepContext, NoGoalAvailableError
from fsenav.policy.classical import (
    BestCostUtilitySelector,
    NearestFrontierSelector,
    RandomSampleSelector,
)

N = 60


def _context(
    explored: np.ndarray, obstacle: np.ndarray, agent_ij=(30.0, 30.0)
) -> GlobalStepContext:
    cfg = FrontierConfig()
    scored = score_frontiers(
        extract_frontiers(explored, obstacle, cfg), explored, obstacle, agent_ij, cfg
    )
    cands = frontier_candidates(scored, explored.shape, 4)
    return GlobalStepContext(
        local_map=np.zeros((20, N, N), np.float32),
        explored=explored,
        obstacle=obstacle,
        local_grid=GridSpec(N, 0.05),
        local_offset_ij=(100, 200),
        agent_local_ij=agent_ij,
        agent_yaw_rad=0.0,
        goal_category_id=1,
        frontiers=scored,
        candidates=cands,
        rng=np.random.default_rng(0),
    )


def _corridor() -> tuple[np.ndarray, np.ndarray]:
    """A horizontal corridor (rows 25..35) explored from column 10 to 55: open at both ends,
    the agent at column 30 is nearer the left end."""
    explored = np.zeros((N, N), bool)
    explored[25:36, 10:56] = True
    obstacle = np.zeros((N, N), bool)
    obstacle[24, 10:56] = obstacle[36, 10:56] = True
    explored[24, 10:56] = explored[36, 10:56] = True
    return explored, obstacle


def test_nearest_frontier_picks_the_closer_end_in_global_cells() -> None:
    """Two frontiers, at columns ~10 and ~55: the nearest selector picks the left one, returned
    in global cells (local + offset)."""
    ctx = _context(*_corridor(), agent_ij=(30.0, 25.0))
    goal = NearestFrontierSelector().select(ctx)
    assert goal.kind == "frontier"
    i, j = goal.cells_global_ij[0] - np.array([100, 200])
    assert j < 20 and 25 <= i <= 35


def test_best_cost_utility_is_channel_zero() -> None:
    """fse-no-policy returns the cell of the top-ranked candidate channel."""
    ctx = _context(*_corridor())
    goal = BestCostUtilitySelector().select(ctx)
    assert tuple(goal.cells_global_ij[0] - [100, 200]) == ctx.candidates.goal_ij(0)
    assert goal.frontier_index == 0


def test_random_sample_stays_on_explored_free_cells() -> None:
    """Sampled goals lie on explored cells away from obstacles."""
    explored, obstacle = _corridor()
    ctx = _context(explored, obstacle)
    for _ in range(20):
        i, j = RandomSampleSelector(clearance_cells=2).select(ctx).cells_global_ij[0] - [100, 200]
        assert explored[i, j] and not obstacle[max(i - 2, 0) : i + 3, max(j - 2, 0) : j + 3].any()


def test_random_sample_on_the_map_reaches_unexplored_cells_but_not_obstacles() -> None:
    """``region="map"`` (the baseline) also draws unexplored cells, never near obstacles; an
    unknown region name is refused."""
    explored, obstacle = _corridor()
    ctx = _context(explored, obstacle)
    selector = RandomSampleSelector(clearance_cells=2, region="map")
    cells = [selector.select(ctx).cells_global_ij[0] - [100, 200] for _ in range(50)]
    assert any(not explored[i, j] for i, j in cells)
    for i, j in cells:
        assert not obstacle[max(i - 2, 0) : i + 3, max(j - 2, 0) : j + 3].any()
    with pytest.raises(ValueError, match="region"):
        RandomSampleSelector(region="anywhere")


def test_no_frontier_raises_no_goal() -> None:
    """With nothing explored there is no frontier and nothing to sample: a typed error."""
    ctx = _context(np.zeros((N, N), bool), np.zeros((N, N), bool))
    for selector in (NearestFrontierSelector(), BestCostUtilitySelector(), RandomSampleSelector()):
        with pytest.raises(NoGoalAvailableError):
            selector.select(ctx)
