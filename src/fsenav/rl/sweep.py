"""The map-level env's 2-D visibility sweep: one frame's map evidence from a house's layers.

One low-level step, per image column of the camera (``W`` rays on the ground plane through
the camera, at the column's angle), sampled every half map cell (one 2.5 cm layer cell) out
to the vision range:

* each sample reads the house's :class:`~fsenav.sim.top_down.TopDownLayers` cell: the top of
  its occupant ``T`` (0 for floor), its base ``B`` (lowest point), its category and the
  ground-plane line of its tallest vertical face;
* where the ray crosses that face inside the cell, the sample moves onto the crossing
  (:func:`face_crossing`): the exact range of the surface rendered points lie on (the map cell
  of a wall's points does not depend on how the house's cells and the map's are aligned, nor
  on the ray sampling);
* a pixel row of upward slope ``s`` (height ``h + s t`` at ground range ``t``) ends at the
  first sample it enters; with the running horizon ``H`` (the largest ``(T - h) / t`` so far
  of occupants standing on the floor, starting at the frustum's lower edge) and the running
  roof ``U`` (the smallest ``(B - h) / t`` so far of occupants reaching above the camera
  with a gap under them, a plant's crown, starting at the upper edge) the rows ending at a
  sample are those with ``H < s <= min((T - h) / t, U)`` (and ``s > (B - h) / t`` under a
  crown): the image rows of that span; rows still open end on the ceiling (over the
  house's floor) instead; see-through objects (open shelves) take points from every open row
  they hold and end none;
* a sample's points have heights ``h + H t .. h + min(...) t``: in the obstacle band they
  count as obstacle points, anything counts as explored points, an object's as category points
  (ground truth scores 1), each weighted by its rows, binned on the mapper's cells and
  thresholded by the mapper's ``*_min_points``; samples nearer than the depth sensor's minimum
  (``z < min_depth_m``) occlude but add no points, as the clipped depth does;
* the view wedge: per column, every sample up to its farthest floor return (points below the
  obstacle band) is explored, as :func:`fsenav.mapping.projection.view_wedge_cells` does.

A ray stops at the first sample where its horizon meets its roof (no row is open past it) or
a few samples past its first full-height cell (a wall, as tall as the house's tallest occupant
and its ceiling) when that wall stands on the floor (its base in the obstacle band's foot) and
hides what is behind it (not see-through): no later sample can add evidence. Why: the wall's
horizon is at least ``(B - h) / t_w`` (``B`` the tallest top, ``t_w`` its surface range,
within ``delta`` of its sample, ``delta`` the face crossing's largest shift: its cell widened
by the crossing tolerance, corner to corner); a later sample's rows lie under ``(B - h) / t'``
with ``t' >= t - delta``, and the ceiling's under ``(C - h) / t_prev`` with ``C <= B``: both at
most the horizon once ``t - t_w >= 2 delta``.

Why a compiled loop (numba): the same rules written as whole-array numpy were a third of the
map-level env's time (160 rays x up to 200 samples, most of them behind walls or closed); one
pass per ray that stops where the ray does is the rules as stated above and costs a fraction
of that (``fsenav bench train``'s ``sweep_ms_*``). Sums are accumulated in ray order, sample
order, as ``np.bincount`` over the rays' samples would, so the evidence matched the
whole-array version it replaced bit for bit on the frames compared when it came in (a check
that left with that version; the tests pin the rules' behaviour).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from fsenav.core.categories import NUM_CATEGORIES
from fsenav.core.geometry import CameraIntrinsics, Pose2D
from fsenav.core.grid import GridSpec
from fsenav.mapping.projection import FrameProjection, ProjectionConfig, vision_box
from fsenav.sim.top_down import TopDownLayers

FACE_CELL_TOLERANCE = 0.25
"""How far (in cells) outside its cell a face crossing may lie and still count as the
cell's surface (the rasteriser marks a face's cell from its centre's nearness)."""


