"""Frames, headings and camera intrinsics, in Habitat's conventions.

World frame (Habitat): ``x`` right, ``y`` up, ``z`` backwards, so an agent with heading 0
looks along ``-z``. The heading ``heading_rad`` is a rotation about ``+y``; it grows
counter-clockwise seen from above, which is what ``turn_left`` does.

Episodic frame (what ``gps`` and ``compass`` report): the agent's start pose is the origin;
``gps = [forward_m, right_m]`` (Habitat returns ``[-z, x]`` of the start-frame position) and
``compass`` is the heading relative to the start, wrapped to ``[-pi, pi]``.

Map frame (what mappers use): a right-handed 2-D frame ``x`` forward, ``y`` left, yaw
counter-clockwise, built from the episodic frame by :func:`pose_from_gps_compass`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle to ``[-pi, pi)``."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def forward_xz(heading_rad: float) -> tuple[float, float]:
    """Unit vector ``(dx, dz)`` in the world's ground plane that an agent of this heading faces."""
    return -math.sin(heading_rad), -math.cos(heading_rad)


def heading_to_quaternion(heading_rad: float) -> list[float]:
    """Habitat's ``[x, y, z, w]`` quaternion of a rotation by ``heading_rad`` about ``+y``."""
    half = 0.5 * heading_rad
    return [0.0, math.sin(half), 0.0, math.cos(half)]


def quaternion_to_heading(quat_xyzw: list[float] | tuple[float, ...] | FloatArray) -> float:
    """Heading (rotation about ``+y``) of a ``[x, y, z, w]`` quaternion.

    Any tilt about other axes is ignored: the heading of the rotated ``-z`` axis is returned.
    """
    x, y, z, w = (float(v) for v in quat_xyzw)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if norm == 0.0:
        raise ValueError("zero quaternion has no heading")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    # Rotate (0, 0, -1) by the quaternion and read the heading of the result.
    fx = -(2.0 * (x * z + w * y))
    fz = -(1.0 - 2.0 * (x * x + y * y))
    return math.atan2(-fx, -fz)


def world_to_episodic(
    position_xyz: FloatArray | list[float],
    heading_rad: float,
    start_xyz: FloatArray | list[float],
    start_heading_rad: float,
) -> tuple[FloatArray, float]:
    """Habitat's ``gps`` (shape (2,), ``[forward_m, right_m]``) and ``compass`` (radians).

    Args:
        position_xyz: current world position, metres.
        heading_rad: current world heading.
        start_xyz: the episode's start position, metres.
        start_heading_rad: the episode's start heading.
    """
    dx = float(position_xyz[0]) - float(start_xyz[0])
    dz = float(position_xyz[2]) - float(start_xyz[2])
    c, s = math.cos(start_heading_rad), math.sin(start_heading_rad)
    # Rotate the displacement by -start_heading about +y.
    x_start = c * dx - s * dz
    z_start = s * dx + c * dz
    gps = np.array([-z_start, x_start], dtype=np.float64)
    return gps, wrap_angle(heading_rad - start_heading_rad)


def episodic_to_world(
    gps: FloatArray | list[float],
    compass_rad: float,
    start_xyz: FloatArray | list[float],
    start_heading_rad: float,
) -> tuple[FloatArray, float]:
    """Inverse of :func:`world_to_episodic` on the ground plane (``y`` taken from the start)."""
    x_start, z_start = float(gps[1]), -float(gps[0])
    c, s = math.cos(start_heading_rad), math.sin(start_heading_rad)
    dx = c * x_start + s * z_start
    dz = -s * x_start + c * z_start
    pos = np.array([start_xyz[0] + dx, start_xyz[1], start_xyz[2] + dz], dtype=np.float64)
    return pos, wrap_angle(compass_rad + start_heading_rad)


@dataclass(frozen=True)
class Pose2D:
    """A planar pose in the map frame: ``x_m`` forward, ``y_m`` left, ``yaw_rad`` CCW."""

    x_m: float
    y_m: float
    yaw_rad: float


def pose_from_gps_compass(gps: FloatArray | list[float], compass_rad: float) -> Pose2D:
    """Map-frame pose of an agent from Habitat's ``gps`` and ``compass`` readings."""
    return Pose2D(x_m=float(gps[0]), y_m=-float(gps[1]), yaw_rad=float(compass_rad))


@dataclass(frozen=True)
class CameraIntrinsics:
    """A pinhole camera with square pixels and the principal point at the image centre.

    Pixel ``(u, v)`` (column, row) has its centre at ``(u + 0.5, v + 0.5)``; the camera frame
    is ``x`` right, ``y`` down, ``z`` forward (metres).
    """

    width_px: int
    height_px: int
    hfov_rad: float

    @property
    def fx_px(self) -> float:
        """Focal length in pixels, from the horizontal field of view."""
        return 0.5 * self.width_px / math.tan(0.5 * self.hfov_rad)

    @property
    def fy_px(self) -> float:
        """Equal to :attr:`fx_px`: pixels are square."""
        return self.fx_px

    @property
    def cx_px(self) -> float:
        return 0.5 * self.width_px

    @property
    def cy_px(self) -> float:
        return 0.5 * self.height_px

    @property
    def vfov_rad(self) -> float:
        """Vertical field of view implied by the aspect ratio."""
        return 2.0 * math.atan(0.5 * self.height_px / self.fy_px)

    @classmethod
    def from_hfov_deg(cls, width_px: int, height_px: int, hfov_deg: float) -> CameraIntrinsics:
        return cls(width_px=width_px, height_px=height_px, hfov_rad=math.radians(hfov_deg))

    def scaled(self, factor: int) -> CameraIntrinsics:
        """The same camera sampled every ``factor``-th pixel (e.g. 640x480 -> 160x120)."""
        return CameraIntrinsics(self.width_px // factor, self.height_px // factor, self.hfov_rad)

    def depth_to_camera_points(self, depth_m: NDArray[np.floating]) -> NDArray[np.float32]:
        """Back-project a depth image (H, W) in metres to camera-frame points (H, W, 3).

        Depth is the distance along the optical axis (``z``), as Habitat's depth sensor reports.
        """
        h, w = depth_m.shape[:2]
        if (w, h) != (self.width_px, self.height_px):
            raise ValueError(
                f"depth is {w}x{h} but the intrinsics are {self.width_px}x{self.height_px}"
            )
        z = depth_m.reshape(h, w).astype(np.float32)
        u = (np.arange(w, dtype=np.float32) + 0.5 - self.cx_px) / self.fx_px
        v = (np.arange(h, dtype=np.float32) + 0.5 - self.cy_px) / self.fy_px
        return np.stack([u[None, :] * z, v[:, None] * z, z], axis=-1)
