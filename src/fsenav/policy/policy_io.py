"""What the global policy sees and what its actions mean (paper III.D, "State/Action Space").

One pure function of a :class:`~fsenav.policy.base.GlobalStepContext` builds the observation,
another the action mask, a third turns an action into a long-term goal, so the training env
(:mod:`fsenav.rl.global_env`) and the learned selectors used in evaluation
(:mod:`fsenav.policy.learned`) cannot drift apart.

Observation (a ``Dict``):

* ``map``: (C, P, P) float32 in {0, 1}: a crop of ``L x L`` cells of the local window centred on
  the agent's cell (zeros outside the window), max-pooled by ``pool`` to ``P = L / pool``.
  Channels: the semantic map ``K = 2 + 16`` (obstacle, explored, the 16 categories), then the
  current-location and visited channels (kept: they tell the policy where it is and has been;
  ``include_location_channels``), then, for ``fse``, the 4 frontier channels (a one-cell 1.0 at
  each top-k cost-utility candidate; max-pooling keeps it). ``C = 24`` for ``fse``, 20 for
  ``semexp`` and ``fse-no-frontier-map``. A candidate farther than ``L / 2`` cells from the agent
  along an axis is not drawn (its action stays valid).
* ``goal``: the goal category's task id (0 chair ... 5 tv).
* ``orientation``: the map-frame heading in 72 bins of 5 degrees (bin 0 = [0, 5) deg).

Actions:

* ``fse`` and ``fse-no-frontier-map``: ``Discrete(4)``, the frontier channel; the goal is that
  candidate's cell. Mask = the candidates' validity mask; when no frontier is valid only action 0
  stays valid and means "a random goal on the explored obstacle-free map" (the random-sample
  baseline, drawn from the episode's rng); when nothing is explored and free either, no goal
  is set and the agent turns in place (``NavAgent``'s behaviour without a goal).
* ``semexp``: ``Discrete(G * G)`` over a ``G x G`` grid of the ``L x L`` crop (row-major, block
  ``L / G`` cells); the goal is the block's centre cell. A block is valid when its centre cell
  lies inside the local window and is not an obstacle (unexplored centres are allowed, as in
  SemExp's goals anywhere on the map; the planner treats unknown cells as free). If no block
  qualifies, action 0 falls back as for ``fse``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final, Literal

import numpy as np
import torch
from gymnasium import spaces
from numpy.typing import NDArray

from fsenav.core.categories import GOAL_CATEGORIES, category_name, task_id
from fsenav.core.errors import FsenavError
from fsenav.mapping.semantic_map import MapperConfig
from fsenav.policy.base import GlobalStepContext, LongTermGoal, NoGoalAvailableError
from fsenav.policy.classical import RandomSampleSelector

Method = Literal["fse", "semexp", "fse-no-frontier-map"]
METHODS: Final[tuple[str, ...]] = ("fse", "semexp", "fse-no-frontier-map")
"""The learned global policies."""

PAPER_POOL: Final[int] = 2
"""The paper's max-pooling of the 480-cell crop: a 240 x 240 policy input (paper III.D)."""
PAPER_SEMEXP_GRID: Final[int] = 16
"""``G`` of SemExp's ``G x G`` goal grid over the paper's input (blocks of 30 cells, 1.5 m)."""

NUM_ORIENTATION_BINS: Final[int] = 72
"""Heading bins of the ``orientation`` observation (5 degrees each, as the reference code)."""


class PolicyIOError(FsenavError, ValueError):
    """An inconsistent :class:`PolicyIOConfig` (e.g. a pool that does not divide the window)."""


