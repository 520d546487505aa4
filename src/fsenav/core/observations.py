"""Checks of Habitat-style ObjectNav observations, with errors that name the field.

An agent fed a wrong observation must fail loudly rather than build a silently wrong map:
:func:`check_observations` verifies presence, shapes, dtypes and value ranges of the sensors
an fsenav agent reads (``rgb``, ``depth``, ``objectgoal``, ``gps``, ``compass``, and
``semantic`` when asked for).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from fsenav.core.categories import GOAL_CATEGORIES, NUM_CATEGORIES
from fsenav.core.errors import FsenavError
from fsenav.core.habitat import FRAME_HEIGHT_PX, FRAME_WIDTH_PX, MAX_DEPTH_M


class ObservationFieldError(FsenavError, ValueError):
    """An observation is missing a field or has a field of the wrong shape, dtype or range."""


@dataclass(frozen=True)
class ObservationSpec:
    """What the agent expects: frame size and whether depth is normalised to [0, 1]."""

    width_px: int = FRAME_WIDTH_PX
    height_px: int = FRAME_HEIGHT_PX
    depth_normalized: bool = True
    max_depth_m: float = MAX_DEPTH_M
    needs_semantic: bool = False


def _field(obs: Mapping[str, object], key: str) -> np.ndarray:
    if key not in obs:
        raise ObservationFieldError(f"observation has no {key!r} (keys: {sorted(obs)})")
    return np.asarray(obs[key])


def _shape(key: str, arr: np.ndarray, shape: tuple[int, ...]) -> None:
    if arr.shape != shape:
        raise ObservationFieldError(f"observation {key!r} has shape {arr.shape}, expected {shape}")


def _check_depth(arr: np.ndarray, spec: ObservationSpec) -> None:
    if arr.dtype.kind != "f":
        raise ObservationFieldError(f"observation 'depth' has dtype {arr.dtype}, expected float32")
    if not np.isfinite(arr).all():
        raise ObservationFieldError("observation 'depth' contains NaN or infinite values")
    top = 1.0 if spec.depth_normalized else spec.max_depth_m
    lo, hi = float(arr.min()), float(arr.max())
    if lo < 0.0 or hi > top + 1e-4:
        unit = "normalised depth" if spec.depth_normalized else "depth in metres"
        raise ObservationFieldError(
            f"observation 'depth' ranges over [{lo:.3g}, {hi:.3g}], outside [0, {top:g}] ({unit})"
        )


def check_observations(obs: Mapping[str, object], spec: ObservationSpec) -> None:
    """Raise :class:`ObservationFieldError` unless ``obs`` matches ``spec``.

    Checks: ``rgb`` uint8 (H, W, 3); ``depth`` float (H, W, 1), finite, in range;
    ``objectgoal`` an integer in the goal task-id range; ``gps`` (2,) and ``compass`` (1,)
    finite floats; ``semantic`` (H, W, 1) integer ids when ``spec.needs_semantic``.
    """
    h, w = spec.height_px, spec.width_px
    rgb = _field(obs, "rgb")
    _shape("rgb", rgb, (h, w, 3))
    if rgb.dtype != np.uint8:
        raise ObservationFieldError(f"observation 'rgb' has dtype {rgb.dtype}, expected uint8")
    depth = _field(obs, "depth")
    _shape("depth", depth, (h, w, 1))
    _check_depth(depth, spec)
    goal = _field(obs, "objectgoal").reshape(-1)
    if goal.size != 1 or goal.dtype.kind not in "iu":
        raise ObservationFieldError("observation 'objectgoal' must be one integer task id")
    if not 0 <= int(goal[0]) < len(GOAL_CATEGORIES):
        raise ObservationFieldError(
            f"observation 'objectgoal' is {int(goal[0])}, outside 0..{len(GOAL_CATEGORIES) - 1}"
        )
    for key, size in (("gps", 2), ("compass", 1)):
        arr = _field(obs, key).reshape(-1)
        if arr.size != size or not np.isfinite(arr.astype(np.float64)).all():
            raise ObservationFieldError(f"observation {key!r} must hold {size} finite numbers")
    if spec.needs_semantic:
        sem = _field(obs, "semantic")
        _shape("semantic", sem, (h, w, 1))
        if sem.dtype.kind not in "iu" or sem.min() < 0 or sem.max() > NUM_CATEGORIES:
            raise ObservationFieldError(
                f"observation 'semantic' must hold integer category ids in 0..{NUM_CATEGORIES}"
            )
