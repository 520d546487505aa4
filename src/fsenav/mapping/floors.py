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
    they were then), which limits this rule, not its value. Doubled (200, ``fsenav tune grid
    ... --set new-storey-after-steps=100,200`` on a two-storey tune split, FSE, ground truth)
    it gains 2 episodes of 120, cross-floor ones losing one: within noise, so it stays."""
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
) -> CellBox | None:
    """Fuse one frame's points into ``surface_m`` (max; NaN = never seen) and ``tall``, in place;
    the box of the cells fused (None: no point was below the camera).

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
    if len(i) == 0:
        return None
    heights = points.height_m[use].astype(np.float32)
    # each hit cell's lowest and highest point, gathered on scratch arrays the size of the box
    # of the frame's cells (a frame hits its vision box at most, not the whole grid)
    box = CellBox(int(i.min()), int(j.min()), int(i.max()) + 1, int(j.max()) + 1)
    width = box.j1 - box.j0
    index = (i - box.i0) * width + (j - box.j0)
    best = np.full(box.shape[0] * width, -np.inf, np.float32)
    low = np.full(box.shape[0] * width, np.inf, np.float32)
    np.maximum.at(best, index, heights)
    np.minimum.at(low, index, heights)
    hit = np.flatnonzero(np.bincount(index, minlength=len(best)))
    rows, cols = np.divmod(hit, width)
    best, low = best[hit], low[hit]
    view = surface_m[box.slices]
    view[rows, cols] = np.fmax(view[rows, cols], best)
    tall[box.slices][rows, cols] |= best - low > config.max_riser_m
    return box


def stairs_cells(
    surface_m: NDArray[np.float32], tall: NDArray[np.bool_], config: FloorConfig
) -> NDArray[np.int8]:
    """(H, W) int8: +1 on cells of stairs going up, -1 going down, 0 elsewhere.

    Args:
        surface_m: (H, W) surface heights above the storey's floor (NaN = unknown).
        tall: (H, W) cells that held a vertical face (never stairs).
        config: the thresholds of the module docstring.
    """
    return stairs_and_furniture(surface_m, tall, config, clears=np.zeros(tall.shape, bool))[0]


def stairs_and_furniture(
    surface_m: NDArray[np.float32],
    tall: NDArray[np.bool_],
    config: FloorConfig,
    marked: NDArray[np.generic] | None = None,
    clears: NDArray[np.bool_] | None = None,
) -> tuple[NDArray[np.int8], NDArray[np.bool_]]:
    """:func:`stairs_cells`, and (H, W) bool the cells of sets found to be furniture, which a
    caller judging part of a map clears wherever they lie (a bed judged stairs from its
    first, partial view keeps no stair label beyond the part judged again).

    A set is furniture when it holds a flat patch (:func:`flat_cells`) or one of the
    ``marked`` cells (those the semantic map gives a category): a marked cell joins its
    neighbours like any other, so the parts of a bed it touches (pillows beside a mattress
    mapped as bed) go with it rather than standing alone as a flight.

    Args:
        surface_m: (H, W) surface heights above the storey's floor (NaN = unknown).
        tall: (H, W) cells that held a vertical face (never stairs).
        config: the thresholds of the module docstring.
        marked: (H, W) bool, or (C, H, W) whose cells are marked where a channel is > 0 (the
            semantic map's category channels on the same cells, read only where needed);
            None: no cell is.
        clears: (H, W) bool the cells whose labels the caller clears where their set is
            furniture; None: every cell. Only the sets holding one of them, or large and
            rising enough to be stairs, are judged for furniture (the flat-top filters and
            the marks, most of the cost, then skip the many sets of clutter that are
            neither): the furniture mask is exact on those and False on the others.
    """
    off = np.abs(surface_m) > config.floor_tolerance_m  # NaN (unseen) is never off
    off &= ~tall
    out = np.zeros(surface_m.shape, np.int8)
    flat_out = np.zeros(surface_m.shape, bool)
    cells = np.flatnonzero(off)  # row-major: the off-floor cells are few, pairs found on them
    if len(cells) == 0:
        return out, flat_out
    heights = surface_m.reshape(-1)
    count, labels = _stair_sets(cells, heights, surface_m.shape, config)
    values = heights[cells]
    hi = np.full(count, -np.inf)
    lo = np.full(count, np.inf)
    np.maximum.at(hi, labels, values)
    np.minimum.at(lo, labels, values)
    big = np.bincount(labels, minlength=count) >= config.min_cells
    up = big & (lo > 0) & (lo <= config.max_foot_m) & (hi >= config.min_rise_m)
    down = big & (hi < 0) & (hi >= -config.max_foot_m) & (lo <= -config.min_rise_m)
    judged = up | down
    if clears is None:
        judged[:] = True
    else:
        judged[labels[clears.reshape(-1)[cells]]] = True
    furniture = _furniture_sets(surface_m, off, cells, labels, judged, config, marked)
    up &= ~furniture
    down &= ~furniture
    sign = np.where(up, 1, np.where(down, -1, 0)).astype(np.int8)
    out.reshape(-1)[cells] = sign[labels]
    flat_out.reshape(-1)[cells] = furniture[labels]
    return out, flat_out


