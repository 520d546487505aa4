"""``--method`` names -> agents: the one explicit table of what ``fsenav eval`` can run."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from functools import partial
from pathlib import Path
from typing import Protocol

import numpy as np

from fsenav.agent import AgentConfig, NavAgent, RandomWalkAgent
from fsenav.core.errors import FsenavError
from fsenav.perception.segmenter import load_segmenter
from fsenav.policy.base import GoalSelector
from fsenav.policy.checkpoint import PolicyCheckpointError
from fsenav.policy.classical import (
    BestCostUtilitySelector,
    NearestFrontierSelector,
    RandomSampleSelector,
)
from fsenav.policy.learned import LearnedFrontierSelector, LearnedSemExpSelector
from fsenav.sim.houses import DEFAULT_WORLD


class Agent(Protocol):
    """habitat.Agent's interface (plus an optional per-episode seed)."""

    def reset(self, seed: int | None = None) -> None: ...

    def act(self, observations: Mapping[str, np.ndarray]) -> int: ...


class UnknownMethodError(FsenavError):
    """A ``--method`` name that is not in :data:`SELECTORS` nor ``random-walk``."""


SELECTORS: dict[str, Callable[[], GoalSelector]] = {
    "frontier": NearestFrontierSelector,
    "random-sample": partial(RandomSampleSelector, region="map"),
    "fse-no-policy": BestCostUtilitySelector,
}
"""Map-based methods: the goal selector each one plugs into :class:`NavAgent`."""

WEIGHTS_DIR = Path(__file__).resolve().parent.parent / "policy" / "weights"
"""Where the committed checkpoints of the learned methods live."""

LEARNED: dict[str, Path] = {
    "fse": WEIGHTS_DIR / "fse.pt",
    "semexp": WEIGHTS_DIR / "semexp.pt",
    "fse-no-frontier-map": WEIGHTS_DIR / "fse-no-frontier-map.pt",
}
"""Learned methods (:mod:`fsenav.policy.learned`) and their committed checkpoints, trained
in :data:`LEARNED_WORLD`: the default of every world that has none of its own."""

LEARNED_WORLD: str = "simple"
"""The world :data:`LEARNED`'s checkpoints were trained in (before the worlds had names, so
their configs name none)."""

LEARNED_BY_WORLD: dict[tuple[str, str], Path] = {
    ("fse", "large"): WEIGHTS_DIR / "fse-large-bc.pt",
    ("fse", "zoned"): WEIGHTS_DIR / "fse-zoned-ctx.pt",
    ("semexp", "zoned"): WEIGHTS_DIR / "semexp-zoned-bc.pt",
}
"""Checkpoints trained in another world (:data:`fsenav.sim.houses.WORLDS`): the default of
a learned method on a dataset of that world, where there is one."""


def default_checkpoint(method: str, world: str = DEFAULT_WORLD) -> Path:
    """The committed checkpoint ``fsenav eval --method METHOD`` uses on a dataset of ``world``:
    the one trained in that world if there is one, else :data:`LEARNED`'s (trained in the
    simple world, :func:`trained_world`)."""
    return LEARNED_BY_WORLD.get((method, world), LEARNED[method])


def trained_world(checkpoint: Path | str) -> str | None:
    """The world a committed policy checkpoint was trained in; None for any other file (its
    training run's ``config.json`` says where it came from)."""
    path = Path(checkpoint).resolve()
    for (_, world), committed in LEARNED_BY_WORLD.items():
        if committed.resolve() == path:
            return world
    if any(committed.resolve() == path for committed in LEARNED.values()):
        return LEARNED_WORLD
    return None


METHODS: tuple[str, ...] = ("random-walk", *SELECTORS, *LEARNED)
"""Every method ``fsenav eval --method`` accepts."""


def learned_selector(
    method: str, checkpoint: Path | str | None = None, world: str = DEFAULT_WORLD
) -> GoalSelector:
    """The learned selector of ``method`` from ``checkpoint`` (default: the committed one of
    ``world``, :func:`default_checkpoint`).

    Raises:
        PolicyCheckpointError: the checkpoint is missing (the message says how to train or
            pass one), of another method, or of the wrong shape.
    """
    path = Path(checkpoint) if checkpoint is not None else default_checkpoint(method, world)
    if checkpoint is None and not path.is_file():
        raise PolicyCheckpointError(
            f"{path}: no committed {method} checkpoint yet; train one with `fsenav train "
            f"--method {method} --out DIR` and pass `--checkpoint DIR/policy.pt`"
        )
    if method == "semexp":
        return LearnedSemExpSelector(path)
    return LearnedFrontierSelector(path, methods=(method,))


def make_agent(
    method: str,
    segmenter_spec: str,
    config: AgentConfig | None = None,
    checkpoint: Path | str | None = None,
    world: str | None = None,
) -> Agent:
    """Build the agent of ``method`` with the segmenter named by ``segmenter_spec``.

    Args:
        method: a name of :data:`METHODS`.
        segmenter_spec: ``gt``, ``learned``, a checkpoint or ``module:callable``.
        config: the agent's settings.
        checkpoint: policy checkpoint of a learned method (default: :data:`LEARNED`'s).
        world: the episodes' world, whose committed segmenter ``learned`` means
            (:func:`fsenav.perception.segmenter.default_checkpoint`; None: the default
            world's).

    Raises:
        UnknownMethodError: the method is not known (the message lists the known ones).
        PolicyCheckpointError: a learned method's checkpoint is missing or does not fit.
    """
    cfg = config if config is not None else AgentConfig()
    if method == "random-walk":
        return RandomWalkAgent(cfg.seed)
    if method not in SELECTORS and method not in LEARNED:
        raise UnknownMethodError(f"unknown method {method!r}; known: {', '.join(METHODS)}")

    learned = method in LEARNED
    selector = learned_selector(method, checkpoint) if learned else SELECTORS[method]()
    return NavAgent(selector, load_segmenter(segmenter_spec, world=world), cfg)


def needs_semantic_sensor(segmenter_spec: str) -> bool:
    """Whether the env must render ground-truth semantics for this segmenter."""
    return segmenter_spec == "gt"
