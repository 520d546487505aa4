"""Pictures of what the agent knows: its semantic map, goals and path (paper Fig. sim_episode).

The paper's figure shows the RGB frame beside a top-down semantic map: grey obstacles, the
robot's trajectory as a red line, the long-term goal as a blue spot, every other colour a
semantic category. :func:`agent_frame` draws that picture from a :class:`~fsenav.agent.NavAgent`
(duck-typed: ``.mapper`` and ``.snapshot``), :class:`EpisodeRecorder` turns one frame per step
into an MP4 and PNG stills.

Orientation. Map cells are ``(i, j)`` = (row, column) with ``j`` growing with map ``x``
(forward at the episode start) and ``i`` with map ``y`` (left), see :mod:`fsenav.core.grid`.
On screen the start heading points **up** and map ``+y`` points **left**, so display row
falls as ``j`` grows and display column falls as ``i`` grows. :func:`map_to_display` is the
one definition of that transform for points (trajectory, agent, goals);
:func:`display_raster` applies the same transform to whole rasters, and the tests check the
two agree.

Everything here reads the agent's state and never changes it.
"""

from __future__ import annotations

import math
import queue
import re
import threading
import weakref
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Final, Protocol

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from fsenav.core.categories import (
    EXPLORED_CHANNEL,
    FIRST_CATEGORY_CHANNEL,
    OBSTACLE_CHANNEL,
    category_id,
)
from fsenav.core.geometry import Pose2D
from fsenav.core.grid import GridSpec, shift_cells
from fsenav.viz.frames import save_png, semantic_legend
from fsenav.viz.palette import category_lut
from fsenav.viz.video import write_mp4

if TYPE_CHECKING:
    from fsenav.agent import AgentSnapshot

RGB = tuple[int, int, int]

UNKNOWN_RGB: Final[RGB] = (255, 255, 255)
"""Cells never observed (the paper's white background)."""
EXPLORED_RGB: Final[RGB] = (232, 232, 232)
"""Observed free space."""
OBSTACLE_RGB: Final[RGB] = (110, 110, 110)
"""Obstacle cells (the paper's grey "barrier" channel)."""
VISITED_RGB: Final[RGB] = (246, 214, 214)
"""Faint tint of free cells the agent's footprint has covered."""
TRAJECTORY_RGB: Final[RGB] = (225, 25, 25)
"""The robot's path (the paper's red line)."""
AGENT_RGB: Final[RGB] = (170, 0, 0)
"""Fill of the agent's arrow."""
GOAL_RGB: Final[RGB] = (30, 80, 255)
"""The long-term goal (the paper's blue spot)."""
CANDIDATE_RGB: Final[RGB] = (255, 140, 0)
"""Rings of the frontier candidates the global policy chose among."""
SHORT_TERM_RGB: Final[RGB] = (0, 0, 0)
"""The local planner's next waypoint."""
GOAL_OUTLINE_RGB: Final[RGB] = (0, 0, 0)
"""Outline of the target category's cells on the plain map."""
TEXT_RGB: Final[RGB] = (0, 0, 0)

TITLE_BAND_PX: Final[int] = 40
"""Height of the two title lines above the map."""
KEY_BAND_PX: Final[int] = 84
"""Height of the marker key at the foot of the legend strip."""
_FONT: Final[int] = cv2.FONT_HERSHEY_SIMPLEX
_SHIFT: Final[int] = 4
"""Fractional bits of cv2 drawing coordinates (1/16 px precision)."""
_SUB: Final[float] = float(1 << _SHIFT)


class MapperLike(Protocol):
    """What the pictures read from a :class:`~fsenav.mapping.SemanticMapper`."""

    @property
    def local_map(self) -> NDArray[np.float32]: ...

    @property
    def local_grid(self) -> GridSpec: ...

    @property
    def local_offset_ij(self) -> tuple[int, int]: ...

    @property
    def agent_pose(self) -> Pose2D: ...


class AgentLike(Protocol):
    """What the pictures read from a :class:`~fsenav.agent.NavAgent`."""

    @property
    def mapper(self) -> MapperLike: ...

    @property
    def snapshot(self) -> AgentSnapshot: ...


# ---------------------------------------------------------------------- the transform


