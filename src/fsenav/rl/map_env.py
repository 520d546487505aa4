"""The map-level training env: :class:`GlobalPolicyEnv` without rendering (2-D visibility sweep).

Design (chosen by measurement, ``fsenav bench train``). A profile of the rendering env (cpu
preset, 160x120 frames, 400 low-level steps under cProfile, one process) puts its time per
low-level step at: local planner 36 % (Fast Marching 22 %, traversable map and collision
window 14 %), rendering 16 %, the mapper's projection 13 %, the smooth-coverage reward 10 % (the
explored area of the whole global map, every step), the target check 7 %, the global step's
frontiers and observation 11 %. A ray-cast renderer for the unchanged mapper (design "a")
could remove at most the 16 %; a sweep written straight into the map (design "b", this
module) removes frame and projection (29 %) and keeps every rule downstream of the map
(frontiers, masks, planner, collisions, reward) literally the same code. On top of it the
env keeps the coverage reward's explored area per changed block (the same rewards, 10 % less),
sweeps each frame only a few samples past its rays' walls (:func:`_wall_cuts`; the same
evidence), and lets its planner keep its traversable map (and so its distance field) for up to
:attr:`MapEnvConfig.rebuild_every_steps` plans while no obstacle within
:attr:`MapEnvConfig.rebuild_near_m` of the agent changed. The same profile of this env then
puts its time per low-level step at: the sweep 39 %, the planner 26 % (Fast Marching 16 %),
the global step's frontiers and observation 15 %, the simulator's step 6 %, fusion 5 %, the
reward 4 %. The sweep (numpy, 160 rays x up to 200 samples) costs about what rendering and
projecting did, and the rest is the agent's own work, the same code as in the rendering env:
that is why the map-level env costs 1.3-1.6 times less CPU per frame than the rendering env,
not 20 times; figures in BENCHMARKS.md.

One low-level step, per image column of the camera (``W`` rays on the ground plane through
the camera, at the column's angle), sampled every :attr:`MapEnvConfig.step_cells` (half a map
cell: one 2.5 cm layer cell) out to the vision range:

* each sample reads the house's :class:`~fsenav.sim.top_down.TopDownLayers` cell: the top of
  its occupant ``T`` (0 for floor), its base ``B`` (lowest point), its category and the
  ground-plane line of its tallest vertical face;
* where the ray crosses that face inside the cell, the sample moves onto the crossing: the
  exact range of the surface rendered points lie on (the map cell of a wall's points does not
  depend on how the house's cells and the map's are aligned, nor on the ray sampling);
* a pixel row of upward slope ``s`` (height ``h + s t`` at ground range ``t``) ends at the
  first sample it enters; with the running horizon ``H`` (the largest ``(T - h) / t`` so far
  of occupants standing on the floor, starting at the frustum's lower edge) and the running
  roof ``U`` (the smallest ``(B - h) / t`` so far of occupants reaching above the camera
  with a gap under them, a plant's crown, starting at the upper edge) the rows ending at a
  sample are those with ``H < s <= min((T - h) / t, U)`` (and ``s > (B - h) / t`` under a
  crown): the image rows of that span; rows still open end on the ceiling (over the
  house's floor) instead; see-through objects (:attr:`MapEnvConfig.see_through_categories`,
  the open bookshelf) take points from every open row they hold and end none;
* a sample's points have heights ``h + H t .. h + min(...) t``: in the obstacle band they
  count as obstacle points, anything counts as explored points, an object's as category points
  (ground truth scores 1), each weighted by its rows, binned on the mapper's cells and
  thresholded by the mapper's ``*_min_points``; samples nearer than the depth sensor's minimum
  (``z < min_depth_m``) occlude but add no points, as the clipped depth does;
* the view wedge: per column, every sample up to its farthest floor return (points below the
  obstacle band) is explored, as :func:`fsenav.mapping.projection.view_wedge_cells` does;
* the result is a :class:`~fsenav.mapping.projection.FrameProjection` that
  :meth:`fsenav.agent.NavAgent.observe_projection` fuses with the mapper's rules (max over
  time, the category evidence rule of ``category_min_frames``).

Motion, collisions, episodes, metrics, reward and episode ends are the rendering env's own:
the simulator (:class:`~fsenav.sim.env.ObjectNavEnv`) runs with a renderer that draws
nothing (:class:`BlankRenderer`), and :class:`MapLevelEnv` overrides only how an observation
reaches the agent and, by default, when its planner rebuilds its map. Simplifications
against rendered frames, each one a difference in the maps or the trajectories:

* the layers' (:mod:`fsenav.sim.top_down`): one occupant per cell, the tallest, solid from
  its base to its top: no floor seen under tables or between chair legs, nothing seen over
  a crown; overhead structure left out; see-through objects hide nothing (a shelf in the
  middle of a room would show what is behind it);
* a cell's face is its tallest vertical face only (a box's corner cell has two), the ray's
  other samples (floor, tops) bin their points where they lie, within 2.5 cm of the surface;
* ground-truth segmentation only;
* the planner keeps its traversable map for up to ``rebuild_every_steps`` (25) plans unless
  the goal or the local window changes, it collides, or an obstacle cell within
  ``rebuild_near_m`` (1 m) of the agent changes: walls seen farther away wait for the next
  rebuild (the trajectories part from the rendering env's sooner; measured by the
  same-action IoU and the SR of ``fsenav bench train``).

Same poses as the rendering env (``fsenav bench train``, 6 tune episodes): explored IoU
0.98, obstacle 0.86 (median).

Optional perception noise (:class:`PerceptionNoiseConfig`, off by default; its rates are to be
measured from the learned segmenter on the tune split, not yet done) drops goal-category
evidence and adds persistent false-positive spots.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
from numpy.typing import NDArray

from fsenav.agent import AgentConfig
from fsenav.core.categories import (
    EXPLORED_CHANNEL,
    NUM_CATEGORIES,
    category_id,
    goal_category_name,
)
from fsenav.core.errors import FsenavError
from fsenav.core.geometry import CameraIntrinsics, Pose2D, pose_from_gps_compass
from fsenav.core.grid import GridSpec
from fsenav.core.observations import CameraConfig
from fsenav.mapping.projection import CellBox, FrameProjection, ProjectionConfig, vision_box
from fsenav.rl.global_env import GlobalEnvConfig, GlobalPolicyEnv
from fsenav.sim.episodes import ObjectNavEpisode
from fsenav.sim.navigability import NavGrid
from fsenav.sim.renderer import RenderedFrame
from fsenav.sim.scene import Scene
from fsenav.sim.top_down import TopDownLayers

SimKind = Literal["map", "render"]
SIM_KINDS: tuple[SimKind, ...] = ("map", "render")
"""The training worlds of ``fsenav train --sim``: ``map`` (this module) or ``render``."""


class UnknownSimError(FsenavError, ValueError):
    """A training world name that is not one of :data:`SIM_KINDS`."""


@dataclass(frozen=True)
class PerceptionNoiseConfig:
    """Segmentation errors of the map-level env (defaults: none; rates not measured yet)."""

    goal_miss_rate: float = 0.0
    """Probability that one frame's category points of the episode's goal category are lost.
    Unmeasured: 0 until it is measured from the learned segmenter on the tune split."""
    false_positive_rate: float = 0.0
    """Probability per frame of a new false-positive spot of a random goal category on a
    random visible floor sample; a spot is drawn again in every later frame that sees it.
    Unmeasured: 0 until it is measured from the learned segmenter on the tune split."""
    false_positive_radius_cells: int = 2
    """Half-size of a false-positive blob (a square of ``2 r + 1`` cells)."""

    def __post_init__(self) -> None:
        for name in ("goal_miss_rate", "false_positive_rate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise FsenavError(f"PerceptionNoiseConfig.{name} must lie in [0, 1]")

    @property
    def enabled(self) -> bool:
        return self.goal_miss_rate > 0.0 or self.false_positive_rate > 0.0


@dataclass(frozen=True)
class MapEnvConfig:
    """Settings of the sweep (the env's other settings are its :class:`GlobalEnvConfig`)."""

    columns: int | None = None
    """Rays per frame; None = one per image column of the camera (its width)."""
    step_cells: float = 0.5
    """Ray sampling step along the ground, in map cells; at most one layer cell
    (``1 / layer_subcells``), or rays step over thin walls."""
    layer_subcells: int = 2
    """House layer cells per map cell edge (2: 2.5 cm layer cells for 5 cm map cells).
    Finer layers keep chair legs and a cell's occupant nearer its true outline: same-pose
    obstacle IoU 0.71 with 1, 0.83 with 2 on 4 tune episodes, at the same ray samples."""
    rebuild_every_steps: int = 25
    """The agent's planner rebuilds its traversable map every this many plans
    (:attr:`fsenav.planning.PlannerConfig.rebuild_every_steps`; 1: every plan, as in the
    rendering env), and sooner where :attr:`rebuild_near_m` says so. Fast Marching after
    each rebuild was the largest cost once frames were gone. With 5 and no near check, the
    committed fse policy ran out of its 500 steps on tune episode house_3000000_001 (reached
    in 433 with 1); 25 with the 1 m check reaches all 4 SR episodes of ``fsenav bench
    train``, as 1 does."""
    rebuild_near_m: float | None = 1.0
    """Between rebuilds, the planner rebuilds all the same once an obstacle cell within this
    distance of the agent (Chebyshev) changed
    (:attr:`fsenav.planning.PlannerConfig.rebuild_near_m`; None: only every
    ``rebuild_every_steps``): what the agent is about to walk into is never ignored, walls
    seen far away wait for the next rebuild."""
    see_through_categories: tuple[str, ...] = ("bookshelf",)
    """Objects whose insides the camera sees into (open shelves): their cells add points to
    every row still open but hide nothing behind them (the shelf's back stands at a wall).
    Same-pose obstacle IoU of the one tune episode of 6 facing a bookshelf 0.83 -> 0.86."""
    noise: PerceptionNoiseConfig = field(default_factory=PerceptionNoiseConfig)
    """Optional segmentation errors."""

    def __post_init__(self) -> None:
        for name in self.see_through_categories:
            try:
                category_id(name)
            except ValueError:
                raise FsenavError(
                    f"MapEnvConfig.see_through_categories: unknown category {name!r}"
                ) from None
        if self.layer_subcells < 1:
            raise FsenavError(
                f"MapEnvConfig.layer_subcells must be >= 1, got {self.layer_subcells}"
            )
        if not 0.0 < self.step_cells * self.layer_subcells <= 1.0:
            raise FsenavError(
                f"MapEnvConfig.step_cells must lie in (0, 1 / layer_subcells = "
                f"{1.0 / self.layer_subcells:g}] map cells, got {self.step_cells}"
            )
        if self.rebuild_every_steps < 1:
            raise FsenavError(
                f"MapEnvConfig.rebuild_every_steps must be >= 1, got {self.rebuild_every_steps}"
            )
        if self.rebuild_near_m is not None and self.rebuild_near_m < 0.0:
            raise FsenavError(
                f"MapEnvConfig.rebuild_near_m must be >= 0 or None, got {self.rebuild_near_m}"
            )


class BlankRenderer:
    """A :class:`~fsenav.sim.env.FrameRenderer` that draws nothing (all-zero frames).

    The map-level env never reads the frames; the simulator still returns them, at the
    camera's size, so its observation space and checks hold.
    """

    def __init__(self, camera: CameraConfig) -> None:
        h, w = camera.height_px, camera.width_px
        self._frame = RenderedFrame(
            rgb=np.zeros((h, w, 3), np.uint8),
            depth_m=np.zeros((h, w), np.float32),
            instance_id=np.zeros((h, w), np.int32),
        )
        for arr in (self._frame.rgb, self._frame.depth_m, self._frame.instance_id):
            arr.flags.writeable = False

    def load_scene(self, scene: Scene) -> None:
        """Nothing to upload."""

    def render(
        self, position_xyz: tuple[float, float, float] | NDArray[np.floating], heading_rad: float
    ) -> RenderedFrame:
        return self._frame


@dataclass(frozen=True, eq=False)
class _Rays:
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
) -> _Rays:
    """Ray constants for ``columns`` rays spread evenly over the image's columns."""
    u = (np.arange(columns) + 0.5) * (intrinsics.width_px / columns) - intrinsics.cx_px
    u_slope = u / intrinsics.fx_px
    norm = np.hypot(1.0, u_slope)
    half = (0.5 * intrinsics.height_px) / intrinsics.fy_px
    steps = math.ceil(vision_range_m / step_m)
    t = ((np.arange(steps) + 0.5) * step_m).astype(np.float64)
    depth = t[None, :] / norm[:, None]
    valid = (depth >= min_depth_m) & (depth < max_depth_m) & (t[None, :] <= vision_range_m)
    return _Rays(
        angle_rad=np.arctan2(-u_slope, 1.0),
        rows_per_slope=intrinsics.fy_px * norm,
        column_weight=intrinsics.width_px / columns,
        centre_row=float(intrinsics.cy_px),
        height_px=intrinsics.height_px,
        half_slope=half / norm,
        range_m=t,
        valid=valid,
    )