@dataclass(frozen=True, eq=False)
class CameraRays:
    """Per-column ray constants of one camera (see :func:`sweep_frame`)."""

    angle_rad: NDArray[np.float64]
    """(W,) ray angle left of the heading."""
    rows_per_slope: NDArray[np.float64]
    """(W,) pixel rows per unit of upward slope ``dh / dt``."""
    column_weight: float
    """Image columns one ray stands for."""
    centre_row: float
    """``cy``: the principal point's row."""
    height_px: int
    """Pixel rows of the image."""
    half_slope: NDArray[np.float64]
    """(W,) the frustum's upper (and minus its lower) edge, as a slope ``dh / dt``."""
    range_m: NDArray[np.float64]
    """(K,) ground range of the samples (every half cell)."""
    valid: NDArray[np.bool_]
    """(W, K) samples whose depth ``z`` lies in the sensor's range (and within the vision
    range): nearer ones occlude but give no points, as the clipped depth does."""


def camera_rays(
    intrinsics: CameraIntrinsics,
    columns: int,
    vision_range_m: float,
    step_m: float,
    min_depth_m: float,
    max_depth_m: float,
) -> CameraRays:
    """Ray constants for ``columns`` rays spread evenly over the image's columns."""
    u = (np.arange(columns) + 0.5) * (intrinsics.width_px / columns) - intrinsics.cx_px
    u_slope = u / intrinsics.fx_px
    norm = np.hypot(1.0, u_slope)
    half = (0.5 * intrinsics.height_px) / intrinsics.fy_px
    steps = math.ceil(vision_range_m / step_m)
    t = ((np.arange(steps) + 0.5) * step_m).astype(np.float64)
    depth = t[None, :] / norm[:, None]
    valid = (depth >= min_depth_m) & (depth < max_depth_m) & (t[None, :] <= vision_range_m)
    return CameraRays(
        angle_rad=np.arctan2(-u_slope, 1.0),
        rows_per_slope=intrinsics.fy_px * norm,
        column_weight=intrinsics.width_px / columns,
        centre_row=float(intrinsics.cy_px),
        height_px=intrinsics.height_px,
        half_slope=half / norm,
        range_m=t,
        valid=valid,
    )


@dataclass(frozen=True, eq=False)
class SweepSamples:
    """What the sweep saw besides the evidence (perception noise draws from it)."""

    floor_cells: NDArray[np.int64]
    """(M,) vision-box cells of the frame's floor-return samples, in ray order."""
    swept: int
    """Samples the rays were swept over (each ray up to where it closed or was cut)."""


@numba.njit(cache=True, error_model="numpy")
def face_crossing(
    nx: float,
    nz: float,
    d: float,
    w0x: float,
    w0z: float,
    ax: float,
    az: float,
    li: float,
    lj: float,
    origin_x_m: float,
    origin_z_m: float,
    inv_cell: float,
    default_m: float,
) -> float:
    """Range at which the ray from world ``(w0x, w0z)`` along ``(ax, az)`` crosses the face
    line ``nx x + nz z = d`` of layer cell ``(li, lj)``, when the crossing lies ahead and within
    :data:`FACE_CELL_TOLERANCE` of the cell; else ``default_m`` (also for no face: NaN)."""
    cross = (d - nx * w0x - nz * w0z) / (nx * ax + nz * az)
    cj = (w0x - origin_x_m + ax * cross) * inv_cell - lj
    ci = (w0z - origin_z_m + az * cross) * inv_cell - li
    tol = FACE_CELL_TOLERANCE
    if cj > -tol and cj < 1 + tol and ci > -tol and ci < 1 + tol and cross > 0:
        return cross
    return default_m


@numba.njit(cache=True, error_model="numpy")
def _rows_between(low: float, high: float, rows_per_slope: float, top: float, n: int) -> float:
    """Pixel rows of one column whose upward slope lies in ``(low, high]``: row ``v`` has slope
    ``-(v + 0.5 - cy) / R``, so the rows above ``low`` are those with ``v < cy - 0.5 - low R``."""
    a = min(max(np.ceil(top - low * rows_per_slope), 0.0), float(n))
    b = min(max(np.ceil(top - high * rows_per_slope), 0.0), float(n))
    return max(a - b, 0.0)


@numba.njit(cache=True, error_model="numpy")
def _layer_cell(
    w0: float, a: float, t: float, origin_m: float, inv: float, size: int
) -> tuple[float, int]:
    """Unclipped layer row (or column) of the sample at range ``t`` and its clipped index."""
    f = math.floor(((w0 - origin_m) + a * t) * inv)
    return float(f), min(max(f, 0), size - 1)


