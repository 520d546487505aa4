"""The semantic map: walls and objects in the right cells, yaw convention, loop consistency,
local window re-centring, channel layout and bad input."""

import math

import numpy as np
import pytest

from fsenav.bench.synthetic_frames import room_depth
from fsenav.core.categories import (
    EXPLORED_CHANNEL,
    NUM_CATEGORIES,
    OBSTACLE_CHANNEL,
    category_id,
    map_channel,
)
from fsenav.core.geometry import CameraIntrinsics, Pose2D
from fsenav.mapping.projection import MapInputError, pixel_rays
from fsenav.mapping.semantic_map import (
    CURRENT_LOCATION_CHANNEL,
    VISITED_CHANNEL,
    MapperConfig,
    MapperConfigError,
    SemanticMapper,
)

CAM = CameraIntrinsics.from_hfov_deg(160, 120, 79.0)
NO_SCORES = np.zeros((NUM_CATEGORIES, 120, 160), np.float32)
FAR = 20.0  # walls this far are out of range: a single wall is seen


def _observe(
    mapper: SemanticMapper,
    pose: Pose2D,
    room: tuple[float, float, float, float],
    scores: np.ndarray = NO_SCORES,
) -> np.ndarray:
    depth = room_depth(CAM, pose, room, mapper.config.camera_height_m, mapper.config.max_depth_m)
    mapper.update(depth, scores, pose, CAM)
    return depth


def test_reset_puts_agent_at_centre_and_window_around_it() -> None:
    """After reset: zeros, agent at the centre of global cell (480, 480) = local (240, 240)."""
    mapper = SemanticMapper()
    assert mapper.global_map.shape == (NUM_CATEGORIES + 4, 960, 960)
    assert mapper.local_map.shape == (NUM_CATEGORIES + 4, 480, 480)
    assert not mapper.global_map.any()
    assert mapper.agent_global_ij() == pytest.approx((480.5, 480.5))
    assert mapper.agent_local_ij() == pytest.approx((240.5, 240.5))
    assert mapper.local_offset_ij == (240, 240)
    assert mapper.local_grid.xy_to_ij(0.0, 0.0) == (240, 240)


def test_channel_layout_constants() -> None:
    """Obstacle 0, explored 1, 16 categories 2..17, current location 18, visited 19."""
    cfg = MapperConfig()
    assert (OBSTACLE_CHANNEL, EXPLORED_CHANNEL) == (0, 1)
    assert cfg.num_semantic_channels == 18
    assert cfg.current_location_channel == CURRENT_LOCATION_CHANNEL == 18
    assert cfg.visited_channel == VISITED_CHANNEL == 19
    assert cfg.num_channels == 20
    assert MapperConfig(num_categories=3).visited_channel == 6


def test_wall_two_metres_ahead_is_forty_cells_ahead() -> None:
    """A fronto-parallel wall 2 m ahead becomes obstacles in column agent + 40, nowhere else;
    the floor up to it is explored and nothing behind it is."""
    mapper = SemanticMapper()
    _observe(mapper, Pose2D(0.0, 0.0, 0.0), (-FAR, 2.0, -FAR, FAR))
    obstacle = mapper.local_map[OBSTACLE_CHANNEL] > 0
    rows, cols = np.nonzero(obstacle)
    assert set(cols.tolist()) == {240 + 40}
    # Half the horizontal FOV (39.5 deg) at 2 m is 1.65 m = 33 cells to each side.
    assert rows.min() <= 240 - 30 and rows.max() >= 240 + 30
    explored = mapper.local_map[EXPLORED_CHANNEL] > 0
    assert explored[240, 241:281].all()  # floor between the camera and the wall
    assert not explored[:, 281:].any()  # behind the wall


