"""Habitat's ObjectNav metrics as pure functions (Anderson et al. 2018; Habitat's task code).

Notation: ``d_0`` the geodesic distance from the start to the nearest view point of any goal
object (the shortest path length), ``d_T`` the same distance when the episode ends, ``L`` the
agent's path length (the sum of its step displacements, :func:`path_length_m`), ``S`` success.

Distances are metres. Each function checks its inputs and raises ``ValueError`` on negative
distances.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

DEFAULT_SUCCESS_DISTANCE_M = 0.1
"""Habitat's ObjectNav success radius around the goals' view points, metres."""


def _check_distances(**values: float) -> None:
    for name, value in values.items():
        if math.isnan(value) or value < 0:
            raise ValueError(f"{name} must be a non-negative distance, got {value}")


def success(
    called_stop: bool,
    distance_to_goal_m: float,
    success_distance_m: float = DEFAULT_SUCCESS_DISTANCE_M,
) -> float:
    """ObjectNav success ``S = 1[called STOP and d_T < success_distance]``.

    Args:
        called_stop: the agent ended the episode with ``STOP`` (reaching the step limit is not
            success, even next to the goal).
        distance_to_goal_m: ``d_T``, geodesic distance to the nearest goal view point.
        success_distance_m: Habitat's ``success_distance`` (0.1 m for ObjectNav).

    Returns:
        1.0 on success, else 0.0.
    """
    if math.isnan(distance_to_goal_m):
        raise ValueError("distance_to_goal_m is NaN")
    return 1.0 if called_stop and distance_to_goal_m < success_distance_m else 0.0


def spl(success_value: float, shortest_path_m: float, path_length_m: float) -> float:
    """Success weighted by Path Length, ``SPL = S * d_0 / max(d_0, L)`` (Anderson et al. 2018).

    Args:
        success_value: ``S`` in {0, 1} (see :func:`success`).
        shortest_path_m: ``d_0``, the shortest path length from the start to the goal.
        path_length_m: ``L``, the summed step displacements of the agent.

    Returns:
        SPL in [0, 1]; an episode with ``d_0 = L = 0`` scores ``S``.
    """
    _check_distances(shortest_path_m=shortest_path_m, path_length_m=path_length_m)
    denom = max(shortest_path_m, path_length_m)
    if denom == 0.0:
        return float(success_value)
    return float(success_value) * shortest_path_m / denom


def soft_spl(distance_to_goal_m: float, start_distance_m: float, path_length_m: float) -> float:
    """Soft SPL, ``max(0, 1 - d_T / d_0) * d_0 / max(d_0, L)`` (Habitat's ``SoftSPL``).

    Success is replaced by the fraction of the start distance covered, so an agent that ends
    half way scores about 0.5 whether or not it called ``STOP``.

    Args:
        distance_to_goal_m: ``d_T``, the current (final) distance to the goal.
        start_distance_m: ``d_0``, the distance at the start.
        path_length_m: ``L``, the summed step displacements.

    Returns:
        Soft SPL in [0, 1]; ``d_0 = 0`` scores 1 if ``d_T = 0`` else 0.
    """
    _check_distances(
        distance_to_goal_m=distance_to_goal_m,
        start_distance_m=start_distance_m,
        path_length_m=path_length_m,
    )
    if start_distance_m == 0.0:
        return 1.0 if distance_to_goal_m == 0.0 else 0.0
    progress = max(0.0, 1.0 - distance_to_goal_m / start_distance_m)
    return progress * start_distance_m / max(start_distance_m, path_length_m)


def path_length_m(positions_xyz: Sequence[Sequence[float]] | NDArray[np.floating]) -> float:
    """``L``: the summed Euclidean displacements between consecutive (N, 3) positions, metres."""
    pts = np.asarray(positions_xyz, dtype=np.float64).reshape(-1, 3)
    if len(pts) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
