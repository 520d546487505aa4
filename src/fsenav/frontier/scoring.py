"""Cost-utility scoring of frontier candidates (paper III.C, after Julia et al. 2012).

``S(a) = U(a) - lambda_cu * C(a)`` for each cluster's candidate cell ``a``:

* ``U(a)``, the information gain: the fraction of unknown (not explored) cells in the disk of
  radius ``utility_radius_m`` (default the 5 m vision range) around ``a``, counting only disk
  cells inside the map. In ``[0, 1]``.
* ``C(a)``, the travel cost: the geodesic distance in metres from the agent to within the agent
  radius of ``a``, by Fast Marching (scikit-fmm) over the traversable map (obstacles dilated by a
  disk of the agent radius, unknown treated as free), divided by the fixed ``cost_scale_m``.
  Cells are converted to metres once, with ``cell_m``; metres are never compared with cells.

Candidates the agent cannot reach are dropped.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from fsenav.core.fast_marching import march_distance
from fsenav.frontier.extraction import (
    DEFAULT_RANK_BY,
    BoolArray,
    FrontierCluster,
    FrontierConfig,
    FrontierInputError,
    RankBy,
    check_maps,
)

FloatArray = NDArray[np.float64]


class NoFrontierError(LookupError):
    """There is no reachable frontier to choose (the map is fully explored or closed off)."""


@dataclass(frozen=True, eq=False)
class ScoredFrontier:
    """A reachable frontier cluster with its cost-utility terms.

    Attributes:
        cluster: the frontier cluster; its ``candidate_ij`` is the goal cell.
        utility: ``U``, fraction of unknown cells around the candidate, in ``[0, 1]``.
        cost_m: geodesic distance from the agent to the candidate, metres.
        score: ``S = U - lambda_cu * cost_m / cost_scale_m``.
    """

    cluster: FrontierCluster
    utility: float
    cost_m: float
    score: float

    @property
    def candidate_ij(self) -> tuple[int, int]:
        return self.cluster.candidate_ij


@dataclass(frozen=True, eq=False)
class CostField:
    """Geodesic distance from the agent, on cells ``downsample`` times coarser than the map.

    Attributes:
        distance_m: (ceil(H / ds), ceil(W / ds)) metres; ``inf`` where unreachable.
        downsample: ``ds``, map cells per coarse cell along each axis.
    """

    distance_m: FloatArray
    downsample: int

    def cost_near_m(self, i: int, j: int, radius_cells: int) -> float:
        """Least distance to any coarse cell within ``radius_cells`` map cells of ``(i, j)``."""
        ds = self.downsample
        r = math.ceil(radius_cells / ds)
        ci, cj = i // ds, j // ds
        window = self.distance_m[max(ci - r, 0) : ci + r + 1, max(cj - r, 0) : cj + r + 1]
        return float(window.min()) if window.size else math.inf


def disk_kernel(radius_cells: float) -> NDArray[np.uint8]:
    """(2R + 1, 2R + 1) uint8 disk of cells whose centres lie within ``radius_cells``."""
    r = math.floor(radius_cells)
    di, dj = np.mgrid[-r : r + 1, -r : r + 1]
    return (di * di + dj * dj <= radius_cells * radius_cells).astype(np.uint8)


def check_agent_ij(agent_ij: object, shape: tuple[int, ...]) -> tuple[int, int]:
    """The agent's cell from continuous or integer ``(i, j)``; it must lie on the map."""
    try:
        fi, fj = (float(v) for v in agent_ij)  # type: ignore[attr-defined]
    except (TypeError, ValueError) as err:
        raise FrontierInputError(f"agent_ij: expected (i, j), got {agent_ij!r}") from err
    if not (math.isfinite(fi) and math.isfinite(fj)):
        raise FrontierInputError(f"agent_ij: must be finite, got {agent_ij!r}")
    i, j = math.floor(fi), math.floor(fj)
    if not (0 <= i < shape[0] and 0 <= j < shape[1]):
        raise FrontierInputError(f"agent_ij: {agent_ij!r} is outside the {shape} map")
    return i, j