def _chair_on_wall(score: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Depth of a wall 2 m ahead and scores marking a chair on it 0.1-0.3 m left of the axis."""
    depth = room_depth(CAM, Pose2D(0.0, 0.0, 0.0), (-FAR, 2.0, -FAR, FAR), 0.88, 5.0)
    u_slope, v_slope = pixel_rays(CAM)
    left = -u_slope[None, :] * depth
    height = 0.88 - v_slope[:, None] * depth
    chair = np.isclose(depth, 2.0) & (left >= 0.1) & (left < 0.3) & (height > 0.3) & (height < 1.2)
    scores = NO_SCORES.copy()
    scores[category_id("chair") - 1] = chair * score
    return depth, scores


def test_object_category_lands_in_its_cells() -> None:
    """Chair pixels on the wall 0.1-0.3 m left of the axis fill chair cells in column +40,
    rows +2..+6, and no other category channel."""
    mapper = SemanticMapper(MapperConfig(category_min_frames=1))
    depth, scores = _chair_on_wall()
    mapper.update(depth, scores, Pose2D(0.0, 0.0, 0.0), CAM)
    cat_map = mapper.local_map[map_channel(category_id("chair"))] > 0
    rows, cols = np.nonzero(cat_map)
    assert set(cols.tolist()) == {280}
    assert {243, 244, 245} <= set(rows.tolist()) <= set(range(242, 247))
    others = [map_channel(k) for k in range(1, NUM_CATEGORIES + 1) if k != category_id("chair")]
    assert not mapper.local_map[others].any()


def test_category_needs_evidence_from_enough_frames_and_enough_confidence() -> None:
    """With ``category_min_frames=3`` the chair cells appear on the third frame that sees them,
    not before; scores under ``category_score_threshold`` never count."""
    pose = Pose2D(0.0, 0.0, 0.0)
    channel = map_channel(category_id("chair"))
    depth, scores = _chair_on_wall()
    mapper = SemanticMapper(MapperConfig(category_min_frames=3))
    counts = []
    for _ in range(4):
        mapper.update(depth, scores, pose, CAM)
        counts.append(int((mapper.local_map[channel] > 0).sum()))
    reference = SemanticMapper(MapperConfig(category_min_frames=1))
    reference.update(depth, scores, pose, CAM)
    assert counts[:2] == [0, 0] and counts[2] == counts[3] > 0
    assert counts[2] == int((reference.local_map[channel] > 0).sum())
    mapper.reset()  # evidence is per episode
    mapper.update(depth, scores, pose, CAM)
    assert not mapper.local_map[channel].any()
    depth, weak = _chair_on_wall(score=0.7)
    strict = SemanticMapper(MapperConfig(category_min_frames=1))  # default threshold 0.8
    strict.update(depth, weak, pose, CAM)
    assert not strict.local_map[channel].any()
    with pytest.raises(MapperConfigError, match="category_min_frames"):
        MapperConfig(category_min_frames=0)


def test_turning_left_ninety_degrees_puts_the_wall_to_the_left() -> None:
    """Yaw +90 deg (CCW) faces map +y: the same wall 2 m ahead lands 40 rows up, not columns."""
    mapper = SemanticMapper()
    _observe(mapper, Pose2D(0.0, 0.0, math.pi / 2), (-FAR, FAR, -FAR, 2.0))
    rows, cols = np.nonzero(mapper.local_map[OBSTACLE_CHANNEL] > 0)
    assert set(rows.tolist()) == {240 + 40}
    assert cols.min() <= 240 - 30 and cols.max() >= 240 + 30


def test_loop_back_to_start_re_observes_the_same_wall_cells() -> None:
    """Moving 1 m and turning left four times returns to the start; the wall seen again there
    fills exactly the same cells, and every obstacle of the loop lies on one of the four walls."""
    room = (-3.0, 2.0, -3.0, 3.0)
    mapper = SemanticMapper()
    first = SemanticMapper()
    _observe(first, Pose2D(0.0, 0.0, 0.0), room)
    x, y, yaw = 0.0, 0.0, 0.0
    _observe(mapper, Pose2D(x, y, yaw), room)
    for _ in range(4):
        for _ in range(4):  # 4 forward steps of 0.25 m
            x, y = x + 0.25 * math.cos(yaw), y + 0.25 * math.sin(yaw)
            _observe(mapper, Pose2D(x, y, yaw), room)
        for _ in range(3):  # 3 left turns of 30 deg
            yaw += math.radians(30.0)
            _observe(mapper, Pose2D(x, y, yaw), room)
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-9)
    last = SemanticMapper()
    _observe(last, Pose2D(x, y, yaw), room)
    np.testing.assert_array_equal(
        last.global_map[OBSTACLE_CHANNEL], first.global_map[OBSTACLE_CHANNEL]
    )
    rows, cols = np.nonzero(mapper.local_map[OBSTACLE_CHANNEL] > 0)
    on_wall = np.isin(cols, [180, 280]) | np.isin(rows, [180, 300])
    assert on_wall.all()
    assert mapper.local_map[VISITED_CHANNEL, 240, 240:261].all()  # the first leg's path


def test_current_location_moves_and_visited_accumulates() -> None:
    """Current location marks only the agent's 3x3 cells now; visited keeps the whole path."""
    mapper = SemanticMapper()
    room = (-FAR, FAR, -FAR, FAR)
    _observe(mapper, Pose2D(0.0, 0.0, 0.0), room)
    _observe(mapper, Pose2D(1.0, 0.0, 0.0), room)
    here = mapper.local_map[CURRENT_LOCATION_CHANNEL]
    assert here.sum() == 9 and here[239:242, 259:262].all()
    assert mapper.local_map[VISITED_CHANNEL, 239:242, 239:262].all()


def test_recentring_moves_the_window_not_the_map() -> None:
    """Walking 7 m ahead re-centres the window once, at 6 m (the margin); the global map is the
    same as without re-centring and the local map is always the global crop at the offset."""
    room = (-FAR, 9.0, -FAR, FAR)
    moving = SemanticMapper()
    fixed = SemanticMapper(MapperConfig(recenter_policy="manual"))
    for k in range(8):
        pose = Pose2D(1.0 * k, 0.0, 0.0)
        _observe(moving, pose, room)
        _observe(fixed, pose, room)
    assert fixed.local_offset_ij == (240, 240)
    assert moving.local_offset_ij == (240, 240 + 120)
    np.testing.assert_array_equal(moving.global_map, fixed.global_map)
    oi, oj = moving.local_offset_ij
    np.testing.assert_array_equal(
        moving.local_map, moving.global_map[:, oi : oi + 480, oj : oj + 480]
    )
    before = moving.global_map.copy()
    moving.recenter_local_window()
    np.testing.assert_array_equal(moving.global_map, before)
    assert moving.agent_local_ij() == pytest.approx((240.5, 240.5))


def test_maps_are_read_only_views() -> None:
    """Callers cannot corrupt the map through global_map or local_map."""
    mapper = SemanticMapper()
    with pytest.raises(ValueError):
        mapper.local_map[0, 0, 0] = 1.0
    with pytest.raises(ValueError):
        mapper.global_map[0, 0, 0] = 1.0


@pytest.mark.parametrize(
    ("field", "kwargs"),
    [
        ("depth_m", {"depth_m": np.ones((120, 160), np.int32)}),
        ("depth_m", {"depth_m": np.full((120, 160), np.nan, np.float32)}),
        ("depth_m", {"depth_m": -np.ones((120, 160), np.float32)}),
        ("depth_m", {"depth_m": np.ones((120, 161), np.float32)}),
        ("category_scores", {"category_scores": np.zeros((3, 120, 160), np.float32)}),
        ("category_scores", {"category_scores": np.full((16, 120, 160), 1.5, np.float32)}),
        ("pose", {"pose": (0.0, 0.0, 0.0)}),
        ("intrinsics", {"intrinsics": CameraIntrinsics.from_hfov_deg(80, 60, 79.0)}),
    ],
)
def test_update_rejects_bad_input_and_leaves_map_unchanged(field: str, kwargs: dict) -> None:
    """Bad depth, scores, pose or intrinsics raise MapInputError naming the field; no map change."""
    mapper = SemanticMapper()
    args = {
        "depth_m": np.ones((120, 160), np.float32),
        "category_scores": NO_SCORES,
        "pose": Pose2D(0.0, 0.0, 0.0),
        "intrinsics": CAM,
    }
    args.update(kwargs)
    with pytest.raises(MapInputError, match=field):
        mapper.update(**args)
    assert not mapper.global_map.any()


def test_habitat_depth_with_trailing_axis_is_accepted() -> None:
    """Habitat's (H, W, 1) depth gives the same map as (H, W)."""
    pose = Pose2D(0.0, 0.0, 0.0)
    depth = room_depth(CAM, pose, (-FAR, 2.0, -FAR, FAR), 0.88, 5.0)
    a, b = SemanticMapper(), SemanticMapper()
    a.update(depth, NO_SCORES, pose, CAM)
    b.update(depth[:, :, None], NO_SCORES, pose, CAM)
    np.testing.assert_array_equal(a.global_map, b.global_map)


def test_inconsistent_config_is_rejected() -> None:
    """A local window bigger than the global map or an empty obstacle band is refused."""
    with pytest.raises(MapperConfigError, match="local_size_m"):
        MapperConfig(local_size_m=50.0)
    with pytest.raises(MapperConfigError, match="band"):
        MapperConfig(obstacle_min_height_m=2.0)
