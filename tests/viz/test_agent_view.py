"""The agent's map pictures: orientation, colours, overlays, frames and recorded episodes."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import imageio.v2 as imageio
import imageio.v3 as iio
import numpy as np
import pytest
from numpy.typing import NDArray

from fsenav.agent import AgentSnapshot
from fsenav.core.actions import Action
from fsenav.core.categories import (
    EXPLORED_CHANNEL,
    NUM_CATEGORIES,
    OBSTACLE_CHANNEL,
    category_id,
    map_channel,
)
from fsenav.core.geometry import Pose2D
from fsenav.core.grid import GridSpec
from fsenav.planning import PlanStep
from fsenav.policy.base import LongTermGoal
from fsenav.viz.agent_view import (
    AGENT_RGB,
    CANDIDATE_RGB,
    EXPLORED_RGB,
    GOAL_OUTLINE_RGB,
    GOAL_RGB,
    OBSTACLE_RGB,
    TITLE_BAND_PX,
    TRAJECTORY_RGB,
    UNKNOWN_RGB,
    EpisodeRecorder,
    MapView,
    RecorderConfig,
    agent_frame,
    categories_present,
    display_raster,
    explored_view,
    final_map_png,
    map_to_display,
    semantic_map_image,
    title_lines,
)
from fsenav.viz.palette import CATEGORY_COLORS

CHANNELS = NUM_CATEGORIES + 4
VISITED = CHANNELS - 1


def empty_map(n: int) -> NDArray[np.float32]:
    """An all-unknown (C + 4, n, n) agent map."""
    return np.zeros((CHANNELS, n, n), np.float32)


def frozen(a: NDArray[np.float32]) -> NDArray[np.float32]:
    """A read-only copy, as ``SemanticMapper.local_map`` hands out (writes would raise)."""
    out = a.copy()
    out.flags.writeable = False
    return out


@dataclass
class FakeMapper:
    local_map: NDArray[np.float32]
    local_grid: GridSpec
    local_offset_ij: tuple[int, int] = (0, 0)
    agent_pose: Pose2D = field(default_factory=lambda: Pose2D(0.0, 0.0, 0.0))


@dataclass
class FakeAgent:
    mapper: FakeMapper
    snapshot: AgentSnapshot


def snapshot(
    trajectory_xy: NDArray[np.float64] | None = None,
    goal: LongTermGoal | None = None,
    candidates_ij: NDArray[np.int64] | None = None,
    candidates_mask: NDArray[np.bool_] | None = None,
    plan: PlanStep | None = None,
    step: int = 7,
) -> AgentSnapshot:
    return AgentSnapshot(
        step=step,
        goal=goal,
        candidates_global_ij=(
            np.full((4, 2), -1, np.int64) if candidates_ij is None else candidates_ij
        ),
        candidates_mask=np.zeros(4, bool) if candidates_mask is None else candidates_mask,
        plan=plan,
        trajectory_xy=np.zeros((0, 2)) if trajectory_xy is None else trajectory_xy,
    )


def fake_agent(n: int = 100, **snap: object) -> FakeAgent:
    """A 5 m (100-cell) window centred on the map origin, agent at the origin facing +x."""
    local = empty_map(n)
    local[EXPLORED_CHANNEL] = 1.0
    grid = GridSpec.centred_on(0.0, 0.0, n, 0.05)
    return FakeAgent(FakeMapper(frozen(local), grid), snapshot(**snap))  # type: ignore[arg-type]


def color_mask(img: NDArray[np.uint8], rgb: tuple[int, int, int], tol: int = 0) -> NDArray:
    return (np.abs(img.astype(int) - np.asarray(rgb)) <= tol).all(axis=-1)


# ---------------------------------------------------------------------- the transform


def test_forward_is_up_and_left_is_left() -> None:
    """Map +x (column j, forward at the start) goes up the screen, map +y (row i) goes left."""
    view = MapView.whole(4)
    here, ahead, left = map_to_display([[1.5, 1.5], [1.5, 2.5], [2.5, 1.5]], view)
    assert ahead[1] < here[1] and ahead[0] == here[0]
    assert left[0] < here[0] and left[1] == here[1]


def test_map_to_display_exact_pixels() -> None:
    """On a 4-cell view at one pixel per cell, cell (i, j) lands on pixel (row 3-j, col 3-i)."""
    view = MapView.whole(4)
    cells = np.array([[0, 0], [0, 3], [3, 0], [2, 1]], np.float64) + 0.5
    np.testing.assert_allclose(map_to_display(cells, view), [[3, 3], [3, 0], [0, 3], [1, 2]])


@pytest.mark.parametrize(
    "view", [MapView.whole(6), MapView(1, 2, 4, 10), MapView(0, 0, 6, 15), MapView(-1, 3, 5, 5)]
)
def test_raster_and_points_share_one_transform(view: MapView) -> None:
    """Every cell's value sits in the raster at the pixel map_to_display gives its centre."""
    grid = np.arange(36, dtype=np.int32).reshape(6, 6) + 1
    shown = display_raster(grid, view, fill=0)
    assert shown.shape == (view.size_px, view.size_px)
    for i in range(view.i0, view.i0 + view.size_cells):
        for j in range(view.j0, view.j0 + view.size_cells):
            x, y = np.round(map_to_display([i + 0.5, j + 0.5], view)).astype(int)
            inside = 0 <= i < 6 and 0 <= j < 6
            assert shown[y, x] == (grid[i, j] if inside else 0), (i, j)


