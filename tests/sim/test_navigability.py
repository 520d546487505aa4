"""Navigable grids and geodesic distances on hand-built rooms with known geometry."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fsenav.sim.navigability import NavGrid, NavGridConfig, NoNavigableTargetError
from fsenav.sim.toy_scenes import open_room, walled_room

OPEN = NavGrid.from_scene(open_room(6.0, 4.0))
WALLED = NavGrid.from_scene(walled_room(6.0, 4.0, wall_x_m=3.0, gap_z_m=(0.0, 1.0)))


def test_navigable_band_is_room_minus_agent_radius() -> None:
    """In an empty 6 x 4 m room the agent's centre may stand anywhere 0.18 m (+-1.5 cm) from
    the walls, and nowhere outside the room."""
    xs = np.arange(-0.5, 6.5, 0.001)
    ok = OPEN.is_navigable_many(np.stack([xs, np.full_like(xs, 2.0)], axis=1))
    assert ok.any()
    assert xs[ok].min() == pytest.approx(0.18, abs=0.015)
    assert xs[ok].max() == pytest.approx(6.0 - 0.18, abs=0.015)
    assert np.count_nonzero(np.diff(ok.astype(int))) == 2  # one contiguous stretch
    area = (6.0 - 0.36) * (4.0 - 0.36)
    assert OPEN.navigable_area_m2 == pytest.approx(area, rel=0.03)


def test_world_cell_round_trip() -> None:
    """cell_to_world gives the centre of the cell that world_to_cell returns."""
    i, j = OPEN.world_to_cell(1.234, 2.345)
    x, z = OPEN.cell_to_world(i, j)
    assert abs(x - 1.234) <= 0.5 * OPEN.cell_m and abs(z - 2.345) <= 0.5 * OPEN.cell_m
    assert OPEN.world_to_cell(x, z) == (i, j)


def test_obstacle_box_blocks_and_low_rug_does_not() -> None:
    """A 0.5 m high box blocks the agent; a 1 cm rug (below the obstacle band) does not."""
    scene = open_room(
        objects=(
            ("bed", (1.0, 0.0, 1.0), (2.0, 0.5, 2.0)),
            ("rug", (4.0, 0.0, 1.0), (5.0, 0.01, 2.0)),
        )
    )
    grid = NavGrid.from_scene(scene)
    assert not grid.is_navigable(1.5, 1.5)
    assert not grid.is_navigable(0.9, 1.5)
    assert grid.is_navigable(4.5, 1.5)


def test_overhead_geometry_does_not_block() -> None:
    """A shelf hanging 1.5-1.6 m above the floor (above the agent) leaves the floor navigable
    but blocks nothing at camera height either."""
    grid = NavGrid.from_scene(open_room(objects=(("cabinet", (2.0, 1.5, 1.0), (3.0, 1.6, 2.0)),)))
    assert grid.is_navigable(2.5, 1.5)
    assert not grid.view_blocking[grid.world_to_cell(2.5, 1.5)]


def test_largest_component_only() -> None:
    """A pocket sealed off by walls is navigable_all but not navigable (largest component)."""
    grid = NavGrid.from_scene(walled_room(6.0, 4.0, wall_x_m=4.5, gap_z_m=(0.0, 0.0)))
    left, right = grid.world_to_cell(2.0, 2.0), grid.world_to_cell(5.2, 2.0)
    assert grid.navigable[left] and not grid.navigable[right] and grid.navigable_all[right]
    assert not grid.is_navigable(5.2, 2.0)
    keep_all = NavGrid.from_scene(
        walled_room(6.0, 4.0, wall_x_m=4.5, gap_z_m=(0.0, 0.0)),
        NavGridConfig(largest_component_only=False),
    )
    assert keep_all.navigable[right]
    assert math.isinf(grid.geodesic_distance([2.0, 0.0, 2.0], [5.2, 0.0, 2.0]))


@settings(max_examples=25, deadline=None)
@given(
    st.floats(0.3, 5.7),
    st.floats(0.3, 3.7),
    st.floats(0.3, 5.7),
    st.floats(0.3, 3.7),
)
def test_geodesic_at_least_euclidean(ax: float, az: float, bx: float, bz: float) -> None:
    """The geodesic distance is never shorter than the straight line, with or without walls."""
    a, b = [ax, 0.0, az], [bx, 0.0, bz]
    euclid = math.hypot(ax - bx, az - bz)
    for grid in (OPEN, WALLED):
        d = grid.geodesic_distance(a, b)
        if math.isfinite(d):
            assert d >= euclid - 1e-9


@pytest.mark.parametrize(("a", "b"), [((0.5, 0.5), (5.5, 3.5)), ((1.0, 2.0), (5.0, 2.0))])
def test_geodesic_equals_euclidean_in_open_room(
    a: tuple[float, float], b: tuple[float, float]
) -> None:
    """In an empty room the geodesic equals the straight line within 3 % (FMM error)."""
    d = OPEN.geodesic_distance([a[0], 0.0, a[1]], [b[0], 0.0, b[1]])
    euclid = math.hypot(a[0] - b[0], a[1] - b[1])
    assert d == pytest.approx(euclid, rel=0.03)


def test_geodesic_detours_around_wall() -> None:
    """Across a wall x in [3.0, 3.1] with a doorway at z in [0, 1], the path from (2, 3.5) to
    (4, 3.5) bends round the wall's end: longer than the polyline through the wall's end
    corners (5.45 m), at most the valid path that keeps 0.18 m off them (5.90 m) plus the FMM
    grid error (3 %)."""
    a, b = [2.0, 0.0, 3.5], [4.0, 0.0, 3.5]
    d = WALLED.geodesic_distance(a, b)
    r = 0.18
    via_corners = math.hypot(1.0, 2.5) + 0.1 + math.hypot(0.9, 2.5)
    around = math.hypot(1.0 - r, 2.5) + math.pi * r + 0.1 + math.hypot(0.9 - r, 2.5)
    assert via_corners * 0.99 <= d <= around * 1.03
    assert d > 2.5 * OPEN.geodesic_distance(a, b)


def test_distance_field_from_point_is_zero_there_and_grows() -> None:
    """A field to one cell is 0 at that cell, about the distance 1 m away, inf outside."""
    field = OPEN.distance_field_to_points(np.array([[3.0, 2.0]]))
    assert field.at(3.0, 2.0) == pytest.approx(0.0, abs=0.03)
    assert field.at(4.0, 2.0) == pytest.approx(1.0, rel=0.03)
    assert math.isinf(field.at(-5.0, 2.0))


def test_empty_target_raises() -> None:
    """A distance field to no navigable cell is a typed error, not an all-inf array."""
    with pytest.raises(NoNavigableTargetError):
        OPEN.distance_field(np.zeros(OPEN.shape, dtype=bool))


def test_line_of_sight_blocked_by_wall_but_not_through_doorway() -> None:
    """Wall cells block a sight line at camera height; the doorway does not."""
    src = np.array([[2.0, 3.0], [2.0, 0.5]])
    dst = np.array([[4.0, 3.0], [4.0, 0.5]])
    assert WALLED.line_of_sight_many(src, dst).tolist() == [False, True]


def test_sample_navigable_is_navigable() -> None:
    """Sampled positions are navigable, on the floor and seeded."""
    rng = np.random.default_rng(0)
    pts = [WALLED.sample_navigable(rng) for _ in range(50)]
    assert all(WALLED.is_navigable(p[0], p[2]) and p[1] == 0.0 for p in pts)
    again = WALLED.sample_navigable(np.random.default_rng(0))
    assert np.array_equal(pts[0], again)


def test_build_is_fast_on_a_large_scene() -> None:
    """A 16 x 16 m, 25k-triangle furnished scene builds in well under a second."""
    from fsenav.bench.render_bench import synthetic_benchmark_scene

    scene = synthetic_benchmark_scene(0, rooms_per_side=4)
    t0 = time.perf_counter()
    grid = NavGrid.from_scene(scene)
    assert time.perf_counter() - t0 < 1.0
    assert grid.navigable.any()
