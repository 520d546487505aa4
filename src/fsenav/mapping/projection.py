"""One RGB-D frame -> map-frame points -> per-cell evidence (paper III.C, "Semantic Map").

Frames:

* camera: ``x`` right, ``y`` down, ``z`` forward (:class:`~fsenav.core.geometry.CameraIntrinsics`);
  depth is the ``z`` distance, as Habitat's depth sensor reports it.
* map: ``x`` forward at the episode start, ``y`` left, heights in metres above the floor
  (:class:`~fsenav.core.geometry.Pose2D`). The camera sits ``camera_height_m`` above the floor
  at the agent's position and looks horizontally along the agent's yaw (Habitat's ObjectNav
  agent: no tilt, no lateral offset).

A camera point ``(xc, yc, zc)`` is therefore ``forward = zc``, ``left = -xc``,
``height = camera_height_m - yc`` in the agent's frame, then rotated by the yaw and shifted by
the agent's position. Cells follow :mod:`fsenav.core.grid`: ``(i, j)`` = (row, column),
``j`` grows with map ``x`` and ``i`` with map ``y``.

Everything is vectorised: the points are binned with :func:`numpy.bincount` on flat indices of
the small box of cells that the frame can reach (the vision range around the agent).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from fsenav.core.errors import FsenavError
from fsenav.core.geometry import CameraIntrinsics, Pose2D
from fsenav.core.grid import GridSpec

BoolArray = NDArray[np.bool_]
FloatArray = NDArray[np.float64]


class MapInputError(FsenavError, ValueError):
    """A frame with a wrong shape, dtype or value; the message names the field."""


@dataclass(frozen=True)
class ProjectionConfig:
    """What turns one frame into per-cell evidence.

    Built by :attr:`fsenav.mapping.semantic_map.MapperConfig.projection`; the defaults live
    there only, so this class has none.

    Attributes:
        vision_range_m: points farther than this (ground-plane distance from the camera) are
            dropped.
        max_depth_m: depth readings ``>= max_depth_m`` (and ``0``) mean "no return".
        camera_height_m: camera height above the floor.
        obstacle_min_height_m: lowest point height that counts as an obstacle.
        obstacle_max_height_m: highest point height that counts as an obstacle.
        obstacle_min_points: points a cell needs, in one frame, to become an obstacle.
        explored_min_points: points a cell needs, in one frame, to become explored.
        category_min_points: points of a category a cell needs, in one frame, to get it.
        category_score_threshold: a pixel counts for category ``c`` when its score is ``>=``.
        fill_view_wedge: also mark as explored the ground-plane wedge each image column sees,
            up to its farthest floor return (see :func:`view_wedge_cells`).
    """

    vision_range_m: float
    max_depth_m: float
    camera_height_m: float
    obstacle_min_height_m: float
    obstacle_max_height_m: float
    obstacle_min_points: int
    explored_min_points: int
    category_min_points: int
    category_score_threshold: float
    fill_view_wedge: bool


@dataclass(frozen=True)
class CellBox:
    """A rectangle of grid cells ``[i0, i1) x [j0, j1)``."""

    i0: int
    j0: int
    i1: int
    j1: int

    @property
    def shape(self) -> tuple[int, int]:
        return self.i1 - self.i0, self.j1 - self.j0

    @property
    def slices(self) -> tuple[slice, slice]:
        """Row and column slices that cut this box out of a full-grid array."""
        return slice(self.i0, self.i1), slice(self.j0, self.j1)

    def shifted(self, di: int, dj: int) -> CellBox:
        """This box moved by ``(di, dj)`` cells: from a crop's frame into the grid's
        (``crop.i0, crop.j0``) or back (their negatives)."""
        return CellBox(self.i0 + di, self.j0 + dj, self.i1 + di, self.j1 + dj)

    def grown(self, cells: int, shape: tuple[int, int]) -> CellBox:
        """This box widened by ``cells`` on every side, within a grid of ``shape``."""
        return CellBox(
            max(self.i0 - cells, 0),
            max(self.j0 - cells, 0),
            min(self.i1 + cells, shape[0]),
            min(self.j1 + cells, shape[1]),
        )

    def intersection(self, other: CellBox) -> CellBox | None:
        """The cells in both boxes (None when they share none)."""
        box = CellBox(
            max(self.i0, other.i0),
            max(self.j0, other.j0),
            min(self.i1, other.i1),
            min(self.j1, other.j1),
        )
        return box if box.i0 < box.i1 and box.j0 < box.j1 else None

    def union(self, other: CellBox | None) -> CellBox:
        """The smallest box holding this one and ``other`` (this one when None)."""
        if other is None:
            return self
        return CellBox(
            min(self.i0, other.i0),
            min(self.j0, other.j0),
            max(self.i1, other.i1),
            max(self.j1, other.j1),
        )


@dataclass(frozen=True, eq=False)
class FramePoints:
    """The valid points of one frame, flattened in row-major pixel order.

    Attributes:
        pixel: (N,) flat pixel index ``v * W + u`` of each point.
        x_m: (N,) map-frame ``x``.
        y_m: (N,) map-frame ``y``.
        height_m: (N,) height above the floor.
        range_m: (N,) ground-plane distance from the camera.
        drop_m: (N,) how far below the camera each point lies (``height_m`` is the camera's
            height less it); None when not kept.
    """

    pixel: NDArray[np.int64]
    x_m: FloatArray
    y_m: FloatArray
    height_m: FloatArray
    range_m: FloatArray
    drop_m: FloatArray | None = None

    def under_camera(self, camera_height_m: float, keep: BoolArray | None = None) -> FramePoints:
        """The points (only ``keep``'s, if given) with heights under a camera
        ``camera_height_m`` above the floor: bit for bit what :func:`frame_points` gives at
        that height for the same depth with the other pixels' returns removed (the rays and
        the drops do not change), for a caller that needs a frame's points at two heights."""
        if self.drop_m is None:
            raise ValueError("FramePoints.under_camera: these points keep no drop_m")
        if keep is None:
            return replace(self, height_m=camera_height_m - self.drop_m)
        drop_m = self.drop_m[keep]
        return FramePoints(
            pixel=self.pixel[keep],
            x_m=self.x_m[keep],
            y_m=self.y_m[keep],
            height_m=camera_height_m - drop_m,
            range_m=self.range_m[keep],
            drop_m=drop_m,
        )