def _pixel_rows(
    rays: _Rays, low: NDArray[np.float64], high: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Pixel rows (times the rays' column weight) whose upward slope lies in ``(low, high]``.

    Row ``v`` of a column has slope ``-(v + 0.5 - cy) / R`` (``R`` rows per unit slope); the
    rows above ``low`` are those with ``v < cy - 0.5 - low R``.
    """
    r = rays.rows_per_slope[:, None]
    top = rays.centre_row - 0.5
    n = rays.height_px

    def below(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.clip(np.ceil(x), 0, n)

    rows = below(top - low * r) - below(top - high * r)
    return np.maximum(rows, 0.0) * rays.column_weight


def _bin(
    flat: NDArray[np.int64], weights: NDArray[np.float64], box: CellBox, min_points: int
) -> NDArray[np.bool_]:
    bh, bw = box.shape
    counts = np.bincount(flat, weights=weights, minlength=bh * bw)
    return (counts >= min_points - 1e-9).reshape(bh, bw)


def _surface_range(
    layers: TopDownLayers,
    lflat: NDArray[np.int64],
    li: NDArray[np.float64],
    lj: NDArray[np.float64],
    w0: tuple[float, float],
    ax: NDArray[np.float64],
    az: NDArray[np.float64],
    t: NDArray[np.float64],
) -> NDArray[np.float64]:
    """(W, K) range of each sample moved onto its cell's vertical face where the ray crosses
    that face inside the cell (the exact surface a rendered point lies on), else the sample's.

    Only the samples whose cell holds a face are computed (a few in a hundred)."""
    out = np.empty(lflat.shape, np.float64)
    out[...] = t
    nx_all = np.take(layers.face_line[0], lflat)
    has = np.flatnonzero(~np.isnan(nx_all))
    if has.size == 0:
        return out
    cells = lflat.ravel()[has]
    nx = nx_all.ravel()[has].astype(np.float64)
    nz = layers.face_line[1].ravel()[cells].astype(np.float64)
    d = layers.face_line[2].ravel()[cells].astype(np.float64)
    ray = has // lflat.shape[1]
    ax_s, az_s = ax[ray, 0], az[ray, 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        cross = (d - nx * w0[0] - nz * w0[1]) / (nx * ax_s + nz * az_s)
        inv = 1.0 / layers.cell_m
        cj = (w0[0] - layers.origin_x_m + ax_s * cross) * inv - lj.ravel()[has]
        ci = (w0[1] - layers.origin_z_m + az_s * cross) * inv - li.ravel()[has]
        tol = _FACE_CELL_TOLERANCE
        inside = (cj > -tol) & (cj < 1 + tol) & (ci > -tol) & (ci < 1 + tol) & (cross > 0)
    out.ravel()[has[inside]] = cross[inside]  # a view: ``out`` is C-contiguous
    return out


_FACE_CELL_TOLERANCE = 0.25
"""How far (in cells) outside its cell a face crossing may lie and still count as the
cell's surface (the rasteriser marks a face's cell from its centre's nearness)."""


def _wall_cuts(
    layers: TopDownLayers,
    lflat: NDArray[np.int64],
    top: NDArray[np.float64],
    range_m: NDArray[np.float64],
    band_min_m: float,
    open_ids: tuple[int, ...],
) -> NDArray[np.int64]:
    """(W,) samples of each ray that can add evidence: past a few samples behind the ray's
    first full-height cell (a wall, as tall as the house's tallest occupant and the ceiling)
    no sample can (the same evidence from fewer samples).

    Why: the wall's horizon is at least ``(B - h) / t_w`` (``B`` the tallest top, ``t_w``
    its surface range, within ``delta`` of its sample, ``delta`` the face crossing's largest
    shift: its cell widened by the crossing tolerance, corner to corner); a later sample's
    rows lie under ``(B - h) / t'`` with ``t' >= t - delta``, and the ceiling's under
    ``(C - h) / t_prev`` with ``C <= B``: both at most the horizon once ``t - t_w >= 2 delta``.
    The wall must stand on the floor (its base in the obstacle band's foot, not a crown) and
    hide what is behind it (not see-through); a ray without such a wall keeps every sample.
    """
    k = top.shape[1]
    wall = top >= max(layers.tallest_m, layers.ceiling_m)
    hit = wall.any(axis=1)
    first = wall.argmax(axis=1)
    cells = lflat[np.arange(len(first)), first]
    hit &= np.take(layers.base_m, cells).astype(np.float64) <= band_min_m
    if open_ids:
        hit &= ~np.isin(np.take(layers.category, cells), open_ids)
    step = float(range_m[1] - range_m[0]) if range_m.size > 1 else 1.0
    delta = (1.0 + 2.0 * _FACE_CELL_TOLERANCE) * math.sqrt(2.0) * layers.cell_m
    return np.where(hit, np.minimum(first + math.ceil(2.0 * delta / step) + 1, k), k)


@dataclass(frozen=True, eq=False)
class _Sight:
    """One frame's constants of the sweep besides its rays (see :func:`sweep_frame`)."""

    layers: TopDownLayers
    projection: ProjectionConfig
    grid: GridSpec
    pose: Pose2D
    box: CellBox
    """The vision box: the cells the frame's evidence covers."""
    world_xz_m: tuple[float, float]
    """World ``(x, z)`` of the camera."""
    open_ids: tuple[int, ...]
    surface_shift_m: float


@dataclass(frozen=True, eq=False)
class _RaySamples:
    """Per-sample evidence of the rays (``(W, n)`` arrays, ``n`` samples per ray)."""

    flat: NDArray[np.int64]
    """Vision-box cell of each sample's points (0 off the box, where the rows are 0)."""
    rows: NDArray[np.float64]
    """Pixel rows (times the column weight) that end on the sample's occupant or floor."""
    ceiling_rows: NDArray[np.float64]
    """Pixel rows that end on the ceiling over the sample."""
    in_band: NDArray[np.float64]
    """Share of the sample's points in the obstacle band."""
    floor: NDArray[np.bool_]
    """Samples with points below the band (floor returns)."""
    category: NDArray[np.int32]
    """1-based category of the sample's occupant (0: none)."""
    wedge: NDArray[np.int64]
    """(M,) vision-box cells of the view wedge (each ray up to its last floor return)."""


def _open_rows(
    sight: _Sight,
    half: NDArray[np.float64],
    slope: NDArray[np.float64],
    t: NDArray[np.float64],
    base: NDArray[np.float64],
    cat: NDArray[np.int32],
    top: NDArray[np.float64],
) -> tuple[NDArray[np.float64], ...]:
    """``(horizon, roof, before, upper)`` of each sample: the running horizon from below and
    roof from above, and the slope span ``(before, upper]`` of the rows that end there."""
    projection = sight.projection
    h = projection.camera_height_m
    over = (base > projection.obstacle_min_height_m) & (top > h)
    see_through = np.isin(cat, sight.open_ids) if sight.open_ids else None
    any_over = bool(over.any())
    if see_through is not None and see_through.any():
        rising = np.where(over | see_through, -np.inf, slope)
    else:
        see_through = None
        rising = np.where(over, -np.inf, slope) if any_over else slope
    horizon = np.maximum(np.maximum.accumulate(rising, axis=1), -half)
    n_rays = slope.shape[0]
    before = np.concatenate([np.broadcast_to(-half, (n_rays, 1)), horizon[:, :-1]], axis=1)
    if not any_over:  # nothing overhead in view: the roof is the frustum's upper edge
        return horizon, np.broadcast_to(half, slope.shape), before, np.minimum(slope, half)
    under = (base - h) / t
    falling = np.where(over if see_through is None else over & ~see_through, under, np.inf)
    roof = np.minimum(np.minimum.accumulate(falling, axis=1), half)
    roof_before = np.concatenate([np.broadcast_to(half, (n_rays, 1)), roof[:, :-1]], axis=1)
    before = np.where(over, np.maximum(before, under), before)
    return horizon, roof, before, np.minimum(np.minimum(slope, half), roof_before)


def _sweep_rays(
    sight: _Sight,
    rays: _Rays,
    direction: tuple[NDArray[np.float64], ...],
    cells: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]],
    top: NDArray[np.float64],
) -> _RaySamples:
    """The sweep of the rays: ``direction`` their map-frame ``(cos, sin)`` and world ``(x, z)``
    per metre of range, ``cells`` their samples' layer row, column and flat index and ``top``
    the occupants' tops, up to the wall cut (:func:`_wall_cuts`)."""
    layers, projection, pose, box = sight.layers, sight.projection, sight.pose, sight.box
    cos_p, sin_p, ax, az = direction
    li, lj, lflat = cells
    h = projection.camera_height_m
    t = _surface_range(
        layers, lflat, li, lj, sight.world_xz_m, ax, az, rays.range_m[None, : top.shape[1]]
    )
    half = rays.half_slope[:, None]
    slope = (top - h) / t  # (T - h) / t
    # Occupants that reach above the camera with nothing in the obstacle band's foot under
    # them (a plant's crown) close rows from above: the rows still open lie between the
    # horizon from below and the ``roof``.
    base = np.take(layers.base_m, lflat).astype(np.float64)
    cat = np.take(layers.category, lflat)
    horizon, roof, before, upper = _open_rows(sight, half, slope, t, base, cat, top)
    # Past the sample where every ray is closed (its horizon has met its roof) no row is open:
    # the rest of the work stops there (the same evidence, fewer samples).
    closed = horizon >= roof
    shut = np.where(closed.any(axis=1), closed.argmax(axis=1), closed.shape[1] - 1)
    n = int(shut.max()) + 1
    t, top, before, upper, horizon, roof = (
        a[:, :n] for a in (t, top, before, upper, horizon, roof)
    )
    lflat, cat = lflat[:, :n], cat[:, :n]
    valid, range_m = rays.valid[:, :n], rays.range_m[:n]
    rows = _pixel_rows(rays, before, upper)
    rows *= valid
    # Upward rows above every occluder end on the ceiling (over the house's floor), between
    # this sample's ceiling slope and the previous one's.
    ceil = (layers.ceiling_m - h) / range_m
    ceil_prev = np.concatenate([[np.inf], ceil[:-1]])
    ceiling_rows = _pixel_rows(
        rays, np.maximum(ceil[None, :], horizon), np.minimum(ceil_prev[None, :], roof)
    )
    ceiling_rows *= valid & np.take(layers.in_house, lflat)
    lo = np.maximum(h + before * t, 0.0)
    hi = h + upper * t
    band_lo, band_hi = projection.obstacle_min_height_m, projection.obstacle_max_height_m
    overlap = np.clip(np.minimum(hi, band_hi) - np.maximum(lo, band_lo), 0.0, None)
    in_band = np.where(hi - lo > 1e-9, overlap / np.maximum(hi - lo, 1e-9), 0.0)
    # Map cell of each sample's points.
    grid = sight.grid
    t_points = t + np.where(top > 0.0, sight.surface_shift_m, 0.0)
    inv_map = 1.0 / grid.cell_m
    i = np.floor((pose.y_m - grid.origin_y_m + sin_p * t_points) * inv_map).astype(np.int64)
    j = np.floor((pose.x_m - grid.origin_x_m + cos_p * t_points) * inv_map).astype(np.int64)
    on_map = (i >= box.i0) & (i < box.i1) & (j >= box.j0) & (j < box.j1)
    flat = np.where(on_map, (i - box.i0) * (box.j1 - box.j0) + (j - box.j0), 0)
    rows *= on_map
    ceiling_rows *= on_map
    floor_return = (rows > 0) & (lo < band_lo)
    wedge = np.zeros(0, np.int64)
    if projection.fill_view_wedge:
        k = np.arange(n)
        reach = np.where(floor_return, k[None, :], -1).max(axis=1)
        wedge = flat[(k[None, :] <= reach[:, None]) & on_map]
    return _RaySamples(flat, rows, ceiling_rows, in_band, floor_return, cat, wedge)


