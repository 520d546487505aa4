"""Fast Marching geodesic distance fields, full, cropped and cached (paper section III.D).

The local policy descends the geodesic distance to the long-term goal, computed with the Fast
Marching Method (Sethian 1996) by scikit-fmm over the traversable cells of the local map. All
arrays follow the grid convention of :mod:`fsenav.core.grid`: index ``(i, j)`` = (row, col).

Masks: ``traversable`` is True where the agent's centre may be; ``goal`` is True on goal cells.
Goal cells that are not traversable are not sources. Distances are float32 metres,
:data:`UNREACHABLE_M` (``inf``) where no traversable path reaches a goal cell.

Cropping. A full 480 x 480 field costs ~45 ms; the planner only reads the field within a few
cells of the agent. :class:`DistanceFieldCache` therefore marches only inside a box around the
agent and the goal, and only up to the distance it needs (skfmm's narrow band). The box is
*certified*: any path that leaves the box passes a cell ``c`` just outside it and is at least
``|c - goal| + |c - agent|`` long (euclidean lower bounds); when that bound exceeds the cropped
distance at the agent plus twice the read radius plus a slack, the cropped values the planner
reads equal the full field's. Otherwise the box grows (at most a few times, then the full grid).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fsenav.core.fast_marching import march_distance
from fsenav.planning.errors import EmptyGoalError, PlannerInputError

BoolArray = NDArray[np.bool_]
DistArray = NDArray[np.float32]

UNREACHABLE_M: float = math.inf
"""Distance stored in cells from which no goal cell can be reached (and outside a crop)."""

_MAX_CROP_ATTEMPTS = 3
"""Cropped marches tried before falling back to the full grid."""


def _check_masks(traversable: BoolArray, goal: BoolArray, cell_m: float) -> None:
    for name, mask in (("traversable", traversable), ("goal", goal)):
        if mask.ndim != 2 or mask.dtype != np.bool_:
            raise PlannerInputError(
                f"{name} must be a 2-D bool array, got {mask.dtype} shape {mask.shape}"
            )
    if traversable.shape != goal.shape:
        raise PlannerInputError(
            f"goal shape {goal.shape} differs from traversable shape {traversable.shape}"
        )
    if not cell_m > 0.0:
        raise PlannerInputError(f"cell_m must be positive, got {cell_m}")


def _march(traversable: BoolArray, sources: BoolArray, cell_m: float, narrow_m: float) -> DistArray:
    """Distances between cell centres from ``sources`` (non-empty, traversable), 0 on them;
    ``narrow_m`` 0 = march all (front on the sources' edge: see :mod:`fsenav.core.fast_marching`).
    """
    outside = traversable & ~sources
    out = np.full(traversable.shape, UNREACHABLE_M, dtype=np.float32)
    out[sources] = 0.0
    if not outside.any():
        return out
    marched = march_distance(traversable, sources, cell_m, narrow_m, front="edge")
    out[outside] = marched[outside]
    return out


def fmm_distance(traversable: BoolArray, goal: BoolArray, cell_m: float) -> DistArray:
    """Geodesic distance to the goal over the whole grid.

    Args:
        traversable: (H, W) bool, True where the agent may be.
        goal: (H, W) bool, True on goal cells; only traversable goal cells are sources.
        cell_m: cell edge length, metres.

    Returns:
        (H, W) float32 metres between cell centres (in the open: at most 0.08 cell below and
        0.35 cell above the straight line; around obstacles a few percent long); 0 on
        traversable goal cells, :data:`UNREACHABLE_M` on cells that are not traversable or
        not connected to a goal cell.

    Raises:
        EmptyGoalError: ``goal`` has no True cell.
        PlannerInputError: shapes or dtypes are wrong.
    """
    _check_masks(traversable, goal, cell_m)
    if not goal.any():
        raise EmptyGoalError("the goal mask is empty")
    sources = goal & traversable
    if not sources.any():
        return np.full(traversable.shape, UNREACHABLE_M, dtype=np.float32)
    return _march(traversable, sources, cell_m, 0.0)


@dataclass(frozen=True)
class CropBox:
    """A half-open box of cells ``[i0, i1) x [j0, j1)`` of a grid."""

    i0: int
    i1: int
    j0: int
    j1: int

    @classmethod
    def full(cls, shape: tuple[int, ...]) -> CropBox:
        return cls(0, shape[0], 0, shape[1])

    @property
    def shape(self) -> tuple[int, int]:
        return self.i1 - self.i0, self.j1 - self.j0

    def contains(self, i: int, j: int) -> bool:
        return self.i0 <= i < self.i1 and self.j0 <= j < self.j1

    def covers(self, shape: tuple[int, ...]) -> bool:
        """True when the box is the whole grid of this shape."""
        return (self.i0, self.j0, self.i1, self.j1) == (0, 0, shape[0], shape[1])

    def slices(self) -> tuple[slice, slice]:
        return slice(self.i0, self.i1), slice(self.j0, self.j1)


@dataclass(frozen=True)
class MapDistanceField:
    """A distance field on the agent's map, computed inside ``box`` of a ``grid_shape`` grid.

    Read by cell ``(i, j)``, float32, cropped and certified near the agent (the planner's view
    of the goal). The simulator's ground-truth geodesics are
    :class:`fsenav.sim.navigability.NavDistanceField` (world metres, whole grid, bilinear); both
    march with :func:`fsenav.core.fast_marching.march_distance`.

    Attributes:
        box: the cells that were marched.
        distance_m: (box height, box width) float32 metres, read-only; ``inf`` = unreachable
            (or, with a narrow band, farther than ``narrow_m``).
        grid_shape: (H, W) of the whole grid.
        cell_m: cell edge, metres.
        narrow_m: the march stopped beyond this distance (``inf``: it did not stop).
        goal_bbox: inclusive ``(i_min, i_max, j_min, j_max)`` of the source cells, or None when
            there were no traversable goal cells.
    """

    box: CropBox
    distance_m: DistArray
    grid_shape: tuple[int, int]
    cell_m: float
    narrow_m: float
    goal_bbox: tuple[int, int, int, int] | None

    def at(self, i: int, j: int) -> float:
        """Distance at cell ``(i, j)`` in metres; ``inf`` outside the box."""
        if not self.box.contains(i, j):
            return UNREACHABLE_M
        return float(self.distance_m[i - self.box.i0, j - self.box.j0])

    def window(self, center_ij: tuple[int, int], radius_cells: int) -> DistArray:
        """The (2r+1, 2r+1) values around ``center_ij`` (a new array), ``inf`` outside the box."""
        size = 2 * radius_cells + 1
        out = np.full((size, size), UNREACHABLE_M, dtype=np.float32)
        i0, j0 = center_ij[0] - radius_cells, center_ij[1] - radius_cells
        a0, a1 = max(i0, self.box.i0), min(i0 + size, self.box.i1)
        b0, b1 = max(j0, self.box.j0), min(j0 + size, self.box.j1)
        if a0 < a1 and b0 < b1:
            out[a0 - i0 : a1 - i0, b0 - j0 : b1 - j0] = self.distance_m[
                a0 - self.box.i0 : a1 - self.box.i0, b0 - self.box.j0 : b1 - self.box.j0
            ]
        return out

    def full(self) -> DistArray:
        """The field as a (H, W) float32 array, ``inf`` outside the box (a new array)."""
        out = np.full(self.grid_shape, UNREACHABLE_M, dtype=np.float32)
        out[self.box.slices()] = self.distance_m
        return out

    def is_exact_near(self, agent_ij: tuple[int, int], radius_cells: int, slack_m: float) -> bool:
        """Whether the cells the planner reads around ``agent_ij`` equal the full field's.

        Those are the cells within ``radius_cells`` of the agent whose distance is at most the
        agent's plus ``radius_cells`` cells. See the module docstring for the bound.
        """
        d_agent = self.at(*agent_ij)
        if not math.isfinite(d_agent) or self.goal_bbox is None:
            return self.box.covers(self.grid_shape) and not math.isfinite(self.narrow_m)
        need_m = d_agent + 2.0 * radius_cells * self.cell_m + slack_m
        if need_m > self.narrow_m:
            return False
        return escape_bound_m(self.box, self.grid_shape, self.goal_bbox, agent_ij, self.cell_m) >= (
            need_m
        )


def goal_bbox_of(mask: BoolArray) -> tuple[int, int, int, int] | None:
    """Inclusive ``(i_min, i_max, j_min, j_max)`` of the True cells, None when there are none."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return int(rows[0]), int(rows[-1]), int(cols[0]), int(cols[-1])


def _ring_cells(box: CropBox, shape: tuple[int, ...]) -> NDArray[np.int64]:
    """(N, 2) cells just outside ``box`` (8-connected ring) that lie inside the grid."""
    i_lo, i_hi = max(box.i0 - 1, 0), min(box.i1, shape[0] - 1)
    j_lo, j_hi = max(box.j0 - 1, 0), min(box.j1, shape[1] - 1)
    parts = []
    cols = np.arange(j_lo, j_hi + 1)
    rows = np.arange(i_lo, i_hi + 1)
    if box.i0 > 0:
        parts.append(np.stack([np.full_like(cols, box.i0 - 1), cols], axis=1))
    if box.i1 < shape[0]:
        parts.append(np.stack([np.full_like(cols, box.i1), cols], axis=1))
    if box.j0 > 0:
        parts.append(np.stack([rows, np.full_like(rows, box.j0 - 1)], axis=1))
    if box.j1 < shape[1]:
        parts.append(np.stack([rows, np.full_like(rows, box.j1)], axis=1))
    if not parts:
        return np.zeros((0, 2), dtype=np.int64)
    return np.concatenate(parts).astype(np.int64)


def escape_bound_m(
    box: CropBox,
    shape: tuple[int, ...],
    goal_bbox: tuple[int, int, int, int],
    agent_ij: tuple[int, int],
    cell_m: float,
) -> float:
    """Lower bound (metres) on the length of any goal-to-agent path that leaves ``box``.

    Such a path crosses a cell ``c`` of the ring just outside the box, so it is at least
    ``dist(c, goal bbox) + dist(c, agent)`` long. ``inf`` when the box is the whole grid.
    """
    ring = _ring_cells(box, shape)
    if ring.shape[0] == 0:
        return math.inf
    gi0, gi1, gj0, gj1 = goal_bbox
    di = np.maximum(np.maximum(gi0 - ring[:, 0], ring[:, 0] - gi1), 0)
    dj = np.maximum(np.maximum(gj0 - ring[:, 1], ring[:, 1] - gj1), 0)
    to_goal = np.hypot(di, dj)
    to_agent = np.hypot(ring[:, 0] - agent_ij[0], ring[:, 1] - agent_ij[1])
    return float(np.min(to_goal + to_agent)) * cell_m


def box_for_path_length(
    agent_ij: tuple[int, int],
    goal_bbox: tuple[int, int, int, int],
    path_cells: float,
    min_margin_cells: int,
    shape: tuple[int, ...],
) -> CropBox:
    """The smallest margin box around agent and goal that holds every path of ``path_cells``.

    A cell at distance ``h`` from the bounding box of agent and goal has, to agent plus goal, a
    summed distance of at least ``sqrt(D^2 + 4 h^2)`` with ``D`` the agent-to-goal-box distance;
    the margin makes that exceed ``path_cells``.
    """
    gi0, gi1, gj0, gj1 = goal_bbox
    ai, aj = agent_ij
    d_i = max(gi0 - ai, ai - gi1, 0)
    d_j = max(gj0 - aj, aj - gj1, 0)
    d2 = float(d_i * d_i + d_j * d_j)
    half_width = 0.5 * math.sqrt(max(path_cells * path_cells - d2, 0.0))
    margin = max(math.ceil(half_width), min_margin_cells)
    return CropBox(
        max(min(ai, gi0) - margin, 0),
        min(max(ai, gi1) + margin + 1, shape[0]),
        max(min(aj, gj0) - margin, 0),
        min(max(aj, gj1) + margin + 1, shape[1]),
    )


def fmm_distance_cropped(
    traversable: BoolArray,
    goal: BoolArray,
    cell_m: float,
    box: CropBox,
    narrow_m: float = UNREACHABLE_M,
) -> MapDistanceField:
    """Geodesic distance to the goal cells inside ``box``, paths confined to the box.

    Args:
        traversable: (H, W) bool, True where the agent may be.
        goal: (H, W) bool, True on goal cells; only those in the box and traversable are sources.
        cell_m: cell edge, metres.
        box: the cells to march.
        narrow_m: stop marching beyond this distance (metres); ``inf`` marches everything.

    Returns:
        The field; cells outside the box, unreachable, or beyond ``narrow_m`` read ``inf``.
    """
    _check_masks(traversable, goal, cell_m)
    sl = box.slices()
    sources = goal[sl] & traversable[sl]
    bbox = goal_bbox_of(sources)
    if bbox is None:
        crop = np.full(box.shape, UNREACHABLE_M, dtype=np.float32)
    else:
        narrow = 0.0 if math.isinf(narrow_m) else narrow_m
        crop = _march(traversable[sl], sources, cell_m, narrow)
        bbox = (bbox[0] + box.i0, bbox[1] + box.i0, bbox[2] + box.j0, bbox[3] + box.j0)
    crop.setflags(write=False)
    shape = (int(traversable.shape[0]), int(traversable.shape[1]))
    return MapDistanceField(box, crop, shape, cell_m, narrow_m, bbox)


def mask_digest(mask: BoolArray) -> bytes:
    """A content hash of a bool array (shape included): equal digests mean equal masks."""
    h = hashlib.blake2b(digest_size=16)
    h.update(np.asarray(mask.shape, dtype=np.int64).tobytes())
    h.update(np.packbits(mask).tobytes())
    return h.digest()


@dataclass(frozen=True)
class _CacheEntry:
    """A stored field and what it was computed from."""

    sources_key: tuple[object, ...]
    """Grid shape, cell size and the digest of the source cells (goal and traversable)."""
    box_key: bytes
    """Digest of the traversable cells inside the field's box."""
    goal_key: bytes
    """Digest of the goal mask, to seed the next box size from this field."""
    field: MapDistanceField


class DistanceFieldCache:
    """Cropped, certified distance fields, reused while the map inside the box is unchanged.

    A cropped field depends only on the source cells (all inside its box) and on the
    traversable cells inside its box, so an entry is reused when the digests of both match,
    even if the map changed elsewhere, and when it is certified for the agent's new cell;
    otherwise a new field is marched. Digests hash the content, not the object identity: a
    caller may refill one array in place between calls.

    Args:
        max_entries: fields kept (least recently used dropped).
        slack_m: margin of the crop certificate, metres (covers FMM discretisation error).
        detour_ratio: expected path length over straight-line distance, minus one, for the
            first box when nothing better is known.
    """

    def __init__(self, max_entries: int = 4, slack_m: float = 0.2, detour_ratio: float = 0.1):
        self.max_entries = max_entries
        self.slack_m = slack_m
        self.detour_ratio = detour_ratio
        self._entries: list[_CacheEntry] = []
        self.hits = 0
        """Calls answered from a stored field."""
        self.marches = 0
        """Fast Marching runs so far (a miss may need more than one)."""

    def clear(self) -> None:
        """Forget every stored field (e.g. at the start of an episode)."""
        self._entries.clear()

    def field_near(
        self,
        traversable: BoolArray,
        goal: BoolArray,
        cell_m: float,
        agent_ij: tuple[int, int],
        radius_cells: int,
    ) -> MapDistanceField:
        """A field whose values within ``radius_cells`` of the agent equal the full field's.

        Args:
            traversable: (H, W) bool, True where the agent may be.
            goal: (H, W) bool, True on goal cells.
            cell_m: cell edge, metres.
            agent_ij: the agent's cell (inside the grid).
            radius_cells: how far from the agent the caller reads the field.

        Returns:
            The field; exact (equal to :func:`fmm_distance`) at the cells within
            ``radius_cells`` of the agent no farther from the goal than the agent plus
            ``radius_cells`` cells; ``inf`` at the agent means no path exists.

        Raises:
            EmptyGoalError: ``goal`` has no True cell.
            PlannerInputError: bad shapes, dtypes, or an agent cell outside the grid.
        """
        _check_masks(traversable, goal, cell_m)
        if not (0 <= agent_ij[0] < goal.shape[0] and 0 <= agent_ij[1] < goal.shape[1]):
            raise PlannerInputError(f"agent cell {agent_ij} is outside the {goal.shape} grid")
        if not goal.any():
            raise EmptyGoalError("the goal mask is empty")
        sources = goal & traversable
        sources_key = (goal.shape, cell_m, mask_digest(sources))
        cached = self._lookup(sources_key, traversable, agent_ij, radius_cells)
        if cached is not None:
            self.hits += 1
            return cached
        goal_key = mask_digest(goal)
        field = self._compute(traversable, sources, cell_m, agent_ij, radius_cells, goal_key)
        box_key = mask_digest(np.ascontiguousarray(traversable[field.box.slices()]))
        self._entries.append(_CacheEntry(sources_key, box_key, goal_key, field))
        del self._entries[: -self.max_entries]
        return field

    def _lookup(
        self,
        sources_key: tuple[object, ...],
        traversable: BoolArray,
        agent_ij: tuple[int, int],
        radius_cells: int,
    ) -> MapDistanceField | None:
        for k in range(len(self._entries) - 1, -1, -1):
            entry = self._entries[k]
            if entry.sources_key != sources_key:
                continue
            if not entry.field.is_exact_near(agent_ij, radius_cells, self.slack_m):
                continue
            box_trav = np.ascontiguousarray(traversable[entry.field.box.slices()])
            if mask_digest(box_trav) == entry.box_key:
                self._entries.append(self._entries.pop(k))
                return entry.field
        return None

    def _first_path_guess_m(
        self,
        goal_key: bytes,
        agent_ij: tuple[int, int],
        sources_bbox: tuple[int, int, int, int],
        cell_m: float,
    ) -> float:
        """Expected agent-to-goal path: the last same-goal field's value, else line + detour."""
        for entry in reversed(self._entries):
            if entry.goal_key == goal_key:
                previous_m = entry.field.at(*agent_ij)
                if math.isfinite(previous_m):
                    return previous_m * (1.0 + 0.5 * self.detour_ratio)
                break
        gi0, gi1, gj0, gj1 = sources_bbox
        d_i = max(gi0 - agent_ij[0], agent_ij[0] - gi1, 0)
        d_j = max(gj0 - agent_ij[1], agent_ij[1] - gj1, 0)
        return math.hypot(d_i, d_j) * cell_m * (1.0 + self.detour_ratio)

    def _compute(
        self,
        traversable: BoolArray,
        sources: BoolArray,
        cell_m: float,
        agent_ij: tuple[int, int],
        radius_cells: int,
        goal_key: bytes,
    ) -> MapDistanceField:
        sources_bbox = goal_bbox_of(sources)
        if sources_bbox is None:
            return fmm_distance_cropped(traversable, sources, cell_m, CropBox.full(sources.shape))
        guess_m = self._first_path_guess_m(goal_key, agent_ij, sources_bbox, cell_m)
        extra_m = 2.0 * radius_cells * cell_m + self.slack_m
        for _ in range(_MAX_CROP_ATTEMPTS):
            need_m = guess_m + extra_m + cell_m
            box = box_for_path_length(
                agent_ij, sources_bbox, need_m / cell_m, radius_cells + 1, sources.shape
            )
            field = fmm_distance_cropped(traversable, sources, cell_m, box, narrow_m=need_m)
            self.marches += 1
            if field.is_exact_near(agent_ij, radius_cells, self.slack_m):
                return field
            d_agent = field.at(*agent_ij)
            guess_m = d_agent if math.isfinite(d_agent) else 2.0 * guess_m
        self.marches += 1
        return fmm_distance_cropped(traversable, sources, cell_m, CropBox.full(sources.shape))