@dataclass(frozen=True, eq=False)
class FrameProjection:
    """Per-cell evidence of one frame, inside the box of cells the frame can reach.

    Attributes:
        box: the cells covered, in the grid the frame was projected on.
        obstacle: (bh, bw) bool, cells with ``>= obstacle_min_points`` points in the height band.
        explored: (bh, bw) bool, cells with ``>= explored_min_points`` points of any height, plus
            the view wedge when ``fill_view_wedge``.
        categories: (C, bh, bw) bool, cells with ``>= category_min_points`` points of category
            ``c`` (0-based index into the score channels).
        present_categories: the indices ``c`` with at least one cell set, ascending.
    """

    box: CellBox
    obstacle: BoolArray
    explored: BoolArray
    categories: BoolArray
    present_categories: tuple[int, ...]


# --------------------------------------------------------------------------- validation


def _check_array(name: str, value: object, ndim: tuple[int, ...]) -> NDArray[np.floating]:
    if not isinstance(value, np.ndarray):
        raise MapInputError(f"{name}: expected a numpy array, got {type(value).__name__}")
    if value.ndim not in ndim:
        raise MapInputError(
            f"{name}: expected {' or '.join(map(str, ndim))} dims, got shape {value.shape}"
        )
    if not np.issubdtype(value.dtype, np.floating):
        raise MapInputError(f"{name}: expected a float array (metres / scores), got {value.dtype}")
    return value


