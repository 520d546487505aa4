"""The one Fast Marching wrapper: exact values on tiny grids for both fronts, the narrow band,
walls, and walled-in sources."""

import numpy as np

from fsenav.core.fast_marching import march_distance

INF = np.inf


def test_a_corridor_reads_centre_to_centre_metres_and_stops_at_a_wall() -> None:
    """1 x 5 corridor, source at the left end, wall at column 3: both fronts agree in 1-D."""
    passable = np.ones((1, 5), bool)
    passable[0, 3] = False
    source = np.zeros((1, 5), bool)
    source[0, 0] = True
    for front in ("edge", "centre"):
        out = march_distance(passable, source, 0.5, front=front)  # type: ignore[arg-type]
        np.testing.assert_allclose(out, [[0.0, 0.5, 1.0, INF, INF]], rtol=0, atol=1e-12)


def test_the_edge_front_around_a_lone_source() -> None:
    """4-neighbours are exactly one cell; diagonals 1 + 1/sqrt(2) / ... as skfmm's second order
    gives them; the source reads its inside value plus half a cell (1 - 1/sqrt(2)) / 2."""
    passable = np.ones((3, 3), bool)
    source = np.zeros((3, 3), bool)
    source[1, 1] = True
    out = march_distance(passable, source, 1.0)
    diag = 1.0 + np.sqrt(0.5)
    centre = 0.5 - np.sqrt(0.125)
    np.testing.assert_allclose(
        out, [[diag, 1.0, diag], [1.0, centre, 1.0], [diag, 1.0, diag]], rtol=0, atol=1e-12
    )
    banded = march_distance(passable, source, 1.0, narrow_m=1.2)
    assert np.isinf(banded[[0, 0, 2, 2], [0, 2, 0, 2]]).all() and banded[0, 1] == 1.0


def test_walled_in_sources_reach_nothing() -> None:
    """A source whose only passable neighbour is diagonal: no front, every cell inf."""
    passable = np.zeros((3, 3), bool)
    passable[1, 1] = passable[0, 0] = True
    source = np.zeros((3, 3), bool)
    source[1, 1] = True
    assert np.isinf(march_distance(passable, source, 1.0)).all()