def sweep_frame(
    layers: TopDownLayers,
    start_xz_m: tuple[float, float],
    start_heading_rad: float,
    pose: Pose2D,
    rays: _Rays,
    grid: GridSpec,
    projection: ProjectionConfig,
    num_categories: int = NUM_CATEGORIES,
    surface_shift_m: float = 0.001,
    open_ids: tuple[int, ...] = (),
) -> tuple[FrameProjection, _SweepSamples]:
    """One frame's per-cell evidence from the house's top-down layers (module docstring).

    The rays are swept only as far as their walls let any sample add evidence
    (:func:`_wall_cuts`): the same evidence from fewer samples.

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
        open_ids: 1-based category ids of see-through objects
            (:attr:`MapEnvConfig.see_through_categories`).
        surface_shift_m: how much further along the ray than its surface (the face crossing,
            or the sample) an occupant's points are binned: a millimetre, so that a point on
            a face that lies on a cell boundary goes to the cell behind it, as the rendered
            point's depth (a hair past the face) does.

    Returns:
        The evidence, and the samples (for perception noise).
    """
    phi = pose.yaw_rad + rays.angle_rad  # (W,) map-frame ray angles
    cos_p, sin_p = np.cos(phi)[:, None], np.sin(phi)[:, None]
    t = rays.range_m[None, :]  # (1, K)
    # World cell of each sample: world = start + R(map), affine in t along each ray.
    c, s = math.cos(start_heading_rad), math.sin(start_heading_rad)
    inv = 1.0 / layers.cell_m
    wx0 = start_xz_m[0] - c * pose.y_m - s * pose.x_m
    wz0 = start_xz_m[1] + s * pose.y_m - c * pose.x_m
    ax = -(c * sin_p + s * cos_p)  # (W, 1) world x per metre of range
    az = s * sin_p - c * cos_p
    li = np.floor(((wz0 - layers.origin_z_m) + az * t) * inv)
    lj = np.floor(((wx0 - layers.origin_x_m) + ax * t) * inv)
    rows_n, cols_n = layers.shape
    # Cells along a ray are monotonic in range: its two ends bound them all.
    end_i, end_j = li[:, [0, -1]], lj[:, [0, -1]]
    if end_i.min() >= 0 and end_i.max() < rows_n and end_j.min() >= 0 and end_j.max() < cols_n:
        lflat = (li * cols_n + lj).astype(np.int64)
    else:
        lflat = (np.clip(li, 0, rows_n - 1) * cols_n + np.clip(lj, 0, cols_n - 1)).astype(np.int64)
    top = np.take(layers.top_m, lflat).astype(np.float64)
    cuts = _wall_cuts(layers, lflat, top, rays.range_m, projection.obstacle_min_height_m, open_ids)
    box = vision_box(grid, pose, projection.vision_range_m)
    sight = _Sight(layers, projection, grid, pose, box, (wx0, wz0), open_ids, surface_shift_m)
    n = int(cuts.max())
    samples = _sweep_rays(
        sight, rays, (cos_p, sin_p, ax, az), (li[:, :n], lj[:, :n], lflat[:, :n]), top[:, :n]
    )
    return _binned(samples, box, projection, num_categories)


