"""Analytic frames of a box-shaped room, for tests and benchmarks of the mapper.

Not a simulator (that is :mod:`fsenav.sim`, which mapping never imports): just the exact depth a
horizontal pinhole camera sees inside an axis-aligned room with a flat floor and ceiling.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fsenav.core.geometry import CameraIntrinsics, Pose2D
from fsenav.mapping.projection import pixel_rays


def room_depth(
    intrinsics: CameraIntrinsics,
    pose: Pose2D,
    room_xy_m: tuple[float, float, float, float],
    camera_height_m: float,
    max_depth_m: float,
    ceiling_height_m: float = float("inf"),
) -> NDArray[np.float32]:
    """Depth image (H, W) of the inside of a room, metres along the optical axis.

    Args:
        intrinsics: the camera; it looks horizontally along ``pose.yaw_rad``.
        pose: camera position and yaw in the map frame (must lie inside the room).
        room_xy_m: ``(x_min, x_max, y_min, y_max)`` of the walls, map frame, metres.
        camera_height_m: camera height above the floor (the floor is at height 0).
        max_depth_m: readings at or beyond this become ``max_depth_m`` (Habitat's clipping).
        ceiling_height_m: ceiling height; ``inf`` for none.
    """
    u_slope, v_slope = pixel_rays(intrinsics)
    c, s = np.cos(pose.yaw_rad), np.sin(pose.yaw_rad)
    # Ray per pixel with unit optical-axis component: forward 1, left -u, up -v.
    dx = np.broadcast_to(c + s * u_slope[None, :], (v_slope.size, u_slope.size))
    dy = np.broadcast_to(s - c * u_slope[None, :], dx.shape)
    up = np.broadcast_to(-v_slope[:, None], dx.shape)
    x0, x1, y0, y1 = room_xy_m
    with np.errstate(divide="ignore", invalid="ignore"):
        hits = [
            np.where(dx > 0, (x1 - pose.x_m) / dx, np.inf),
            np.where(dx < 0, (x0 - pose.x_m) / dx, np.inf),
            np.where(dy > 0, (y1 - pose.y_m) / dy, np.inf),
            np.where(dy < 0, (y0 - pose.y_m) / dy, np.inf),
            np.where(up < 0, camera_height_m / -up, np.inf),
            np.where(up > 0, (ceiling_height_m - camera_height_m) / up, np.inf),
        ]
    depth = np.minimum.reduce(hits)
    return np.minimum(depth, max_depth_m).astype(np.float32)


def striped_scores(
    intrinsics: CameraIntrinsics, num_categories: int, phase: int = 0
) -> NDArray[np.float32]:
    """One-hot scores (C, H, W): vertical stripes of 10 columns over the middle half of the rows.

    Every third stripe carries a category (cycling with ``phase``), the rest is background,
    so about a sixth of the pixels belong to some category.
    """
    h, w = intrinsics.height_px, intrinsics.width_px
    scores = np.zeros((num_categories, h, w), dtype=np.float32)
    if num_categories == 0:
        return scores
    for stripe in range(0, (w + 9) // 10, 3):
        cat = (stripe // 3 + phase) % num_categories
        scores[cat, h // 4 : 3 * h // 4, stripe * 10 : stripe * 10 + 10] = 1.0
    return scores
