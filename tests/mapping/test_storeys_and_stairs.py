"""Storeys from the elevation, stairs from surface heights, on tiny hand-made grids."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from fsenav.mapping.floors import (
    FloorConfig,
    flat_cells,
    graph_components,
    refine_floor,
    stairs_and_furniture,
    stairs_cells,
    stairway_cells,
    storey_at,
    surface_heights,
)
from fsenav.mapping.projection import FramePoints

CONFIG = FloorConfig()


TWO = {0: 0.0, 1: 2.7}
"""Floors of the hand-built two-storey house."""


@pytest.mark.parametrize(
    ("elevation_m", "floors_m", "expected"),
    [
        (1.26, {0: 0.0}, 0),  # a landing half-way up a 2.7 m storey stays below
        (1.44, {0: 0.0}, 1),  # the first tread above it is more than 1.35 m up: new storey
        (1.44, TWO, 1),  # nearer 2.7 than 0
        (1.26, TWO, 0),  # coming down: nearer 0
        (-1.4, {0: 0.0}, -1),  # below the start's storey
        (5.4, TWO, 2),  # beyond the top floor by more than half a storey
        (2.2, {0: 0.0, 1: 3.15}, 1),  # a high landing of a 3.15 m storey: the upper one
    ],
)
def test_storey_at_is_the_nearest_floor_or_a_new_one(
    elevation_m: float, floors_m: dict[int, float], expected: int
) -> None:
    assert storey_at(elevation_m, floors_m, CONFIG) == expected


def _storeys(
    trace_m: list[float], floors_m: dict[int, float], start: int, hysteresis: bool
) -> list[int]:
    """The storey after each elevation of ``trace_m``, each decision from the last."""
    storey, out = start, []
    for elevation_m in trace_m:
        storey = storey_at(elevation_m, floors_m, CONFIG, storey if hysteresis else None)
        out.append(storey)
    return out


HOMES = {0: 0.0, 1: 2.989}
"""Floors of a homes house whose landing (1.494 m) is half a storey up: risers of 0.187 m."""


def test_stepping_across_the_half_way_height_keeps_the_storey() -> None:
    """Coming down a homes stair to its landing and stepping back and forth between the
    landing (1.494 m, 0.001 m nearer the ground floor) and the tread above it: without
    hysteresis every step flips the storey; with it (0.25 m) the agent stays on storey 1
    until the tread below the landing (1.308 m, 0.373 m nearer the ground), then on 0 while
    it steps back onto the landing; climbing again, storey 1 only on the tread above it."""
    down = [2.802, 1.681, 1.494, 1.681, 1.494, 1.681, 1.494, 1.308, 1.494, 1.308, 1.121]
    assert _storeys(down, HOMES, 1, hysteresis=False) == [1, 1, 0, 1, 0, 1, 0, 0, 0, 0, 0]
    assert _storeys(down, HOMES, 1, hysteresis=True) == [1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0]
    up = [1.121, 1.308, 1.494, 1.308, 1.494, 1.681, 1.494, 1.681, 1.868]
    assert _storeys(up, HOMES, 0, hysteresis=True) == [0, 0, 0, 0, 0, 1, 1, 1, 1]


def test_refine_floor_takes_the_level_farthest_from_the_entry() -> None:
    """A storey reached from the ground (entry 0) is guessed at 2.7 m: a level landing at
    2.22 m is taken first (within 0.5 m of the guess), the real floor at 3.15 m replaces it
    (farther from the entry), a later level at 2.22 m does not; 1.49 m is too far from the
    guess to be a floor."""
    floor_m = refine_floor(1.49, 2.7, 2.7, 0.0, CONFIG)
    assert floor_m == 2.7
    floor_m = refine_floor(2.22, 2.7, floor_m, 0.0, CONFIG)
    assert floor_m == 2.22
    floor_m = refine_floor(3.15, 2.7, floor_m, 0.0, CONFIG)
    assert floor_m == 3.15
    assert refine_floor(2.22, 2.7, floor_m, 0.0, CONFIG) == 3.15


def _staircase(rows: int = 20, cols: int = 40) -> np.ndarray:
    """Floor (0 m) for columns 0-4, then treads 0.18 m higher every 5 columns (0.18 ... 0.9
    m on columns 5-29), floor again beyond; rows 5-14 only (a 0.5 m wide flight)."""
    h = np.zeros((rows, cols), np.float32)
    for k in range(5):
        h[5:15, 5 + 5 * k : 10 + 5 * k] = 0.18 * (k + 1)
    return h


def test_a_staircase_is_stairs_up() -> None:
    """Five treads of 0.18 m from the floor: every tread cell is +1, nothing else is."""
    h = _staircase()
    stairs = stairs_cells(h, np.zeros(h.shape, bool), CONFIG)
    expected = np.zeros(h.shape, np.int8)
    expected[5:15, 5:30] = 1
    assert np.array_equal(stairs, expected)


def test_furniture_and_walls_are_not_stairs() -> None:
    """A 0.45 m seat (a single level starting above two risers), a 0.9 m table top and a wall
    of cells marked tall, even touching the stair's top tread: no stairs but the flight."""
    h = _staircase()
    h[0:3, 0:10] = 0.45  # seat
    h[16:19, 30:38] = 0.9  # table top
    tall = np.zeros(h.shape, bool)
    h[15, 5:35] = 0.83  # a wall beside the flight, at camera height
    tall[15, 5:35] = True
    stairs = stairs_cells(h, tall, CONFIG)
    assert int((stairs == 1).sum()) == 250 and not stairs[:5].any() and not stairs[15:].any()