@dataclass(frozen=True)
class PolicyIOConfig:
    """Observation and action layout of one learned method."""

    method: Method = "fse"
    """``fse`` (frontier channels in, frontier out), ``semexp`` (no frontier channels, grid goal
    out), ``fse-no-frontier-map`` (no frontier channels, frontier out)."""
    local_size_cells: int = 480
    """``L``: edge of the crop, cells of the mapper (the local window's size, 24 m at 5 cm)."""
    pool: int = PAPER_POOL
    """Max-pooling factor: policy input ``P = L / pool`` (paper: 480 -> 240)."""
    num_semantic_channels: int = 18
    """``K``: obstacle, explored and the categories (the mapper's first K channels)."""
    include_location_channels: bool = True
    """Also feed the mapper's current-location and visited channels."""
    num_frontiers: int = 4
    """Frontier channels / frontier actions (paper: 4)."""
    semexp_grid: int = PAPER_SEMEXP_GRID
    """``G``: the SemExp goal grid is ``G x G`` over the crop."""

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise PolicyIOError(f"unknown method {self.method!r}; known: {', '.join(METHODS)}")
        if self.pool < 1 or self.local_size_cells % self.pool:
            raise PolicyIOError(f"pool {self.pool} must divide L = {self.local_size_cells}")
        if self.semexp_grid < 1 or self.semexp_grid > self.local_size_cells:
            raise PolicyIOError(f"semexp_grid {self.semexp_grid} outside 1..L")

    @classmethod
    def for_mapper(
        cls, method: Method, mapper: MapperConfig, pool: int, semexp_grid: int
    ) -> PolicyIOConfig:
        """The layout for a mapper's window size and channel count."""
        return cls(
            method=method,
            local_size_cells=mapper.local_size_cells,
            pool=pool,
            num_semantic_channels=mapper.num_semantic_channels,
            semexp_grid=semexp_grid,
        )

    @property
    def uses_frontier_map(self) -> bool:
        return self.method == "fse"

    @property
    def uses_frontier_actions(self) -> bool:
        return self.method != "semexp"

    @property
    def num_map_channels(self) -> int:
        """``C`` of the ``map`` observation."""
        extra = 2 if self.include_location_channels else 0
        return self.num_semantic_channels + extra + (self.num_frontiers * self.uses_frontier_map)

    @property
    def policy_size_cells(self) -> int:
        """``P``: edge of the ``map`` observation."""
        return self.local_size_cells // self.pool

    @property
    def num_actions(self) -> int:
        return self.num_frontiers if self.uses_frontier_actions else self.semexp_grid**2

    def observation_space(self) -> spaces.Dict:
        p = self.policy_size_cells
        return spaces.Dict(
            {
                "map": spaces.Box(0.0, 1.0, (self.num_map_channels, p, p), np.float32),
                "goal": spaces.Discrete(len(GOAL_CATEGORIES)),
                "orientation": spaces.Discrete(NUM_ORIENTATION_BINS),
            }
        )

    def action_space(self) -> spaces.Discrete:
        return spaces.Discrete(self.num_actions)


# --------------------------------------------------------------------------- observation


def orientation_bin(yaw_rad: float) -> int:
    """Heading bin in ``0..71``: ``floor((yaw mod 2 pi) / 5 deg)``."""
    frac = (yaw_rad % (2.0 * math.pi)) / (2.0 * math.pi)
    return int(frac * NUM_ORIENTATION_BINS) % NUM_ORIENTATION_BINS


def crop_origin_ij(context: GlobalStepContext, size_cells: int) -> tuple[int, int]:
    """Local cell of the crop's cell (0, 0): the agent's cell sits at ``(L // 2, L // 2)``."""
    ai, aj = (math.floor(v) for v in context.agent_local_ij)
    return ai - size_cells // 2, aj - size_cells // 2


def _crop(stacks: Sequence[NDArray[Any]], origin: tuple[int, int], n: int) -> NDArray[np.float32]:
    """(C, n, n) float32 window of the channels of ``stacks`` (each (C_k, H, W), joined in
    order) starting at ``origin``, zeros outside: each stack is copied once, into the window."""
    out = np.zeros((sum(len(stack) for stack in stacks), n, n), np.float32)
    h, w = stacks[0].shape[1:]
    i0, j0 = origin
    si, sj = max(i0, 0), max(j0, 0)
    ei, ej = min(i0 + n, h), min(j0 + n, w)
    if si < ei and sj < ej:
        c = 0
        for stack in stacks:
            out[c : c + len(stack), si - i0 : ei - i0, sj - j0 : ej - j0] = stack[:, si:ei, sj:ej]
            c += len(stack)
    return out


def max_pool(maps: NDArray[np.float32], pool: int) -> NDArray[np.float32]:
    """(C, H, W) -> (C, H / pool, W / pool) by the maximum over each ``pool x pool`` block."""
    if pool == 1:
        return maps
    # torch's pooling kernel is ~6x faster than numpy's strided reduction on a 20x480x480 map,
    # which made pooling 40% of a training step.
    pooled = torch.nn.functional.max_pool2d(torch.from_numpy(np.ascontiguousarray(maps)), pool)
    return pooled.numpy()


def _channel_parts(context: GlobalStepContext, config: PolicyIOConfig) -> list[NDArray[Any]]:
    """The (C_k, L, L) local-window stacks whose channels, in order, make the ``map``."""
    k = config.num_semantic_channels
    parts = [
        context.local_map[: k + 2] if config.include_location_channels else context.local_map[:k]
    ]
    if config.uses_frontier_map:
        parts.append(context.candidates.channels[: config.num_frontiers])
    return parts