def validate_depth(depth_m: object, intrinsics: CameraIntrinsics) -> NDArray[np.floating]:
    """Check a depth image and return it as (H, W).

    Args:
        depth_m: (H, W) or Habitat's (H, W, 1) float depth in metres; ``0`` or values
            ``>= max_depth_m`` (``+inf`` included) mean "no return".
        intrinsics: the camera; its size must be W x H.

    Raises:
        MapInputError: not a float array, wrong shape, NaN or negative values.
    """
    depth = _check_array("depth_m", depth_m, (2, 3))
    if depth.ndim == 3:
        if depth.shape[2] != 1:
            raise MapInputError(f"depth_m: expected (H, W) or (H, W, 1), got {depth.shape}")
        depth = depth[:, :, 0]
    h, w = depth.shape
    if (w, h) != (intrinsics.width_px, intrinsics.height_px):
        raise MapInputError(
            f"depth_m: image is {w}x{h} (WxH) but intrinsics are "
            f"{intrinsics.width_px}x{intrinsics.height_px}"
        )
    lowest = float(np.min(depth))  # NaN propagates through min
    if math.isnan(lowest):
        raise MapInputError("depth_m: contains NaN; mark missing returns with 0 instead")
    if lowest < 0.0:
        raise MapInputError(f"depth_m: negative depth {lowest:.3g} m; depth must be >= 0")
    return depth


def validate_scores(
    scores: object, depth_shape: tuple[int, int], num_categories: int | None
) -> NDArray[np.floating]:
    """Check per-pixel category scores.

    Args:
        scores: (C, H, W) float scores (or one-hot) in ``[0, 1]``.
        depth_shape: ``(H, W)`` of the depth image.
        num_categories: the expected ``C`` (``None``: any).

    Raises:
        MapInputError: not a float array, wrong shape, NaN or values outside ``[0, 1]``.
    """
    arr = _check_array("category_scores", scores, (3,))
    expected = (arr.shape[0] if num_categories is None else num_categories, *depth_shape)
    if arr.shape != expected:
        raise MapInputError(
            f"category_scores: expected shape (C, H, W) = {expected}, got {arr.shape}"
        )
    if arr.size == 0:
        return arr
    lo, hi = float(np.min(arr)), float(np.max(arr))
    if math.isnan(lo) or math.isnan(hi):
        raise MapInputError("category_scores: contains NaN")
    if lo < 0.0 or hi > 1.0:
        raise MapInputError(f"category_scores: values must lie in [0, 1], got [{lo:.3g}, {hi:.3g}]")
    return arr


def validate_pose(pose: object) -> Pose2D:
    """Check that ``pose`` is a :class:`Pose2D` with finite values."""
    if not isinstance(pose, Pose2D):
        raise MapInputError(f"pose: expected Pose2D, got {type(pose).__name__}")
    if not all(math.isfinite(v) for v in (pose.x_m, pose.y_m, pose.yaw_rad)):
        raise MapInputError(f"pose: values must be finite, got {pose}")
    return pose


def validate_intrinsics(intrinsics: object) -> CameraIntrinsics:
    """Check that ``intrinsics`` is a :class:`CameraIntrinsics` with a positive size and FOV."""
    if not isinstance(intrinsics, CameraIntrinsics):
        raise MapInputError(
            f"intrinsics: expected CameraIntrinsics, got {type(intrinsics).__name__}"
        )
    if intrinsics.width_px <= 0 or intrinsics.height_px <= 0:
        raise MapInputError(f"intrinsics: size must be positive, got {intrinsics}")
    if not 0.0 < intrinsics.hfov_rad < math.pi:
        raise MapInputError(f"intrinsics: hfov_rad must lie in (0, pi), got {intrinsics.hfov_rad}")
    return intrinsics


# --------------------------------------------------------------------------- geometry


@functools.lru_cache(maxsize=16)
def pixel_rays(intrinsics: CameraIntrinsics) -> tuple[FloatArray, FloatArray]:
    """Normalised ray slopes of the pixel centres.

    Returns:
        ``(u_slope (W,), v_slope (H,))``: a pixel at depth ``z`` lies at camera
        ``x = u_slope[u] * z``, ``y = v_slope[v] * z``. Read-only arrays (cached).
    """
    u = (
        np.arange(intrinsics.width_px, dtype=np.float64) + 0.5 - intrinsics.cx_px
    ) / intrinsics.fx_px
    v = (
        np.arange(intrinsics.height_px, dtype=np.float64) + 0.5 - intrinsics.cy_px
    ) / intrinsics.fy_px
    u.flags.writeable = False
    v.flags.writeable = False
    return u.astype(np.float64, copy=False), v.astype(np.float64, copy=False)


