"""Storeys from the elevation, stairs from surface heights, on tiny hand-made grids."""

from __future__ import annotations

import numpy as np
import pytest

from fsenav.mapping.floors import (
    FloorConfig,
    refine_floor,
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


def _sign(values: list[float], config: FloorConfig) -> int:
    lo, hi = min(values), max(values)
    if len(values) < config.min_cells:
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
    for start in zip(*np.nonzero(off), strict=True):
        if not seen[start]:
            component = _flood(start, surface_m, off, seen, config.max_riser_m)
            sign = _sign([float(surface_m[c]) for c in component], config)
            for c in component:
                out[c] = sign
    return out


def test_stairs_cells_agrees_with_plain_loops_on_random_grids() -> None:
    """On 60 random grids of treads, floor, unseen and tall cells (up to 30 x 30, noisy
    heights, 1-8 cells a staircase at least), the vectorised stairs_cells labels every cell
    as the flood fill does, and at least a third of the grids hold stairs."""
    rng = np.random.default_rng(7)
    levels = [np.nan, 0.0, 0.05, 0.18, 0.36, 0.54, 0.72, -0.18, -0.36, -0.54, -0.72, 0.9]
    share = [0.2, 0.3, 0.05, 0.07, 0.07, 0.07, 0.07, 0.04, 0.04, 0.04, 0.04, 0.01]
    with_stairs = 0
    for _ in range(60):
        height, width = (int(v) for v in rng.integers(1, 31, 2))
        h = rng.choice(levels, size=(height, width), p=share).astype(np.float32)
        h += (rng.normal(0, 0.02, h.shape) * (rng.random(h.shape) < 0.5)).astype(np.float32)
        tall = rng.random(h.shape) < 0.05
        config = FloorConfig(min_cells=int(rng.integers(1, 9)))
        expected = _stairs_by_loops(h, tall, config)
        assert np.array_equal(stairs_cells(h, tall, config), expected)
        with_stairs += bool(expected.any())
    assert with_stairs >= 20