@dataclass(frozen=True)
class MapView:
    """A square window of local-map cells and the pixel size it is drawn at.

    Attributes:
        i0: first local row (map ``y``) in the window.
        j0: first local column (map ``x``) in the window.
        size_cells: cells per side of the window.
        size_px: pixels per side of the drawn window.
    """

    i0: int
    j0: int
    size_cells: int
    size_px: int

    @property
    def px_per_cell(self) -> float:
        return self.size_px / self.size_cells

    @classmethod
    def whole(cls, map_cells: int, size_px: int | None = None) -> MapView:
        """The whole ``map_cells`` square, one pixel per cell unless ``size_px`` is given."""
        return cls(0, 0, map_cells, map_cells if size_px is None else size_px)

    @classmethod
    def around(
        cls, center_ij: tuple[float, float], crop_cells: int, map_cells: int, size_px: int
    ) -> MapView:
        """A ``crop_cells`` square centred on ``center_ij``, shifted to stay inside the map."""
        size = max(1, min(crop_cells, map_cells))
        i0 = min(max(round(center_ij[0] - size / 2), 0), map_cells - size)
        j0 = min(max(round(center_ij[1] - size / 2), 0), map_cells - size)
        return cls(int(i0), int(j0), size, size_px)


def map_to_display(ij: ArrayLike, view: MapView) -> NDArray[np.float64]:
    """Continuous local cell coordinates -> display pixel coordinates, for cv2 drawing.

    Map ``+x`` (``+j``, forward at the start) goes **up** the screen and map ``+y``
    (``+i``, left) goes **left**.

    Args:
        ij: (..., 2) ``[i, j]`` with cell centres at ``k + 0.5`` (as
            ``SemanticMapper.agent_local_ij`` returns; add 0.5 to integer cells).
        view: the window drawn.

    Returns:
        (..., 2) float ``[x_px, y_px]`` = (column, row), pixel ``(r, c)`` centred at ``(c, r)``.
    """
    a = np.asarray(ij, np.float64)
    s = view.px_per_cell
    x_px = (view.i0 + view.size_cells - a[..., 0]) * s - 0.5
    y_px = (view.j0 + view.size_cells - a[..., 1]) * s - 0.5
    return np.stack([x_px, y_px], axis=-1)


def display_raster(grid: NDArray[np.generic], view: MapView, fill: float = 0) -> NDArray:
    """A (L, L) or (L, L, C) local-map raster in display orientation, ``view.size_px`` square.

    The same transform as :func:`map_to_display`; cells of the view outside the raster get
    ``fill``. Scaling is nearest-neighbour with pixel centres sampled (``INTER_NEAREST_EXACT``).
    """
    return _turn_and_scale(_crop_cells(grid, view, fill), view)


def _turn_and_scale(window: NDArray[np.generic], view: MapView) -> NDArray:
    """An (n, n[, C]) raster of the view's cells (map orientation) -> the display image."""
    turned = np.ascontiguousarray(window[::-1, ::-1].swapaxes(0, 1))
    if view.size_px == view.size_cells:
        return turned
    size = (view.size_px, view.size_px)
    return cv2.resize(turned, size, interpolation=cv2.INTER_NEAREST_EXACT)


def _crop_cells(
    grid: NDArray[np.generic], view: MapView, fill: float, first_axis: int = 0
) -> NDArray:
    """The view's cells of ``grid``, whose map rows and columns are axes ``first_axis`` and
    ``first_axis + 1`` (a view of ``grid`` when the window lies inside it, else a padded copy).
    """
    n, a = view.size_cells, first_axis
    rows, cols = grid.shape[a], grid.shape[a + 1]
    lead = (slice(None),) * a
    if view.i0 >= 0 and view.j0 >= 0 and view.i0 + n <= rows and view.j0 + n <= cols:
        return grid[(*lead, slice(view.i0, view.i0 + n), slice(view.j0, view.j0 + n))]
    shape = (*grid.shape[:a], n, n, *grid.shape[a + 2 :])
    out = np.full(shape, fill, grid.dtype)
    si, sj = max(view.i0, 0), max(view.j0, 0)
    ei, ej = min(view.i0 + n, rows), min(view.j0 + n, cols)
    if si < ei and sj < ej:
        dst = (*lead, slice(si - view.i0, ei - view.i0), slice(sj - view.j0, ej - view.j0))
        out[dst] = grid[(*lead, slice(si, ei), slice(sj, ej))]
    return out


def xy_to_local_ij(xy_m: ArrayLike, grid: GridSpec) -> NDArray[np.float64]:
    """(N, 2) map-frame ``[x, y]`` metres -> (N, 2) continuous local ``[i, j]`` (centres k+0.5)."""
    xy = np.asarray(xy_m, np.float64).reshape(-1, 2)
    i = (xy[:, 1] - grid.origin_y_m) / grid.cell_m
    j = (xy[:, 0] - grid.origin_x_m) / grid.cell_m
    return np.stack([i, j], axis=1)


