"""``--method`` names -> agents: the one explicit table of what ``fsenav eval`` can run."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Protocol

import numpy as np

from fsenav.agent import AgentConfig, NavAgent, RandomWalkAgent
from fsenav.core.errors import FsenavError
from fsenav.policy.base import GoalSelector
from fsenav.policy.classical import (
    BestCostUtilitySelector,
    NearestFrontierSelector,
    RandomSampleSelector,
)


class Agent(Protocol):
    """habitat.Agent's interface (plus an optional per-episode seed)."""

    def reset(self, seed: int | None = None) -> None: ...

    def act(self, observations: Mapping[str, np.ndarray]) -> int: ...


class UnknownMethodError(FsenavError):
    """A ``--method`` name that is not in :data:`SELECTORS` nor ``random-walk``."""


SELECTORS: dict[str, Callable[[], GoalSelector]] = {
    "frontier": NearestFrontierSelector,
    "random-sample": RandomSampleSelector,
    "fse-no-policy": BestCostUtilitySelector,
}
"""Map-based methods: the goal selector each one plugs into :class:`NavAgent`."""

METHODS: tuple[str, ...] = ("random-walk", *SELECTORS)
"""Every method ``fsenav eval --method`` accepts."""


def make_agent(method: str, segmenter_spec: str = "gt", config: AgentConfig | None = None) -> Agent:
    """Build the agent of ``method`` with the segmenter named by ``segmenter_spec``.

    Raises:
        UnknownMethodError: the method is not known (the message lists the known ones).
    """
    cfg = config if config is not None else AgentConfig()
    if method == "random-walk":
        return RandomWalkAgent(cfg.seed)
    if method not in SELECTORS:
        raise UnknownMethodError(f"unknown method {method!r}; known: {', '.join(METHODS)}")
    from fsenav.perception.segmenter import load_segmenter

    return NavAgent(SELECTORS[method](), load_segmenter(segmenter_spec), cfg)


def needs_semantic_sensor(segmenter_spec: str) -> bool:
    """Whether the env must render ground-truth semantics for this segmenter."""
    return segmenter_spec == "gt"
