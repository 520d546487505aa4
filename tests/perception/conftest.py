"""Synthetic labelled RGB-D frames: coloured shapes whose class depends only on the shape."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import torch

from fsenav.perception.rednet import RedNetConfig
from fsenav.perception.seg_dataset import (
    FrameBatch,
    SegDatasetConfig,
    shard_path,
    write_meta,
    write_shard,
)

SQUARE_ID = 1  # chair
DISC_ID = 5  # toilet


def make_synthetic_frames(n: int, h: int = 48, w: int = 64, seed: int = 0) -> FrameBatch:
    """``n`` frames, each with one square (class 1) and one disc (class 5) of random colours.

    Colours are drawn independently of the class, so only shape (and the depth step the
    shapes make against a 4 m background) tells the classes apart.
    """
    rng = np.random.default_rng(seed)
    rgb = np.zeros((n, h, w, 3), np.uint8)
    depth_mm = np.full((n, h, w), 4000, np.uint16)
    label = np.zeros((n, h, w), np.uint8)
    yy, xx = np.mgrid[0:h, 0:w]
    for k in range(n):
        rgb[k] = rng.integers(60, 120, size=3, dtype=np.uint8)
        half = w // 2
        size = int(rng.integers(h // 4, h // 2))
        top, left = int(rng.integers(0, h - size)), int(rng.integers(0, half - size))
        square = (yy >= top) & (yy < top + size) & (xx >= left) & (xx < left + size)
        radius = int(rng.integers(h // 8, h // 4))
        cy, cx = int(rng.integers(radius, h - radius)), int(rng.integers(half + radius, w - radius))
        disc = (yy - cy) ** 2 + (xx - cx) ** 2 <= radius**2
        for mask, cls in ((square, SQUARE_ID), (disc, DISC_ID)):
            rgb[k][mask] = rng.integers(0, 256, size=3, dtype=np.uint8)
            depth_mm[k][mask] = int(rng.integers(1200, 3000))
            label[k][mask] = cls
    return FrameBatch(
        rgb=rgb,
        depth_mm=depth_mm,
        label=label,
        position_xyz=np.zeros((n, 3), np.float32),
        heading_rad=np.zeros(n, np.float32),
    )


def tiny_model_config() -> RedNetConfig:
    """A very small network, fast enough to train for dozens of steps in a test."""
    return RedNetConfig(
        name="tiny",
        stem_channels=8,
        stage_channels=(8, 16, 16, 32),
        decoder_channels=(16, 16, 8, 8),
    )


@pytest.fixture(autouse=True)
def _one_thread() -> None:
    """The machine's cores are shared: every test here runs torch on one thread."""
    torch.set_num_threads(1)


@pytest.fixture
def synthetic_frames() -> Callable[..., FrameBatch]:
    """:func:`make_synthetic_frames` (square = category 1, disc = category 5)."""
    return make_synthetic_frames


@pytest.fixture
def tiny_config() -> RedNetConfig:
    return tiny_model_config()


@pytest.fixture
def synthetic_dataset(tmp_path: Path) -> Path:
    """A dataset folder in the on-disk format holding two shards of 6 synthetic frames."""
    out = tmp_path / "data"
    config = SegDatasetConfig(
        split="synthetic", num_houses=2, frames_per_house=6, width_px=64, height_px=48
    )
    out.mkdir()
    write_meta(out, config)
    for seed in (0, 1):
        write_shard(shard_path(out, seed), make_synthetic_frames(6, seed=seed), seed)
    return out
