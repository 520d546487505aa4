"""Frontier extraction and clustering on hand-made maps."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fsenav.frontier.extraction import (
    FrontierConfig,
    FrontierInputError,
    extract_frontiers,
    frontier_mask,
)


def _room(size: int = 40, lo: int = 5, hi: int = 34) -> tuple[np.ndarray, np.ndarray]:
    """An explored square room [lo, hi]^2 whose outermost ring is wall."""
    explored = np.zeros((size, size), bool)
    explored[lo : hi + 1, lo : hi + 1] = True
    obstacle = np.zeros_like(explored)
    obstacle[lo, lo : hi + 1] = obstacle[hi, lo : hi + 1] = True
    obstacle[lo : hi + 1, lo] = obstacle[lo : hi + 1, hi] = True
    return explored, obstacle


def test_closed_room_has_no_frontier() -> None:
    """An explored room with walls all around has no frontier, walls explored or not."""
    explored, obstacle = _room()
    assert extract_frontiers(explored, obstacle) == []
    interior_only = explored & ~obstacle
    assert extract_frontiers(interior_only, obstacle) == []


def test_corridor_open_at_both_ends_has_two_clusters() -> None:
    """A walled corridor open at both ends gives exactly two clusters, one per end, each with
    its candidate on the frontier in the middle of the opening."""
    explored = np.zeros((40, 60), bool)
    explored[10:22, 5:55] = True
    obstacle = np.zeros_like(explored)
    obstacle[10, 5:55] = obstacle[21, 5:55] = True
    clusters = extract_frontiers(explored, obstacle)
    assert len(clusters) == 2
    ends = sorted({int(c.cells_ij[:, 1].max()) for c in clusters})
    assert ends == [5, 54]
    for c in clusters:
        assert c.size_cells == 8  # rows 12..19: rows 11 and 20 touch the dilated walls
        assert c.candidate_ij in {tuple(ij) for ij in c.cells_ij.tolist()}
        assert c.candidate_ij[0] in (15, 16)


def _room_with_door(door_cells: int) -> tuple[np.ndarray, np.ndarray]:
    explored, obstacle = _room()
    obstacle[5, 18 : 18 + door_cells] = False
    return explored, obstacle


def test_single_opening_gives_one_cluster_not_zero() -> None:
    """A room with one 9-cell door has exactly one cluster: the first cluster is not skipped."""
    clusters = extract_frontiers(*_room_with_door(9))
    assert len(clusters) == 1
    assert sorted(clusters[0].cells_ij[:, 1].tolist()) == list(range(19, 26))
    assert set(clusters[0].cells_ij[:, 0].tolist()) == {5}
    assert clusters[0].candidate_ij == (5, 22)


def test_tiny_clusters_are_dropped() -> None:
    """A 5-cell door leaves a 3-cell cluster: dropped by default (< 5 cells), kept with 1."""
    explored, obstacle = _room_with_door(5)
    assert extract_frontiers(explored, obstacle) == []
    kept = extract_frontiers(explored, obstacle, FrontierConfig(min_cluster_cells=1))
    assert [c.size_cells for c in kept] == [3]


def test_every_explored_component_contributes() -> None:
    """Two separate explored patches in open space give two ring-shaped clusters."""
    explored = np.zeros((50, 50), bool)
    explored[5:15, 5:15] = True
    explored[30:45, 25:40] = True
    clusters = extract_frontiers(explored, np.zeros_like(explored))
    assert sorted(c.size_cells for c in clusters) == [36, 56]


def test_small_unknown_holes_are_not_frontiers() -> None:
    """A 1-cell unknown hole inside explored space is filled; without filling it is a cluster."""
    explored = np.zeros((40, 40), bool)
    explored[5:35, 5:35] = True
    explored[20, 20] = False
    obstacle = np.zeros_like(explored)
    assert len(extract_frontiers(explored, obstacle)) == 1
    unfilled = FrontierConfig(max_hole_cells=0, min_cluster_cells=1)
    assert len(extract_frontiers(explored, obstacle, unfilled)) == 2


def test_map_border_is_not_a_frontier() -> None:
    """Explored cells at the edge of the window are not frontiers (2-cell border removed)."""
    explored = np.zeros((30, 30), bool)
    explored[:, :15] = True
    mask = frontier_mask(explored, np.zeros_like(explored), FrontierConfig())
    assert np.nonzero(mask)[1].tolist() == [14] * 26
    assert not mask[:2].any() and not mask[-2:].any()


def test_inputs_are_validated_and_not_mutated() -> None:
    """Non-bool or mismatched maps raise naming the field; valid inputs are left unchanged."""
    explored, obstacle = _room_with_door(9)
    before = explored.copy(), obstacle.copy()
    extract_frontiers(explored, obstacle)
    np.testing.assert_array_equal(explored, before[0])
    np.testing.assert_array_equal(obstacle, before[1])
    with pytest.raises(FrontierInputError, match="explored"):
        extract_frontiers(explored.astype(np.float32), obstacle)
    with pytest.raises(FrontierInputError, match="obstacle"):
        extract_frontiers(explored, obstacle[:, :10])


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_frontier_cells_satisfy_the_definition(seed: int) -> None:
    """On random maps every frontier cell is explored, off the border, not next to an obstacle,
    borders unknown space, and belongs to one cluster of >= 5 cells holding its candidate."""
    rng = np.random.default_rng(seed)
    explored = np.zeros((32, 32), bool)
    for _ in range(4):
        i, j, h, w = rng.integers(0, 28, 2).tolist() + rng.integers(3, 15, 2).tolist()
        explored[i : i + h, j : j + w] = True
    obstacle = explored & (rng.uniform(size=explored.shape) < 0.05)
    cfg = FrontierConfig(max_hole_cells=0)
    clusters = extract_frontiers(explored, obstacle, cfg)
    padded_unknown = np.pad(~explored, 1, constant_values=True)
    padded_obstacle = np.pad(obstacle, 1)
    seen: set[tuple[int, int]] = set()
    for c in clusters:
        cells = {tuple(ij) for ij in c.cells_ij.tolist()}
        assert c.size_cells >= 5 and c.candidate_ij in cells and not cells & seen
        seen |= cells
        for i, j in cells:
            assert explored[i, j] and 2 <= i < 30 and 2 <= j < 30
            assert not padded_obstacle[i : i + 3, j : j + 3].any()
            cross = padded_unknown[i, j + 1], padded_unknown[i + 2, j + 1]
            cross += padded_unknown[i + 1, j], padded_unknown[i + 1, j + 2]
            assert any(cross)