def test_a_stair_seen_only_from_its_third_tread_is_still_stairs() -> None:
    """The first two treads unseen (NaN, under the camera): the flight starts at 0.54 m, above
    ``max_foot_m`` (0.4): not stairs; seen from 0.36 m: stairs."""
    h = _staircase()
    h[5:15, 5:15] = np.nan
    assert not stairs_cells(h, np.zeros(h.shape, bool), CONFIG).any()
    h[5:15, 10:15] = 0.36
    assert int((stairs_cells(h, np.zeros(h.shape, bool), CONFIG) == 1).sum()) == 200


def test_one_unseen_column_does_not_cut_a_flight() -> None:
    """An unseen column (NaN) inside a tread: the cells either side are still joined."""
    h = _staircase()
    h[5:15, 22] = np.nan
    assert int((stairs_cells(h, np.zeros(h.shape, bool), CONFIG) == 1).sum()) == 240


def test_stairs_going_down_are_minus_one() -> None:
    """The staircase below the floor (a stairwell seen from above) is -1."""
    h = -_staircase()
    stairs = stairs_cells(h, np.zeros(h.shape, bool), CONFIG)
    assert int((stairs == -1).sum()) == 250 and not (stairs == 1).any()


def _bed(rows: int = 50, cols: int = 50) -> np.ndarray:
    """A bed on the floor: a 0.3 m frame rim round a 0.5 m mattress (rows 6-43, columns
    6-37: 1.6 x 1.9 m), 0.6 m pillows on columns 38-41 and a 0.8 m headboard on 42-43 (what
    the homes world's beds look like in surface heights: riser-sized steps to a wide top)."""
    h = np.zeros((rows, cols), np.float32)
    h[5:45, 5:45] = 0.3
    h[6:44, 6:38] = 0.5
    h[6:44, 38:42] = 0.6
    h[6:44, 42:44] = 0.8
    return h


