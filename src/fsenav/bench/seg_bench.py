"""Segmenter timing for ``fsenav bench seg``: :meth:`LearnedSegmenter.segment` end to end on
one frame, random weights."""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import torch

from fsenav.perception.rednet import RedNet, RedNetConfig, count_parameters
from fsenav.perception.segmenter import LearnedSegmenter


def benchmark_segmenter(
    preset: str = "cpu",
    width_px: int = 160,
    height_px: int = 120,
    num_threads: int = 2,
    repeats: int = 50,
    warmup: int = 5,
    device: str = "cpu",
) -> dict[str, Any]:
    """Time :meth:`LearnedSegmenter.segment` end to end (numpy in, numpy out) on one frame.

    The weights are random (timing does not depend on them). Sets torch's intra-op threads
    to ``num_threads`` for the measurement and restores them afterwards.

    Returns:
        ``preset``, ``frame`` ("WxH"), ``threads``, ``device``, ``parameters``, ``median_ms``,
        ``p90_ms``, ``min_ms``, ``repeats``.
    """
    previous_threads = torch.get_num_threads()
    torch.set_num_threads(num_threads)
    try:
        torch.manual_seed(0)
        model = RedNet(RedNetConfig.preset(preset)).to(device)
        seg = LearnedSegmenter.from_model(model)
        rng = np.random.default_rng(0)
        obs: dict[str, np.ndarray] = {
            "rgb": rng.integers(0, 256, (height_px, width_px, 3), dtype=np.uint8),
            "depth": rng.random((height_px, width_px, 1), dtype=np.float32),
        }
        for _ in range(warmup):
            seg.segment(obs)
        times_ms = []
        for _ in range(repeats):
            start = time.perf_counter()
            seg.segment(obs)
            times_ms.append(1000.0 * (time.perf_counter() - start))
    finally:
        torch.set_num_threads(previous_threads)
    return {
        "preset": preset,
        "frame": f"{width_px}x{height_px}",
        "threads": num_threads,
        "device": device,
        "parameters": count_parameters(model),
        "median_ms": float(np.median(times_ms)),
        "p90_ms": float(np.percentile(times_ms, 90)),
        "min_ms": float(np.min(times_ms)),
        "repeats": repeats,
    }
