"""Projection of one frame: vectorised binning equals a per-pixel loop; geometry; bad input."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fsenav.bench.synthetic_frames import room_depth
from fsenav.core.geometry import CameraIntrinsics, Pose2D
from fsenav.core.grid import GridSpec
from fsenav.mapping.projection import (
    CellBox,
    FrameProjection,
    MapInputError,
    ProjectionConfig,
    frame_points,
    project_frame,
    vision_box,
)
from fsenav.mapping.semantic_map import MapperConfig

CAM = CameraIntrinsics.from_hfov_deg(160, 120, 79.0)
GRID = GridSpec(200, 0.05, -5.025, -5.025)  # the origin is the centre of cell (100, 100)


def _tiny_config(fill_view_wedge: bool) -> ProjectionConfig:
    cfg = MapperConfig(category_min_points=2, vision_range_m=3.0, fill_view_wedge=fill_view_wedge)
    return cfg.projection


def _slow_projection(
    depth: np.ndarray,
    scores: np.ndarray,
    pose: Pose2D,
    cam: CameraIntrinsics,
    grid: GridSpec,
    cfg: ProjectionConfig,
) -> FrameProjection:
    """Per-pixel reference: scalar back-projection, dict counts, per-column wedge sampling."""
    box = vision_box(grid, pose, cfg.vision_range_m)
    bh, bw = box.shape
    counts = {"obstacle": np.zeros((bh, bw), int), "explored": np.zeros((bh, bw), int)}
    cat_counts = np.zeros((scores.shape[0], bh, bw), int)
    reach = [0.0] * cam.width_px
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    for v in range(cam.height_px):
        for u in range(cam.width_px):
            z = float(depth[v, u])
            if not 0.0 < z < cfg.max_depth_m:
                continue
            xc = (u + 0.5 - cam.cx_px) / cam.fx_px * z
            yc = (v + 0.5 - cam.cy_px) / cam.fy_px * z
            forward, left, height = z, -xc, cfg.camera_height_m - yc
            x = pose.x_m + c * forward - s * left
            y = pose.y_m + s * forward + c * left
            i, j = grid.xy_to_ij(x, y)
            rng = math.hypot(forward, left)
            if rng > cfg.vision_range_m or not (box.i0 <= i < box.i1 and box.j0 <= j < box.j1):
                continue
            li, lj = i - box.i0, j - box.j0
            counts["explored"][li, lj] += 1
            if cfg.obstacle_min_height_m <= height <= cfg.obstacle_max_height_m:
                counts["obstacle"][li, lj] += 1
            if height < cfg.obstacle_min_height_m:
                reach[u] = max(reach[u], rng)
            for k in range(scores.shape[0]):
                if scores[k, v, u] >= cfg.category_score_threshold:
                    cat_counts[k, li, lj] += 1
    explored = counts["explored"] >= cfg.explored_min_points
    if cfg.fill_view_wedge:
        _slow_wedge(explored, reach, pose, cam, grid, box)
    cats = cat_counts >= cfg.category_min_points
    present = tuple(k for k in range(scores.shape[0]) if cats[k].any())
    obstacle = counts["obstacle"] >= cfg.obstacle_min_points
    return FrameProjection(box, obstacle, explored, cats, present)


def _slow_wedge(
    explored: np.ndarray,
    reach: list[float],
    pose: Pose2D,
    cam: CameraIntrinsics,
    grid: GridSpec,
    box: CellBox,
) -> None:
    """Per-column reference of the view wedge: half-cell steps along each column's ray."""
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    step = 0.025
    for u in range(cam.width_px):
        slope = (u + 0.5 - cam.cx_px) / cam.fx_px
        norm = math.hypot(1.0, slope)
        fwd, left = 1.0 / norm, -slope / norm
        k = 0
        while (k + 0.5) * step <= reach[u]:
            t = (k + 0.5) * step
            x = pose.x_m + t * (c * fwd - s * left)
            y = pose.y_m + t * (s * fwd + c * left)
            i, j = grid.xy_to_ij(x, y)
            if box.i0 <= i < box.i1 and box.j0 <= j < box.j1:
                explored[i - box.i0, j - box.j0] = True
            k += 1


