"""The camera of the observations, and checks of Habitat-style ObjectNav observations.

:class:`CameraConfig` is the one description of the RGB-D camera (frame size, field of view,
height, depth range and encoding) that the simulator, its renderer and the agent share.

An agent fed a wrong observation must fail loudly rather than build a silently wrong map:
:func:`check_observations` verifies presence, shapes, dtypes and value ranges of the sensors
an fsenav agent reads (``rgb``, ``depth``, ``objectgoal``, ``gps``, ``compass``, and
``semantic`` when asked for).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from fsenav.core.categories import GOAL_CATEGORIES, NUM_CATEGORIES
from fsenav.core.errors import FsenavError
from fsenav.core.geometry import CameraIntrinsics
from fsenav.core.habitat import (
    CAMERA_HEIGHT_M,
    FRAME_HEIGHT_PX,
    FRAME_WIDTH_PX,
    HFOV_DEG,
    MAX_DEPTH_M,
    MIN_DEPTH_M,
)


class ObservationFieldError(FsenavError, ValueError):
    """An observation is missing a field or has a field of the wrong shape, dtype or range."""


@dataclass(frozen=True)
class CameraConfig:
    """The RGB-D camera: what the simulator renders, the agent expects and the checks verify.

    The env (:class:`fsenav.sim.env.EnvConfig`), the renderer
    (:class:`fsenav.sim.renderer.RendererConfig`) and the agent (:class:`fsenav.agent.AgentConfig`)
    each hold one, so the three cannot disagree on a frame size or a depth encoding; the
    defaults are Habitat's ObjectNav camera (:mod:`fsenav.core.habitat`).
    """

    width_px: int = FRAME_WIDTH_PX
    """Image width, pixels."""
    height_px: int = FRAME_HEIGHT_PX
    """Image height, pixels."""
    hfov_deg: float = HFOV_DEG
    """Horizontal field of view, degrees (the vertical one follows from the aspect ratio)."""
    camera_height_m: float = CAMERA_HEIGHT_M
    """Height of the optical centre above the agent's base (the floor), metres."""
    min_depth_m: float = MIN_DEPTH_M
    """Depth readings are clipped below at this distance, metres (a normalised 0 means no
    reading)."""
    max_depth_m: float = MAX_DEPTH_M
    """Depth readings are clipped above at this distance, metres."""
    normalize_depth: bool = True
    """Depth is reported as ``(d - min) / (max - min)`` in [0, 1] (Habitat's default), else in
    metres."""

    def __post_init__(self) -> None:
        if self.width_px < 1 or self.height_px < 1:
            raise ValueError(f"image size must be positive, got {self.width_px}x{self.height_px}")
        if not 0.0 < self.hfov_deg < 180.0:
            raise ValueError(f"hfov_deg must lie in (0, 180), got {self.hfov_deg}")
        if not 0.0 <= self.min_depth_m < self.max_depth_m:
            raise ValueError("need 0 <= min_depth_m < max_depth_m")

    @property
    def intrinsics(self) -> CameraIntrinsics:
        """The pinhole camera of these frames."""
        return CameraIntrinsics.from_hfov_deg(self.width_px, self.height_px, self.hfov_deg)

    @property
    def depth_range(self) -> tuple[float, float]:
        """``(low, high)`` of the reported depth values: (0, 1) normalised, else metres."""
        return (0.0, 1.0) if self.normalize_depth else (self.min_depth_m, self.max_depth_m)

    def with_size(self, width_px: int, height_px: int) -> CameraConfig:
        """The same camera at another resolution (same field of view)."""
        return replace(self, width_px=width_px, height_px=height_px)


@dataclass(frozen=True)
class ObservationSpec:
    """What the agent expects: its camera's frames, and the ``semantic`` sensor or not."""

    camera: CameraConfig = field(default_factory=CameraConfig)
    """Frame size and depth encoding."""
    needs_semantic: bool = False
    """Require the ground-truth ``semantic`` observation."""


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
    top = 1.0 if spec.camera.normalize_depth else spec.camera.max_depth_m
    lo, hi = float(arr.min()), float(arr.max())
    if lo < 0.0 or hi > top + 1e-4:
        unit = "normalised depth" if spec.camera.normalize_depth else "depth in metres"
        raise ObservationFieldError(
            f"observation 'depth' ranges over [{lo:.3g}, {hi:.3g}], outside [0, {top:g}] ({unit})"
        )


def check_observations(obs: Mapping[str, object], spec: ObservationSpec) -> None:
    """Raise :class:`ObservationFieldError` unless ``obs`` matches ``spec``.

    Checks: ``rgb`` uint8 (H, W, 3); ``depth`` float (H, W, 1), finite, in range;
    ``objectgoal`` an integer in the goal task-id range; ``gps`` (2,) and ``compass`` (1,)
    finite floats; ``semantic`` (H, W, 1) integer ids when ``spec.needs_semantic``.
    """
    h, w = spec.camera.height_px, spec.camera.width_px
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