def test_view_around_stays_inside_the_map() -> None:
    """A crop near the window's edge is shifted inside; a crop larger than the map is the map."""
    assert MapView.around((2.0, 98.0), 40, 100, 200) == MapView(0, 60, 40, 200)
    assert MapView.around((50.0, 50.0), 400, 100, 200) == MapView(0, 0, 100, 200)


# ---------------------------------------------------------------------- the raster


def test_colours_of_unknown_explored_obstacle_and_category() -> None:
    """Unknown cells are white, explored light grey, obstacles dark grey, a chair its colour."""
    m = empty_map(4)
    m[EXPLORED_CHANNEL, :, 2:] = 1.0
    m[OBSTACLE_CHANNEL, 1, 3] = 1.0
    m[map_channel(category_id("chair")), 2, 2] = 1.0
    img = semantic_map_image(frozen(m))
    assert img.shape == (4, 4, 3) and img.dtype == np.uint8
    # cell (i, j) -> pixel (row 3 - j, col 3 - i)
    assert tuple(img[3, 3]) == UNKNOWN_RGB  # cell (0, 0)
    assert tuple(img[1, 3]) == EXPLORED_RGB  # cell (0, 2)
    assert tuple(img[0, 2]) == OBSTACLE_RGB  # cell (1, 3)
    assert tuple(img[1, 1]) == CATEGORY_COLORS["chair"]  # cell (2, 2)


def test_goal_category_drawn_over_others_and_outlined() -> None:
    """Where chair and couch overlap the later couch wins, unless chair is the goal."""
    m = empty_map(5)
    m[EXPLORED_CHANNEL] = 1.0
    m[map_channel(category_id("chair")), 2, 2] = 1.0
    m[map_channel(category_id("couch")), 2, 2] = 1.0
    plain = semantic_map_image(frozen(m))
    goal = semantic_map_image(frozen(m), goal_category_id=category_id("chair"))
    assert tuple(plain[2, 2]) == CATEGORY_COLORS["couch"]
    assert tuple(goal[2, 2]) == CATEGORY_COLORS["chair"]
    assert tuple(goal[1, 2]) == GOAL_OUTLINE_RGB and tuple(plain[1, 2]) == EXPLORED_RGB


