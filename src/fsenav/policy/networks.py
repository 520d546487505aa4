"""The global policy's network (paper III.D): conv features of the map + goal + orientation.

:class:`MapFeaturesExtractor` is an SB3 ``BaseFeaturesExtractor``: a 5-layer fully
convolutional net over the ``map`` observation (3x3 convolutions with ReLU, max-pooling by 2
before the first four), flattened into a fully connected layer to 2048-d features (paper), joined
with 8-d embeddings of the goal category and of the 72 heading bins (as the reference code
does), then the two fully connected layers the paper's PPO model shares between its actor and
critic. SB3's policy then adds the two branches: a linear actor head (masked categorical) and a
linear value head (``net_arch = dict(pi=[], vf=[])``).

Presets (:meth:`PolicyNetConfig.preset`): ``paper`` (~16 M parameters at 24x240x240: the
2048-d layer holds most of them), ``cpu`` (a narrower net for 120x120 inputs, ~0.4 M), and
``debug`` (tests). Any preset can add the candidate-context head
(:meth:`PolicyNetConfig.with_candidate_context`, :mod:`fsenav.policy.candidate_context`; not in the
paper), which scores each frontier from the map around it. :mod:`fsenav.policy.architecture` turns a
config into an SB3 policy.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from fsenav.core.errors import FsenavError

NetPreset = Literal["paper", "cpu", "debug"]
CONTEXT_RADII_M: tuple[float, ...] = (0.4, 1.0, 2.4, 5.0)
"""Box half-widths (m) of the candidate-context head: the candidate's own cell, a piece of
furniture beside it, the room around it, the rooms beyond."""


@dataclass(frozen=True)
class PolicyNetConfig:
    """Layer sizes of the policy network."""

    name: str = "cpu"
    """The preset's name (stored with checkpoints)."""
    conv_channels: tuple[int, ...] = (16, 32, 64, 32, 16)
    """Output channels of the 5 convolutions."""
    pool_before: tuple[bool, ...] = (True, True, True, True, False)
    """Max-pool by 2 before each convolution."""
    feature_dim: int = 256
    """Width of the fully connected layer after the convolutions (paper: 2048)."""
    embed_dim: int = 8
    """Width of the goal-category and orientation embeddings."""
    shared_dims: tuple[int, ...] = (128, 64)
    """The two shared fully connected layers before the actor and critic heads."""
    context_radii: tuple[int, ...] = ()
    """Box half-widths (policy-input cells) of the candidate-context head
    (:mod:`fsenav.policy.candidate_context`, not in the paper); empty: the paper's linear actor."""
    context_hidden: tuple[int, ...] = (128, 64)
    """Hidden layers of the candidate-context head's scoring MLP."""
    num_candidates: int = 4
    """Frontier candidates the candidate-context head scores (the env's frontier actions)."""

    def __post_init__(self) -> None:
        if len(self.conv_channels) != len(self.pool_before):
            raise FsenavError("PolicyNetConfig: conv_channels and pool_before differ in length")

    @classmethod
    def preset(cls, name: NetPreset) -> PolicyNetConfig:
        """``paper``, ``cpu`` or ``debug``."""
        if name == "paper":
            return cls("paper", (32, 64, 128, 64, 32), feature_dim=2048, shared_dims=(512, 256))
        if name == "cpu":
            return cls()
        if name == "debug":
            return cls("debug", (4, 8, 8, 8, 4), feature_dim=32, shared_dims=(32, 16))
        raise FsenavError(f"unknown network preset {name!r}; known: paper, cpu, debug")

    def with_candidate_context(self, input_cell_m: float = 0.2) -> PolicyNetConfig:
        """This net with the candidate-context head, its boxes :data:`CONTEXT_RADII_M` wide
        around each candidate for policy-input cells of ``input_cell_m`` (the mapper's cell
        times the env's pool: 0.2 m for ``cpu``, 0.1 m for ``paper``)."""
        if input_cell_m <= 0:
            raise FsenavError(f"input_cell_m must be > 0, got {input_cell_m}")
        radii = tuple(max(1, round(r / input_cell_m)) for r in CONTEXT_RADII_M)
        return self.with_context_radii(radii)

    def with_context_radii(self, radii: tuple[int, ...]) -> PolicyNetConfig:
        """This net with the candidate-context head and box half-widths ``radii`` (cells)."""
        return replace(self, context_radii=tuple(radii))

    @property
    def features_dim(self) -> int:
        """Width of the extractor's output (the last shared layer, then the candidates' scores
        when the candidate-context head is on)."""
        trunk = self.shared_dims[-1] if self.shared_dims else self.feature_dim + 2 * self.embed_dim
        return trunk + (self.num_candidates if self.context_radii else 0)


