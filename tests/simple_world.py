"""The simple world for tests that are not about the houses.

The default world is ``homes`` (:data:`fsenav.sim.houses.DEFAULT_WORLD`); tests of the training
envs, runs and resumes keep the simple world's small, quick houses, named here once, so their
figures (pinned rollouts, frame counts) stay those of before and the suite no slower.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from fsenav.policy.policy_io import Method
from fsenav.rl.global_env import EpisodeSourceConfig, GlobalEnvConfig
from fsenav.rl.train import TrainConfig

SIMPLE = "simple"

DEBUG_EPISODES: EpisodeSourceConfig = replace(
    GlobalEnvConfig.preset("debug").episodes, world=SIMPLE
)
"""The debug preset's training episodes, in the simple world."""


def debug_env(method: Method = "fse") -> GlobalEnvConfig:
    """``GlobalEnvConfig.preset("debug", method)`` on simple-world houses."""
    return replace(GlobalEnvConfig.preset("debug", method), episodes=DEBUG_EPISODES)


def debug_train(method: Method = "fse", **kw: Any) -> TrainConfig:
    """``TrainConfig.from_preset(method, "debug", **kw)`` on simple-world houses."""
    return TrainConfig.from_preset(method, "debug", episodes=DEBUG_EPISODES, **kw)