def test_a_bed_rising_in_riser_sized_steps_is_furniture_not_stairs() -> None:
    """The bed is one set of off-floor cells rising 0.8 m from a 0.3 m foot, which the rules
    of old took for stairs up; its mattress holds 0.4 m flat patches, so it is furniture:
    no stair cell, every one of its 1,600 cells marked furniture."""
    h = _bed()
    assert (stairs_cells(h, np.zeros(h.shape, bool), FloorConfig(flat_patch_cells=100)) == 1).all(
        where=h > 0
    )
    labels, furniture = stairs_and_furniture(h, np.zeros(h.shape, bool), CONFIG)
    assert not labels.any()
    assert int(furniture.sum()) == 1600 and np.array_equal(furniture, h > 0)


def test_the_highest_tread_seen_from_the_floor_makes_no_flat_patch() -> None:
    """Four treads of 0.195 m seen from the floor, the fourth (0.78 m) followed by the next
    riser seen up to 0.8 m only (the rest above the camera's cut, or hidden) and nothing
    beyond: the fourth tread and that riser make a patch within ``flat_tolerance_m``, but
    above ``flat_max_m``, so the flight stays stairs (with ``flat_max_m`` 0.9 it would be
    furniture)."""
    h = np.full((20, 40), np.nan, np.float32)
    h[:, :5] = 0.0
    for k in range(4):
        h[5:15, 5 + 5 * k : 10 + 5 * k] = 0.195 * (k + 1)
    h[5:15, 25] = 0.8
    assert int((stairs_cells(h, np.zeros(h.shape, bool), CONFIG) == 1).sum()) == 210
    high = FloorConfig(flat_max_m=0.9)
    assert not stairs_cells(h, np.zeros(h.shape, bool), high).any()


def test_an_unseen_cell_breaks_a_flat_patch() -> None:
    """``flat_seen_share`` 1: a mattress with one unseen cell in every 6 x 6 patch (a grid of
    holes every fifth row and column) is no longer furniture; ``flat_seen_share`` 0.9
    tolerates the holes."""
    h = _bed()
    h[6:44:5, 6:38:5] = np.nan
    assert (stairs_cells(h, np.zeros(h.shape, bool), CONFIG) == 1).any()
    lenient = FloorConfig(flat_seen_share=0.9)
    assert not stairs_cells(h, np.zeros(h.shape, bool), lenient).any()


def test_no_flat_patch_on_a_flight_or_its_high_landing() -> None:
    """Treads 0.25 m deep (five cells) never hold a 6-cell flat patch, and the landing (a
    flat 1 x 1 m stretch) is 1.26 m up, beyond ``flat_max_m``: a flight of seven treads,
    its landing and a second flight are all stairs; the same landing at 0.54 m makes the
    whole set furniture."""
    h = np.zeros((30, 80), np.float32)
    for k in range(7):
        h[5:25, 5 + 5 * k : 10 + 5 * k] = 0.18 * (k + 1)
    h[5:25, 40:60] = 1.26
    for k in range(4):
        h[5:25, 60 + 5 * k : 65 + 5 * k] = 1.26 + 0.18 * (k + 1)
    off = np.isfinite(h) & (h > CONFIG.floor_tolerance_m)
    assert not flat_cells(h, np.isfinite(h), off, CONFIG)[:, :40].any()
    assert int((stairs_cells(h, np.zeros(h.shape, bool), CONFIG) == 1).sum()) == 20 * 75
    low = np.zeros((30, 80), np.float32)  # two treads, the landing at 0.54 m, two treads
    low[5:25, 5:10], low[5:25, 10:15], low[5:25, 15:35] = 0.18, 0.36, 0.54
    low[5:25, 35:40], low[5:25, 40:45] = 0.72, 0.9
    assert not stairs_cells(low, np.zeros(h.shape, bool), CONFIG).any()


def test_a_marked_cell_makes_its_whole_set_furniture() -> None:
    """A staircase-like set (the five treads) with one cell the semantic map gives a category
    is furniture: no stair label, all its 250 cells marked; unmarked, it is stairs."""
    h = _staircase()
    marked = np.zeros(h.shape, bool)
    marked[10, 12] = True
    labels, furniture = stairs_and_furniture(h, np.zeros(h.shape, bool), CONFIG, marked)
    assert not labels.any() and int(furniture.sum()) == 250
    assert int((stairs_cells(h, np.zeros(h.shape, bool), CONFIG) == 1).sum()) == 250


