"""The agent's semantic map: a global map and the local window the policy sees (paper III.C).

Channel layout of :attr:`SemanticMapper.global_map` (``C = config.num_categories``; the
first ``K = C + 2`` channels are the paper's semantic map, the last two feed the policy):

===========================  =====================  ==========================================
channel                      constant (C = 16)      content
===========================  =====================  ==========================================
0                            ``OBSTACLE_CHANNEL``   points in the obstacle height band
1                            ``EXPLORED_CHANNEL``   any point in range, plus the view wedge
2 .. C + 1                   ``map_channel(id)``    category ``id`` (1-based), ``>= N`` points
C + 2                        ``CURRENT_LOCATION``   the agent's cells now (cleared each update)
C + 3                        ``VISITED_CHANNEL``    every cell the agent's path has crossed
===========================  =====================  ==========================================

Values are 0 or 1 in float32 (so the policy reads the map as is), fused over time by ``max``:
once seen, a cell keeps its evidence. The map starts at zero; the episode start (map-frame
origin) is the centre of the global map's cell ``(G // 2, G // 2)``.

The local window is an ``L x L`` crop of the global map at an integer cell offset; re-centring
moves the offset only, never the information (see :class:`MapperConfig.recenter_policy`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final, Literal

import numpy as np
from numpy.typing import NDArray

from fsenav.core.categories import (
    EXPLORED_CHANNEL,
    FIRST_CATEGORY_CHANNEL,
    NUM_CATEGORIES,
    OBSTACLE_CHANNEL,
)
from fsenav.core.errors import FsenavError
from fsenav.core.geometry import CameraIntrinsics, Pose2D
from fsenav.core.grid import GridSpec
from fsenav.core.habitat import CAMERA_HEIGHT_M, MAX_DEPTH_M
from fsenav.mapping.projection import (
    FramePoints,
    FrameProjection,
    MapInputError,
    ProjectionConfig,
    project_frame,
)

DEFAULT_CELL_M: Final[float] = 0.05
"""Map resolution of the paper and its reference code (5 cm)."""

DEFAULT_VISION_RANGE_M: Final[float] = 5.0
"""Farthest ground-plane distance a frame is mapped to (Habitat's depth range)."""

CURRENT_LOCATION_CHANNEL: Final[int] = FIRST_CATEGORY_CHANNEL + NUM_CATEGORIES
"""Current-location channel for the default ``num_categories`` (18 for 16 categories)."""

VISITED_CHANNEL: Final[int] = CURRENT_LOCATION_CHANNEL + 1
"""Visited-trajectory channel for the default ``num_categories`` (19 for 16 categories)."""

RecenterPolicy = Literal["margin", "always", "manual"]


class MapperConfigError(FsenavError, ValueError):
    """An inconsistent :class:`MapperConfig`."""


@dataclass(frozen=True)
class MapperConfig:
    """Settings of :class:`SemanticMapper` (defaults: the paper's reference implementation)."""

    cell_m: float = DEFAULT_CELL_M
    """Edge of one map cell, metres."""
    global_size_m: float = 48.0
    """Edge of the global map, metres (960 cells at 5 cm)."""
    local_size_m: float = 24.0
    """Edge of the local window the policy and frontiers see, metres (480 cells at 5 cm)."""
    vision_range_m: float = DEFAULT_VISION_RANGE_M
    """Points farther than this ground-plane distance from the camera are not mapped."""
    max_depth_m: float = MAX_DEPTH_M
    """Depth readings at or above this (and 0) mean "no return" (Habitat clips at 5 m)."""
    camera_height_m: float = CAMERA_HEIGHT_M
    """Camera height above the floor (Habitat ObjectNav agent)."""
    obstacle_min_height_m: float = 0.25
    """Lowest point height above the floor that counts as an obstacle."""
    obstacle_headroom_m: float = 0.5
    """The obstacle band ends this far above the camera (camera height + 0.5 m = 1.38 m)."""
    obstacle_min_points: int = 1
    """Points in the band a cell needs, in one frame, to become an obstacle."""
    explored_min_points: int = 1
    """Points of any height a cell needs, in one frame, to become explored."""
    category_min_points: int = 5
    """Points of one category a cell needs, in one frame, to get that category."""
    category_score_threshold: float = 0.8
    """A pixel counts for category ``c`` when its score for ``c`` is at least this. The
    learned segmenter's false positives mostly score 0.5-0.6, its true objects 0.85-0.97
    (tune split); ground truth scores 1."""
    category_min_frames: int = 3
    """Frames in which a cell must get a category (``category_min_points`` points each) before
    the map shows it. The reference code uses 1 (and a 0.5 score threshold); on the tune split
    the learned segmenter then sends the frontier agent to a wrong STOP in 16 of 20 episodes
    (SR 0.20), with 0.8 and 3 frames in 1 (SR 0.80)."""
    num_categories: int = NUM_CATEGORIES
    """Category channels ``C``; ``category_scores`` must have ``C`` channels."""
    fill_view_wedge: bool = True
    """Also mark the floor each image column sees up to its farthest floor return as explored."""
    agent_mark_radius_cells: int = 1
    """Half-size of the square marked in the location channels (1: 3 x 3 cells)."""
    recenter_policy: RecenterPolicy = "margin"
    """When the local window re-centres on the agent: ``margin`` (when the agent comes within
    ``recenter_margin_m`` of its edge), ``always`` (every update), ``manual`` (only on
    :meth:`SemanticMapper.recenter_local_window`)."""
    recenter_margin_m: float = 6.0
    """Distance from the local window's edge that triggers re-centring under ``margin``."""

    def __post_init__(self) -> None:
        checks = [
            (self.cell_m > 0, "cell_m must be > 0"),
            (self.local_size_cells >= 1, "local_size_m must cover at least one cell"),
            (self.local_size_cells <= self.global_size_cells, "local_size_m > global_size_m"),
            (self.vision_range_m > 0, "vision_range_m must be > 0"),
            (self.max_depth_m > 0, "max_depth_m must be > 0"),
            (self.obstacle_min_height_m < self.obstacle_max_height_m, "empty obstacle band"),
            (min(self.obstacle_min_points, self.explored_min_points) >= 1, "min points < 1"),
            (self.category_min_points >= 1, "category_min_points must be >= 1"),
            (1 <= self.category_min_frames <= 255, "category_min_frames not in 1..255"),
            (0.0 < self.category_score_threshold <= 1.0, "category_score_threshold not in (0, 1]"),
            (self.num_categories >= 0, "num_categories must be >= 0"),
            (self.agent_mark_radius_cells >= 0, "agent_mark_radius_cells must be >= 0"),
            (self.recenter_policy in ("margin", "always", "manual"), "unknown recenter_policy"),
            (0 <= self.recenter_margin_m < 0.5 * self.local_size_m, "recenter_margin_m too big"),
        ]
        for ok, message in checks:
            if not ok:
                raise MapperConfigError(f"MapperConfig: {message}")

    @property
    def global_size_cells(self) -> int:
        """``G``: cells per side of the global map."""
        return round(self.global_size_m / self.cell_m)

    @property
    def local_size_cells(self) -> int:
        """``L``: cells per side of the local window."""
        return round(self.local_size_m / self.cell_m)

    @property
    def recenter_margin_cells(self) -> int:
        return round(self.recenter_margin_m / self.cell_m)

    @property
    def obstacle_max_height_m(self) -> float:
        """Top of the obstacle band above the floor."""
        return self.camera_height_m + self.obstacle_headroom_m

    @property
    def num_semantic_channels(self) -> int:
        """``K = C + 2``: obstacle, explored and the categories (the paper's map)."""
        return FIRST_CATEGORY_CHANNEL + self.num_categories

    @property
    def current_location_channel(self) -> int:
        return self.num_semantic_channels

    @property
    def visited_channel(self) -> int:
        return self.num_semantic_channels + 1

    @property
    def num_channels(self) -> int:
        """``K + 2``: all channels of the map."""
        return self.num_semantic_channels + 2

    @property
    def projection(self) -> ProjectionConfig:
        """The per-frame settings handed to :func:`~fsenav.mapping.projection.project_frame`."""
        return ProjectionConfig(
            vision_range_m=self.vision_range_m,
            max_depth_m=self.max_depth_m,
            camera_height_m=self.camera_height_m,
            obstacle_min_height_m=self.obstacle_min_height_m,
            obstacle_max_height_m=self.obstacle_max_height_m,
            obstacle_min_points=self.obstacle_min_points,
            explored_min_points=self.explored_min_points,
            category_min_points=self.category_min_points,
            category_score_threshold=self.category_score_threshold,
            fill_view_wedge=self.fill_view_wedge,
        )


class SemanticMapper:
    """Builds the (K + 2, G, G) semantic map from depth, category scores and poses.

    Usage: ``reset()`` at the start of each episode, then ``update(...)`` once per step;
    read :attr:`local_map` (a read-only view of the global map) for the policy and frontiers.

    Args:
        config: the mapper's settings; ``None`` takes the defaults.
    """

    def __init__(self, config: MapperConfig | None = None) -> None:
        self._config = config if config is not None else MapperConfig()
        self._projection = self._config.projection
        g = self._config.global_size_cells
        half = (g // 2 + 0.5) * self._config.cell_m
        self._global_grid = GridSpec(g, self._config.cell_m, -half, -half)
        self._map = np.zeros((self._config.num_channels, g, g), dtype=np.float32)
        # Frames each cell got each category in; only kept when more than one is needed.
        self._evidence = (
            np.zeros((self._config.num_categories, g, g), dtype=np.uint8)
            if self._config.category_min_frames > 1
            else None
        )
        self._offset_ij = (0, 0)
        self._pose = Pose2D(0.0, 0.0, 0.0)
        self._last_pose: Pose2D | None = None
        self._location_box: tuple[slice, slice] | None = None
        self.reset()

    # ------------------------------------------------------------------ state

    @property
    def config(self) -> MapperConfig:
        return self._config

    @property
    def global_map(self) -> NDArray[np.float32]:
        """(K + 2, G, G) read-only view of the whole map (channel layout: module docstring)."""
        view = self._map.view()
        view.flags.writeable = False
        return view

    @property
    def local_map(self) -> NDArray[np.float32]:
        """(K + 2, L, L) read-only view of the local window; copy it before changing it."""
        rows, cols = self._local_slices()
        view = self._map[:, rows, cols]
        view.flags.writeable = False
        return view

    @property
    def global_grid(self) -> GridSpec:
        """Map-frame metres <-> global-map cells."""
        return self._global_grid

    @property
    def local_grid(self) -> GridSpec:
        """Map-frame metres <-> local-window cells (changes when the window re-centres)."""
        oi, oj = self._offset_ij
        g = self._global_grid
        return GridSpec(
            self._config.local_size_cells,
            g.cell_m,
            g.origin_x_m + oj * g.cell_m,
            g.origin_y_m + oi * g.cell_m,
        )

    @property
    def local_offset_ij(self) -> tuple[int, int]:
        """Global cell of the local window's cell ``(0, 0)``."""
        return self._offset_ij

    @property
    def agent_pose(self) -> Pose2D:
        """The pose of the last update (the map-frame origin after :meth:`reset`)."""
        return self._pose

    def agent_global_ij(self) -> tuple[float, float]:
        """Continuous global-map cell coordinates of the agent (cell centres at ``k + 0.5``)."""
        return self._global_grid.xy_to_ij_float(self._pose.x_m, self._pose.y_m)

    def agent_local_ij(self) -> tuple[float, float]:
        """Continuous local-window cell coordinates of the agent (``floor`` gives its cell)."""
        gi, gj = self.agent_global_ij()
        return gi - self._offset_ij[0], gj - self._offset_ij[1]

    def local_to_global_ij(self, i: int, j: int) -> tuple[int, int]:
        """Global cell of local-window cell ``(i, j)`` under the current offset."""
        return i + self._offset_ij[0], j + self._offset_ij[1]

    def global_to_local_ij(self, i: int, j: int) -> tuple[int, int]:
        """Local-window cell of global cell ``(i, j)`` (may fall outside the window)."""
        return i - self._offset_ij[0], j - self._offset_ij[1]

    # ------------------------------------------------------------------ updates

    def reset(self) -> None:
        """Start an episode: all zeros, agent at the map-frame origin, window centred on it."""
        self._map.fill(0.0)
        if self._evidence is not None:
            self._evidence.fill(0)
        self._pose = Pose2D(0.0, 0.0, 0.0)
        self._last_pose = None
        self._location_box = None
        self.recenter_local_window()

    def update(
        self,
        depth_m: NDArray[np.floating],
        category_scores: NDArray[np.floating],
        pose: Pose2D,
        intrinsics: CameraIntrinsics,
        projection: ProjectionConfig | None = None,
        points: FramePoints | None = None,
    ) -> None:
        """Fuse one frame into the map (max over time) and move the agent to ``pose``.

        Args:
            depth_m: (H, W) or (H, W, 1) float depth in metres; ``0`` or ``>= max_depth_m``
                mean "no return". Habitat's normalised depth must be turned into metres first:
                ``min + d * (max - min)``.
            category_scores: (C, H, W) float per-pixel scores or one-hot in ``[0, 1]``,
                ``C = config.num_categories`` in :data:`~fsenav.core.categories.CATEGORIES`
                order; a pixel counts for ``c`` when its score is ``>= category_score_threshold``.
            pose: agent pose in the map frame (e.g. ``pose_from_gps_compass``).
            intrinsics: the depth camera, W x H.
            projection: this frame's projection settings when they are not the config's (an
                agent on stairs: its camera higher above the storey's floor); None: the
                config's.
            points: the frame's points when the caller made them already (see
                :func:`~fsenav.mapping.projection.project_frame`); None: made here.

        Raises:
            MapInputError: wrong type, shape or dtype, NaN or negative depth, scores outside
                ``[0, 1]``, sizes that disagree; the map is left unchanged.
        """
        frame = project_frame(
            depth_m,
            category_scores,
            pose,
            intrinsics,
            self._global_grid,
            self._projection if projection is None else projection,
            num_categories=self._config.num_categories,
            points=points,
        )
        self.fuse_projection(frame, pose)

    def fuse_projection(self, frame: FrameProjection, pose: Pose2D) -> None:
        """Fuse per-cell evidence made elsewhere (max over time, the category evidence rule)
        and move the agent to ``pose``: the second half of :meth:`update`.

        The map-level training env computes ``frame`` from a house's top-down layers instead of
        projecting a rendered frame; the fusion rules are the same.

        Args:
            frame: evidence on cells of :attr:`global_grid` (its ``box`` inside the map).
            pose: agent pose in the map frame.
        """
        self._fuse(frame)
        self._move_agent(pose)
        policy = self._config.recenter_policy
        if policy == "always" or (policy == "margin" and self._near_window_edge()):
            self.recenter_local_window()

    def recenter_local_window(self) -> None:
        """Move the local window so that the agent's cell is at its centre ``(L // 2, L // 2)``.

        The offset is clamped to keep the window inside the global map; the map is untouched.
        """
        g, n = self._config.global_size_cells, self._config.local_size_cells
        gi, gj = (math.floor(v) for v in self.agent_global_ij())
        self._offset_ij = (
            min(max(gi - n // 2, 0), g - n),
            min(max(gj - n // 2, 0), g - n),
        )

    # ------------------------------------------------------------------ internals

    def _local_slices(self) -> tuple[slice, slice]:
        n = self._config.local_size_cells
        oi, oj = self._offset_ij
        return slice(oi, oi + n), slice(oj, oj + n)

    def _fuse(self, frame: FrameProjection) -> None:
        rows, cols = frame.box.slices
        region = self._map[:, rows, cols]
        np.maximum(region[OBSTACLE_CHANNEL], frame.obstacle, out=region[OBSTACLE_CHANNEL])
        np.maximum(region[EXPLORED_CHANNEL], frame.explored, out=region[EXPLORED_CHANNEL])
        for c in frame.present_categories:
            ch = FIRST_CATEGORY_CHANNEL + c
            seen = frame.categories[c]
            if self._evidence is not None:
                frames = self._evidence[c, rows, cols]
                frames += seen & (frames < 255)
                seen = frames >= self._config.category_min_frames
            np.maximum(region[ch], seen, out=region[ch])

    def _move_agent(self, pose: Pose2D) -> None:
        start = self._last_pose if self._last_pose is not None else pose
        self._pose = pose
        self._last_pose = pose
        cl = self._config.current_location_channel
        if self._location_box is not None:
            self._map[(cl, *self._location_box)] = 0.0
        self._location_box = self._mark_square(cl, pose)
        self._mark_path(start, pose)

    def _agent_square(self, pose: Pose2D) -> tuple[slice, slice] | None:
        """Slices of the agent's marking square, clipped to the map (None when off the map)."""
        r, g = self._config.agent_mark_radius_cells, self._config.global_size_cells
        ai, aj = self._global_grid.xy_to_ij(pose.x_m, pose.y_m)
        i0, i1 = max(ai - r, 0), min(ai + r + 1, g)
        j0, j1 = max(aj - r, 0), min(aj + r + 1, g)
        if i0 >= i1 or j0 >= j1:
            return None
        return slice(i0, i1), slice(j0, j1)

    def _mark_square(self, channel: int, pose: Pose2D) -> tuple[slice, slice] | None:
        box = self._agent_square(pose)
        if box is not None:
            self._map[(channel, *box)] = 1.0
        return box

    def _mark_path(self, start: Pose2D, end: Pose2D) -> None:
        """Mark the visited channel along the straight segment ``start -> end``."""
        length_m = math.hypot(end.x_m - start.x_m, end.y_m - start.y_m)
        steps = max(1, math.ceil(length_m / (0.5 * self._config.cell_m)))
        ch = self._config.visited_channel
        for t in np.linspace(0.0, 1.0, steps + 1):
            x = start.x_m + t * (end.x_m - start.x_m)
            y = start.y_m + t * (end.y_m - start.y_m)
            self._mark_square(ch, Pose2D(x, y, 0.0))

    def _near_window_edge(self) -> bool:
        margin, n = self._config.recenter_margin_cells, self._config.local_size_cells
        li, lj = self.agent_local_ij()
        return min(li, lj) < margin or max(li, lj) >= n - margin


__all__ = [
    "CURRENT_LOCATION_CHANNEL",
    "DEFAULT_CELL_M",
    "DEFAULT_VISION_RANGE_M",
    "EXPLORED_CHANNEL",
    "FIRST_CATEGORY_CHANNEL",
    "OBSTACLE_CHANNEL",
    "VISITED_CHANNEL",
    "MapInputError",
    "MapperConfig",
    "MapperConfigError",
    "RecenterPolicy",
    "SemanticMapper",
]
