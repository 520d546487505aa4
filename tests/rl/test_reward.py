"""Reward terms by hand; smooth coverage in global coordinates across window re-centring."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsenav.bench.synthetic_frames import room_depth, striped_scores
from fsenav.core.categories import EXPLORED_CHANNEL
from fsenav.core.geometry import CameraIntrinsics, Pose2D
from fsenav.mapping.semantic_map import MapperConfig, SemanticMapper
from fsenav.rl.reward import (
    CoverageTracker,
    RewardConfig,
    RewardConfigError,
    smooth_coverage,
    step_reward,
)


def test_smooth_coverage_by_hand() -> None:
    """C = sum A_i / sqrt(n_i): 4 m2 seen once + 2 m2 seen 4 times = 4 + 1 = 5 m2; an explored
    cell never counted weighs as n = 1; unexplored cells add nothing."""
    area = np.array([[4.0, 2.0], [0.0, 0.5]])
    counts = np.array([[1, 4], [9, 0]])
    assert smooth_coverage(area, counts) == pytest.approx(4.0 + 1.0 + 0.0 + 0.5)


def test_step_reward_terms_by_hand() -> None:
    """alpha_d = 1 per m: 0.75 m closer -> 0.75; alpha_e = 0.05 per m2: 2 m2 -> 0.1; lambda =
    -0.001; success adds the bonus; an infinite distance gives r_d = 0."""
    cfg = RewardConfig()
    r = step_reward(cfg, 3.0, 2.25, 2.0, success=False)
    assert (r.distance, r.coverage, r.time, r.success) == pytest.approx((0.75, 0.1, -0.001, 0.0))
    assert r.total == pytest.approx(0.849)
    assert step_reward(cfg, 1.0, 1.0, 0.0, success=True).success == 2.5
    assert step_reward(cfg, math.inf, 2.0, 0.0, success=False).distance == 0.0


def test_coverage_counts_and_gain_on_a_hand_made_map() -> None:
    """On a 4 m map of 1 m coverage cells (20 x 20 map cells of 5 cm), an explored 1 m2 block in
    front of the agent gives C = 1 m2 after one look, then 1/sqrt(2) after a second look: the
    gain is negative (re-scanning is penalised); a block behind the agent is not counted."""
    cfg = RewardConfig(coverage_cell_m=1.0)
    tracker = CoverageTracker(80, 0.05, (-2.0, -2.0), cfg)
    explored = np.zeros((80, 80), np.float32)
    explored[40:60, 60:80] = 1.0  # coverage cell (2, 3): x in [1, 2], y in [0, 1]
    explored[40:60, 0:20] = 1.0  # coverage cell (2, 0): behind an agent facing +x
    gain1 = tracker.update(explored, 0.1, 0.1, 0.0)
    assert tracker.counts[2, 3] == 1 and tracker.counts[2, 0] == 0
    assert gain1 == pytest.approx(2.0)  # cell (2, 0) explored but unseen counts as n = 1
    gain2 = tracker.update(explored, 0.1, 0.1, 0.0)
    assert tracker.counts[2, 3] == 2
    assert gain2 == pytest.approx(1.0 / math.sqrt(2.0) - 1.0)


def test_coverage_cell_must_tile_the_map() -> None:
    """A coverage cell that is not a whole number of map cells is refused (BelowMapCell)."""
    with pytest.raises(RewardConfigError):
        CoverageTracker(80, 0.05, (0.0, 0.0), RewardConfig(coverage_cell_m=0.33))


def _walk(policy: str) -> tuple[list[float], np.ndarray, list[tuple[int, int]]]:
    """Coverage gains of an agent walking 6 m along +x in a 12 m room under a recentre policy."""
    cfg = MapperConfig(
        global_size_m=24.0, local_size_m=8.0, recenter_margin_m=2.0, recenter_policy=policy
    )  # type: ignore[arg-type]
    mapper = SemanticMapper(cfg)
    cam = CameraIntrinsics.from_hfov_deg(32, 24, 79.0)
    grid = mapper.global_grid
    tracker = CoverageTracker(
        grid.size_cells, grid.cell_m, (grid.origin_x_m, grid.origin_y_m), RewardConfig()
    )
    gains, offsets = [], []
    for k in range(25):
        pose = Pose2D(0.25 * k, 0.0, 0.3 * math.sin(k))
        depth = room_depth(cam, pose, (-6.0, 9.0, -4.0, 4.0), cfg.camera_height_m, cfg.max_depth_m)
        mapper.update(depth, striped_scores(cam, cfg.num_categories, k), pose, cam)
        offsets.append(mapper.local_offset_ij)
        explored = mapper.global_map[EXPLORED_CHANNEL]
        gains.append(tracker.update(explored, pose.x_m, pose.y_m, pose.yaw_rad))
    return gains, tracker.counts.copy(), offsets


def test_coverage_counts_stay_aligned_when_the_window_recentres() -> None:
    """The same walk with the local window re-centring ("margin", it moves) and never
    re-centring ("manual") gives identical visit counts and coverage gains: counts live on the
    global map, so a window shift cannot misalign them (the reference code's defect)."""
    gains_m, counts_m, offsets_m = _walk("margin")
    gains_x, counts_x, offsets_x = _walk("manual")
    assert len(set(offsets_m)) > 1 and len(set(offsets_x)) == 1  # the window did move
    np.testing.assert_array_equal(counts_m, counts_x)
    np.testing.assert_allclose(gains_m, gains_x)
    assert counts_m.max() > 1 and sum(gains_m) > 0
