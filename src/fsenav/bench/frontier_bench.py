"""Frontier timing for ``fsenav bench agent``: a partly explored house map and the median wall
time of extraction, scoring and the top-k channels on it."""

from __future__ import annotations

import statistics
import time

import cv2
import numpy as np

from fsenav.frontier.candidates import frontier_candidates
from fsenav.frontier.extraction import BoolArray, FrontierCluster, FrontierConfig, extract_frontiers
from fsenav.frontier.scoring import score_frontiers


def benchmark_maps(
    size_cells: int = 480, seed: int = 0
) -> tuple[BoolArray, BoolArray, tuple[int, int]]:
    """A partly explored house for benchmarks: ``(explored, obstacle, agent_ij)``.

    Rooms of 4 m (80 cells) with 1-cell walls and 1 m doors; the agent has walked a random
    path and seen a 3.5 m disk around every step (walls only where seen).
    """
    rng = np.random.default_rng(seed)
    walls = np.zeros((size_cells, size_cells), dtype=bool)
    walls[::80, :] = True
    walls[:, ::80] = True
    for k in range(0, size_cells, 80):
        for m in range(40, size_cells, 80):
            walls[k, m - 10 : m + 10] = False
            walls[m - 10 : m + 10, k] = False
    seen = np.zeros((size_cells, size_cells), dtype=np.uint8)
    pos = np.array([size_cells / 2, size_cells / 2])
    for _ in range(12):
        cv2.circle(seen, (int(pos[1]), int(pos[0])), 70, 1, thickness=-1)
        pos = np.clip(pos + rng.normal(0.0, 25.0, size=2), 90, size_cells - 90)
    explored = seen.astype(bool)
    agent = (int(pos[0]), int(pos[1]))
    return explored, walls & explored, agent


def benchmark_frontier(
    config: FrontierConfig | None = None,
    size_cells: int = 480,
    repeats: int = 30,
    seed: int = 0,
) -> dict[str, float | int | str]:
    """Median wall time of extraction + scoring (+ channels) on :func:`benchmark_maps`.

    Returns:
        ``frontier_ms`` (median of the whole pipeline), ``extract_ms``, ``score_ms``
        (medians of the parts), ``num_clusters``, ``num_valid``, ``map`` ("HxW"), ``repeats``.
    """
    cfg = config if config is not None else FrontierConfig()
    explored, obstacle, agent = benchmark_maps(size_cells, seed)
    totals, extracts, scores = [], [], []
    clusters: list[FrontierCluster] = []
    result = None
    for _ in range(repeats + 2):
        t0 = time.perf_counter()
        clusters = extract_frontiers(explored, obstacle, cfg)
        t1 = time.perf_counter()
        scored = score_frontiers(clusters, explored, obstacle, agent, cfg)
        t2 = time.perf_counter()
        result = frontier_candidates(scored, (size_cells, size_cells), cfg.top_k, cfg.rank_by)
        t3 = time.perf_counter()
        totals.append(1e3 * (t3 - t0))
        extracts.append(1e3 * (t1 - t0))
        scores.append(1e3 * (t2 - t1))
    skip = slice(2, None)  # warm-up
    return {
        "frontier_ms": statistics.median(totals[skip]),
        "extract_ms": statistics.median(extracts[skip]),
        "score_ms": statistics.median(scores[skip]),
        "num_clusters": len(clusters),
        "num_valid": result.num_valid if result is not None else 0,
        "map": f"{size_cells}x{size_cells}",
        "repeats": repeats,
    }
