"""From layer sizes to an SB3 policy: which actor-critic class, with which extractor.

The paper's network (:class:`~fsenav.policy.networks.MapFeaturesExtractor` under MaskablePPO's
multi-input actor-critic) or the candidate-context head
(:mod:`fsenav.policy.candidate_context`), picked by
:attr:`~fsenav.policy.networks.PolicyNetConfig.context_radii`. Training and checkpoint loading
both build their policy here, so the two can never disagree on the architecture.
"""

from __future__ import annotations

from typing import Any

import torch
from gymnasium import spaces
from sb3_contrib.common.maskable.policies import MaskableMultiInputActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from fsenav.core.errors import FsenavError
from fsenav.policy.candidate_context import CandidateContextExtractor, CandidateScoringPolicy
from fsenav.policy.networks import MapFeaturesExtractor, PolicyNetConfig


def policy_class(net: PolicyNetConfig) -> type[Any]:
    """The SB3 policy class: MaskablePPO's multi-input actor-critic, or
    :class:`~fsenav.policy.candidate_context.CandidateScoringPolicy` with the context head."""
    if net.context_radii:
        return CandidateScoringPolicy
    return MaskableMultiInputActorCriticPolicy


def policy_kwargs(net: PolicyNetConfig) -> dict[str, Any]:
    """``policy_kwargs`` for :func:`policy_class` (linear actor and critic heads)."""
    extractor: type[BaseFeaturesExtractor] = (
        CandidateContextExtractor if net.context_radii else MapFeaturesExtractor
    )
    return {
        "features_extractor_class": extractor,
        "features_extractor_kwargs": {"net": net},
        "net_arch": {"pi": [], "vf": []},
        "activation_fn": nn.ReLU,
        "normalize_images": False,
        "optimizer_kwargs": {"eps": 1e-5},
    }


def build_policy(
    observation_space: spaces.Dict,
    action_space: spaces.Discrete,
    net: PolicyNetConfig,
    device: str = "cpu",
) -> Any:
    """A bare MaskablePPO actor-critic policy (for inference and benchmarks), in eval mode.

    Raises:
        FsenavError: the candidate-context head on an action space that is not its candidates.
    """
    if net.context_radii and int(action_space.n) != net.num_candidates:
        raise FsenavError(
            f"the candidate-context head scores {net.num_candidates} frontiers; the action space "
            f"has {action_space.n} actions (use it with --method fse)"
        )
    policy = policy_class(net)(observation_space, action_space, lambda _: 0.0, **policy_kwargs(net))
    return policy.to(torch.device(device)).eval()
