"""The map-based baselines of the paper's Table I and Table II (no learning).

* :class:`NearestFrontierSelector` (``frontier``): classical frontier exploration after
  Yamauchi (1997): the reachable frontier with the lowest geodesic cost.
* :class:`RandomSampleSelector` (``random-sample``): a uniform goal on the local map at every
  global step ("random sample on map": anywhere off known obstacles, unexplored space included,
  which is what lets it "explore roughly and quickly", paper V.B); restricted to the explored
  free map it is also the agent's fallback once no frontier is left.
* :class:`BestCostUtilitySelector` (``fse-no-policy``): FSE's frontier map without a learned
  policy, the frontier of highest cost-utility ``S = U - lambda * C``.

Once the target is on the map the agent heads for it itself (paper III.D), whatever the
selector; these classes only choose where to explore.
"""

from __future__ import annotations

from typing import Literal

import cv2
import numpy as np

from fsenav.frontier import nearest_frontier
from fsenav.policy.base import GlobalStepContext, LongTermGoal, NoGoalAvailableError


class NearestFrontierSelector:
    """The closest frontier by geodesic cost (Yamauchi's frontier-based exploration)."""

    def reset(self) -> None:
        return None

    def select(self, context: GlobalStepContext) -> LongTermGoal:
        if not context.frontiers:
            raise NoGoalAvailableError("no reachable frontier")
        best = nearest_frontier(context.frontiers)
        cell = np.array([best.candidate_ij], np.int64)
        return LongTermGoal(context.to_global(cell), "frontier")


class BestCostUtilitySelector:
    """The frontier with the highest cost-utility score (channel 0 of the candidates)."""

    def reset(self) -> None:
        return None

    def select(self, context: GlobalStepContext) -> LongTermGoal:
        cands = context.candidates
        if cands.num_valid == 0:
            raise NoGoalAvailableError("no reachable frontier")
        cell = np.array([cands.goal_ij(0)], np.int64)
        return LongTermGoal(context.to_global(cell), "frontier", frontier_index=0)


class RandomSampleSelector:
    """A cell drawn uniformly from the local map, off obstacles.

    Cells within ``clearance_cells`` of a known obstacle are excluded so the goal is one the
    agent can stand on. ``region="explored"`` (the default) draws only explored cells, which
    never leads the agent into new space: a safe fallback; ``region="map"`` draws from the
    whole local window (the ``random-sample`` baseline), where unknown cells count as free,
    as they do for the planner.
    """

    def __init__(
        self, clearance_cells: int = 4, region: Literal["explored", "map"] = "explored"
    ) -> None:
        if region not in ("explored", "map"):
            raise ValueError(f"region must be 'explored' or 'map', got {region!r}")
        self._kernel = np.ones((2 * clearance_cells + 1, 2 * clearance_cells + 1), np.uint8)
        self.region = region

    def reset(self) -> None:
        return None

    def select(self, context: GlobalStepContext) -> LongTermGoal:
        blocked = cv2.dilate(context.obstacle.astype(np.uint8), self._kernel).astype(bool)
        free = np.argwhere(~blocked & (context.explored if self.region == "explored" else True))
        if len(free) == 0:
            raise NoGoalAvailableError(f"no {self.region} cell free to sample a goal from")
        cell = free[context.rng.integers(len(free))][None, :]
        return LongTermGoal(context.to_global(cell), "sample")
