"""Storeys and stairs on the agent's side: which storey it stands on, and where stairs are.

The signal is the optional ``elevation`` observation (the agent's height above its start,
:data:`fsenav.core.observations.ELEVATION_KEY`), not the depth-derived floor plane: on a
staircase the floor plane under the camera is a tread, so a plane fit follows every riser and
cannot tell a landing from a floor, while the height of the base separates storeys directly.
Without the observation nothing here runs, so single-storey behaviour is unchanged.

Storeys (:func:`storey_at`, :func:`refine_floor`): storey 0 is the start's, its floor at
elevation 0. A storey first reached from below (above) has its floor ``storey_height_m``
higher (lower) until the agent walks *level* on it (a forward step that advanced without
changing the elevation; ``level_steps`` in a row: one may run along a tread) within
``floor_search_m`` of that guess: then that level is its floor
(a later level farther from the storey it came from replaces it: a landing may come first).
The agent is on the storey whose floor is nearest its elevation, or on a new one when it is
more than half ``storey_height_m`` beyond the highest (lowest) known floor; it leaves its
storey for another known one only ``storey_hysteresis_m`` nearer that one's floor (more than a
riser: an agent stepping back and forth across the half-way height keeps its storey). In the
hand-built house (2.7 m storeys, a landing at 1.26 m) the change comes on the first tread
above the landing (1.44 m) and, coming down, on the first tread below it (1.08 m: the landing
is only 0.18 m nearer the ground floor); in the homes world (storeys 2.68-3.18 m
apart, landings 1.3-2.2 m up) somewhere on the stairs, which is all the maps need: on the
stairs the agent's map takes heights above its storey's floor (the camera higher by the
agent's rise), the stairs are kept as elevations (so a refined floor changes nothing already
mapped), and on a floor everything is as without storeys.

Stairs (:func:`surface_heights` and :func:`stairs_cells`): a per-cell *surface height*, the
highest point of the cell below the camera (a tread seen from above or level; the ceiling
and whatever else is above the camera never enter, so overhead structure cannot look like a
step), fused by ``max`` over time, and a sticky *tall* mark on cells whose points in one frame
span more than ``max_riser_m`` (walls, railings, furniture faces: one cell holds the whole
vertical face; a tread or riser cell holds one riser at most). A staircase is a 4-connected
set of off-floor (``|h| > floor_tolerance_m``), not tall cells whose neighbours (or cells two
apart across an unseen one: treads seen at a grazing angle leave gaps) differ by at most
``max_riser_m``, of at least ``min_cells`` cells, starting within ``max_foot_m`` of the
floor (its first treads may be too close under the camera to be seen) and rising (or
falling) at least ``min_rise_m``: furniture tops are single levels, stairs climb a riser at
a time. A set holding a *flat* patch (:func:`flat_cells`: a ``flat_patch_cells`` square, heights
within ``flat_tolerance_m``) at most ``flat_max_m`` from the floor is furniture: a tread
is shallower than the patch and a landing is higher, while a bed's frame, mattress, pillows
and headboard rise from the floor in riser-sized steps to a top far wider than a tread (in
the homes world's two-storey houses beds drew the agent upstairs on the top storey).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from fsenav.mapping.projection import CellBox, FramePoints


@dataclass(frozen=True)
class FloorConfig:
    """Storey detection and stair mapping (used only when observations carry ``elevation``)."""

    min_storey_height_m: float = 2.4
    """Storeys are at least this far apart, metres (the homes world's 2.68-3.18 m): the largest
    elevation change one step may make (more is a height source gone wrong), and the height
    above (when on stairs) or below the storey's floor beyond which points are another
    storey's, never mapped."""
    floor_tolerance_m: float = 0.1
    """Cells whose surface is within this of the storey's floor are floor; the agent is on
    stairs when farther from its storey's floor, metres."""
    storey_height_m: float = 2.7
    """The first guess of a storey's floor above (below) the one it is reached from, metres
    (the homes world's 2.5 m walls plus a 0.2 m slab)."""
    storey_hysteresis_m: float = 0.25
    """The agent leaves its storey for another known one only where its elevation is nearer
    that storey's floor by at least this, metres: more than the tallest riser (0.196 m), so
    stepping up and down one riser across the half-way height (a landing there, as in
    homes houses whose landing is half a storey up) never flips the storey, each flip
    dropping the goal and counting a visit."""
    floor_search_m: float = 0.5
    """A level step this close to the guess is on the storey's floor, metres."""
    level_tolerance_m: float = 0.02
    """A step changing the elevation by at most this is level, metres."""
    level_steps: int = 2
    """Consecutive level steps that make a level a floor (one may cross a tread)."""
    min_advance_m: float = 0.1
    """A level step must have advanced this far in the ground plane (turns do not count:
    the agent may turn on a tread), metres."""
    max_riser_m: float = 0.22
    """Largest height step between neighbouring cells of a staircase (risers are 0.15-0.2 m),
    and largest height span of a stair cell's points in one frame, metres."""
    min_rise_m: float = 0.5
    """A staircase climbs (or descends) at least this far from the floor, metres."""
    max_foot_m: float = 0.4
    """A staircase's lowest seen cell is at most this far from the floor (two risers), metres
    (beds, seats and tables are higher)."""
    stairs_context_m: float = 2.0
    """Stairs are judged again only on the cells a frame can update (its vision box), each
    with the cells this far around them, metres (:meth:`fsenav.agent.NavAgent._stairs_local`):
    a flight crossing the box's edge keeps its foot and treads beyond it (a flight and its
    landing are at most 3 m long), else its cells inside the box, cut off from their foot,
    would lose their label."""
    min_cells: int = 20
    """Cells a staircase has at least (0.05 m2 at 5 cm)."""
    flat_patch_cells: int = 6
    """Side of the square patch of one level that no tread holds, cells (0.3 m at 5 cm;
    treads are 0.25-0.26 m deep, so the patch spans a riser on any flight; a bed, couch
    seat or desk top holds one)."""
    flat_tolerance_m: float = 0.05
    """Heights of a flat patch lie within this of each other, metres: far less than a riser
    (0.18-0.196 m); a mattress or a seat is flat to a centimetre or two."""
    flat_seen_share: float = 1.0
    """Share of a flat patch's cells that must be seen (the others unseen): all of them, as
    the highest tread seen from below is followed by unseen cells (the next tread is above
    the camera) and would otherwise make a flight furniture."""
    flat_max_m: float = 0.65
    """Only a flat patch nearer the floor than this makes furniture, metres: beds (0.5 m
    mattresses, 0.6 m pillows) and seats are lower, and landings (1.26-2.2 m in the toy and
    homes houses) and the next storey's floor are higher; so is the highest tread seen from
    the floor (the fourth, 0.72-0.78 m), whose riser, cut at the camera's height (0.83 m),
    may look nearly level with it."""
    below_camera_margin_m: float = 0.05
    """Surface points are those at least this far below the camera, metres."""
    target_cells: int = 4
    """Stair cells offered as a stairway goal: of the highest (or lowest), the nearest."""
    max_storey_visits: int = 2
    """Stairs are offered as goals to a storey entered fewer times than this (up once and
    back once for a house of two storeys)."""
    new_storey_after_steps: int = 100
    """Steps on a storey after which seen stairs to a storey never entered are chosen before
    the frontiers (a rule of their own, not the cost-utility score: a stairway's utility,
    a whole storey, is not on the map), while the goal is not on the map; stairs to a storey
    already entered are still offered only when this one is exhausted, so the agent does
    not go up and down. Without the rule stairs wait for a storey without frontiers, which
    in the homes world's two-storey houses seldom comes within 500 steps; much sooner, and a
    goal on the start's storey is left before it is found (a fifth of the 500 steps is what
    a same-floor search is given). Measured on the first cross-floor episode of each of the
    two-storey val split's 10 houses (ground truth, ``--elevation``): frontier succeeds in
    2 of 10 with and without it (one success 15 steps sooner), FSE in 0 of 10, and FSE never
    leaves its storey either way (with ``arrival_ahead_m`` as well: frontier 2 of 10 and on
    the goal's storey in 3, FSE 0 of 10 and on it in 1): the stairs are seldom seen at all
    (from their foot or top only, the sides being walled or guarded by solid panels, as
    they were then), which limits this rule, not its value."""
    arrival_ahead_m: float = 1.0
    """An agent on the stairs that brought it to its storey heads this far straight ahead
    (along the flight, to the storey's floor) rather than for the new storey's frontiers,
    metres (:meth:`fsenav.agent.NavAgent._ahead_goal`): four forward steps."""
    stairs_exclusion_m: float = 0.3
    """A reached (or unreachable) stairway goal excludes the stair cells this close, metres
    (a tread and a bit: the next goal is the next treads up)."""
    survey_min_m: float = 1.5
    """A storey without frontiers or stairs is surveyed at explored cells at least this far
    from the agent's path, metres (none left: the agent wanders as without storeys)."""
    survey_clearance_m: float = 0.3
    """A survey cell keeps this far from obstacles, metres."""
    survey_turns: int = 12
    """Turns of a look round (12 x 30 deg: a full circle): on a survey cell, on the floor of
    a storey entered for the first time (the flight may arrive facing a wall, the floor
    going on beside it, unseen), and on the stairs away from a storey with no flight seen
    onward (a landing whose next flight turns off)."""
    cue_depth_m: float = 0.2
    """A point seen this far below the storey's floor, from its floor, marks a *stairwell
    cue* on its cell, metres: a solid floor hides everything below it, so such points are
    seen through an opening (from 2-3 m, between the balusters, the stairwell's far wall
    below the floor line; its treads only from about 1.5 m beside it)."""
    cue_view_m: float = 1.5
    """A stairwell goal is a free explored cell this close to a cue, metres (whence the
    treads can be seen)."""
    cue_goals: int = 3
    """Stairwell goals offered per storey at most (each reached one excludes its
    surroundings and is looked round from)."""
    look_spot_m: float = 1.0
    """No look round is begun within this of an earlier one on the same storey, metres."""


def storey_at(
    elevation_m: float,
    floors_m: dict[int, float],
    config: FloorConfig,
    current: int | None = None,
) -> int:
    """The storey at ``elevation_m`` given the known storeys' floors (see the module doc).

    Args:
        elevation_m: the agent's elevation, metres.
        floors_m: each known storey's floor, metres.
        config: ``storey_height_m`` and ``storey_hysteresis_m``.
        current: the storey the agent stands on (None: no hysteresis). It is left for
            another known storey only when ``elevation_m`` is nearer that one's floor by at
            least ``storey_hysteresis_m``.
    """
    top, bottom = max(floors_m), min(floors_m)
    if elevation_m > floors_m[top] + 0.5 * config.storey_height_m:
        return top + 1
    if elevation_m < floors_m[bottom] - 0.5 * config.storey_height_m:
        return bottom - 1
    nearest = min(floors_m, key=lambda k: (abs(elevation_m - floors_m[k]), k))
    if current is None or current not in floors_m or nearest == current:
        return nearest
    margin_m = abs(elevation_m - floors_m[current]) - abs(elevation_m - floors_m[nearest])
    return nearest if margin_m >= config.storey_hysteresis_m else current


def refine_floor(
    elevation_m: float, guess_m: float, floor_m: float, entry_m: float, config: FloorConfig
) -> float:
    """A storey's floor after a level step at ``elevation_m`` (see the module doc).

    Args:
        elevation_m: the level step's elevation, metres.
        guess_m: the storey's first guess (``storey_height_m`` from the one it came from).
        floor_m: its floor so far (``guess_m`` until a level step was taken).
        entry_m: the floor of the storey it was first reached from.
        config: ``floor_search_m``.
    """
    if abs(elevation_m - guess_m) > config.floor_search_m:
        return floor_m
    if floor_m == guess_m or abs(elevation_m - entry_m) > abs(floor_m - entry_m):
        return elevation_m
    return floor_m


def surface_heights(
    points: FramePoints,
    camera_height_m: float,
    keep: NDArray[np.bool_],
    cell_ij: tuple[NDArray[np.int64], NDArray[np.int64]],
    surface_m: NDArray[np.float32],
    tall: NDArray[np.bool_],
    config: FloorConfig,
) -> None:
    """Fuse one frame's points into ``surface_m`` (max; NaN = never seen) and ``tall``, in place.

    Args:
        points: the frame's points, heights above the storey's floor.
        camera_height_m: the camera's height above the storey's floor for this frame.
        keep: (N,) the points in range and on the map.
        cell_ij: (N,) rows and columns of each point's cell in ``surface_m``.
        surface_m: (G, G) float32 surface heights of the storey.
        tall: (G, G) bool cells whose points once spanned more than ``max_riser_m``.
        config: the margin below the camera and the riser.
    """
    use = keep & (points.height_m < camera_height_m - config.below_camera_margin_m)
    i, j = cell_ij[0][use], cell_ij[1][use]
    flat = i * surface_m.shape[1] + j
    heights = points.height_m[use].astype(np.float32)
    if len(flat) == 0:
        return
    # the frame's points sorted by cell, then height: each cell's run starts at its lowest
    # point and ends at its highest (no full-grid scratch arrays: the frame hits few cells)
    order = np.lexsort((heights, flat))
    flat, heights = flat[order], heights[order]
    first = np.flatnonzero(np.r_[True, flat[1:] != flat[:-1]])
    last = np.r_[first[1:], len(flat)] - 1
    hit, low, best = flat[first], heights[first], heights[last]
    view = surface_m.reshape(-1)
    view[hit] = np.fmax(view[hit], best)
    tall.reshape(-1)[hit] |= best - low > config.max_riser_m


def stairs_cells(
    surface_m: NDArray[np.float32], tall: NDArray[np.bool_], config: FloorConfig
) -> NDArray[np.int8]:
    """(H, W) int8: +1 on cells of stairs going up, -1 going down, 0 elsewhere.

    Args:
        surface_m: (H, W) surface heights above the storey's floor (NaN = unknown).
        tall: (H, W) cells that held a vertical face (never stairs).
        config: the thresholds of the module docstring.
    """
    return stairs_and_furniture(surface_m, tall, config)[0]


def stairs_and_furniture(
    surface_m: NDArray[np.float32],
    tall: NDArray[np.bool_],
    config: FloorConfig,
    marked: NDArray[np.bool_] | None = None,
) -> tuple[NDArray[np.int8], NDArray[np.bool_]]:
    """:func:`stairs_cells`, and (H, W) bool the cells of sets found to be furniture, which a
    caller judging part of a map clears wherever they lie (a bed judged stairs from its
    first, partial view keeps no stair label beyond the part judged again).

    A set is furniture when it holds a flat patch (:func:`flat_cells`) or one of the
    ``marked`` cells (those the semantic map gives a category): a marked cell joins its
    neighbours like any other, so the parts of a bed it touches (pillows beside a mattress
    mapped as bed) go with it rather than standing alone as a flight.
    """
    known = np.isfinite(surface_m)
    h = np.where(known, surface_m, 0.0)
    off = known & (np.abs(h) > config.floor_tolerance_m) & ~tall
    out = np.zeros(surface_m.shape, np.int8)
    flat_out = np.zeros(surface_m.shape, bool)
    cells = np.flatnonzero(off)  # row-major: the off-floor cells are few, pairs found on them
    n = len(cells)
    if n == 0:
        return out, flat_out
    height, width = surface_m.shape
    ci, cj = np.divmod(cells, width)
    values = h.reshape(-1)[cells]
    rows, cols = [], []
    # right, down, and two apart across one unseen cell (right, down)
    for di, dj in ((0, 1), (1, 0), (0, 2), (2, 0)):
        a = np.flatnonzero((ci + di < height) & (cj + dj < width))
        pos = np.minimum(np.searchsorted(cells, cells[a] + di * width + dj), n - 1)
        both = (cells[pos] == cells[a] + di * width + dj) & (
            np.abs(values[a] - values[pos]) <= config.max_riser_m
        )
        if di == 2 or dj == 2:
            both &= ~known.reshape(-1)[cells[a] + (di // 2) * width + dj // 2]
        rows.append(a[both])
        cols.append(pos[both])
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(r), np.int8), (r, c)), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    furniture = np.zeros(count, bool)
    furniture[labels[flat_cells(h, known, off, config).reshape(-1)[cells]]] = True
    if marked is not None:
        furniture[labels[marked.reshape(-1)[cells]]] = True
    hi = np.full(count, -np.inf)
    lo = np.full(count, np.inf)
    np.maximum.at(hi, labels, values)
    np.minimum.at(lo, labels, values)
    big = (np.bincount(labels, minlength=count) >= config.min_cells) & ~furniture
    up = big & (lo > 0) & (lo <= config.max_foot_m) & (hi >= config.min_rise_m)
    down = big & (hi < 0) & (hi >= -config.max_foot_m) & (lo <= -config.min_rise_m)
    sign = np.where(up, 1, np.where(down, -1, 0)).astype(np.int8)
    out.reshape(-1)[cells] = sign[labels]
    flat_out.reshape(-1)[cells] = furniture[labels]
    return out, flat_out


def flat_cells(
    heights_m: NDArray[np.floating],
    known: NDArray[np.bool_],
    off: NDArray[np.bool_],
    config: FloorConfig,
) -> NDArray[np.bool_]:
    """(H, W) bool: off-floor cells at most ``flat_max_m`` from the floor at the centre of a
    ``flat_patch_cells`` square whose seen cells are all off-floor, at least
    ``flat_seen_share`` of it seen, with heights within ``flat_tolerance_m`` (a furniture
    top; see the module doc). Unseen cells break a patch only below ``flat_seen_share``.

    Args:
        heights_m: (H, W) heights above the storey's floor (read only where ``off``).
        known: (H, W) the seen cells.
        off: (H, W) the seen off-floor, not tall cells (another seen cell breaks a patch).
        config: the patch, its tolerance, ``flat_seen_share`` and ``flat_max_m``.
    """
    k = config.flat_patch_cells
    out = np.zeros(off.shape, bool)
    held = mask_box(off)
    if min(off.shape) < k or held is None:
        return out
    # Only off-floor cells can be flat, and a filter at one reads k // 2 cells round it: the
    # box of the off-floor cells widened by that is all the filters need (the same result at
    # a fraction of a judged box's cells; beyond the array's edge both read the constant).
    box = held.grown(k // 2 + 1, off.shape).slices
    out[box] = _flat_in(heights_m[box], known[box], off[box], config)
    return out


def _flat_in(
    heights_m: NDArray[np.floating],
    known: NDArray[np.bool_],
    off: NDArray[np.bool_],
    config: FloorConfig,
) -> NDArray[np.bool_]:
    """:func:`flat_cells` on one box (the filters over every cell of it)."""
    k = config.flat_patch_cells
    breaks = known & ~off
    top = np.where(off, heights_m, np.where(breaks, np.inf, -np.inf))
    bottom = np.where(off, heights_m, np.where(breaks, -np.inf, np.inf))
    high = ndimage.maximum_filter(top, size=k, mode="constant", cval=-np.inf)
    low = ndimage.minimum_filter(bottom, size=k, mode="constant", cval=np.inf)
    share = ndimage.uniform_filter(off.astype(np.float32), size=k, mode="constant")
    near = off & (np.abs(np.where(off, heights_m, 0.0)) <= config.flat_max_m)
    return near & (high - low <= config.flat_tolerance_m) & (share >= config.flat_seen_share - 1e-6)


def seen_box(surface_m: NDArray[np.float32]) -> CellBox | None:
    """The smallest box of cells holding every seen (finite) surface; None when none is."""
    return mask_box(np.isfinite(surface_m))


def mask_box(mask: NDArray[np.bool_]) -> CellBox | None:
    """The smallest box of cells holding every True cell of ``mask``; None when none is."""
    rows = np.flatnonzero(mask.any(axis=1))
    if len(rows) == 0:
        return None
    cols = np.flatnonzero(mask[rows[0] : rows[-1] + 1].any(axis=0))
    return CellBox(int(rows[0]), int(cols[0]), int(rows[-1]) + 1, int(cols[-1]) + 1)


def stairway_cells(
    surface_m: NDArray[np.float32],
    stairs: NDArray[np.int8],
    allowed: NDArray[np.bool_],
    config: FloorConfig,
    agent_ij: tuple[float, float],
    direction: int = 0,
) -> NDArray[np.int64]:
    """(k, 2) cells to head for to change storey: the top of the farthest-climbed stairs.

    Among ``allowed`` stair cells (only up, ``direction`` +1, or down, -1, when asked), those
    within ``floor_tolerance_m`` of the largest ``|height|`` (the next floor where the stairs
    arrive there), the ``target_cells`` nearest to ``agent_ij`` (the floor beyond the stairs
    stretches far; its near edge is the stairs' top); (0, 2) when there is none.
    """
    wanted = stairs != 0 if direction == 0 else stairs == direction
    cells = np.argwhere(wanted & allowed)
    if len(cells) == 0:
        return cells.astype(np.int64)
    rise = np.abs(surface_m[cells[:, 0], cells[:, 1]])
    top = cells[rise >= rise.max() - config.floor_tolerance_m]
    away = np.hypot(top[:, 0] + 0.5 - agent_ij[0], top[:, 1] + 0.5 - agent_ij[1])
    order = np.argsort(away, kind="stable")[: config.target_cells]
    return top[order].astype(np.int64)


__all__ = [
    "FloorConfig",
    "flat_cells",
    "mask_box",
    "refine_floor",
    "seen_box",
    "stairs_and_furniture",
    "stairs_cells",
    "stairway_cells",
    "storey_at",
    "surface_heights",
]