@numba.njit(cache=True, error_model="numpy")
def _is_open(category: float, open_ids: NDArray[np.int32]) -> bool:
    """Whether the category is see-through."""
    for c in open_ids:  # noqa: SIM110 - numba compiles loops, not generator expressions
        if int(category) == c:
            return True
    return False


@numba.njit(cache=True, error_model="numpy")
def _sample_range(
    cell: NDArray[np.float32], t: float, fi: float, fj: float, ray: NDArray[np.float64],
    layer: NDArray[np.float64], camera: NDArray[np.float64],
) -> float:  # fmt: skip
    """The sample's range, moved onto its cell's face where the ray crosses it."""
    nx = np.float64(cell[4])
    if math.isnan(nx):
        return t
    nz, d = np.float64(cell[5]), np.float64(cell[6])
    return face_crossing(
        nx, nz, d, camera[0], camera[1], ray[2], ray[3], fi, fj, layer[0], layer[1], layer[2], t
    )


@numba.njit(cache=True, error_model="numpy")
def _band_share(lo: float, hi: float, band_lo: float, band_hi: float) -> float:
    """Share of the heights ``[lo, hi]`` inside the obstacle band."""
    if hi - lo <= 1e-9:
        return 0.0
    return max(min(hi, band_hi) - max(lo, band_lo), 0.0) / max(hi - lo, 1e-9)


@numba.njit(cache=True, error_model="numpy")
def _map_cell(ts: float, top: float, ray: NDArray[np.float64], camera: NDArray[np.float64],
              box: NDArray[np.int64]) -> int:  # fmt: skip
    """Vision-box cell of the sample's points (-1 off the box)."""
    tp = ts + (camera[10] if top > 0.0 else 0.0)
    mi = math.floor(((camera[3] - camera[5]) + ray[1] * tp) * camera[6])
    mj = math.floor(((camera[2] - camera[4]) + ray[0] * tp) * camera[6])
    if mi >= box[0] and mi < box[2] and mj >= box[1] and mj < box[3]:
        return (mi - box[0]) * (box[3] - box[1]) + (mj - box[1])
    return -1


@numba.njit(cache=True, error_model="numpy")
def _sweep_ray(
    packed: NDArray[np.float32],
    layer: NDArray[np.float64],
    ray: NDArray[np.float64],
    range_m: NDArray[np.float64],
    valid: NDArray[np.bool_],
    camera: NDArray[np.float64],
    box: NDArray[np.int64],
    open_ids: NDArray[np.int32],
    cut_ray: bool,
    out: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.int64],
               NDArray[np.int64], NDArray[np.int64]],
) -> int:  # fmt: skip
    """One ray, sample by sample (module docstring), until no row is open or (``cut_ray``) a
    few samples past its first wall; returns its last floor return (-1: none).

    ``out``: obstacle and explored weights per vision-box cell, the object samples ``(category,
    cell, rows)``, floor-return cells, this ray's cells per sample, and the counts of the
    object samples, floor returns and samples swept so far (updated)."""
    obstacle_w, explored_w, objects, floor_cells, ray_cells, counts = out
    rows_n, cols_n = packed.shape[0], packed.shape[1]
    h, band_lo, band_hi = camera[7], camera[8], camera[9]
    per_slope, half = ray[4], ray[5]
    k_end, wall_seen = range_m.shape[0], not cut_ray
    horizon, roof, ceil_prev, reach = -half, half, np.inf, -1
    k = 0
    while k < k_end:
        t = range_m[k]
        fi, i = _layer_cell(camera[1], ray[3], t, layer[1], layer[2], rows_n)
        fj, j = _layer_cell(camera[0], ray[2], t, layer[0], layer[2], cols_n)
        cell = packed[i, j]
        top, base = np.float64(cell[0]), np.float64(cell[1])
        see_through = _is_open(cell[2], open_ids)
        if not wall_seen and top >= layer[4]:  # the first full-height cell: the wall cut
            wall_seen = True
            if base <= band_lo and not see_through:
                k_end = min(k + int(layer[5]) + 1, k_end)
        ts = _sample_range(cell, t, fi, fj, ray, layer, camera)
        slope, under = (top - h) / ts, (base - h) / ts
        over = base > band_lo and top > h
        before, roof_before = max(horizon, under) if over else horizon, roof
        if not (over or see_through):
            horizon = max(horizon, slope)
        if over and not see_through:
            roof = min(roof, under)
        upper = min(min(slope, half), roof_before)
        ceil_k = (layer[3] - h) / t
        rows, ceiling_rows = 0.0, 0.0
        if valid[k]:
            rows = _rows_between(before, upper, per_slope, camera[11], int(camera[12]))
            if cell[3] > 0.0:
                ceiling_rows = _rows_between(
                    max(ceil_k, horizon), min(ceil_prev, roof), per_slope, camera[11],
                    int(camera[12]),
                )  # fmt: skip
        ceil_prev = ceil_k
        m = _map_cell(ts, top, ray, camera, box)
        ray_cells[k] = m
        if m >= 0 and (rows > 0.0 or ceiling_rows > 0.0):
            rows *= camera[13]
            lo = max(h + before * ts, 0.0)
            obstacle_w[m] += rows * _band_share(lo, h + upper * ts, band_lo, band_hi)
            explored_w[m] += rows + ceiling_rows * camera[13]
            if rows > 0.0 and cell[2] > 0.0:
                n = counts[0]
                objects[n, 0], objects[n, 1], objects[n, 2] = cell[2], m, rows
                counts[0] = n + 1
            if rows > 0.0 and lo < band_lo:
                floor_cells[counts[1]] = m
                counts[1] += 1
                reach = k
        k += 1
        if horizon >= roof:  # closed: no row is open past this sample
            break
    counts[2] += k
    return reach


