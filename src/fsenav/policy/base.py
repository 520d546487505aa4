"""What a global goal selector sees and returns.

A selector runs once per global step (every 25 low-level steps by default, or sooner when
the last goal was reached or became unreachable). It sees the local window of the semantic
map with its frontier candidates and answers with the cells of a long-term goal. Goals are
returned in *global* map cells, so they stay valid when the local window re-centres.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from fsenav.core.grid import GridSpec
from fsenav.frontier import FrontierCandidates, ScoredFrontier


@dataclass(frozen=True, eq=False)
class GlobalStepContext:
    """Inputs of one global decision (all arrays are the local window, read-only).

    Attributes:
        local_map: (K + 2, L, L) float32 semantic map window (layout: :mod:`fsenav.mapping`).
        explored: (L, L) bool, True = observed.
        obstacle: (L, L) bool, True = obstacle.
        local_grid: metres <-> local cells.
        local_offset_ij: global cell of local cell (0, 0).
        agent_local_ij: the agent's continuous local cell coordinates.
        agent_yaw_rad: map-frame heading.
        goal_category_id: 1-based id of the target category.
        frontiers: every reachable scored frontier (unranked).
        candidates: the top-k cost-utility frontiers as channels + validity mask.
        rng: the episode's random generator (selectors draw from it only).
    """

    local_map: NDArray[np.float32]
    explored: NDArray[np.bool_]
    obstacle: NDArray[np.bool_]
    local_grid: GridSpec
    local_offset_ij: tuple[int, int]
    agent_local_ij: tuple[float, float]
    agent_yaw_rad: float
    goal_category_id: int
    frontiers: Sequence[ScoredFrontier]
    candidates: FrontierCandidates
    rng: np.random.Generator

    def to_global(self, cells_local_ij: NDArray[np.int64]) -> NDArray[np.int64]:
        """(N, 2) local cells -> (N, 2) global cells."""
        return np.asarray(cells_local_ij, np.int64) + np.asarray(self.local_offset_ij, np.int64)


@dataclass(frozen=True, eq=False)
class LongTermGoal:
    """A long-term goal: a set of global map cells and where it came from.

    Attributes:
        cells_global_ij: (N, 2) int64 global cells, N >= 1.
        kind: ``"frontier"``, ``"sample"`` or ``"object"``.
        frontier_index: the candidate channel chosen (frontier goals of learned policies).
    """

    cells_global_ij: NDArray[np.int64]
    kind: str
    frontier_index: int | None = None


class NoGoalAvailableError(LookupError):
    """The selector found nothing to head for (no frontier, nothing explored to sample)."""


class GoalSelector(Protocol):
    """Picks the long-term goal; implementations hold no state beyond the episode."""

    def reset(self) -> None:
        """Forget the previous episode."""

    def select(self, context: GlobalStepContext) -> LongTermGoal:
        """The next long-term goal.

        Raises:
            NoGoalAvailableError: nothing to head for; the agent then explores by turning.
        """
        ...
