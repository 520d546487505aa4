"""Fast Marching distances on a grid (Sethian 1996, by scikit-fmm): the one wrapper of skfmm.

The agent's planner (:mod:`fsenav.planning.distance_field`), the frontier cost field
(:mod:`fsenav.frontier.scoring`) and the simulator's ground-truth geodesics
(:mod:`fsenav.sim.navigability`) all march through here. Arrays follow the grid convention of
:mod:`fsenav.core.grid`: index ``(i, j)`` = (row, col).

Where the front starts (``front``):

* ``"edge"``: level set -1 on the sources and +1 elsewhere, so skfmm puts the front on the
  sources' outer edge, half a cell out; half a cell is added to every marched value, which
  gives the distance between cell centres (exact next to a source). Source cells read skfmm's
  inside value plus half a cell (about 0.15 cell for a lone source), not 0: callers that want 0
  there set it.
* ``"centre"``: level set 0 on the sources and 1 elsewhere: the front passes through the source
  cells' centres, which read 0.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import skfmm
from numpy.typing import NDArray

Front = Literal["edge", "centre"]
"""Where the front starts: on the sources' outer edge or through their centres."""


def _touches(sources: NDArray[np.bool_], others: NDArray[np.bool_]) -> bool:
    """Whether some ``others`` cell is a 4-neighbour of a source cell."""
    return bool(
        (sources[1:] & others[:-1]).any()
        or (sources[:-1] & others[1:]).any()
        or (sources[:, 1:] & others[:, :-1]).any()
        or (sources[:, :-1] & others[:, 1:]).any()
    )


def march_distance(
    passable: NDArray[np.bool_],
    sources: NDArray[np.bool_],
    cell_m: float,
    narrow_m: float = 0.0,
    front: Front = "edge",
) -> NDArray[np.float64]:
    """Fast Marching (second order) distance from the source cells through the passable ones.

    Args:
        passable: (H, W) bool, True where the front may travel.
        sources: (H, W) bool, the cells the front starts from (passable ones; non-empty).
        cell_m: cell edge length, metres (1.0 for distances in cells).
        narrow_m: stop marching beyond this distance, metres; 0 marches everywhere.
        front: where the front starts (see the module docstring).

    Returns:
        (H, W) float64 metres; ``inf`` on cells that are not passable, that the front cannot
        reach, or that lie beyond ``narrow_m``. Sources walled in (no passable 4-neighbour)
        give ``inf`` everywhere (with ``front="edge"``; skfmm finds no front to march).

    Raises:
        ValueError: skfmm refused the input for another reason.
    """
    if front == "edge":
        phi = np.where(sources, -1.0, 1.0)
    else:
        phi = np.ones(passable.shape, dtype=np.float64)
        phi[sources] = 0.0
    try:
        marched = skfmm.distance(np.ma.MaskedArray(phi, ~passable), dx=cell_m, narrow=narrow_m)
    except ValueError:
        if _touches(sources, passable & ~sources):
            raise
        return np.full(passable.shape, np.inf)
    out = np.asarray(np.ma.filled(marched, np.inf), dtype=np.float64)
    if front == "edge":
        out = out + 0.5 * cell_m
    out[~passable] = np.inf
    return out