def test_stairway_cells_are_the_top_nearest_the_agent() -> None:
    """The top tread (0.9 m, columns 25-29): its four cells nearest the agent at (10, 40), on
    its last column;
    with those columns excluded, the 0.72 m tread's nearest; only stairs going down: none."""
    h = _staircase()
    stairs = stairs_cells(h, np.zeros(h.shape, bool), CONFIG)
    allowed = np.ones(h.shape, bool)
    cells = stairway_cells(h, stairs, allowed, CONFIG, (10.0, 40.0))
    assert sorted(cells.tolist()) == [[8, 29], [9, 29], [10, 29], [11, 29]]
    allowed[:, 25:] = False
    assert stairway_cells(h, stairs, allowed, CONFIG, (10.0, 40.0)).tolist()[0] == [9, 24]
    assert stairway_cells(h, stairs, allowed, CONFIG, (10.0, 40.0), direction=-1).shape == (0, 2)


def test_surface_heights_keep_the_top_below_the_camera_and_mark_faces() -> None:
    """Cell (0, 0): points at 0.1 and 0.5 m (a face): surface 0.5, tall; cell (0, 1): 0.3 and
    0.35 m: surface 0.35, not tall; cell (1, 1): a point at 1.0 m, above the camera (0.88 m
    less 0.05): never seen. A second frame only raises a surface."""
    n = 5
    points = FramePoints(
        pixel=np.arange(n),
        x_m=np.zeros(n),
        y_m=np.zeros(n),
        height_m=np.array([0.1, 0.5, 0.3, 0.35, 1.0]),
        range_m=np.ones(n),
    )
    ij = (np.array([0, 0, 0, 0, 1]), np.array([0, 0, 1, 1, 1]))
    surface = np.full((2, 2), np.nan, np.float32)
    tall = np.zeros((2, 2), bool)
    surface_heights(points, 0.88, np.ones(n, bool), ij, surface, tall, CONFIG)
    assert surface[0, 0] == pytest.approx(0.5) and surface[0, 1] == pytest.approx(0.35)
    assert np.isnan(surface[1, 1]) and np.isnan(surface[1, 0])
    assert tall.tolist() == [[True, False], [False, False]]
    low = FramePoints(
        pixel=np.arange(1), x_m=np.zeros(1), y_m=np.zeros(1), height_m=np.array([0.2]),
        range_m=np.ones(1),
    )  # fmt: skip
    surface_heights(low, 0.88, np.ones(1, bool), (ij[0][2:3], ij[1][2:3]), surface, tall, CONFIG)
    assert surface[0, 1] == pytest.approx(0.35)


STEPS = (((0, 1), None), ((1, 0), None), ((0, 2), (0, 1)), ((2, 0), (1, 0)))
"""Neighbour offsets of a stair cell, and the cell between that must be unseen (or None)."""


def _flood(
    start: tuple[int, int], surface_m: np.ndarray, off: np.ndarray, seen: np.ndarray, riser: float
) -> list[tuple[int, int]]:
    """The off-floor cells linked to ``start`` (marked in ``seen``), by plain loops."""
    height, width = surface_m.shape
    inside = lambda c: 0 <= c[0] < height and 0 <= c[1] < width  # noqa: E731
    component, todo = [], [start]
    seen[start] = True
    while todo:
        i, j = todo.pop()
        component.append((i, j))
        for (di, dj), gap in STEPS:
            for sgn in (1, -1):
                b = (i + sgn * di, j + sgn * dj)
                g = None if gap is None else (i + sgn * gap[0], j + sgn * gap[1])
                ok = inside(b) and off[b] and not seen[b]
                ok = ok and (g is None or not np.isfinite(surface_m[g]))
                if ok and abs(float(surface_m[i, j]) - float(surface_m[b])) <= riser:
                    seen[b] = True
                    todo.append(b)
    return component