def frame_points(
    depth_m: NDArray[np.floating],
    pose: Pose2D,
    intrinsics: CameraIntrinsics,
    camera_height_m: float,
    max_depth_m: float,
) -> FramePoints:
    """Map-frame points of every pixel with a return (``0 < depth < max_depth_m``).

    Args:
        depth_m: (H, W) depth in metres, already validated.
        pose: agent pose in the map frame.
        intrinsics: the camera (W x H).
        camera_height_m: camera height above the floor.
        max_depth_m: readings at or above this are "no return".
    """
    u_slope, v_slope = pixel_rays(intrinsics)
    z = np.asarray(depth_m, dtype=np.float64).ravel()
    pixel = np.flatnonzero((z > 0.0) & (z < max_depth_m))
    z = z[pixel]
    w = intrinsics.width_px
    forward = z
    left = -u_slope[pixel % w] * z
    drop = v_slope[pixel // w] * z
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    return FramePoints(
        pixel=pixel,
        x_m=pose.x_m + c * forward - s * left,
        y_m=pose.y_m + s * forward + c * left,
        height_m=camera_height_m - drop,
        range_m=np.hypot(forward, left),
        drop_m=drop,
    )


def vision_box(grid: GridSpec, pose: Pose2D, vision_range_m: float) -> CellBox:
    """Cells of ``grid`` within ``vision_range_m`` (plus one cell) of the agent, clipped to it."""
    ai, aj = grid.xy_to_ij(pose.x_m, pose.y_m)
    r = math.ceil(vision_range_m / grid.cell_m) + 1
    n = grid.size_cells
    return CellBox(
        i0=min(max(ai - r, 0), n),
        j0=min(max(aj - r, 0), n),
        i1=max(min(ai + r + 1, n), 0),
        j1=max(min(aj + r + 1, n), 0),
    )


def _flat_box_index(
    x_m: FloatArray, y_m: FloatArray, grid: GridSpec, box: CellBox
) -> tuple[NDArray[np.int64], BoolArray]:
    """Flat index into the box of each point's cell, and whether the cell is inside the box."""
    i = np.floor((y_m - grid.origin_y_m) / grid.cell_m).astype(np.int64)
    j = np.floor((x_m - grid.origin_x_m) / grid.cell_m).astype(np.int64)
    inside = (i >= box.i0) & (i < box.i1) & (j >= box.j0) & (j < box.j1)
    return (i - box.i0) * (box.j1 - box.j0) + (j - box.j0), inside


def _cells_with(flat: NDArray[np.int64], box: CellBox, min_points: int) -> BoolArray:
    """(bh, bw) bool: cells of the box hit by at least ``min_points`` of the flat indices."""
    bh, bw = box.shape
    counts = np.bincount(flat, minlength=bh * bw)
    return (counts >= min_points).reshape(bh, bw)


def view_wedge_cells(
    points: FramePoints,
    pose: Pose2D,
    intrinsics: CameraIntrinsics,
    keep: BoolArray,
    floor: BoolArray,
    cell_m: float,
) -> tuple[FloatArray, FloatArray]:
    """Ground-plane samples of the free space each image column sees.

    With a horizontal pinhole camera every image column is one vertical plane through the
    camera, i.e. one ray on the ground. A floor return at ground range ``r`` in that column
    means the line of sight to it is empty, so the ray from the camera to ``r`` crosses only
    open floor; the sparse far floor samples (16 cm apart at 4 m for a 160x120 frame) are
    joined that way. Obstacle and ceiling returns add only their own cells (a shelf above a
    floor gap does not open it). Columns without a floor return add nothing.

    Args:
        points: the frame's points.
        pose: agent pose.
        intrinsics: the camera.
        keep: (N,) which points count (in range and on the map).
        floor: (N,) which points are floor returns (below the obstacle band).
        cell_m: sampling step is half a cell.

    Returns:
        ``(x_m, y_m)`` of the samples, each (M,).
    """
    u_slope, _ = pixel_rays(intrinsics)
    w = intrinsics.width_px
    sel = keep & floor
    reach = np.zeros(w, dtype=np.float64)
    np.maximum.at(reach, points.pixel[sel] % w, points.range_m[sel])
    cols = np.flatnonzero(reach > 0.0)
    if cols.size == 0:
        empty = np.zeros(0, dtype=np.float64)
        return empty, empty
    step = 0.5 * cell_m
    t = (np.arange(math.ceil(float(reach.max()) / step)) + 0.5) * step
    norm = np.hypot(1.0, u_slope[cols])
    fwd, left = 1.0 / norm, -u_slope[cols] / norm
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    dx, dy = c * fwd - s * left, s * fwd + c * left
    use = t[None, :] <= reach[cols, None]
    x = pose.x_m + dx[:, None] * t[None, :]
    y = pose.y_m + dy[:, None] * t[None, :]
    return x[use], y[use]


def project_frame(
    depth_m: NDArray[np.floating],
    category_scores: NDArray[np.floating],
    pose: Pose2D,
    intrinsics: CameraIntrinsics,
    grid: GridSpec,
    config: ProjectionConfig,
    num_categories: int | None = None,
    points: FramePoints | None = None,
) -> FrameProjection:
    """Project one frame onto ``grid`` (paper III.C: point cloud -> height band -> top-down map).

    Args:
        depth_m: (H, W) or (H, W, 1) float depth in metres; ``0`` / ``>= max_depth_m`` = no return.
        category_scores: (C, H, W) float scores in ``[0, 1]``.
        pose: agent pose in the map frame.
        intrinsics: the camera (W x H).
        grid: the grid to bin into (metres <-> cells).
        config: thresholds and ranges.
        num_categories: the ``C`` that ``category_scores`` must have (``None``: any).
        points: the frame's points when the caller made them already (:func:`frame_points`
            of ``depth_m`` at ``config.camera_height_m`` and ``config.max_depth_m``, or
            :meth:`FramePoints.under_camera`); None: made here.

    Returns:
        The frame's evidence inside the box of cells within the vision range of the agent.
        Inputs are not modified.

    Raises:
        MapInputError: see :func:`validate_depth`, :func:`validate_scores`, :func:`validate_pose`,
            :func:`validate_intrinsics`.
    """
    pose = validate_pose(pose)
    intrinsics = validate_intrinsics(intrinsics)
    depth = validate_depth(depth_m, intrinsics)
    scores = validate_scores(category_scores, (depth.shape[0], depth.shape[1]), num_categories)
    if points is None:
        points = frame_points(depth, pose, intrinsics, config.camera_height_m, config.max_depth_m)
    box = vision_box(grid, pose, config.vision_range_m)
    flat, inside = _flat_box_index(points.x_m, points.y_m, grid, box)
    keep = inside & (points.range_m <= config.vision_range_m)
    height = points.height_m
    band = (height >= config.obstacle_min_height_m) & (height <= config.obstacle_max_height_m)
    obstacle = _cells_with(flat[keep & band], box, config.obstacle_min_points)
    explored = _cells_with(flat[keep], box, config.explored_min_points)
    if config.fill_view_wedge:
        floor = height < config.obstacle_min_height_m
        wx, wy = view_wedge_cells(points, pose, intrinsics, keep, floor, grid.cell_m)
        wflat, winside = _flat_box_index(wx, wy, grid, box)
        explored.reshape(-1)[wflat[winside]] = True
    categories, present = _category_cells(scores, points, flat, keep, box, config)
    return FrameProjection(box, obstacle, explored, categories, present)


def _category_cells(
    category_scores: NDArray[np.floating],
    points: FramePoints,
    flat: NDArray[np.int64],
    keep: BoolArray,
    box: CellBox,
    config: ProjectionConfig,
) -> tuple[BoolArray, tuple[int, ...]]:
    """(C, bh, bw) cells per category and the categories present (one bincount per category)."""
    num = category_scores.shape[0]
    bh, bw = box.shape
    cells = np.zeros((num, bh, bw), dtype=bool)
    if num == 0:
        return cells, ()
    # Box cell of every pixel, -1 where the pixel maps nowhere (no return, out of range).
    pixel_cell = np.full(category_scores[0].size, -1, dtype=np.int64)
    pixel_cell[points.pixel[keep]] = flat[keep]
    hits = category_scores.reshape(num, -1) >= config.category_score_threshold
    present = []
    for c in np.flatnonzero(hits.any(axis=1)):
        cell = pixel_cell[hits[c]]
        cells[c] = _cells_with(cell[cell >= 0], box, config.category_min_points)
        if cells[c].any():
            present.append(int(c))
    return cells, tuple(present)
