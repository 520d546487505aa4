"""Fixtures shared across test folders."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from fsenav.rl.imitation import ImitationConfig
from fsenav.rl.train import TrainConfig
from simple_world import debug_train


@pytest.fixture
def warm_start_config(tmp_path: Path) -> Callable[[int], TrainConfig]:
    """A tiny fse training run into ``tmp_path``: debug preset, one worker, 40 frames after an
    oracle warm start of 6 decisions cloned for the given number of epochs."""

    def make(epochs: int) -> TrainConfig:
        return debug_train(
            "fse",
            frames=40,
            workers=1,
            out_dir=str(tmp_path),
            progress=False,
            imitation=ImitationConfig(decisions=6, epochs=epochs),
        )

    return make
