"""A frontier-scoring head: each candidate judged by what the map shows around it.

Not in the paper. The paper's network sees the 4 candidates only as one-cell dots in the last 4
map channels; its convolutions must learn to relate a dot to the furniture metres away, and from
a few thousand oracle decisions they do not (zoned world, RESULTS.md: held-out regret 2.43 m
against the top-1 rule's 2.64 m, while a linear model on hand-made per-candidate features reached
1.95 m). This head keeps the paper's trunk (:class:`~fsenav.policy.networks.MapFeaturesExtractor`)
and adds, for each candidate ``k``:

* its **context**: for every non-frontier map channel (obstacle, explored, the 16 categories,
  current location, visited) and every box half-width ``r`` of
  :attr:`~fsenav.policy.networks.PolicyNetConfig.context_radii` (policy-input cells), the count of
  set cells in the ``(2r + 1)^2`` box centred on the candidate, as
  ``log1p(count) / log1p((2r + 1)^2)`` in [0, 1] (integral images: O(1) per box), the same at
  the agent (the crop's centre), and the candidate's offset from the agent, its rank and whether
  it is drawn at all (a candidate outside the crop has no dot; its context is zero);
* a **score**: a small MLP over that context, its product with the goal's one-hot (so each goal
  can weigh the same context differently, as the linear probe's goal-specific weights did), the
  trunk's features and the goal embedding. The same MLP scores every candidate; its channel
  index (the cost-utility rank) is one input among the others, not a separate output unit.

The extractor returns ``[trunk features | 4 scores]``; :class:`CandidateScoringPolicy` makes the
scores the actor's logits (its ``action_net`` takes the last 4 columns) and leaves the critic a
linear head over all of it, so MaskablePPO, masking and checkpoints work unchanged.
"""

from __future__ import annotations

import math
from typing import Any

import torch
from gymnasium import spaces
from sb3_contrib.common.maskable.policies import MaskableMultiInputActorCriticPolicy
from torch import nn
from torch.nn import functional

from fsenav.core.errors import FsenavError
from fsenav.policy.networks import MapFeaturesExtractor, PolicyNetConfig

GEOMETRY_FEATURES = 3
"""Per candidate: row and column offset from the agent (fractions of half the crop), drawn."""


def box_context(maps: torch.Tensor, centres: torch.Tensor, radii: tuple[int, ...]) -> torch.Tensor:
    """Normalised counts of set cells in boxes around points.

    Args:
        maps: (B, C, P, P) values in [0, 1].
        centres: (B, N, 2) long (row, column) cells inside the crop.
        radii: box half-widths in cells.

    Returns:
        (B, N, C * len(radii)): ``log1p(sum over the box) / log1p((2r + 1)^2)``, the box
        clipped to the crop (cells outside count as empty); radius-major per channel.
    """
    b, c, p, _ = maps.shape
    n = centres.shape[1]
    integral = functional.pad(maps.cumsum(2).cumsum(3), (1, 0, 1, 0)).flatten(2)  # (B, C, (P+1)^2)

    def at(rows: torch.Tensor, cols: torch.Tensor) -> torch.Tensor:
        index = (rows * (p + 1) + cols)[:, None, :].expand(b, c, n)
        return integral.gather(2, index)

    out = []
    for r in radii:
        lo, hi = (centres - r).clamp(0, p), (centres + r + 1).clamp(0, p)
        total = at(hi[..., 0], hi[..., 1]) - at(lo[..., 0], hi[..., 1])
        total = total - at(hi[..., 0], lo[..., 1]) + at(lo[..., 0], lo[..., 1])
        out.append(torch.log1p(total.clamp(min=0.0)) / math.log1p((2 * r + 1) ** 2))
    return torch.stack(out, dim=-1).permute(0, 2, 1, 3).reshape(b, n, c * len(radii))


