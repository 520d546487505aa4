"""One global step's frontiers: ranking, global candidate cells, excluded goals dropped."""

import numpy as np
import pytest

from fsenav.frontier import (
    FrontierConfig,
    exclude_disk,
    exclusion_radius_cells,
    global_step_frontiers,
)

OFFSET = (100, 200)
"""Global cell of local cell (0, 0)."""
AGENT = (8.5, 5.5)
"""The agent's continuous local cell: cell (8, 5), nearer the upper frontier."""
CONFIG = FrontierConfig(utility_radius_m=0.25, fmm_downsample=1)
"""A 5-cell utility disk, the cost field at full resolution."""


def _two_frontiers() -> tuple[np.ndarray, np.ndarray]:
    """30 x 30 window, columns 0-14 explored, a wall on column 14 rows 12-17.

    The explored edge is column 14; the 2-cell border drops rows 0-1 and 28-29, the wall
    (dilated by one cell) rows 11-18, which leaves two 9-cell frontiers: rows 2-10 (candidate
    (6, 14), nearest its centroid) and rows 19-27 (candidate (23, 14)).
    """
    explored = np.zeros((30, 30), bool)
    explored[:, :15] = True
    obstacle = np.zeros((30, 30), bool)
    obstacle[12:18, 14] = True
    return explored, obstacle


def _no_exclusion() -> np.ndarray:
    return np.zeros((300, 300), bool)


def test_frontiers_are_ranked_and_candidates_given_in_global_cells() -> None:
    """Both frontiers see 35 unknown cells of their 81-cell disk (the 5-cell disk's half
    beyond column 14); the nearer one scores higher and fills channel 0; the candidates'
    global cells are their local cells plus the window offset, -1 for empty channels."""
    explored, obstacle = _two_frontiers()
    step = global_step_frontiers(explored, obstacle, AGENT, OFFSET, _no_exclusion(), CONFIG)
    near, far = step.frontiers
    assert (near.candidate_ij, far.candidate_ij) == ((6, 14), (23, 14))
    assert near.cluster.size_cells == far.cluster.size_cells == 9
    assert near.utility == far.utility == pytest.approx(35 / 81)
    assert near.cost_m < far.cost_m
    assert near.score == pytest.approx(35 / 81 - 0.5 * near.cost_m / 12.0)
    np.testing.assert_array_equal(step.candidates.mask, [True, True, False, False])
    np.testing.assert_array_equal(step.candidates.cells_ij, [[6, 14], [23, 14], [-1, -1], [-1, -1]])
    np.testing.assert_array_equal(
        step.candidates_global_ij, [[106, 214], [123, 214], [-1, -1], [-1, -1]]
    )


def test_an_excluded_candidate_is_dropped() -> None:
    """Excluding the disk around the best candidate's global cell (106, 214) drops that
    frontier: the other one moves to channel 0 and only one channel stays valid."""
    explored, obstacle = _two_frontiers()
    excluded = _no_exclusion()
    exclude_disk(excluded, (106, 214), 2)
    step = global_step_frontiers(explored, obstacle, AGENT, OFFSET, excluded, CONFIG)
    assert [f.candidate_ij for f in step.frontiers] == [(23, 14)]
    np.testing.assert_array_equal(step.candidates.mask, [True, False, False, False])
    np.testing.assert_array_equal(step.candidates_global_ij[0], [123, 214])


def test_exclusion_reads_the_candidate_cell_only() -> None:
    """An excluded cell of a frontier that is not its candidate cell (global (102, 214), the
    frontier's first row) leaves the frontier in place."""
    explored, obstacle = _two_frontiers()
    excluded = _no_exclusion()
    excluded[102, 214] = True
    step = global_step_frontiers(explored, obstacle, AGENT, OFFSET, excluded, CONFIG)
    assert [f.candidate_ij for f in step.frontiers] == [(6, 14), (23, 14)]


def test_nothing_explored_gives_no_candidate() -> None:
    """An unexplored window has no frontier: every channel is invalid and at (-1, -1)."""
    empty = np.zeros((30, 30), bool)
    step = global_step_frontiers(empty, empty, AGENT, OFFSET, _no_exclusion(), CONFIG)
    assert step.frontiers == []
    assert not step.candidates.mask.any()
    np.testing.assert_array_equal(step.candidates_global_ij, np.full((4, 2), -1))


def test_exclusion_disk_cells_and_clipping() -> None:
    """Radius 1 marks the centre and its 4 neighbours, radius 2 the 13 cells within 2 cells;
    at the map corner the disk is clipped (3 and 6 cells); marks accumulate."""
    mask = np.zeros((5, 5), bool)
    exclude_disk(mask, (2, 2), 1)
    assert sorted(map(tuple, np.argwhere(mask).tolist())) == [
        (1, 2),
        (2, 1),
        (2, 2),
        (2, 3),
        (3, 2),
    ]
    exclude_disk(mask, (2, 2), 2)
    assert mask.sum() == 13 and mask[0, 2] and mask[2, 0] and not mask[0, 0]
    corner = np.zeros((5, 5), bool)
    exclude_disk(corner, (0, 0), 1)
    assert corner.sum() == 3
    exclude_disk(corner, (0, 0), 2)
    assert corner.sum() == 6 and corner[0, 2] and corner[1, 1] and not corner[2, 1]


def test_exclusion_radius_in_cells() -> None:
    """1 m at 5 cm cells is 20 cells; the radius is rounded and never below one cell."""
    assert exclusion_radius_cells(1.0, 0.05) == 20
    assert exclusion_radius_cells(0.08, 0.05) == 2
    assert exclusion_radius_cells(0.01, 0.05) == 1