@pytest.mark.parametrize("fill_view_wedge", [False, True])
def test_vectorised_projection_equals_per_pixel_loop(fill_view_wedge: bool) -> None:
    """On a random 8x6 frame the vectorised projection gives exactly the per-pixel loop's cells."""
    rng = np.random.default_rng(7)
    cam = CameraIntrinsics.from_hfov_deg(8, 6, 79.0)
    depth = rng.uniform(0.3, 6.0, size=(6, 8)).astype(np.float32)
    depth[0, 0], depth[2, 3] = 0.0, 5.0  # no return: zero and at the maximum
    depth[5, :] = rng.uniform(1.4, 2.5, size=8)  # bottom row: floor returns for the wedge
    scores = (rng.uniform(size=(3, 6, 8)) > 0.4).astype(np.float32)
    pose = Pose2D(0.3, -0.7, 0.9)
    cfg = _tiny_config(fill_view_wedge)
    fast = project_frame(depth, scores, pose, cam, GRID, cfg)
    slow = _slow_projection(depth, scores, pose, cam, GRID, cfg)
    assert fast.box == slow.box
    np.testing.assert_array_equal(fast.obstacle, slow.obstacle)
    np.testing.assert_array_equal(fast.explored, slow.explored)
    np.testing.assert_array_equal(fast.categories, slow.categories)
    assert fast.present_categories == slow.present_categories
    assert fast.explored.sum() > 0 and fast.obstacle.sum() > 0


def test_projection_does_not_mutate_inputs() -> None:
    """The depth image and scores are read, never written."""
    depth = room_depth(CAM, Pose2D(0, 0, 0), (-9, 2, -9, 9), 0.88, 5.0)
    scores = np.zeros((2, 120, 160), np.float32)
    before = depth.copy(), scores.copy()
    project_frame(depth, scores, Pose2D(0, 0, 0), CAM, GRID, MapperConfig().projection)
    np.testing.assert_array_equal(depth, before[0])
    np.testing.assert_array_equal(scores, before[1])


@settings(max_examples=15, deadline=None)
@given(
    x=st.floats(-1.0, 1.0),
    y=st.floats(-1.0, 1.0),
    wall_m=st.floats(1.0, 3.0),
)
def test_wall_lands_in_one_column_at_its_distance(x: float, y: float, wall_m: float) -> None:
    """Facing +x from any (x, y), a wall at x + d gives obstacles only in that wall's column."""
    wall_x = x + wall_m
    j_wall = GRID.xy_to_ij(wall_x, 0.0)[1]
    # Keep clear of cell boundaries: float32 depth must not decide the column.
    frac = (wall_x - GRID.origin_x_m) / GRID.cell_m % 1.0
    if min(frac, 1.0 - frac) < 1e-3:
        return
    pose = Pose2D(x, y, 0.0)
    depth = room_depth(CAM, pose, (-9.0, wall_x, -9.0, 9.0), 0.88, 5.0)
    proj = project_frame(
        depth, np.zeros((0, 120, 160), np.float32), pose, CAM, GRID, MapperConfig().projection
    )
    cols = np.unique(np.nonzero(proj.obstacle)[1] + proj.box.j0)
    assert cols.tolist() == [j_wall]


def test_points_beyond_vision_range_are_dropped() -> None:
    """A wall 4 m ahead leaves no cells with a 3 m vision range, but the floor before it does."""
    pose = Pose2D(0.0, 0.0, 0.0)
    depth = room_depth(CAM, pose, (-9.0, 4.0, -9.0, 9.0), 0.88, 5.0)
    cfg = MapperConfig(vision_range_m=3.0).projection
    proj = project_frame(depth, np.zeros((0, 120, 160), np.float32), pose, CAM, GRID, cfg)
    assert not proj.obstacle.any()
    _, cols = np.nonzero(proj.explored)
    assert 0 < (cols + proj.box.j0).max() <= GRID.xy_to_ij(3.0, 0.0)[1]


BAD_FRAMES = [
    ("depth_m", lambda d, s: (d.astype(np.uint16), s)),
    ("depth_m", lambda d, s: (np.where(d > 1.9, np.nan, d).astype(np.float32), s)),
    ("depth_m", lambda d, s: (d - 3.0, s)),
    ("depth_m", lambda d, s: (d[:, :100], s)),
    ("depth_m", lambda d, s: (d.tolist(), s)),
    ("category_scores", lambda d, s: (d, s * 2.0)),
    ("category_scores", lambda d, s: (d, s[:, :60])),
    ("category_scores", lambda d, s: (d, s.astype(np.int32))),
    ("category_scores", lambda d, s: (d, np.full_like(s, np.nan))),
]


