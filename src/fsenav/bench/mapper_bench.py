"""Mapper timing for ``fsenav bench agent``: the median wall time of
:meth:`~fsenav.mapping.SemanticMapper.update` on analytic frames of a room."""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from fsenav.bench.synthetic_frames import room_depth, striped_scores
from fsenav.core.geometry import CameraIntrinsics, Pose2D
from fsenav.mapping.semantic_map import MapperConfig, SemanticMapper


def benchmark_mapper(
    config: MapperConfig | None = None,
    width_px: int = 160,
    height_px: int = 120,
    hfov_deg: float = 79.0,
    num_updates: int = 60,
    warmup: int = 5,
    seed: int = 0,
) -> dict[str, float | int | str]:
    """Median wall time of :meth:`SemanticMapper.update` on synthetic frames.

    The agent walks a loop in a 10 m x 8 m room with a ceiling (analytic depth from
    :func:`fsenav.bench.synthetic_frames.room_depth`) and every frame carries one-hot scores with
    several categories on the walls.

    Returns:
        ``mapper_ms`` (median), ``mapper_p90_ms``, and the settings: ``frame`` ("WxH"),
        ``local_size_cells``, ``num_categories``, ``num_updates``.
    """
    cfg = config if config is not None else MapperConfig()
    cam = CameraIntrinsics.from_hfov_deg(width_px, height_px, hfov_deg)
    rng = np.random.default_rng(seed)
    mapper = SemanticMapper(cfg)
    frames = []
    for k in range(warmup + num_updates):
        angle = 2.0 * math.pi * k / 24.0
        pose = Pose2D(2.0 * math.cos(angle), 1.5 * math.sin(angle), angle + rng.uniform(-0.3, 0.3))
        depth = room_depth(cam, pose, (-5.0, 5.0, -4.0, 4.0), cfg.camera_height_m, cfg.max_depth_m)
        frames.append((depth, striped_scores(cam, cfg.num_categories, k), pose))
    times_ms = []
    for k, (depth, scores, pose) in enumerate(frames):
        t0 = time.perf_counter()
        mapper.update(depth, scores, pose, cam)
        if k >= warmup:
            times_ms.append(1e3 * (time.perf_counter() - t0))
    times_ms.sort()
    return {
        "mapper_ms": statistics.median(times_ms),
        "mapper_p90_ms": times_ms[int(0.9 * (len(times_ms) - 1))],
        "frame": f"{width_px}x{height_px}",
        "local_size_cells": cfg.local_size_cells,
        "num_categories": cfg.num_categories,
        "num_updates": num_updates,
    }