def traversable_map(
    obstacle: BoolArray, agent_ij: tuple[int, int], config: FrontierConfig
) -> BoolArray:
    """(H, W) bool, True where the agent's centre may go.

    Obstacles are dilated by a disk of the agent radius; unknown cells count as free. A disk of
    that radius around the agent is cleared: the agent stands there, so obstacle cells under
    it are mapping noise and must not wall it in.
    """
    radius = config.agent_radius_cells
    blocked: BoolArray = cv2.dilate(obstacle.astype(np.uint8), disk_kernel(radius)).astype(bool)
    r = math.ceil(radius)
    ai, aj = agent_ij
    h, w = obstacle.shape
    i0, i1, j0, j1 = max(ai - r, 0), min(ai + r + 1, h), max(aj - r, 0), min(aj + r + 1, w)
    di, dj = np.ogrid[i0 - ai : i1 - ai, j0 - aj : j1 - aj]
    near = di * di + dj * dj <= max(radius, 1.0) ** 2
    blocked[i0:i1, j0:j1] &= ~near
    free: BoolArray = ~blocked
    return free


def _coarse_free(traversable: BoolArray, ds: int) -> BoolArray:
    """Free coarse cells: any of their ``ds x ds`` map cells is free (the map is padded)."""
    h, w = traversable.shape
    padded = np.pad(traversable, ((0, -h % ds), (0, -w % ds)), constant_values=False)
    hc, wc = padded.shape[0] // ds, padded.shape[1] // ds
    free: BoolArray = np.asarray(padded.reshape(hc, ds, wc, ds).any(axis=(1, 3)))
    return free