def candidate_cells(frontier_maps: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Where each frontier channel's dot is.

    Args:
        frontier_maps: (B, A, P, P), one set cell per drawn candidate.

    Returns:
        (B, A, 2) long (row, column) of each channel's maximum, and (B, A) bool "drawn" (the
        channel has a set cell; an undrawn candidate's cell is (0, 0)).
    """
    p = frontier_maps.shape[-1]
    peak, flat = frontier_maps.flatten(2).max(dim=2)
    cells = torch.stack([flat // p, flat % p], dim=-1)
    return cells, peak > 0.5


class CandidateContextExtractor(MapFeaturesExtractor):
    """The paper's trunk plus a score for each frontier candidate from its context.

    Args:
        observation_space: an ``fse`` observation space (the last ``num_candidates`` map
            channels are the frontier channels).
        net: layer sizes; ``net.context_radii`` and ``net.context_hidden`` shape the head.

    Forward: as :class:`MapFeaturesExtractor` -> (B, ``net.features_dim``): the trunk's
    ``net.shared_dims[-1]`` features, then one score per candidate.
    """

    def __init__(self, observation_space: spaces.Dict, net: PolicyNetConfig) -> None:
        super().__init__(observation_space, net)
        map_space, goal_space = observation_space["map"], observation_space["goal"]
        assert isinstance(map_space, spaces.Box) and map_space.shape is not None
        assert isinstance(goal_space, spaces.Discrete)
        if not net.context_radii or not net.shared_dims:
            raise FsenavError("CandidateContextExtractor needs context_radii and shared_dims")
        self.num_candidates = net.num_candidates
        self.context_channels = map_space.shape[0] - net.num_candidates
        self.size = map_space.shape[1]
        self.radii = tuple(net.context_radii)
        self.num_goals = int(goal_space.n)
        box = self.context_channels * len(self.radii)
        per_candidate = box + GEOMETRY_FEATURES + net.num_candidates
        width = per_candidate * (1 + self.num_goals) + box + net.shared_dims[-1] + net.embed_dim
        layers: list[nn.Module] = []
        for dim in net.context_hidden:
            layers += [nn.Linear(width, dim), nn.ReLU()]
            width = dim
        layers.append(nn.Linear(width, 1))
        self.scorer = nn.Sequential(*layers)

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        trunk = super().forward(observations)
        maps = observations["map"]
        b, a, p = maps.shape[0], self.num_candidates, self.size
        context_maps, frontier_maps = maps[:, : self.context_channels], maps[:, -a:]
        cells, drawn = candidate_cells(frontier_maps)
        centre = torch.full((b, 1, 2), p // 2, dtype=cells.dtype, device=cells.device)
        boxes = box_context(context_maps, torch.cat([cells, centre], dim=1), self.radii)
        agent_box = boxes[:, -1]
        offset = (cells - p // 2).float() / (p / 2) * drawn[..., None]
        rank = torch.eye(a, device=maps.device).expand(b, a, a)
        drawn_f = drawn[..., None].float()
        own = torch.cat([boxes[:, :a] * drawn_f, offset, drawn_f, rank], dim=2)
        goal = observations["goal"].reshape(b, -1).argmax(dim=1)
        goal_hot = functional.one_hot(goal, self.num_goals).float()
        by_goal = (own[..., None] * goal_hot[:, None, None, :]).flatten(2)
        shared = torch.cat([agent_box, trunk, self.goal_embedding(goal)], dim=1)
        inputs = torch.cat([own, by_goal, shared[:, None, :].expand(b, a, -1)], dim=2)
        scores = self.scorer(inputs).squeeze(-1)
        return torch.cat([trunk, scores], dim=1)


class _LastColumns(nn.Module):
    """The last ``n`` features: the candidates' scores, used as the actor's logits."""

    def __init__(self, n: int) -> None:
        super().__init__()
        self.n = n

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        return latent[:, -self.n :]


class CandidateScoringPolicy(MaskableMultiInputActorCriticPolicy):
    """MaskablePPO's multi-input policy whose logits are :class:`CandidateContextExtractor`'s
    per-candidate scores (the critic stays a linear head on all features)."""

    def _build(self, lr_schedule: Any) -> None:
        super()._build(lr_schedule)
        assert isinstance(self.action_space, spaces.Discrete)
        self.action_net = _LastColumns(int(self.action_space.n))
        # the optimizer built by super() still holds the replaced linear head's weights
        self.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )
