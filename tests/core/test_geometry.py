"""Frame conventions: headings, quaternions, gps/compass and back-projection."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fsenav.core.geometry import (
    CameraIntrinsics,
    episodic_to_world,
    forward_xz,
    heading_to_quaternion,
    pose_from_gps_compass,
    quaternion_to_heading,
    world_to_episodic,
    wrap_angle,
)

angles = st.floats(min_value=-math.pi + 1e-6, max_value=math.pi - 1e-6)
coords = st.floats(min_value=-50, max_value=50)


def test_heading_zero_faces_minus_z_and_left_turn_faces_minus_x() -> None:
    """Heading 0 looks along -z; a +90 deg (left) turn looks along -x, as in Habitat."""
    assert forward_xz(0.0) == pytest.approx((0.0, -1.0))
    assert forward_xz(math.pi / 2) == pytest.approx((-1.0, 0.0))


@given(angles)
def test_quaternion_round_trip(heading: float) -> None:
    """heading -> [x, y, z, w] -> heading is the identity."""
    assert quaternion_to_heading(heading_to_quaternion(heading)) == pytest.approx(heading, abs=1e-9)


def test_gps_reports_forward_then_right() -> None:
    """One metre ahead of a start facing -x reads gps [1, 0]; one metre to its right [0, 1]."""
    start = [2.0, 0.0, 3.0]
    start_heading = math.pi / 2  # facing -x
    gps, compass = world_to_episodic([1.0, 0.0, 3.0], start_heading, start, start_heading)
    assert gps == pytest.approx([1.0, 0.0])
    assert compass == pytest.approx(0.0)
    # Facing -x, the right-hand side is -z.
    gps, _ = world_to_episodic([2.0, 0.0, 2.0], start_heading, start, start_heading)
    assert gps == pytest.approx([0.0, 1.0])


@given(coords, coords, angles, coords, coords, angles)
def test_episodic_round_trip(x: float, z: float, h: float, sx: float, sz: float, sh: float) -> None:
    """world -> episodic -> world returns the same ground-plane pose."""
    gps, compass = world_to_episodic([x, 0.5, z], h, [sx, 0.5, sz], sh)
    pos, heading = episodic_to_world(gps, compass, [sx, 0.5, sz], sh)
    assert pos == pytest.approx([x, 0.5, z], abs=1e-7)
    assert wrap_angle(heading - h) == pytest.approx(0.0, abs=1e-9)


def test_map_frame_is_forward_left() -> None:
    """gps [forward, right] becomes map x forward, y left."""
    pose = pose_from_gps_compass(np.array([1.5, 2.0]), 0.3)
    assert (pose.x_m, pose.y_m, pose.yaw_rad) == pytest.approx((1.5, -2.0, 0.3))


def test_intrinsics_and_back_projection() -> None:
    """A 79 deg HFOV at 640 px gives fx = 320 / tan(39.5 deg)."""
    cam = CameraIntrinsics.from_hfov_deg(640, 480, 79.0)
    assert cam.fx_px == pytest.approx(320 / math.tan(math.radians(39.5)))
    depth = np.full((480, 640), 2.0, dtype=np.float32)
    pts = cam.depth_to_camera_points(depth)
    assert pts.shape == (480, 640, 3)
    # The left edge of the image sits at x = -z * tan(hfov / 2).
    assert pts[0, 0, 0] == pytest.approx(-2.0 * (320 - 0.5) / cam.fx_px, rel=1e-5)
    assert cam.scaled(4).width_px == 160
    with pytest.raises(ValueError, match="intrinsics"):
        cam.depth_to_camera_points(depth[:100])
