"""Shared tiny set-up: the debug preset on one procedural training house, 64x48 frames."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from fsenav.rl.global_env import GlobalEnvConfig, GlobalPolicyEnv
from simple_world import debug_env


@pytest.fixture(scope="module")
def debug_config() -> GlobalEnvConfig:
    return debug_env("fse")


@pytest.fixture(scope="module")
def fse_env(debug_config: GlobalEnvConfig) -> Iterator[GlobalPolicyEnv]:
    env = GlobalPolicyEnv(debug_config)
    yield env
    env.close()