@pytest.mark.parametrize(("field", "corrupt"), BAD_FRAMES)
def test_bad_frame_raises_naming_the_field(field: str, corrupt: object) -> None:
    """Wrong dtype/shape, NaN, negative depth, scores outside [0, 1] raise MapInputError(field)."""
    pose = Pose2D(0.0, 0.0, 0.0)
    depth = room_depth(CAM, pose, (-9.0, 2.0, -9.0, 9.0), 0.88, 5.0)
    scores = np.full((2, 120, 160), 0.6, np.float32)
    bad_depth, bad_scores = corrupt(depth, scores)  # type: ignore[operator]
    with pytest.raises(MapInputError, match=field):
        project_frame(bad_depth, bad_scores, pose, CAM, GRID, MapperConfig().projection)


def test_bad_pose_and_intrinsics_raise_naming_the_field() -> None:
    """A NaN pose or a non-intrinsics object is rejected with the field named."""
    depth = np.ones((120, 160), np.float32)
    scores = np.zeros((0, 120, 160), np.float32)
    cfg = MapperConfig().projection
    with pytest.raises(MapInputError, match="pose"):
        project_frame(depth, scores, Pose2D(math.nan, 0, 0), CAM, GRID, cfg)
    with pytest.raises(MapInputError, match="intrinsics"):
        project_frame(depth, scores, Pose2D(0, 0, 0), (160, 120), GRID, cfg)  # type: ignore[arg-type]


def test_a_grown_box_stays_on_its_grid() -> None:
    """grown widens every side by the margin and stops at the grid's edges."""
    box = CellBox(2, 5, 6, 9)
    assert box.grown(3, (20, 10)) == CellBox(0, 2, 9, 10)
    assert box.grown(0, (20, 10)) == box
    assert CellBox(10, 3, 12, 4).grown(2, (20, 10)).shape == (6, 5)


def test_boxes_intersect_in_the_cells_they_share() -> None:
    """intersection is the overlap, the box itself inside a larger one, and None for boxes
    that only touch at an edge or lie apart."""
    box = CellBox(2, 5, 6, 9)
    assert box.intersection(CellBox(4, 0, 10, 7)) == CellBox(4, 5, 6, 7)
    assert box.intersection(CellBox(0, 0, 20, 20)) == box
    assert box.intersection(CellBox(6, 5, 8, 9)) is None
    assert box.intersection(CellBox(0, 10, 3, 12)) is None


def test_a_shifted_box_cuts_the_same_cells_out_of_a_crop() -> None:
    """A box moved into a crop's frame cuts from the crop the cells it cuts from the grid."""
    grid = np.arange(200).reshape(10, 20)
    crop_box, box = CellBox(3, 4, 9, 15), CellBox(5, 6, 8, 10)
    crop = grid[crop_box.slices]
    np.testing.assert_array_equal(crop[box.shifted(-3, -4).slices], grid[box.slices])
    assert box.shifted(-3, -4).shifted(3, 4) == box


def test_points_under_another_camera_are_those_of_its_frame_bit_for_bit() -> None:
    """A frame's points at 0.88 m re-heighted to 1.3 m, the pixels of a removed block left
    out, are exactly (every field, every bit) the points of the frame with that block's
    returns removed at 1.3 m; with every pixel kept, of the whole frame at 1.3 m. The
    projection made from them is the one made from the depth."""
    rng = np.random.default_rng(2)
    depth = room_depth(CAM, Pose2D(0.2, 0.1, 0.4), (-9, 2, -9, 9), 0.88, 5.0)
    depth *= rng.uniform(0.9, 1.1, depth.shape).astype(np.float32)
    pose = Pose2D(0.2, 0.1, 0.4)
    points = frame_points(depth, pose, CAM, 0.88, 5.0)
    cut = depth.copy()
    cut[40:70, 60:100] = 0.0
    keep = cut.reshape(-1)[points.pixel] > 0
    fields = ("pixel", "x_m", "y_m", "height_m", "range_m", "drop_m")
    for expected, got in (
        (frame_points(cut, pose, CAM, 1.3, 5.0), points.under_camera(1.3, keep)),
        (frame_points(depth, pose, CAM, 1.3, 5.0), points.under_camera(1.3)),
    ):
        for name in fields:
            assert np.array_equal(getattr(expected, name), getattr(got, name)), name
    assert 0 < keep.sum() < len(keep)
    cfg = replace(MapperConfig().projection, camera_height_m=1.3)
    scores = (rng.random((2, 120, 160)) > 0.5).astype(np.float32)
    direct = project_frame(cut, scores, pose, CAM, GRID, cfg)
    given_points = project_frame(
        cut, scores, pose, CAM, GRID, cfg, points=points.under_camera(1.3, keep)
    )
    for name in ("obstacle", "explored", "categories"):
        assert np.array_equal(getattr(direct, name), getattr(given_points, name)), name
    assert direct.obstacle.any() and direct.explored.any()