def _binned(
    samples: _RaySamples, box: CellBox, projection: ProjectionConfig, num_categories: int
) -> tuple[FrameProjection, _SweepSamples]:
    """The samples' points binned on the vision box's cells by the mapper's thresholds."""
    flat, rows, cat = samples.flat.ravel(), samples.rows.ravel(), samples.category.ravel()
    obstacle = _bin(flat, rows * samples.in_band.ravel(), box, projection.obstacle_min_points)
    explored = _bin(flat, rows + samples.ceiling_rows.ravel(), box, projection.explored_min_points)
    if projection.fill_view_wedge:
        explored.reshape(-1)[samples.wedge] = True
    categories = np.zeros((num_categories, *box.shape), bool)
    present = []
    is_object = np.flatnonzero((cat > 0) & (rows > 0))
    if is_object.size:
        obj_cat, obj_flat, obj_rows = cat[is_object], flat[is_object], rows[is_object]
        for cid in np.unique(obj_cat):
            sel = obj_cat == cid
            cells = _bin(obj_flat[sel], obj_rows[sel], box, projection.category_min_points)
            if cells.any():
                categories[int(cid) - 1] = cells
                present.append(int(cid) - 1)
    frame = FrameProjection(box, obstacle, explored, categories, tuple(present))
    return frame, _SweepSamples(samples.flat[samples.floor])