# ---------------------------------------------------------------------- the map raster


def _num_categories(local_map: NDArray[np.floating]) -> int:
    """Category channels of a (C + 4, L, L) agent map (obstacle, explored, C, location, visited)."""
    return int(local_map.shape[0]) - FIRST_CATEGORY_CHANNEL - 2


def _category_colors(num_categories: int) -> NDArray[np.uint8]:
    lut = category_lut()
    if num_categories > len(lut) - 1:
        raise ValueError(f"{num_categories} category channels, palette has {len(lut) - 1}")
    return lut


def map_cell_colors(
    local_map: NDArray[np.floating], view: MapView, goal_category_id: int | None = None
) -> NDArray[np.uint8]:
    """(n, n, 3) colours of the view's cells, in map orientation (rows ``i``, columns ``j``).

    Layers, later over earlier: unknown white, explored light grey, visited tint, obstacles
    dark grey, categories in :data:`~fsenav.core.categories.CATEGORIES` order, the goal
    category last with a dark one-cell outline.
    """
    n_cat = _num_categories(local_map)
    lut = _category_colors(n_cat)
    cells = _crop_cells(local_map, view, 0.0, first_axis=1) > 0  # (channels, n, n)
    img = np.empty((*cells.shape[1:], 3), np.uint8)
    img[:] = UNKNOWN_RGB
    img[cells[EXPLORED_CHANNEL]] = EXPLORED_RGB
    img[cells[-1] & ~cells[OBSTACLE_CHANNEL]] = VISITED_RGB
    img[cells[OBSTACLE_CHANNEL]] = OBSTACLE_RGB
    for cat in range(1, n_cat + 1):
        if cat != goal_category_id:
            img[cells[FIRST_CATEGORY_CHANNEL + cat - 1]] = lut[cat]
    if goal_category_id is not None and 1 <= goal_category_id <= n_cat:
        goal = cells[FIRST_CATEGORY_CHANNEL + goal_category_id - 1]
        ring = cv2.dilate(goal.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
        img[ring & ~goal] = GOAL_OUTLINE_RGB
        img[goal] = lut[goal_category_id]
    return img


def semantic_map_image(
    local_map: NDArray[np.floating],
    goal_category_id: int | None = None,
    crop: MapView | None = None,
) -> NDArray[np.uint8]:
    """The semantic map in the paper's style, as a top-down display image.

    Args:
        local_map: (C + 4, L, L) agent map (channel layout: :mod:`fsenav.mapping.semantic_map`:
            obstacle, explored, C categories, current location, visited).
        goal_category_id: 1-based id of the target category, drawn last and outlined.
        crop: the window to draw (default: all of it, one pixel per cell).

    Returns:
        (S, S, 3) uint8 RGB, ``S = crop.size_px``; map ``+x`` up, ``+y`` left.
    """
    view = crop if crop is not None else MapView.whole(int(local_map.shape[-1]))
    return _turn_and_scale(map_cell_colors(local_map, view, goal_category_id), view)


def categories_present(local_map: NDArray[np.floating], view: MapView) -> list[int]:
    """1-based ids of the categories with at least one cell in the view."""
    n_cat = _num_categories(local_map)
    sl = local_map[FIRST_CATEGORY_CHANNEL : FIRST_CATEGORY_CHANNEL + n_cat]
    i0, j0 = max(view.i0, 0), max(view.j0, 0)
    window = sl[:, i0 : view.i0 + view.size_cells, j0 : view.j0 + view.size_cells]
    return [int(c) + 1 for c in np.flatnonzero(window.reshape(n_cat, -1).max(axis=1) > 0)]


# ---------------------------------------------------------------------- overlays


def _pt(xy: NDArray[np.float64]) -> tuple[int, int]:
    """A display point in cv2's fixed-point form (``shift=_SHIFT``)."""
    return round(float(xy[0]) * _SUB), round(float(xy[1]) * _SUB)


def _circle(
    img: NDArray[np.uint8], xy: NDArray[np.float64], r_px: float, color: RGB, th: int
) -> None:
    cv2.circle(img, _pt(xy), round(r_px * _SUB), color, th, cv2.LINE_AA, _SHIFT)


def draw_trajectory(
    img: NDArray[np.uint8], trajectory_xy: NDArray[np.floating], grid: GridSpec, view: MapView
) -> None:
    """Draw the red path polyline on ``img`` (a view-sized display image; drawn in place)."""
    if len(trajectory_xy) < 2:
        return
    px = map_to_display(xy_to_local_ij(trajectory_xy, grid), view)
    pts = np.round(px * _SUB).astype(np.int32).reshape(-1, 1, 2)
    thickness = max(2, round(view.size_px / 220))
    cv2.polylines(img, [pts], False, TRAJECTORY_RGB, thickness, cv2.LINE_AA, _SHIFT)


def draw_agent(img: NDArray[np.uint8], pose: Pose2D, grid: GridSpec, view: MapView) -> None:
    """Draw the agent as a filled arrow head at its pose, pointing along its yaw (in place)."""
    ij = xy_to_local_ij([[pose.x_m, pose.y_m]], grid)[0]
    di, dj = math.sin(pose.yaw_rad), math.cos(pose.yaw_rad)
    here, ahead = map_to_display(np.stack([ij, ij + (di, dj)]), view)
    u = (ahead - here) / max(float(np.linalg.norm(ahead - here)), 1e-9)
    perp = np.array([-u[1], u[0]])
    size = max(9.0, view.size_px / 32)
    tip, back = here + u * size, here - u * 0.6 * size
    poly = np.stack(
        [tip, back + perp * 0.7 * size, here - u * 0.2 * size, back - perp * 0.7 * size]
    )
    pts = np.round(poly * _SUB).astype(np.int32).reshape(-1, 1, 2)
    cv2.fillPoly(img, [pts], AGENT_RGB, cv2.LINE_AA, _SHIFT)
    cv2.polylines(img, [pts], True, (0, 0, 0), 1, cv2.LINE_AA, _SHIFT)


def draw_candidates(
    img: NDArray[np.uint8],
    candidates_ij: NDArray[np.integer],
    mask: NDArray[np.bool_],
    view: MapView,
) -> None:
    """Draw the valid frontier candidates as orange rings labelled with their channel index."""
    r = max(9.0, view.size_px / 50)
    for k in np.flatnonzero(np.asarray(mask, bool)):
        xy = map_to_display(np.asarray(candidates_ij[k], np.float64) + 0.5, view)
        _circle(img, xy, r, CANDIDATE_RGB, 2)
        org = (round(float(xy[0]) + r), round(float(xy[1]) - r))
        cv2.putText(img, str(int(k)), org, _FONT, 0.45, CANDIDATE_RGB, 1, cv2.LINE_AA)


def draw_goal(
    img: NDArray[np.uint8],
    cells_local_ij: NDArray[np.integer],
    kind: str,
    view: MapView,
) -> None:
    """Draw the long-term goal: a blue spot at its cells' centre, or for an object a blue halo.

    The halo (a blue line in a white band just outside the cells) leaves the object's own
    colour visible and stands out whatever that colour is (``bed`` is blue too).
    """
    if len(cells_local_ij) == 0:
        return
    if kind == "object":
        _draw_object_halo(img, np.asarray(cells_local_ij, np.int64), view)
        return
    centre = map_to_display(np.asarray(cells_local_ij, np.float64).mean(axis=0) + 0.5, view)
    r = max(5.0, view.size_px / 80)
    _circle(img, centre, r + 2.0, (255, 255, 255), -1)
    _circle(img, centre, r, GOAL_RGB, -1)
    _circle(img, centre, r + 2.0, (0, 0, 0), 1)


def _draw_object_halo(img: NDArray[np.uint8], cells_ij: NDArray[np.int64], view: MapView) -> None:
    n = view.size_cells
    mask = np.zeros((n, n), np.uint8)
    rel = cells_ij - (view.i0, view.j0)
    rel = rel[((rel >= 0) & (rel < n)).all(axis=1)]
    if len(rel) == 0:
        return
    mask[rel[:, 0], rel[:, 1]] = 1
    grown = cv2.dilate(_turn_and_scale(mask, view), np.ones((5, 5), np.uint8))
    contours, _ = cv2.findContours(grown, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    cv2.drawContours(img, contours, -1, (255, 255, 255), 5, cv2.LINE_AA)
    cv2.drawContours(img, contours, -1, GOAL_RGB, 2, cv2.LINE_AA)


def draw_short_term_goal(img: NDArray[np.uint8], cell_ij: tuple[int, int], view: MapView) -> None:
    """Draw the local planner's waypoint as a small dark dot with a white rim."""
    xy = map_to_display(np.asarray(cell_ij, np.float64) + 0.5, view)
    _circle(img, xy, 3.5, (255, 255, 255), -1)
    _circle(img, xy, 2.5, SHORT_TERM_RGB, -1)


# ---------------------------------------------------------------------- panels


def _crop_view(mapper: MapperLike, map_crop_m: float | None, size_px: int) -> MapView:
    """The square of ``map_crop_m`` metres around the agent (None: the whole local window)."""
    n = int(mapper.local_map.shape[-1])
    if map_crop_m is None:
        return MapView.whole(n, size_px)
    grid = mapper.local_grid
    centre = xy_to_local_ij([[mapper.agent_pose.x_m, mapper.agent_pose.y_m]], grid)[0]
    crop_cells = max(1, round(map_crop_m / grid.cell_m))
    return MapView.around((float(centre[0]), float(centre[1])), crop_cells, n, size_px)


def explored_view(
    local_map: NDArray[np.floating], size_px: int, margin_cells: int = 20, min_cells: int = 80
) -> MapView:
    """The smallest square holding every explored cell plus ``margin_cells``, inside the map."""
    n = int(local_map.shape[-1])
    rows = np.flatnonzero(local_map[EXPLORED_CHANNEL].max(axis=1) > 0)
    cols = np.flatnonzero(local_map[EXPLORED_CHANNEL].max(axis=0) > 0)
    if len(rows) == 0:
        return MapView.whole(n, size_px)
    side = max(int(rows[-1] - rows[0]), int(cols[-1] - cols[0])) + 1 + 2 * margin_cells
    centre = (0.5 * (rows[0] + rows[-1] + 1), 0.5 * (cols[0] + cols[-1] + 1))
    return MapView.around(centre, max(side, min_cells), n, size_px)


def draw_overlays(img: NDArray[np.uint8], agent: AgentLike, view: MapView) -> None:
    """Trajectory, candidates, goals and the agent on a view-sized map image (in place).

    The frontier candidates are left out once the goal is an object: they belong to the last
    global step and no longer steer the agent.
    """
    mapper, snap = agent.mapper, agent.snapshot
    grid = mapper.local_grid
    draw_trajectory(img, snap.trajectory_xy, grid, view)
    if snap.goal is not None:
        local = shift_cells(snap.goal.cells_global_ij, mapper.local_offset_ij, -1)
        draw_goal(img, local, snap.goal.kind, view)
    if snap.goal is None or snap.goal.kind != "object":
        local = shift_cells(snap.candidates_global_ij, mapper.local_offset_ij, -1)
        draw_candidates(img, local, snap.candidates_mask, view)
    if snap.plan is not None:
        draw_short_term_goal(img, snap.plan.short_term_goal_ij, view)
    draw_agent(img, mapper.agent_pose, grid, view)


def _key(width_px: int) -> NDArray[np.uint8]:
    """The marker key: what the grey, red, blue and orange marks mean (two columns)."""
    key = np.full((KEY_BAND_PX, width_px, 3), 255, np.uint8)
    col = width_px // 2
    entries = [
        ("obstacle", "box", OBSTACLE_RGB),
        ("explored", "box", EXPLORED_RGB),
        ("path", "line", TRAJECTORY_RGB),
        ("agent", "arrow", AGENT_RGB),
        ("goal", "dot", GOAL_RGB),
        ("frontier", "ring", CANDIDATE_RGB),
        ("next", "dot", SHORT_TERM_RGB),
    ]
    for idx, (label, mark, color) in enumerate(entries):
        x, y = 8 + (idx % 2) * col, 8 + (idx // 2) * 19
        if mark == "box":
            cv2.rectangle(key, (x, y), (x + 12, y + 12), color, -1)
            cv2.rectangle(key, (x, y), (x + 12, y + 12), (150, 150, 150), 1)
        elif mark == "arrow":
            tri = np.array([[x + 6, y], [x + 12, y + 12], [x + 6, y + 9], [x, y + 12]], np.int32)
            cv2.fillPoly(key, [tri], color, cv2.LINE_AA)
        elif mark == "line":
            cv2.line(key, (x, y + 6), (x + 12, y + 6), color, 2, cv2.LINE_AA)
        else:
            cv2.circle(key, (x + 6, y + 6), 5, color, -1 if mark == "dot" else 2, cv2.LINE_AA)
        cv2.putText(key, label, (x + 17, y + 11), _FONT, 0.4, TEXT_RGB, 1, cv2.LINE_AA)
    return key


def legend_strip(category_ids: list[int], height_px: int) -> NDArray[np.uint8]:
    """The categories on the map with their colours (palette), then the marker key."""
    cats = semantic_legend(np.asarray(category_ids, np.int64), max(height_px - KEY_BAND_PX, 1))
    return np.concatenate([cats, _key(cats.shape[1])], axis=0)[:height_px]


def title_lines(
    goal_category_name: str, snapshot: AgentSnapshot, info: Mapping[str, object] | None
) -> list[str]:
    """``find <category> | step N | <goal kind>``, then the episode measures in ``info``."""
    kind = snapshot.goal.kind if snapshot.goal is not None else "no goal"
    lines = [f"find {goal_category_name} | step {snapshot.step} | {kind}"]
    if info:
        parts = []
        if "distance_to_goal" in info:
            parts.append(f"distance to goal {float(info['distance_to_goal']):.2f} m")  # type: ignore[arg-type]
        if "success" in info:
            parts.append(f"success {'yes' if bool(info['success']) else 'no'}")
        if parts:
            lines.append(" | ".join(parts))
    return lines


def _title_band(lines: list[str], width_px: int) -> NDArray[np.uint8]:
    band = np.full((TITLE_BAND_PX, width_px, 3), 255, np.uint8)
    for row, text in enumerate(lines[:2]):
        cv2.putText(band, text, (8, 16 + row * 18), _FONT, 0.5, TEXT_RGB, 1, cv2.LINE_AA)
    return band


def map_panel(
    agent: AgentLike,
    goal_category_name: str,
    info: Mapping[str, object] | None = None,
    map_crop_m: float | None = 12.0,
    height_px: int = 480,
    fit_explored: bool = False,
) -> NDArray[np.uint8]:
    """Title, semantic map with every overlay, and legend: the right half of :func:`agent_frame`.

    Args:
        agent: a NavAgent or anything with ``.mapper`` and ``.snapshot``.
        goal_category_name: the target, e.g. ``"chair"``.
        info: the env's step info; ``distance_to_goal`` and ``success`` are shown.
        map_crop_m: edge of the square drawn around the agent, metres (None: the whole window).
        height_px: height of the panel; the map is ``height_px - TITLE_BAND_PX`` square.
        fit_explored: draw the square around everything explored instead (ignores
            ``map_crop_m``).

    Returns:
        (height_px, W, 3) uint8 RGB.
    """
    mapper = agent.mapper
    local_map = mapper.local_map
    map_px = height_px - TITLE_BAND_PX
    if map_px < 16:
        raise ValueError(f"height_px={height_px} leaves no room for the map")
    if fit_explored:
        view = explored_view(local_map, map_px)
    else:
        view = _crop_view(mapper, map_crop_m, map_px)
    image = semantic_map_image(local_map, category_id(goal_category_name), view)
    draw_overlays(image, agent, view)
    cv2.rectangle(image, (0, 0), (map_px - 1, map_px - 1), (160, 160, 160), 1)
    body = np.concatenate([image, legend_strip(categories_present(local_map, view), map_px)], 1)
    title = _title_band(title_lines(goal_category_name, agent.snapshot, info), body.shape[1])
    return np.concatenate([title, body], axis=0)


def agent_frame(
    rgb: NDArray[np.uint8],
    agent: AgentLike,
    goal_category_name: str,
    info: Mapping[str, object] | None = None,
    map_crop_m: float | None = 12.0,
    height_px: int = 480,
) -> NDArray[np.uint8]:
    """One video frame in the paper's style: RGB on the left, the annotated map on the right.

    Args:
        rgb: (H, W, 3) uint8 camera frame; kept as is when ``H == height_px``, else resized
            to ``height_px`` keeping its aspect ratio.
        agent: a NavAgent or anything with ``.mapper`` and ``.snapshot``.
        goal_category_name: the target category.
        info: the env's step info (``distance_to_goal``, ``success``), if any.
        map_crop_m: edge of the map square drawn around the agent (None: the whole window).
        height_px: height of the frame.

    Returns:
        (height_px, W', 3) uint8 RGB.
    """
    frame_rgb = np.asarray(rgb)
    if frame_rgb.ndim != 3 or frame_rgb.shape[2] != 3 or frame_rgb.dtype != np.uint8:
        raise ValueError(f"rgb must be (H, W, 3) uint8, got {frame_rgb.shape} {frame_rgb.dtype}")
    if frame_rgb.shape[0] != height_px:
        width = max(1, round(frame_rgb.shape[1] * height_px / frame_rgb.shape[0]))
        resized = cv2.resize(frame_rgb, (width, height_px), interpolation=cv2.INTER_AREA)
        frame_rgb = np.asarray(resized, np.uint8)
    panel = map_panel(agent, goal_category_name, info, map_crop_m, height_px)
    return np.concatenate([frame_rgb, panel], axis=1)


def final_map_png(
    path: Path | str,
    agent: AgentLike,
    goal_category_name: str,
    info: Mapping[str, object] | None = None,
    height_px: int = 720,
) -> Path:
    """Write the explored part of the map with trajectory, goals and legend as a PNG (atomic).

    The square drawn holds every explored cell of the local window (plus a 1 m margin).
    """
    out = Path(path)
    save_png(out, map_panel(agent, goal_category_name, info, None, height_px, fit_explored=True))
    return out


# ---------------------------------------------------------------------- recording


_DONE: Final = object()
_ABORT: Final = object()


class _AbortedError(Exception):
    """Raised inside the frame stream so the atomic MP4 write discards its file."""


class _Mp4Stream:
    """Feeds frames to :func:`write_mp4` on a thread, so an episode never sits in memory."""

    def __init__(self, path: Path, fps: float, max_queued: int = 8) -> None:
        self._queue: queue.Queue[object] = queue.Queue(max_queued)
        self._error: BaseException | None = None
        self._count = 0
        self._thread = threading.Thread(target=self._run, args=(path, fps), daemon=True)
        self._thread.start()

    def _frames(self) -> Iterator[NDArray[np.uint8]]:
        while True:
            item = self._queue.get()
            if item is _DONE:
                return
            if item is _ABORT:
                raise _AbortedError
            yield item  # type: ignore[misc]

    def _run(self, path: Path, fps: float) -> None:
        try:
            self._count = write_mp4(path, self._frames(), fps)
        except _AbortedError:
            pass
        except BaseException as exc:  # handed to the caller in close()
            self._error = exc

    def _put(self, item: object) -> None:
        while self._thread.is_alive():
            try:
                self._queue.put(item, timeout=0.5)
                return
            except queue.Full:
                continue
        self._raise()

    def _raise(self) -> None:
        if self._error is not None:
            raise RuntimeError(f"writing the episode video failed: {self._error}") from self._error

    def add(self, frame: NDArray[np.uint8]) -> None:
        self._put(frame)

    def close(self) -> int:
        self._put(_DONE)
        self._thread.join()
        self._raise()
        return self._count

    def abort(self) -> None:
        """Discard the video (idempotent; never raises)."""
        if self._thread.is_alive():
            self._put(_ABORT)
            self._thread.join()


@dataclass(frozen=True)
class RecorderConfig:
    """Settings of :class:`EpisodeRecorder`."""

    every_k_steps: int = 1
    """Record every k-th call of :meth:`EpisodeRecorder.record`."""
    still_every_n: int | None = 50
    """Also save a PNG of every n-th recorded frame (None: first and last only)."""
    video: bool = True
    """Write ``<episode_id>.mp4``."""
    stills: bool = True
    """Write PNG stills to ``<episode_id>_frames/``."""
    final_map: bool = True
    """Write ``<episode_id>_map.png`` when the recorder closes."""
    fps: float = 10.0
    """Frames per second of the video."""
    map_crop_m: float | None = 12.0
    """Edge of the map square around the agent, metres (None: the whole local window)."""
    height_px: int = 480
    """Height of every frame."""

    def __post_init__(self) -> None:
        if self.every_k_steps < 1:
            raise ValueError(f"every_k_steps must be >= 1, got {self.every_k_steps}")
        if self.still_every_n is not None and self.still_every_n < 1:
            raise ValueError(f"still_every_n must be >= 1 or None, got {self.still_every_n}")


@dataclass(frozen=True)
class RecordedEpisode:
    """What :meth:`EpisodeRecorder.close` wrote.

    Attributes:
        video: the MP4, if one was written.
        frames: frames recorded.
        stills: the PNG stills, in step order.
        final_map: the final map PNG, if written.
    """

    video: Path | None
    frames: int
    stills: tuple[Path, ...]
    final_map: Path | None


_SAFE_ID = re.compile(r"^[A-Za-z0-9._-]+$")


class EpisodeRecorder:
    """Collects :func:`agent_frame` images over one episode and writes them out.

    Writes ``<out>/<episode_id>.mp4`` (frames are streamed to the encoder as they arrive, so
    an episode never sits in memory), PNG stills ``<out>/<episode_id>_frames/step_NNNNN.png``
    (the first recorded frame, every n-th, the last) and ``<out>/<episode_id>_map.png`` (the
    explored map at the end). All writes are atomic; :meth:`abort` leaves no video behind.

    Usage::

        rec = EpisodeRecorder(out_dir, episode.episode_id)
        while not done:
            action = agent.act(obs)
            rec.add(obs["rgb"], agent, episode.object_category, info)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        rec.close(info)

    Args:
        out_dir: folder of every episode's files.
        episode_id: names the files; letters, digits, ``.``, ``_`` and ``-`` only.
        config: what to write and how large.
    """

    def __init__(
        self, out_dir: Path | str, episode_id: str, config: RecorderConfig | None = None
    ) -> None:
        if not _SAFE_ID.match(episode_id):
            raise ValueError(f"episode_id {episode_id!r} must match {_SAFE_ID.pattern}")
        self.out_dir = Path(out_dir)
        self.episode_id = episode_id
        self.config = config if config is not None else RecorderConfig()
        self._calls = 0
        self._recorded = 0
        self._stream: _Mp4Stream | None = None
        self._stills: list[Path] = []
        self._last: tuple[int, NDArray[np.uint8]] | None = None
        self._last_seen: tuple[AgentLike, str, Mapping[str, object] | None] | None = None
        self._closed = False
        self._finalizer: weakref.finalize | None = None

    @property
    def video_path(self) -> Path:
        return self.out_dir / f"{self.episode_id}.mp4"

    def still_path(self, step: int) -> Path:
        return self.out_dir / f"{self.episode_id}_frames" / f"step_{step:05d}.png"

    @property
    def final_map_path(self) -> Path:
        return self.out_dir / f"{self.episode_id}_map.png"

    def add(
        self,
        rgb: NDArray[np.uint8],
        agent: AgentLike,
        goal_category_name: str,
        info: Mapping[str, object] | None = None,
    ) -> NDArray[np.uint8] | None:
        """Draw and keep this step's frame (every k-th call); returns it, or None if skipped."""
        if self._closed:
            raise RuntimeError(f"recorder of episode {self.episode_id} is closed")
        self._calls += 1
        self._last_seen = (agent, goal_category_name, info)
        if (self._calls - 1) % self.config.every_k_steps:
            return None
        cfg = self.config
        frame = agent_frame(rgb, agent, goal_category_name, info, cfg.map_crop_m, cfg.height_px)
        step = agent.snapshot.step
        if cfg.video:
            if self._stream is None:
                self._stream = _Mp4Stream(self.video_path, cfg.fps)
                # A recorder dropped or a process ending mid-episode discards its video.
                self._finalizer = weakref.finalize(self, self._stream.abort)
            self._stream.add(frame)
        every = cfg.still_every_n
        first_or_nth = self._recorded == 0 or (every is not None and self._recorded % every == 0)
        if cfg.stills and first_or_nth:
            self._save_still(step, frame)
        self._recorded += 1
        self._last = (step, frame)
        return frame

    def _save_still(self, step: int, frame: NDArray[np.uint8]) -> None:
        path = self.still_path(step)
        save_png(path, frame)
        if path not in self._stills:
            self._stills.append(path)

    def close(self, info: Mapping[str, object] | None = None) -> RecordedEpisode:
        """Finish the video, save the last still and the final map of the last agent added.

        Args:
            info: the episode's final step info for the final map's title (default: the
                last ``info`` passed to :meth:`add`).
        """
        if self._closed:
            raise RuntimeError(f"recorder of episode {self.episode_id} is already closed")
        self._closed = True
        video, frames = None, self._recorded
        if self._stream is not None:
            stream, self._stream = self._stream, None
            self._detach()
            frames = stream.close()
            video = self.video_path
        if self.config.stills and self._last is not None:
            self._save_still(*self._last)
        final = None
        if self.config.final_map and self._last_seen is not None:
            agent, goal, last_info = self._last_seen
            final = final_map_png(self.final_map_path, agent, goal, info or last_info)
        return RecordedEpisode(video, frames, tuple(self._stills), final)

    def abort(self) -> None:
        """Drop the episode: no video is written (stills already saved stay)."""
        self._closed = True
        if self._stream is not None:
            stream, self._stream = self._stream, None
            self._detach()
            stream.abort()

    def _detach(self) -> None:
        if self._finalizer is not None:
            self._finalizer.detach()
            self._finalizer = None