@numba.njit(cache=True, error_model="numpy")
def _sweep_kernel(
    packed: NDArray[np.float32],
    layer: NDArray[np.float64],
    rays: NDArray[np.float64],
    range_m: NDArray[np.float64],
    valid: NDArray[np.bool_],
    camera: NDArray[np.float64],
    box: NDArray[np.int64],
    open_ids: NDArray[np.int32],
    cut_rays: bool,
    obstacle_w: NDArray[np.float64],
    explored_w: NDArray[np.float64],
    wedge: NDArray[np.bool_],
    objects: NDArray[np.float64],
    floor_cells: NDArray[np.int64],
) -> NDArray[np.int64]:
    """Sweep every ray (:func:`_sweep_ray`) in order and mark the view wedge; returns how many
    object samples and floor returns were listed and how many samples were swept.

    ``layer``: ``(origin_x, origin_z, inv_cell, ceiling, wall_m, wall_extra)``; ``rays``: (W, 6)
    ``(cos, sin, ax, az, rows_per_slope, half_slope)`` (map-frame direction, world direction
    per metre, the column's constants); ``camera``: ``(w0x, w0z, pose_x, pose_y, grid_origin_x,
    grid_origin_y, inv_map_cell, h, band_lo, band_hi, surface_shift, centre_row - 0.5,
    height_px, column_weight, fill_wedge)``; ``box``: ``(i0, j0, i1, j1)``.
    """
    ray_cells = np.empty(range_m.shape[0], np.int64)
    counts = np.zeros(3, np.int64)
    out = (obstacle_w, explored_w, objects, floor_cells, ray_cells, counts)
    for r in range(rays.shape[0]):
        reach = _sweep_ray(
            packed, layer, rays[r], range_m, valid[r], camera, box, open_ids, cut_rays, out
        )
        if camera[14] > 0.5:
            for k in range(reach + 1):
                if ray_cells[k] >= 0:
                    wedge[ray_cells[k]] = True
    return counts