def _flat_by_loops(surface_m: np.ndarray, off: np.ndarray, config: FloorConfig) -> np.ndarray:
    """flat_cells written as plain loops over each cell's patch (scipy's window: ``k // 2``
    cells before the centre, the rest after)."""
    height, width = surface_m.shape
    k = config.flat_patch_cells
    known = np.isfinite(surface_m)
    out = np.zeros(off.shape, bool)
    if min(off.shape) < k:
        return out
    for i in range(height):
        for j in range(width):
            if not off[i, j] or abs(float(surface_m[i, j])) > config.flat_max_m:
                continue
            rows = range(i - k // 2, i - k // 2 + k)
            cols = range(j - k // 2, j - k // 2 + k)
            if min(rows) < 0 or min(cols) < 0 or max(rows) >= height or max(cols) >= width:
                continue
            patch = [(a, b) for a in rows for b in cols]
            if any(known[c] and not off[c] for c in patch):
                continue
            values = [float(surface_m[c]) for c in patch if off[c]]
            share = len(values) / (k * k)
            out[i, j] = share >= config.flat_seen_share - 1e-6 and (
                max(values) - min(values) <= config.flat_tolerance_m
            )
    return out


def _sign(values: list[float], config: FloorConfig, furniture: bool = False) -> int:
    lo, hi = min(values), max(values)
    if len(values) < config.min_cells or furniture:
        return 0
    if 0 < lo <= config.max_foot_m and hi >= config.min_rise_m:
        return 1
    if -config.max_foot_m <= hi < 0 and lo <= -config.min_rise_m:
        return -1
    return 0


def _stairs_by_loops(surface_m: np.ndarray, tall: np.ndarray, config: FloorConfig) -> np.ndarray:
    """stairs_cells written as plain loops: flood fill over off-floor cells, then the rules."""
    known = np.isfinite(surface_m)
    off = known & ~tall & (np.abs(np.where(known, surface_m, 0.0)) > config.floor_tolerance_m)
    out = np.zeros(surface_m.shape, np.int8)
    seen = np.zeros(surface_m.shape, bool)
    flat = _flat_by_loops(surface_m, off, config)
    for start in zip(*np.nonzero(off), strict=True):
        if not seen[start]:
            component = _flood(start, surface_m, off, seen, config.max_riser_m)
            furniture = any(flat[c] for c in component)
            sign = _sign([float(surface_m[c]) for c in component], config, furniture)
            for c in component:
                out[c] = sign
    return out


def _random_grid(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, FloorConfig]:
    """A random grid of treads, floor, unseen and tall cells with a flat block in half of
    them, and a config drawn with it (up to 30 x 30 cells, noisy heights, 1-8 cells a
    staircase at least, flat patches of 2-4 cells)."""
    levels = [np.nan, 0.0, 0.05, 0.18, 0.36, 0.54, 0.72, -0.18, -0.36, -0.54, -0.72, 0.9]
    share = [0.2, 0.3, 0.05, 0.07, 0.07, 0.07, 0.07, 0.04, 0.04, 0.04, 0.04, 0.01]
    height, width = (int(v) for v in rng.integers(1, 31, 2))
    h = rng.choice(levels, size=(height, width), p=share).astype(np.float32)
    if rng.random() < 0.5:  # a flat block (a furniture top) somewhere
        i, j, size = (int(v) for v in rng.integers(0, 25, 3) % [height, width, 6])
        h[i : i + size + 2, j : j + size + 2] = rng.choice([0.36, 0.54])
    h += (rng.normal(0, 0.02, h.shape) * (rng.random(h.shape) < 0.5)).astype(np.float32)
    tall = rng.random(h.shape) < 0.05
    config = FloorConfig(
        min_cells=int(rng.integers(1, 9)), flat_patch_cells=int(rng.integers(2, 5))
    )
    return h, tall, config


def test_stairs_cells_agrees_with_plain_loops_on_random_grids() -> None:
    """On 60 random grids of treads, floor, unseen and tall cells (up to 30 x 30, noisy
    heights, 1-8 cells a staircase at least, flat patches of 2-4 cells), the vectorised
    stairs_cells labels every cell as the flood fill does, at least a third of the grids
    hold stairs and at least a tenth a set that only its flat patch (half the grids get a
    flat block) makes furniture."""
    rng = np.random.default_rng(7)
    with_stairs = with_flat = 0
    for _ in range(60):
        h, tall, config = _random_grid(rng)
        expected = _stairs_by_loops(h, tall, config)
        assert np.array_equal(stairs_cells(h, tall, config), expected)
        with_stairs += bool(expected.any())
        no_flat = replace(config, flat_patch_cells=100)
        with_flat += bool((_stairs_by_loops(h, tall, no_flat) != expected).any())
    assert with_stairs >= 20 and with_flat >= 6


def test_a_table_top_is_furniture_only_where_its_labels_are_cleared() -> None:
    """A 0.45 m table top of 10 x 10 cells (one level: never stairs) beside the bed: judged
    for every cell, both are furniture; with no cell to clear only the bed is (it rises like
    stairs, so it is judged anyway), and with one table cell to clear the table is too."""
    h = np.zeros((50, 70), np.float32)
    h[:, :50] = _bed()
    h[20:30, 55:65] = 0.45
    tall = np.zeros(h.shape, bool)
    table = np.zeros(h.shape, bool)
    table[20:30, 55:65] = True
    _, every = stairs_and_furniture(h, tall, CONFIG)
    assert np.array_equal(every, (h > 0) & (h < 0.9))
    _, none = stairs_and_furniture(h, tall, CONFIG, clears=np.zeros(h.shape, bool))
    assert np.array_equal(none, every & ~table)
    one = np.zeros(h.shape, bool)
    one[25, 60] = True
    labels, some = stairs_and_furniture(h, tall, CONFIG, clears=one)
    assert np.array_equal(some, every) and not labels.any()


def test_restricted_judgements_agree_with_the_whole_one_on_random_grids() -> None:
    """On 60 random grids with random marks: the labels do not depend on ``clears``, the
    furniture mask agrees with the whole judgement on every cell to clear and is never wider;
    marks as category channels (any > 0) judge as the boolean marks do; ``flat_cells`` asked
    about some cells answers for them as over the whole grid; and a grid padded with unseen
    cells gets the same labels on the grid (what judging only a window's seen box relies
    on). At least a tenth of the grids hold a furniture set that the restriction skips."""
    rng = np.random.default_rng(11)
    skipped = 0
    for _ in range(60):
        h, tall, config = _random_grid(rng)
        marked = rng.random(h.shape) < 0.01
        channels = np.stack([marked & (rng.random(h.shape) < 0.5), marked]).astype(np.float32)
        clears = rng.random(h.shape) < 0.05
        labels, furniture = stairs_and_furniture(h, tall, config, marked)
        some_labels, some = stairs_and_furniture(h, tall, config, channels, clears)
        assert np.array_equal(some_labels, labels)
        assert np.array_equal(some[clears], furniture[clears]) and not (some & ~furniture).any()
        skipped += bool((furniture & ~some).any())
        known = np.isfinite(h)
        off = known & ~tall & (np.abs(np.where(known, h, 0.0)) > config.floor_tolerance_m)
        everywhere = flat_cells(h, known, off, config)
        assert np.array_equal(flat_cells(h, known, off, config, clears), everywhere & clears)
        padded = np.pad(h, 7, constant_values=np.nan)
        padded_tall = np.pad(tall, 7)
        whole = stairs_cells(padded, padded_tall, config)[7:-7, 7:-7]
        assert np.array_equal(whole, stairs_cells(h, tall, config))
    assert skipped >= 6


def test_surface_heights_agree_with_a_plain_loop_on_random_points() -> None:
    """300 random points on a 12 x 9 grid (a third above the camera's cut, some off the map),
    fused into surfaces seen before on some cells: every cell's surface is the highest of
    its old surface and its points below the cut, and it is tall where its points below the
    cut span more than ``max_riser_m`` (or was tall already), as plain loops say; some
    cells become tall and some seen surfaces rise."""
    rng = np.random.default_rng(3)
    n, shape, camera_m = 300, (12, 9), 0.88
    points = FramePoints(
        pixel=np.arange(n),
        x_m=np.zeros(n),
        y_m=np.zeros(n),
        height_m=rng.uniform(-0.5, 1.2, n),
        range_m=np.ones(n),
    )
    ij = (rng.integers(0, shape[0], n), rng.integers(0, shape[1], n))
    keep = rng.random(n) < 0.9
    surface = np.where(rng.random(shape) < 0.3, 0.2, np.nan).astype(np.float32)
    tall = rng.random(shape) < 0.1
    before_surface, before_tall = surface.copy(), tall.copy()
    expected_surface, expected_tall = surface.copy(), tall.copy()
    for cell in np.ndindex(*shape):
        on = keep & (ij[0] == cell[0]) & (ij[1] == cell[1])
        values = points.height_m[on & (points.height_m < camera_m - CONFIG.below_camera_margin_m)]
        values = values.astype(np.float32)
        if len(values):
            expected_surface[cell] = np.fmax(expected_surface[cell], values.max())
            expected_tall[cell] |= values.max() - values.min() > CONFIG.max_riser_m
    surface_heights(points, camera_m, keep, ij, surface, tall, CONFIG)
    assert np.array_equal(surface, expected_surface, equal_nan=True)
    assert np.array_equal(tall, expected_tall)
    assert (tall & ~before_tall).any() and (surface > np.nan_to_num(before_surface, nan=9)).any()


def test_graph_components_of_a_hand_made_graph() -> None:
    """Six nodes, edges 0-3, 5-3 and 2-1 (one twice, one a loop on 4): three sets, numbered
    by their lowest node ({0, 3, 5} 0, {1, 2} 1, {4} 2); no edge at all: one set a node."""
    a, b = np.array([0, 5, 2, 1, 4]), np.array([3, 3, 1, 2, 4])
    count, labels = graph_components(6, a, b)
    assert count == 3 and labels.tolist() == [0, 1, 1, 0, 2, 0]
    empty = np.zeros(0, np.int64)
    count, labels = graph_components(3, empty, empty)
    assert count == 3 and labels.tolist() == [0, 1, 2]


def test_graph_components_agree_with_scipy_on_random_graphs() -> None:
    """On 200 random graphs (1-300 nodes, 0-2 edges a node, nodes numbered at random, as
    well as grid graphs of long snaking sets numbered row by row): the same sets and labels
    as scipy's ``connected_components``, and some graphs hold a set of 50 nodes or more."""
    rng = np.random.default_rng(5)
    large = 0
    for trial in range(200):
        if trial % 2:
            n = int(rng.integers(1, 301))
            m = int(rng.integers(0, 2 * n + 1))
            a, b = rng.integers(0, n, m), rng.integers(0, n, m)
        else:  # a grid's 4-neighbours, most of the edges kept: snakes and blobs
            side = int(rng.integers(2, 25))
            ids = np.arange(side * side).reshape(side, side)
            a = np.concatenate([ids[:, :-1].ravel(), ids[:-1].ravel()])
            b = np.concatenate([ids[:, 1:].ravel(), ids[1:].ravel()])
            keep = rng.random(len(a)) < 0.6
            a, b, n = a[keep], b[keep], side * side
        expected = connected_components(coo_matrix((np.ones(len(a)), (a, b)), (n, n)), False)
        count, labels = graph_components(n, a, b)
        assert count == expected[0] and np.array_equal(labels, expected[1])
        large += bool(np.bincount(labels).max() >= 50)
    assert large >= 20