@dataclass(frozen=True, eq=False)
class _SweepSamples:
    floor_cells: NDArray[np.int64]
    """(M,) vision-box cells of the frame's floor-return samples, in ray order."""


def _apply_noise(
    frame: FrameProjection,
    samples: _SweepSamples,
    goal_index: int,
    noise: PerceptionNoiseConfig,
    rng: np.random.Generator,
    spots: list[tuple[int, int, int]],
) -> FrameProjection:
    """Drop the goal category's evidence and/or add false-positive blobs (copies).

    A false positive is a spot (global cell and category) made on a random visible floor
    sample at ``false_positive_rate`` per frame and kept in ``spots`` for the episode: a
    misclassified place stays misclassified each time it is seen again, so it can pass the
    mapper's evidence rule as the learned segmenter's persistent errors do.
    """
    categories = frame.categories
    present = set(frame.present_categories)
    box = frame.box
    if noise.goal_miss_rate > 0 and goal_index in present and rng.random() < noise.goal_miss_rate:
        categories = categories.copy()
        categories[goal_index] = False
        present.discard(goal_index)
    if noise.false_positive_rate > 0 and rng.random() < noise.false_positive_rate:
        visible = samples.floor_cells
        if visible.size:
            cell = int(visible[rng.integers(visible.size)])
            ci, cj = divmod(cell, box.shape[1])
            goals = [category_id(goal_category_name(k)) - 1 for k in range(6)]
            spots.append((box.i0 + ci, box.j0 + cj, int(rng.choice(goals))))
    r = noise.false_positive_radius_cells
    for gi, gj, c in spots:
        li, lj = gi - box.i0, gj - box.j0
        if not (0 <= li < box.shape[0] and 0 <= lj < box.shape[1] and frame.explored[li, lj]):
            continue
        if categories is frame.categories:
            categories = categories.copy()
        categories[c, max(li - r, 0) : li + r + 1, max(lj - r, 0) : lj + r + 1] = True
        present.add(c)
    if categories is frame.categories:
        return frame
    return FrameProjection(
        frame.box, frame.obstacle, frame.explored, categories, tuple(sorted(present))
    )