def _conv_stack(in_channels: int, config: PolicyNetConfig) -> nn.Sequential:
    layers: list[nn.Module] = []
    c = in_channels
    for out, pool in zip(config.conv_channels, config.pool_before, strict=True):
        if pool:
            layers.append(nn.MaxPool2d(2))
        layers += [nn.Conv2d(c, out, 3, padding=1), nn.ReLU()]
        c = out
    layers.append(nn.Flatten())
    return nn.Sequential(*layers)


class MapFeaturesExtractor(BaseFeaturesExtractor):
    """Features of ``{"map", "goal", "orientation"}`` for SB3's actor-critic policy.

    Args:
        observation_space: the env's ``Dict`` space (``map`` (C, P, P), ``goal`` Discrete(6),
            ``orientation`` Discrete(72)).
        net: the layer sizes.

    Forward: ``map`` (B, C, P, P) float, ``goal`` (B, 6) and ``orientation`` (B, 72) one-hot
    (SB3's preprocessing of Discrete spaces; (B, 1, n) is flattened too)
    -> (B, ``net.features_dim``).
    """

    def __init__(self, observation_space: spaces.Dict, net: PolicyNetConfig) -> None:
        super().__init__(observation_space, features_dim=net.features_dim)
        if net.context_radii and type(self) is MapFeaturesExtractor:
            raise FsenavError("a net with context_radii needs CandidateContextExtractor")
        map_space = observation_space["map"]
        goal_space, orient_space = observation_space["goal"], observation_space["orientation"]
        assert isinstance(map_space, spaces.Box) and map_space.shape is not None
        assert isinstance(goal_space, spaces.Discrete)
        assert isinstance(orient_space, spaces.Discrete)
        self.conv = _conv_stack(map_space.shape[0], net)
        with torch.no_grad():
            flat = self.conv(torch.zeros(1, *map_space.shape)).shape[1]
        self.fc = nn.Sequential(nn.Linear(flat, net.feature_dim), nn.ReLU())
        self.goal_embedding = nn.Embedding(int(goal_space.n), net.embed_dim)
        self.orientation_embedding = nn.Embedding(int(orient_space.n), net.embed_dim)
        shared: list[nn.Module] = []
        width = net.feature_dim + 2 * net.embed_dim
        for dim in net.shared_dims:
            shared += [nn.Linear(width, dim), nn.ReLU()]
            width = dim
        self.shared = nn.Sequential(*shared)

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        maps = self.fc(self.conv(observations["map"]))
        batch = maps.shape[0]
        goal = self.goal_embedding(observations["goal"].reshape(batch, -1).argmax(dim=1))
        orient_hot = observations["orientation"].reshape(batch, -1)
        orient = self.orientation_embedding(orient_hot.argmax(dim=1))
        out: torch.Tensor = self.shared(torch.cat([maps, goal, orient], dim=1))
        return out


def count_parameters(module: nn.Module) -> int:
    """Trainable parameters of ``module``."""
    return sum(p.numel() for p in module.parameters() if p.requires_grad)