def test_crop_scales_to_the_requested_size() -> None:
    """A cropped view is drawn view.size_px square, each cell a block of its colour."""
    m = empty_map(10)
    m[OBSTACLE_CHANNEL, 4, 6] = 1.0
    view = MapView(2, 2, 5, 20)
    img = semantic_map_image(frozen(m), crop=view)
    assert img.shape == (20, 20, 3)
    x, y = np.round(map_to_display([4.5, 6.5], view)).astype(int)
    assert color_mask(img, OBSTACLE_RGB).sum() == 16 and tuple(img[y, x]) == OBSTACLE_RGB


def test_categories_present_only_in_view() -> None:
    """The legend lists the categories with cells inside the drawn window, in id order."""
    m = empty_map(10)
    m[map_channel(category_id("tv")), 1, 1] = 1.0
    m[map_channel(category_id("bed")), 8, 8] = 1.0
    m[map_channel(category_id("chair")), 7, 9] = 1.0
    assert categories_present(m, MapView(5, 5, 5, 5)) == [category_id("chair"), category_id("bed")]
    assert categories_present(m, MapView.whole(10)) == [1, 4, 6]


def test_explored_view_fits_the_explored_cells() -> None:
    """The final map's square holds all explored cells with the margin, and no more."""
    m = empty_map(200)
    m[EXPLORED_CHANNEL, 90:110, 100:140] = 1.0
    view = explored_view(m, 300, margin_cells=5, min_cells=10)
    assert view.size_cells == 50
    assert view.i0 <= 90 and view.i0 + 50 >= 110 and view.j0 == 95


# ---------------------------------------------------------------------- overlays and frames


def test_trajectory_is_red_along_the_path_ahead_of_the_start() -> None:
    """A path 1.5 m straight forward is a red vertical line above the start point."""
    path = np.stack([np.linspace(0.0, 1.5, 16), np.zeros(16)], axis=1)
    agent = fake_agent(trajectory_xy=path)
    agent.mapper.agent_pose = Pose2D(-2.0, 2.0, 0.0)  # arrow out of the way
    view = MapView.whole(100, 400)
    frame = agent_frame(
        np.zeros((400, 10, 3), np.uint8),
        agent,
        "chair",
        map_crop_m=None,
        height_px=400 + TITLE_BAND_PX,
    )
    panel = frame[TITLE_BAND_PX:, 10 : 10 + 400]
    grid = agent.mapper.local_grid
    x0, y0 = map_to_display([grid.xy_to_ij_float(0.0, 0.0)], view)[0]
    x1, y1 = map_to_display([grid.xy_to_ij_float(1.5, 0.0)], view)[0]
    assert y1 < y0 - 100 and abs(x1 - x0) < 1e-9
    red = color_mask(panel, TRAJECTORY_RGB, tol=10)
    col = round(x0)
    rows = np.arange(round(y1) + 2, round(y0) - 1)
    assert red[rows, col].all()
    assert not red[: round(y1) - 6].any() and not red[round(y0) + 6 :].any()


def test_agent_arrow_points_along_its_yaw() -> None:
    """At yaw 0 the arrow reaches up from its centre; at yaw +90 deg (map +y) it reaches left."""
    px = 400
    for yaw, axis in ((0.0, 0), (np.pi / 2, 1)):
        agent = fake_agent()
        agent.mapper.agent_pose = Pose2D(0.0, 0.0, float(yaw))
        rgb = np.zeros((px + TITLE_BAND_PX, 4, 3), np.uint8)
        frame = agent_frame(rgb, agent, "tv", map_crop_m=None, height_px=px + TITLE_BAND_PX)
        panel = frame[TITLE_BAND_PX:, 4 : 4 + px]
        ys, xs = np.nonzero(color_mask(panel, AGENT_RGB, tol=30))
        centre = agent.mapper.local_grid.xy_to_ij_float(0.0, 0.0)
        cx, cy = map_to_display([centre], MapView.whole(100, px))[0]
        reach = (ys - cy) if axis == 0 else (xs - cx)
        assert reach.min() < -8  # the tip: up (rows) or left (columns)
        assert -reach.min() > 1.5 * reach.max()  # the tail is shorter than the tip