def _stair_sets(
    cells: NDArray[np.intp],
    heights_m: NDArray[np.floating],
    shape: tuple[int, int],
    config: FloorConfig,
) -> tuple[int, NDArray[np.intp]]:
    """The sets of :func:`stairs_cells` (see the module doc) as ``(count, label of each of
    the off-floor cells)``: ``cells`` ascending flat indices into ``heights_m``, the
    row-major (NaN = unseen) heights of a grid of ``shape``."""
    n = len(cells)
    height, width = shape
    ci, cj = np.divmod(cells, width)
    values = heights_m[cells]
    # each cell's neighbour right, down, and two apart across one unseen cell (right, down),
    # all four at once: (cell, step) pairs whose neighbour lies on the grid
    di, dj = np.array([0, 1, 0, 2]), np.array([1, 0, 2, 0])
    a, step = np.nonzero((ci[:, None] + di < height) & (cj[:, None] + dj < width))
    target = cells[a] + (di * width + dj)[step]
    pos = np.minimum(np.searchsorted(cells, target), n - 1)
    both = (cells[pos] == target) & (np.abs(values[a] - values[pos]) <= config.max_riser_m)
    apart = step >= 2  # the cell between must be unseen
    both[apart] &= ~np.isfinite(heights_m[(cells[a[apart]] + target[apart]) // 2])
    return graph_components(n, a[both], pos[both])


def graph_components(
    nodes: int, a: NDArray[np.integer], b: NDArray[np.integer]
) -> tuple[int, NDArray[np.intp]]:
    """Connected sets of the undirected graph on ``nodes`` nodes with edges ``(a[e], b[e])``:
    ``(count, (nodes,) label of each node)``, labels numbered by each set's lowest node.

    Each round hooks every root to the lowest root it shares an edge with, then points every
    node at its root; the rounds end when no edge joins two roots. On the few hundred
    off-floor cells of a judged box this takes a handful of array operations, where scipy's
    ``connected_components`` spent most of its millisecond building and checking sparse
    matrices.
    """
    parent = np.arange(nodes)
    while True:
        root_a, root_b = parent[a], parent[b]
        joined = root_a != root_b
        if not joined.any():
            break
        low = np.minimum(root_a[joined], root_b[joined])
        high = np.maximum(root_a[joined], root_b[joined])
        np.minimum.at(parent, high, low)
        while True:  # point every node at its root (parents only ever lower)
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand
    root = parent == np.arange(nodes)  # a set's root is its lowest node
    return int(root.sum()), (np.cumsum(root) - 1)[parent]


def _furniture_sets(
    surface_m: NDArray[np.floating],
    off: NDArray[np.bool_],
    cells: NDArray[np.intp],
    labels: NDArray[np.intp],
    judged: NDArray[np.bool_],
    config: FloorConfig,
    marked: NDArray[np.generic] | None,
) -> NDArray[np.bool_]:
    """(count,) bool: which ``judged`` sets are furniture (a flat patch or a marked cell in
    them; see :func:`stairs_and_furniture`), False for the sets not judged."""
    furniture = np.zeros(len(judged), bool)
    need = judged[labels]
    if not need.any():
        return furniture
    wanted = cells[need]
    centres = np.zeros(off.shape, bool)
    centres.reshape(-1)[wanted] = True
    known = np.isfinite(surface_m)
    flat = flat_cells(surface_m, known, off, config, centres).reshape(-1)[wanted]
    furniture[labels[need][flat]] = True
    if marked is not None:
        channels = marked[None] if marked.ndim == 2 else marked
        if len(channels):
            i, j = np.divmod(wanted, off.shape[1])
            furniture[labels[need][channels[:, i, j].max(axis=0) > 0]] = True
    return furniture


def flat_cells(
    heights_m: NDArray[np.floating],
    known: NDArray[np.bool_],
    off: NDArray[np.bool_],
    config: FloorConfig,
    centres: NDArray[np.bool_] | None = None,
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
        centres: (H, W) bool the only cells asked about (None: every cell); the others are
            False.
    """
    k = config.flat_patch_cells
    out = np.zeros(off.shape, bool)
    asked = off if centres is None else off & centres
    held = mask_box(asked)
    if min(off.shape) < k or held is None:
        return out
    # Only off-floor cells can be flat, and a filter at one reads k // 2 cells round it: the
    # box of the cells asked about widened by that is all the filters need (the same result
    # at a fraction of a judged box's cells; beyond the array's edge both read the constant).
    box = held.grown(k // 2 + 1, off.shape).slices
    out[box] = _flat_in(heights_m[box], known[box], off[box], config) & asked[box]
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
    "graph_components",
    "mask_box",
    "refine_floor",
    "seen_box",
    "stairs_and_furniture",
    "stairs_cells",
    "stairway_cells",
    "storey_at",
    "surface_heights",
]