class MapLevelEnv(GlobalPolicyEnv):
    """:class:`GlobalPolicyEnv` whose agent sees a 2-D visibility sweep instead of frames.

    Same observation space, action space, masks, reward terms, episode ends, houses, episodes,
    dynamics and collisions as :class:`GlobalPolicyEnv` (it is one, with a
    :class:`BlankRenderer` and its own :meth:`_perceive`); what the map holds after each step
    is computed as the module docstring describes. See :class:`GlobalPolicyEnv` for the
    gymnasium sections.

    Args:
        config: the env settings (those of the rendering env; the camera's size sets the rays).
        episodes / scene_loader: explicit episodes (tests); by default from ``config.episodes``.
        map_config: the sweep's settings.
    """

    def __init__(
        self,
        config: GlobalEnvConfig | None = None,
        episodes: Sequence[ObjectNavEpisode] | None = None,
        scene_loader: Callable[[str], Scene] | None = None,
        map_config: MapEnvConfig | None = None,
    ) -> None:
        config = config if config is not None else GlobalEnvConfig()
        self.map_config = map_config if map_config is not None else MapEnvConfig()
        super().__init__(config, episodes, scene_loader, BlankRenderer(config.sim.camera))
        mapper = self.config.mapper
        self._projection = mapper.projection
        intrinsics = self.config.agent.processing_intrinsics
        columns = self.map_config.columns or intrinsics.width_px
        camera = self.config.sim.camera
        self._rays = camera_rays(
            intrinsics,
            columns,
            mapper.vision_range_m,
            self.map_config.step_cells * mapper.cell_m,
            camera.min_depth_m,
            mapper.max_depth_m,
        )
        self._layers: dict[str, TopDownLayers] = {}
        self._see_through_ids = tuple(
            category_id(name) for name in self.map_config.see_through_categories
        )
        n = self.coverage.counts.shape[0]
        self._area_m2 = np.zeros((n, n), np.float64)
        self._changed: CellBox | None = None
        self._false_spots: list[tuple[int, int, int]] = []

    def _agent_config(self) -> AgentConfig:
        """The rendering env's agent with this env's planner rebuild interval (the agent's
        own planner from its first episode on: a planner swapped in after construction would
        be undone by the agent's reset)."""
        agent = self.config.agent
        planner = replace(
            agent.planner,
            rebuild_every_steps=self.map_config.rebuild_every_steps,
            rebuild_near_m=self.map_config.rebuild_near_m,
        )
        return replace(agent, planner=planner)

    def layers(self) -> TopDownLayers:
        """The current house's top-down layers (built once per house)."""
        scene = self.sim.scene
        found = self._layers.get(scene.scene_id)
        if found is None:
            navgrid: NavGrid = self.sim.navgrid
            found = TopDownLayers.from_scene(
                scene,
                navgrid,
                self._projection.obstacle_max_height_m,
                self.map_config.layer_subcells,
            )
            self._layers[scene.scene_id] = found
            while len(self._layers) > self.config.sim.scene_cache_size:
                self._layers.pop(next(iter(self._layers)))
        return found

    def _perceive(self, obs: dict[str, Any]) -> None:
        pose = pose_from_gps_compass(
            np.asarray(obs["gps"]).reshape(-1), float(np.asarray(obs["compass"]).reshape(-1)[0])
        )
        episode = self.sim.episode
        start = episode.start_position
        frame, samples = sweep_frame(
            self.layers(),
            (float(start[0]), float(start[2])),
            episode.start_heading_rad,
            pose,
            self._rays,
            self.agent.mapper.global_grid,
            self._projection,
            self.config.mapper.num_categories,
            open_ids=self._see_through_ids,
        )
        if self.agent.state.map_version == 0:  # a new episode: the map was reset
            self._area_m2.fill(0.0)
            self._false_spots.clear()
        task = int(np.asarray(obs["objectgoal"]).reshape(-1)[0])
        noise = self.map_config.noise
        if noise.enabled:
            goal_index = category_id(goal_category_name(task)) - 1
            frame = _apply_noise(
                frame, samples, goal_index, noise, self.np_random, self._false_spots
            )
        self.agent.observe_projection(frame, pose, task)
        self._changed = frame.box

    def _coverage_gain(self) -> float:
        """The rendering env's coverage gain, with the explored area per coarse cell updated
        only where this step's frame could change it (the same numbers, without summing the
        whole global map every step)."""
        box = self._changed
        if box is not None:
            b = self.coverage.block_cells
            bi0, bj0 = box.i0 // b, box.j0 // b
            bi1, bj1 = -(-box.i1 // b), -(-box.j1 // b)
            explored = self.agent.mapper.global_map[EXPLORED_CHANNEL]
            part = explored[bi0 * b : bi1 * b, bj0 * b : bj1 * b] > 0
            blocks = part.reshape(bi1 - bi0, b, bj1 - bj0, b).sum(axis=(1, 3))
            self._area_m2[bi0:bi1, bj0:bj1] = blocks * self.coverage.map_cell_m**2
            self._changed = None
        pose = self.agent.mapper.agent_pose
        return self.coverage.update_with_area(self._area_m2, pose.x_m, pose.y_m, pose.yaw_rad)


def make_env(
    config: GlobalEnvConfig,
    sim: str = "render",
    episodes_dir: Path | str | None = None,
    map_config: MapEnvConfig | None = None,
) -> GlobalPolicyEnv:
    """The training env of world ``sim`` (what ``SubprocVecEnv`` workers call; 1 torch thread).

    Raises:
        UnknownSimError: ``sim`` is not one of :data:`SIM_KINDS`.
    """
    check_sim(sim)
    torch.set_num_threads(1)
    if episodes_dir is not None:
        config = replace(config, episodes=replace(config.episodes, dataset_dir=str(episodes_dir)))
    if sim == "map":
        return MapLevelEnv(config, map_config=map_config)
    return GlobalPolicyEnv(config)


def check_sim(sim: str) -> SimKind:
    """``sim`` as a :data:`SimKind`, or a one-line error naming the choices."""
    if sim == "map":
        return "map"
    if sim == "render":
        return "render"
    raise UnknownSimError(f"unknown training world --sim {sim!r}; expected one of: map, render")