def test_goal_spot_candidates_and_waypoint_are_drawn() -> None:
    """The frontier goal is a blue spot at its cell; valid candidates only get orange rings."""
    n = 100
    goal = LongTermGoal(np.array([[50, 80]], np.int64), "frontier", 0)
    cands = np.array([[50, 80], [20, 50], [80, 50], [-1, -1]], np.int64)
    mask = np.array([True, True, False, False])
    plan = PlanStep(Action.MOVE_FORWARD, (50, 55), 1.5, False, (50, 50))
    agent = fake_agent(n, goal=goal, candidates_ij=cands, candidates_mask=mask, plan=plan)
    frame = agent_frame(
        np.zeros((400 + TITLE_BAND_PX, 4, 3), np.uint8),
        agent,
        "tv",
        map_crop_m=None,
        height_px=400 + TITLE_BAND_PX,
    )
    panel = frame[TITLE_BAND_PX:, 4 : 4 + 400]
    view = MapView.whole(n, 400)
    gx, gy = np.round(map_to_display([50.5, 80.5], view)).astype(int)
    assert color_mask(panel[gy - 2 : gy + 3, gx - 2 : gx + 3], GOAL_RGB, tol=10).all()
    orange = color_mask(panel, CANDIDATE_RGB, tol=40)
    for k, valid in enumerate(mask):
        x, y = np.round(map_to_display(cands[k] + 0.5, view)).astype(int)
        if cands[k][0] >= 0:
            assert orange[y - 14 : y + 15, x - 14 : x + 15].any() == bool(valid), k


def test_candidates_stay_put_when_the_window_recentres() -> None:
    """Candidates are kept in global cells: with the window moved by (10, 0) cells, a candidate
    at global (60, 80) is drawn at local (50, 80), where the map shows it."""
    n = 100
    cands = np.array([[60, 80], [-1, -1], [-1, -1], [-1, -1]], np.int64)
    agent = fake_agent(n, candidates_ij=cands, candidates_mask=np.array([1, 0, 0, 0], bool))
    agent.mapper.local_offset_ij = (10, 0)
    height = 400 + TITLE_BAND_PX
    frame = agent_frame(np.zeros((height, 4, 3), np.uint8), agent, "tv", None, None, height)
    orange = color_mask(frame[TITLE_BAND_PX:, 4 : 4 + 400], CANDIDATE_RGB, tol=40)
    view = MapView.whole(n, 400)
    x, y = np.round(map_to_display([50.5, 80.5], view)).astype(int)
    sx, sy = np.round(map_to_display([60.5, 80.5], view)).astype(int)
    assert orange[y - 14 : y + 15, x - 14 : x + 15].any()
    assert not orange[sy - 14 : sy + 15, sx - 14 : sx + 15].any()


def test_object_goal_is_haloed_blue_and_keeps_its_colour() -> None:
    """An object goal gets a blue outline around its cells, which keep their palette colour;
    the stale frontier candidates are not drawn."""
    n = 100
    local = empty_map(n)
    local[EXPLORED_CHANNEL] = 1.0
    local[map_channel(category_id("chair")), 40:46, 70:76] = 1.0
    cells = np.argwhere(local[map_channel(category_id("chair"))] > 0)
    goal = LongTermGoal(cells.astype(np.int64), "object")
    cands = np.array([[20, 20], [-1, -1], [-1, -1], [-1, -1]], np.int64)
    agent = fake_agent(
        n, goal=goal, candidates_ij=cands, candidates_mask=np.array([1, 0, 0, 0], bool)
    )
    agent.mapper.local_map = frozen(local)
    height = 400 + TITLE_BAND_PX
    frame = agent_frame(np.zeros((height, 4, 3), np.uint8), agent, "chair", None, None, height)
    panel = frame[TITLE_BAND_PX:, 4 : 4 + 400]
    view = MapView.whole(n, 400)
    cx, cy = np.round(map_to_display([43.0, 73.0], view)).astype(int)
    assert tuple(panel[cy, cx]) == CATEGORY_COLORS["chair"]
    blue = color_mask(panel, GOAL_RGB, tol=40)
    box = blue[cy - 25 : cy + 26, cx - 25 : cx + 26]
    assert box.sum() > 50 and blue.sum() == box.sum()
    assert not color_mask(panel, CANDIDATE_RGB, tol=40).any()