def _windows(ij: Sequence[tuple[int, int]], ds: int, reach_cells: int) -> list[tuple[slice, slice]]:
    """Coarse-cell windows within ``reach_cells`` map cells of each target."""
    r = math.ceil(reach_cells / ds)
    return [
        (slice(max(i // ds - r, 0), i // ds + r + 1), slice(max(j // ds - r, 0), j // ds + r + 1))
        for i, j in ij
    ]


def _reachable_windows(
    free: BoolArray, agent: tuple[int, int], windows: list[tuple[slice, slice]]
) -> list[tuple[slice, slice]]:
    """The target windows that touch the agent's 4-connected free component."""
    _, labels = cv2.connectedComponents(free.astype(np.uint8), connectivity=4)
    mine = labels[agent]
    return [w for w in windows if (labels[w] == mine).any()]


def _initial_band(agent: tuple[int, int], windows: list[tuple[slice, slice]]) -> float:
    """Narrow-band half-width: 1.5 x the farthest window centre's straight distance + 8."""
    far = max(
        math.hypot(0.5 * (r.start + r.stop) - agent[0], 0.5 * (c.start + c.stop) - agent[1])
        for r, c in windows
    )
    return 1.5 * far + 8.0


def geodesic_cost_field(
    traversable: BoolArray,
    agent_ij: tuple[int, int],
    config: FrontierConfig,
    targets_ij: Sequence[tuple[int, int]] | None = None,
    reach_cells: int = 0,
) -> CostField:
    """Fast Marching distance from the agent over ``traversable`` (4-connected wavefront).

    With ``fmm_downsample = ds > 1`` a coarse cell is free when any of its ``ds x ds`` map cells
    is free: every map-cell passage stays open (reachability is never lost), at the price of
    opening walls thinner than ``ds`` cells, which the agent-radius dilation (>= 7 cells at the
    defaults) rules out. The distance error is below one coarse cell plus the grid's Fast
    Marching error.

    With ``targets_ij``, only what those targets need is computed, exactly: targets outside the
    agent's 4-connected free component are unreachable without marching, and the march stops
    at a narrow band (1.5 x the farthest target's straight distance), doubled until every
    other target is reached within ``reach_cells``. Fast Marching accepts cells in increasing
    distance, so every value it returns is the full march's value; cells beyond are ``inf``.
    """
    ds = config.fmm_downsample
    free = _coarse_free(traversable, ds)
    agent = (agent_ij[0] // ds, agent_ij[1] // ds)
    free[agent] = True
    source = np.zeros(free.shape, dtype=bool)
    source[agent] = True
    band = 0.0  # 0 = no narrow band, march everywhere
    windows: list[tuple[slice, slice]] = []
    if targets_ij is not None:
        windows = _reachable_windows(free, agent, _windows(targets_ij, ds, reach_cells))
        if not windows:
            dist = np.full(free.shape, np.inf)
            dist[agent] = 0.0
            return CostField(distance_m=dist, downsample=ds)
        band = _initial_band(agent, windows)
    while True:
        dist = march_distance(free, source, 1.0, band, front="edge")  # coarse cells
        reached = all(np.isfinite(dist[w]).any() for w in windows)
        if band == 0.0 or reached or band > sum(free.shape):
            break
        band *= 2.0
    dist[agent] = 0.0
    return CostField(distance_m=dist * (ds * config.cell_m), downsample=ds)


def unknown_fraction(
    explored: BoolArray, centres_ij: Sequence[tuple[int, int]], radius_cells: float
) -> FloatArray:
    """(M,) fraction of unknown cells in the disk of ``radius_cells`` around each centre.

    Only disk cells inside the map count (the denominator shrinks near the edge).
    """
    if not centres_ij:
        return np.zeros(0)
    disk = disk_kernel(radius_cells).astype(np.float32)
    r = disk.shape[0] // 2
    unknown = (~explored).astype(np.float32)
    h, w = explored.shape
    out = np.empty(len(centres_ij))
    for k, (i, j) in enumerate(centres_ij):
        i0, i1, j0, j1 = max(i - r, 0), min(i + r + 1, h), max(j - r, 0), min(j + r + 1, w)
        sub = disk[i0 - i + r : i1 - i + r, j0 - j + r : j1 - j + r]
        num = float(np.einsum("ij,ij->", unknown[i0:i1, j0:j1], sub))
        out[k] = num / max(float(sub.sum()), 1.0)
    return out


def rank_frontiers(
    scored: Sequence[ScoredFrontier], by: RankBy = DEFAULT_RANK_BY
) -> list[ScoredFrontier]:
    """Best first: highest score (``cost_utility``) or lowest geodesic cost (``nearest``).

    Ties fall back to the other criterion, then to the candidate cell, so the order is
    deterministic.
    """
    if by == "cost_utility":
        return sorted(scored, key=lambda s: (-s.score, s.cost_m, s.candidate_ij))
    if by == "nearest":
        return sorted(scored, key=lambda s: (s.cost_m, -s.score, s.candidate_ij))
    raise FrontierInputError(f"rank_by: unknown ranking {by!r}; use cost_utility or nearest")


def nearest_frontier(scored: Sequence[ScoredFrontier]) -> ScoredFrontier:
    """The frontier with the least geodesic cost (Yamauchi's classical choice).

    Raises:
        NoFrontierError: ``scored`` is empty.
    """
    if not scored:
        raise NoFrontierError("no reachable frontier")
    return rank_frontiers(scored, "nearest")[0]


def score_frontiers(
    clusters: Sequence[FrontierCluster],
    explored: BoolArray,
    obstacle: BoolArray,
    agent_ij: tuple[float, float],
    config: FrontierConfig | None = None,
) -> list[ScoredFrontier]:
    """Cost-utility scores of the reachable clusters, best first (module docstring).

    Args:
        clusters: from :func:`~fsenav.frontier.extraction.extract_frontiers` on the same maps.
        explored: (H, W) bool, True = explored.
        obstacle: (H, W) bool, True = obstacle.
        agent_ij: the agent's cell, continuous or integer (``floor`` is taken), e.g.
            ``SemanticMapper.agent_local_ij()``.
        config: settings; ``None`` takes the defaults.

    Returns:
        One :class:`ScoredFrontier` per reachable cluster, ranked by ``config.rank_by``.
        Unreachable clusters are left out. Inputs are not modified.

    Raises:
        FrontierInputError: malformed maps or an agent outside the map.
    """
    cfg = config if config is not None else FrontierConfig()
    explored, obstacle = check_maps(explored, obstacle)
    agent = check_agent_ij(agent_ij, explored.shape)
    if not clusters:
        return []
    centres = [c.candidate_ij for c in clusters]
    reach_cells = math.ceil(cfg.agent_radius_cells)
    traversable = traversable_map(obstacle, agent, cfg)
    field = geodesic_cost_field(traversable, agent, cfg, centres, reach_cells)
    utilities = unknown_fraction(explored, centres, cfg.utility_radius_cells)
    scored = []
    for cluster, utility in zip(clusters, utilities, strict=True):
        cost_m = field.cost_near_m(*cluster.candidate_ij, reach_cells)
        if math.isfinite(cost_m):
            score = float(utility) - cfg.lambda_cu * cost_m / cfg.cost_scale_m
            scored.append(ScoredFrontier(cluster, float(utility), cost_m, score))
    return rank_frontiers(scored, cfg.rank_by)