def map_channels(context: GlobalStepContext, config: PolicyIOConfig) -> NDArray[np.float32]:
    """(C, L, L) local-window channels in the order of the ``map`` observation (before crop)."""
    return np.concatenate(_channel_parts(context, config), axis=0).astype(np.float32, copy=False)


def build_observation(context: GlobalStepContext, config: PolicyIOConfig) -> dict[str, Any]:
    """The policy's observation for one global step (layout: module docstring).

    Returns:
        ``{"map": (C, P, P) float32, "goal": int64 task id, "orientation": int64 bin}``.
    """
    n = config.local_size_cells
    if context.local_map.shape[1:] != (n, n):
        raise PolicyIOError(
            f"local map is {context.local_map.shape[1:]}, the policy expects ({n}, {n})"
        )
    crop = _crop(_channel_parts(context, config), crop_origin_ij(context, n), n)
    goal = task_id(category_name(context.goal_category_id))
    return {
        "map": max_pool(crop, config.pool),
        "goal": np.int64(goal),
        "orientation": np.int64(orientation_bin(context.agent_yaw_rad)),
    }


# --------------------------------------------------------------------------- actions


def _semexp_centres_local(context: GlobalStepContext, config: PolicyIOConfig) -> NDArray[np.int64]:
    """(G * G, 2) local cells of the block centres, row-major."""
    n, g = config.local_size_cells, config.semexp_grid
    centres = ((np.arange(g) + 0.5) * n / g).astype(np.int64)
    ii, jj = np.meshgrid(centres, centres, indexing="ij")
    origin = np.asarray(crop_origin_ij(context, n), np.int64)
    return np.stack([ii.ravel(), jj.ravel()], axis=1) + origin


def _semexp_valid(context: GlobalStepContext, config: PolicyIOConfig) -> NDArray[np.bool_]:
    cells = _semexp_centres_local(context, config)
    h, w = context.obstacle.shape
    inside = (cells[:, 0] >= 0) & (cells[:, 0] < h) & (cells[:, 1] >= 0) & (cells[:, 1] < w)
    valid = inside.copy()
    ci, cj = cells[inside, 0], cells[inside, 1]
    valid[inside] = ~context.obstacle[ci, cj]
    return valid


def raw_action_mask(context: GlobalStepContext, config: PolicyIOConfig) -> NDArray[np.bool_]:
    """(A,) bool: the actions that name a real goal (may be all False)."""
    if config.uses_frontier_actions:
        return np.asarray(context.candidates.mask[: config.num_frontiers], bool).copy()
    return _semexp_valid(context, config)


def action_mask(context: GlobalStepContext, config: PolicyIOConfig) -> NDArray[np.bool_]:
    """(A,) bool, True = valid, never all False: action 0 stays valid as the fallback."""
    mask = raw_action_mask(context, config)
    if not mask.any():
        mask[0] = True
    return mask


def valid_action_goals(
    context: GlobalStepContext, config: PolicyIOConfig
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """``(actions, cells)``: every action that names a real goal and its goal's global cell
    ((K,) and (K, 2)), the cells :func:`decode_action` gives them, computed in one pass."""
    actions = np.flatnonzero(raw_action_mask(context, config)).astype(np.int64)
    if config.uses_frontier_actions:
        local = [context.candidates.goal_ij(int(a)) for a in actions]
        cells = np.asarray(local, np.int64).reshape(-1, 2)
    else:
        cells = _semexp_centres_local(context, config)[actions]
    return actions, context.to_global(cells)


def decode_action(
    action: int, context: GlobalStepContext, config: PolicyIOConfig
) -> LongTermGoal | None:
    """The long-term goal (global cells) of ``action``; ``None`` when nothing can be set.

    A valid frontier action -> that candidate's cell (``kind="frontier"``); a valid SemExp action
    -> its block's centre (``kind="sample"``); an action whose goal is invalid (the all-invalid
    fallback) -> a random explored free cell, or ``None`` when there is none.
    """
    mask = raw_action_mask(context, config)
    if not 0 <= action < config.num_actions:
        raise PolicyIOError(f"action {action} outside 0..{config.num_actions - 1}")
    if mask[action] and config.uses_frontier_actions:
        cell = np.array([context.candidates.goal_ij(action)], np.int64)
        return LongTermGoal(context.to_global(cell), "frontier", frontier_index=action)
    if mask[action]:
        cell = _semexp_centres_local(context, config)[action][None, :]
        return LongTermGoal(context.to_global(cell), "sample")
    try:
        return RandomSampleSelector().select(context)
    except NoGoalAvailableError:
        return None