def test_frame_keeps_rgb_and_height() -> None:
    """The RGB is the frame's left part, unchanged; the frame is height_px tall."""
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    before = rgb.copy()
    agent = fake_agent()
    frame = agent_frame(rgb, agent, "chair", {"distance_to_goal": 1.25, "success": 0.0})
    assert frame.shape[0] == 480 and frame.shape[1] > 640 + 400 and frame.dtype == np.uint8
    np.testing.assert_array_equal(frame[:, :640], rgb)
    np.testing.assert_array_equal(rgb, before)
    small = agent_frame(rgb[::2, ::2], agent, "chair", height_px=480)
    assert small.shape[0] == 480


def test_title_names_target_step_goal_kind_and_info() -> None:
    """The title reads 'find <category> | step N | <kind>' and then the info measures."""
    snap = snapshot(goal=LongTermGoal(np.zeros((1, 2), np.int64), "sample"), step=12)
    lines = title_lines("bed", snap, {"distance_to_goal": 3.456, "success": 1.0})
    assert lines == ["find bed | step 12 | sample", "distance to goal 3.46 m | success yes"]
    assert title_lines("tv", snapshot(step=0), None) == ["find tv | step 0 | no goal"]


def test_real_agent_state_draws() -> None:
    """A NavAgent after a few steps on synthetic frames is drawn without touching its map."""
    from fsenav.agent import NavAgent
    from fsenav.perception.segmenter import GroundTruthSegmenter
    from fsenav.policy.classical import NearestFrontierSelector

    agent = NavAgent(NearestFrontierSelector(), GroundTruthSegmenter())
    obs = {
        "rgb": np.full((480, 640, 3), 128, np.uint8),
        "depth": np.full((480, 640, 1), 0.4, np.float32),
        "semantic": np.zeros((480, 640, 1), np.int32),
        "gps": np.zeros(2, np.float32),
        "compass": np.zeros(1, np.float32),
        "objectgoal": np.zeros(1, np.int64),
    }
    for _ in range(3):
        agent.act(obs)
    before = agent.mapper.local_map.copy()
    frame = agent_frame(obs["rgb"], agent, "chair")
    assert frame.shape[0] == 480
    np.testing.assert_array_equal(agent.mapper.local_map, before)
    assert color_mask(frame[:, 640:], OBSTACLE_RGB).any()


# ---------------------------------------------------------------------- recording


def test_recorder_writes_playable_mp4_and_stills(tmp_path: Path) -> None:
    """Every 2nd of 9 steps is encoded (5 frames); stills: first, every 2nd recorded, last."""
    agent = fake_agent()
    cfg = RecorderConfig(every_k_steps=2, still_every_n=2, height_px=120)
    rec = EpisodeRecorder(tmp_path, "ep_0", cfg)
    rgb = np.full((120, 160, 3), 90, np.uint8)
    for step in range(9):
        agent.snapshot = snapshot(step=step)
        rec.add(rgb, agent, "chair", {"distance_to_goal": 1.0, "success": 0.0})
    result = rec.close({"distance_to_goal": 0.1, "success": 1.0})
    assert result.video == tmp_path / "ep_0.mp4" and result.frames == 5
    reader = imageio.get_reader(result.video, format="FFMPEG")
    frames = list(reader.iter_data())
    reader.close()
    assert len(frames) == 5 and frames[0].shape[0] == 120
    assert abs(int(frames[0][60, 80, 1]) - 90) < 8  # the RGB survived encoding
    names = [p.name for p in result.stills]
    assert names == ["step_00000.png", "step_00004.png", "step_00008.png"]
    still = iio.imread(result.stills[0])
    assert still.shape == frames[0].shape and (still[:, :160] == 90).all()
    assert result.final_map == tmp_path / "ep_0_map.png"
    assert iio.imread(result.final_map).shape[0] == 720
    assert not list(tmp_path.glob(".*"))  # no temporary files left
    with pytest.raises(RuntimeError, match="closed"):
        rec.add(rgb, agent, "chair")


