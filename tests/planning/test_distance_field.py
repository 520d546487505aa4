"""Fast Marching distance fields: full, cropped, certified and cached."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fsenav.planning import (
    CropBox,
    DistanceFieldCache,
    EmptyGoalError,
    MapDistanceField,
    PlannerInputError,
    fmm_distance,
    fmm_distance_cropped,
)
from fsenav.planning.distance_field import box_for_path_length, escape_bound_m

CELL_M = 0.05
Cell = tuple[int, int]


def _point_goal(shape: tuple[int, int], ij: tuple[int, int]) -> np.ndarray:
    goal = np.zeros(shape, dtype=bool)
    goal[ij] = True
    return goal


def test_open_grid_distance_is_euclidean() -> None:
    """On an open 41x41 grid the field is 0 at the goal, exactly one cell next to it, and
    elsewhere between 0.08 cells shorter and 0.35 cells longer than the straight line."""
    goal = _point_goal((41, 41), (20, 20))
    dist = fmm_distance(np.ones((41, 41), dtype=bool), goal, CELL_M)
    ii, jj = np.indices(dist.shape)
    euclid = np.hypot(ii - 20, jj - 20) * CELL_M
    assert dist.dtype == np.float32
    assert dist[20, 20] == 0.0
    assert dist[20, 21] == pytest.approx(CELL_M)
    assert dist[20, 40] == pytest.approx(20 * CELL_M, abs=0.08 * CELL_M)
    assert dist[0, 20] == dist[20, 40] == dist[40, 20] == dist[20, 0]
    assert np.all(dist >= euclid - 0.08 * CELL_M)
    assert np.max(dist - euclid) <= 0.35 * CELL_M


def test_goal_behind_wall_is_farther() -> None:
    """A wall (rows 0-15 of column 10) between goal (2, 5) and cell (2, 15) makes the distance
    the way round the wall's end, via cell (16, 10): 2 * hypot(14, 5) = 29.73 cells, within 6%,
    instead of the straight 10 cells."""
    traversable = np.ones((21, 21), dtype=bool)
    traversable[0:16, 10] = False
    dist = fmm_distance(traversable, _point_goal((21, 21), (2, 5)), 1.0)
    detour = 2 * math.hypot(14, 5)
    assert detour - 1e-4 <= dist[2, 15] <= 1.06 * detour
    assert dist[2, 9] == pytest.approx(4.0, abs=0.08)


def test_unreachable_and_obstacle_cells_are_inf() -> None:
    """A full-height wall cuts the grid: the far side and the wall itself read inf."""
    traversable = np.ones((10, 10), dtype=bool)
    traversable[:, 5] = False
    dist = fmm_distance(traversable, _point_goal((10, 10), (3, 1)), CELL_M)
    assert np.all(np.isinf(dist[:, 5:]))
    assert np.all(np.isfinite(dist[:, :5]))


def test_goal_only_on_obstacles_gives_all_inf() -> None:
    """Goal cells that are not traversable are no sources: nothing is reachable."""
    traversable = np.ones((8, 8), dtype=bool)
    traversable[2, 2] = False
    dist = fmm_distance(traversable, _point_goal((8, 8), (2, 2)), CELL_M)
    assert np.all(np.isinf(dist))


def test_empty_goal_raises() -> None:
    """An all-False goal is a typed error, not a field of infinities."""
    with pytest.raises(EmptyGoalError):
        fmm_distance(np.ones((5, 5), dtype=bool), np.zeros((5, 5), dtype=bool), CELL_M)


def test_bad_inputs_name_the_field() -> None:
    """Wrong dtype or mismatched shapes raise PlannerInputError naming the array."""
    with pytest.raises(PlannerInputError, match="traversable"):
        fmm_distance(np.ones((5, 5)), _point_goal((5, 5), (0, 0)), CELL_M)
    with pytest.raises(PlannerInputError, match="goal shape"):
        fmm_distance(np.ones((5, 5), dtype=bool), _point_goal((6, 5), (0, 0)), CELL_M)


def test_inputs_are_not_mutated() -> None:
    """The fields read their masks and never write them."""
    traversable = np.ones((30, 30), dtype=bool)
    traversable[10, 5:25] = False
    goal = _point_goal((30, 30), (2, 2))
    before = traversable.copy(), goal.copy()
    fmm_distance(traversable, goal, CELL_M)
    DistanceFieldCache().field_near(traversable, goal, CELL_M, (25, 25), 7)
    assert np.array_equal(traversable, before[0]) and np.array_equal(goal, before[1])


def test_escape_bound_on_tiny_box() -> None:
    """Box [3, 6) x [3, 6) of a 9x9 grid with goal and agent at (4, 4): the nearest ring cell
    is 2 cells away, so a path leaving the box is at least 2 + 2 = 4 cells long."""
    bound = escape_bound_m(CropBox(3, 6, 3, 6), (9, 9), (4, 4, 4, 4), (4, 4), 1.0)
    assert bound == pytest.approx(4.0)
    assert escape_bound_m(CropBox.full((9, 9)), (9, 9), (4, 4, 4, 4), (4, 4), 1.0) == math.inf


def test_box_for_straight_path_is_thin() -> None:
    """Agent and goal 40 cells apart on one row, paths up to 50 cells: margin
    ceil(sqrt(50^2 - 40^2) / 2) = 15 cells around the segment."""
    box = box_for_path_length((50, 20), (50, 50, 60, 60), 50.0, 2, (100, 100))
    assert box == CropBox(35, 66, 5, 76)


def test_cropped_field_inside_box_only() -> None:
    """A cropped march is inf outside its box and equals the full field on an open grid
    where no path needs to leave the box."""
    traversable = np.ones((40, 40), dtype=bool)
    goal = _point_goal((40, 40), (20, 20))
    field = fmm_distance_cropped(traversable, goal, CELL_M, CropBox(10, 30, 10, 30))
    full = fmm_distance(traversable, goal, CELL_M)
    assert field.at(5, 5) == math.inf
    assert field.at(25, 22) == pytest.approx(float(full[25, 22]), abs=1e-6)
    assert np.isinf(field.full()[0]).all()


def test_cache_reuses_field_until_the_box_changes() -> None:
    """Same goal, agent one cell further, a change outside the box: no new march; a change
    inside the box: one new march. Stored fields are read-only."""
    traversable = np.ones((200, 200), dtype=bool)
    goal = _point_goal((200, 200), (100, 60))
    cache = DistanceFieldCache()
    first = cache.field_near(traversable, goal, CELL_M, (100, 100), 7)
    assert not first.box.covers((200, 200))
    assert cache.marches == 1
    outside = traversable.copy()
    outside[195, 195] = False
    second = cache.field_near(outside, goal, CELL_M, (100, 99), 7)
    assert second is first and cache.hits == 1 and cache.marches == 1
    inside = outside.copy()
    inside[100, 80] = False
    cache.field_near(inside, goal, CELL_M, (100, 99), 7)
    assert cache.marches == 2
    with pytest.raises(ValueError):
        first.distance_m[0, 0] = 1.0


@st.composite
def _random_map(draw: st.DrawFn) -> tuple[np.ndarray, Cell, Cell, Cell]:
    """A 60-140 cell square map with random wall segments; free goal, agent and later cells."""
    n = draw(st.integers(60, 140))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    traversable = np.ones((n, n), dtype=bool)
    for _ in range(draw(st.integers(0, 12))):
        i, j = (int(v) for v in rng.integers(0, n, 2))
        length = int(rng.integers(5, n // 2))
        if rng.random() < 0.5:
            traversable[i, j : j + length] = False
        else:
            traversable[i : i + length, j] = False
    traversable[rng.random((n, n)) < draw(st.floats(0.0, 0.05))] = False
    free = np.argwhere(traversable)
    goal_ij, agent_ij, later_ij = (
        tuple(int(v) for v in free[k]) for k in rng.integers(len(free), size=3)
    )
    return traversable, goal_ij, agent_ij, later_ij  # type: ignore[return-value]


def _assert_equal_near(
    field: MapDistanceField, full: np.ndarray, agent_ij: Cell, radius: int
) -> None:
    d_full = float(full[agent_ij])
    assert math.isinf(d_full) == math.isinf(field.at(*agent_ij))
    if math.isinf(d_full):
        return
    i0, j0 = max(agent_ij[0] - radius, 0), max(agent_ij[1] - radius, 0)
    sl = (slice(i0, agent_ij[0] + radius + 1), slice(j0, agent_ij[1] + radius + 1))
    window_full, window_crop = full[sl], field.full()[sl]
    ii, jj = np.indices(window_full.shape)
    near = np.hypot(ii + i0 - agent_ij[0], jj + j0 - agent_ij[1]) <= radius
    read = near & (window_full <= d_full + radius * CELL_M)
    np.testing.assert_allclose(window_crop[read], window_full[read], atol=1e-5)


@settings(max_examples=60, deadline=None)
@given(_random_map())
def test_cropped_cached_field_equals_full_near_agent(
    case: tuple[np.ndarray, Cell, Cell, Cell],
) -> None:
    """On random maps the cache's field equals the full field on every cell the planner reads
    (within 7 cells of the agent, no farther from the goal than the agent plus 7 cells), both
    for a fresh march and for a second agent cell served from the cache."""
    traversable, goal_ij, agent_ij, later_ij = case
    goal = _point_goal(traversable.shape, goal_ij)
    full = fmm_distance(traversable, goal, CELL_M)
    cache = DistanceFieldCache()
    for ij in (agent_ij, later_ij):
        _assert_equal_near(cache.field_near(traversable, goal, CELL_M, ij, 7), full, ij, 7)