def sweep_frame(
    layers: TopDownLayers,
    start_xz_m: tuple[float, float],
    start_heading_rad: float,
    pose: Pose2D,
    rays: CameraRays,
    grid: GridSpec,
    projection: ProjectionConfig,
    num_categories: int = NUM_CATEGORIES,
    surface_shift_m: float = 0.001,
    open_ids: tuple[int, ...] = (),
    cut_rays: bool = True,
) -> tuple[FrameProjection, SweepSamples]:
    """One frame's per-cell evidence from the house's top-down layers (module docstring).

    Args:
        layers: the house's layers (world frame; their border cells are empty, as the
            NavGrid's padding makes them).
        start_xz_m: world ``(x, z)`` of the episode's start (the map frame's origin).
        start_heading_rad: world heading of the start (the map frame's ``x`` axis).
        pose: the agent's map-frame pose.
        rays: the camera's rays (:func:`camera_rays`).
        grid: the mapper's global grid.
        projection: the mapper's per-frame rules.
        num_categories: category channels ``C``.
        surface_shift_m: how much further along the ray than its surface (the face crossing,
            or the sample) an occupant's points are binned: a millimetre, so that a point on
            a face that lies on a cell boundary goes to the cell behind it, as the rendered
            point's depth (a hair past the face) does.
        open_ids: 1-based category ids of see-through objects.
        cut_rays: stop each ray a few samples past its first wall (module docstring; the same
            evidence, fewer samples); False sweeps on (tests).

    Returns:
        The evidence, and the samples (for perception noise).
    """
    phi = pose.yaw_rad + rays.angle_rad  # (W,) map-frame ray angles
    cos_p, sin_p = np.cos(phi), np.sin(phi)
    # World cell of each sample: world = start + R(map), affine in t along each ray.
    c, s = math.cos(start_heading_rad), math.sin(start_heading_rad)
    wx0 = start_xz_m[0] - c * pose.y_m - s * pose.x_m
    wz0 = start_xz_m[1] + s * pose.y_m - c * pose.x_m
    ray_table = np.stack(
        [cos_p, sin_p, -(c * sin_p + s * cos_p), s * sin_p - c * cos_p, rays.rows_per_slope,
         rays.half_slope],
        axis=1,
    )  # fmt: skip
    step = float(rays.range_m[1] - rays.range_m[0]) if rays.range_m.size > 1 else 1.0
    delta = (1.0 + 2.0 * FACE_CELL_TOLERANCE) * math.sqrt(2.0) * layers.cell_m
    wall_m = max(layers.tallest_m, layers.ceiling_m)
    layer = np.array(
        [layers.origin_x_m, layers.origin_z_m, 1.0 / layers.cell_m, layers.ceiling_m, wall_m,
         math.ceil(2.0 * delta / step)],
    )  # fmt: skip
    box = vision_box(grid, pose, projection.vision_range_m)
    camera = np.array(
        [wx0, wz0, pose.x_m, pose.y_m, grid.origin_x_m, grid.origin_y_m, 1.0 / grid.cell_m,
         projection.camera_height_m, projection.obstacle_min_height_m,
         projection.obstacle_max_height_m, surface_shift_m, rays.centre_row - 0.5,
         rays.height_px, rays.column_weight, float(projection.fill_view_wedge)],
    )  # fmt: skip
    bh, bw = box.shape
    cells = bh * bw
    obstacle_w = np.zeros(cells, np.float64)
    explored_w = np.zeros(cells, np.float64)
    wedge = np.zeros(cells, np.bool_)
    samples = rays.valid.size
    object_samples = np.empty((samples, 3), np.float64)
    floor_cells = np.empty(samples, np.int64)
    n_obj, n_floor, swept = _sweep_kernel(
        layers.packed, layer, ray_table, rays.range_m, rays.valid, camera,
        np.array([box.i0, box.j0, box.i1, box.j1], np.int64), np.array(open_ids, np.int32),
        cut_rays, obstacle_w, explored_w, wedge, object_samples, floor_cells,
    )  # fmt: skip
    obstacle = (obstacle_w >= projection.obstacle_min_points - 1e-9).reshape(bh, bw)
    explored = (explored_w >= projection.explored_min_points - 1e-9) | wedge
    categories = np.zeros((num_categories, bh, bw), bool)
    present = []
    if n_obj:
        obj = object_samples[:n_obj]
        obj_cat, obj_cell = obj[:, 0].astype(np.int64), obj[:, 1].astype(np.int64)
        for cid in np.unique(obj_cat):
            sel = obj_cat == cid
            counts = np.bincount(obj_cell[sel], weights=obj[sel, 2], minlength=cells)
            found = counts >= projection.category_min_points - 1e-9
            if found.any():
                categories[int(cid) - 1] = found.reshape(bh, bw)
                present.append(int(cid) - 1)
    frame = FrameProjection(box, obstacle, explored.reshape(bh, bw), categories, tuple(present))
    return frame, SweepSamples(floor_cells[:n_floor].copy(), int(swept))