def test_recorder_abort_leaves_no_video(tmp_path: Path) -> None:
    """An aborted episode writes no MP4 (and no final map); the next episode's recorder works."""
    agent = fake_agent()
    cfg = RecorderConfig(stills=False, height_px=120)
    first = EpisodeRecorder(tmp_path, "a", cfg)
    first.add(np.zeros((120, 160, 3), np.uint8), agent, "tv")
    first.abort()
    second = EpisodeRecorder(tmp_path, "b", cfg)
    second.add(np.zeros((120, 160, 3), np.uint8), agent, "tv")
    result = second.close()
    assert result.frames == 1 and result.video == tmp_path / "b.mp4"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.mp4", "b_map.png"]


def test_recorder_rejects_path_like_episode_ids(tmp_path: Path) -> None:
    """An episode id that would escape the output folder is refused, naming the id."""
    with pytest.raises(ValueError, match="episode_id"):
        EpisodeRecorder(tmp_path, "../x")


def test_final_map_png_shows_the_whole_explored_area(tmp_path: Path) -> None:
    """The final map is a PNG of the requested height with the obstacles on it."""
    agent = fake_agent()
    local = agent.mapper.local_map.copy()
    local[OBSTACLE_CHANNEL, 10:12, 10:90] = 1.0
    agent.mapper.local_map = frozen(local)
    path = final_map_png(tmp_path / "m.png", agent, "chair", height_px=300)
    img = iio.imread(path)
    assert img.shape[0] == 300 and color_mask(img, OBSTACLE_RGB).sum() > 100


def test_dropped_recorder_leaves_no_files(tmp_path: Path) -> None:
    """A recorder lost mid-episode (an exception, say) discards its half-written video."""
    import gc

    rec = EpisodeRecorder(tmp_path, "lost", RecorderConfig(stills=False, height_px=120))
    rec.add(np.zeros((120, 160, 3), np.uint8), fake_agent(), "tv")
    del rec
    gc.collect()
    assert list(tmp_path.iterdir()) == []


def test_process_exit_mid_episode_leaves_no_files(tmp_path: Path) -> None:
    """A process that dies with an open recorder leaves neither the MP4 nor its temp file."""
    import subprocess
    import sys

    script = f"""
import numpy as np
from fsenav.viz.agent_view import EpisodeRecorder, RecorderConfig
from types import SimpleNamespace
from fsenav.core.grid import GridSpec
from fsenav.core.geometry import Pose2D

class M:
    local_map = np.zeros(({CHANNELS}, 50, 50), np.float32)
    local_grid = GridSpec.centred_on(0.0, 0.0, 50, 0.05)
    local_offset_ij = (0, 0)
    agent_pose = Pose2D(0.0, 0.0, 0.0)

class A:
    mapper = M()
    snapshot = SimpleNamespace(step=3, goal=None, candidates_global_ij=np.zeros((4, 2), np.int64),
                               candidates_mask=np.zeros(4, bool), plan=None,
                               trajectory_xy=np.zeros((0, 2)))

rec = EpisodeRecorder({str(tmp_path)!r}, "crash", RecorderConfig(stills=False, height_px=120))
for _ in range(3):
    rec.add(np.zeros((120, 160, 3), np.uint8), A(), "tv")
raise SystemExit(3)
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, timeout=60)
    assert done.returncode == 3, done.stderr.decode()
    assert list(tmp_path.iterdir()) == []
