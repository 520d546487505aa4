"""Grid metres <-> cells conversions."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fsenav.core.grid import (
    GridSpec,
    largest_component,
    largest_component_cells,
    shift_cells,
    yaw_to_ij_direction,
)


def test_centred_grid_puts_point_in_centre_cell() -> None:
    """A 480-cell, 5 cm grid centred on (1, 2) m has (1, 2) in cell (240, 240)."""
    grid = GridSpec.centred_on(1.0, 2.0, 480, 0.05)
    assert grid.xy_to_ij(1.0, 2.0) == (240, 240)
    assert grid.size_m == pytest.approx(24.0)


def test_columns_follow_x_rows_follow_y() -> None:
    """Moving 1 m forward (+x) adds 20 columns; 1 m left (+y) adds 20 rows."""
    grid = GridSpec(100, 0.05)
    assert grid.xy_to_ij(1.01, 0.01) == (0, 20)
    assert grid.xy_to_ij(0.01, 1.01) == (20, 0)
    assert yaw_to_ij_direction(np.pi / 2) == pytest.approx((1.0, 0.0))


@given(st.integers(0, 99), st.integers(0, 99))
def test_cell_centre_round_trip(i: int, j: int) -> None:
    """The centre of a cell maps back to the same cell, scalar and vectorised."""
    grid = GridSpec(100, 0.05, -2.5, 3.0)
    x, y = grid.ij_to_xy(i, j)
    assert grid.xy_to_ij(x, y) == (i, j)
    assert grid.xy_array_to_ij(np.array([[x, y]])).tolist() == [[i, j]]


def test_shift_cells_round_trips_and_keeps_missing_rows() -> None:
    """Global -> local -> global is the identity; a (-1, -1) "no cell" row stays (-1, -1)
    both ways, even where the shifted value would be a valid cell."""
    cells = np.array([[10, 20], [-1, -1], [3, 4]])
    local = shift_cells(cells, (5, 2), -1)
    assert local.tolist() == [[5, 18], [-1, -1], [-2, 2]]
    assert shift_cells(local[[0, 1]], (5, 2), +1).tolist() == [[10, 20], [-1, -1]]
    assert shift_cells(np.array([[-1, -1]]), (1, 1), +1).tolist() == [[-1, -1]]


def test_largest_component_keeps_the_biggest_8_connected_blob() -> None:
    """A diagonal pair (8-connected: one blob of 2) beats a lone cell; empty masks give none."""
    mask = np.zeros((4, 5), bool)
    mask[0, 0] = mask[1, 1] = True
    mask[3, 4] = True
    np.testing.assert_array_equal(largest_component_cells(mask), [[0, 0], [1, 1]])
    assert largest_component(mask).sum() == 2 and largest_component(mask)[1, 1]
    assert largest_component_cells(np.zeros((3, 3), bool)).shape == (0, 2)
    assert not largest_component(np.zeros((3, 3), bool)).any()


def test_largest_component_ties_go_to_opencvs_first_label() -> None:
    """Two lone cells, (2, 26) first in row-major order: OpenCV's two-row scan meets (3, 2)
    first, and that is the one kept (the agent's goal cells rely on this choice)."""
    mask = np.zeros((5, 27), bool)
    mask[2, 26] = mask[3, 2] = True
    np.testing.assert_array_equal(largest_component_cells(mask), [[3, 2]])
