"""Verification before STOP: a second look at a goal component before ending the episode.

With a learned segmenter, the map's goal category may hold a false detection; stopping at
it ends the episode as a failure. When the agent would STOP on a goal component, it first
looks at the component again: it turns to face the component's centroid and re-segments
``views`` frames, each from another heading (one turn apart). The confirmation rule
(:func:`confirms`), on the views' pooled pixels:

* the pixels counted are those with a depth return whose back-projected point (depth + pose,
  as :func:`fsenav.mapping.projection.frame_points` projects them for the map) lies within the
  vision range, above the floor (``min_height_m``) and on a cell of the component dilated by
  ``dilate_cells``;
* of those, the ones scored as the goal category at or above ``score_threshold`` are the goal
  pixels (a setting of its own, at the mapper's 0.8 by default: on the homes tune split no
  stricter score separated true goals from false detections better);
* confirmed iff goal pixels ``>= min_goal_pixels`` and goal pixels / counted pixels
  ``>= min_goal_share``.

A rejected component is marked on the agent's per-episode rejected mask and never chosen as
the object goal again; a phase that would take more than ``max_steps`` actions ends as a
rejection. An agent fed per-cell evidence instead of frames (the map-level training env,
:meth:`fsenav.agent.NavAgent.observe_projection`) has no pixels to look at and STOPs unverified.

Each view also counts the component's pixels at every score of :data:`SCORE_LADDER`, so that
a recording run (both thresholds 0) lets ``fsenav tune verify`` choose the score threshold
as well as the two others without running the episodes again.

The module sits below :mod:`fsenav.agent` (which runs the phase) and imports only the core and
the mapper's projection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from fsenav.core.errors import FsenavError
from fsenav.core.geometry import CameraIntrinsics, Pose2D
from fsenav.core.grid import GridSpec
from fsenav.mapping.projection import frame_points


class VerifyConfigError(FsenavError, ValueError):
    """A verification setting out of its range (the message names it)."""


@dataclass(frozen=True)
class VerifyConfig:
    """Settings of the verification phase before STOP (on by default, with the thresholds
    below chosen on the tune split; ``--no-verify`` gives the paper's pipeline, which STOPs at
    the first goal component reached)."""

    enabled: bool = True
    """Verify a goal component before STOP; off, the agent STOPs as soon as the planner says
    the object is reached."""
    max_distance_m: float = 1.5
    """The views are taken within this straight-line distance of the component's nearest
    cell; farther, the agent first walks towards it. The phase starts where the planner
    would STOP (about 0.75 m from the object), so this rarely applies."""
    views: int = 2
    """Frames re-segmented, each from another heading (one turn apart), while the component's
    centroid is within ``view_max_bearing_deg`` of the heading."""
    view_max_bearing_deg: float = 35.0
    """A frame is a view when the centroid's bearing is within this of the heading (the
    camera's half field of view is ~40 degrees); otherwise the agent turns towards it."""
    dilate_cells: int = 2
    """The component is grown by this many cells (a square) before pixels are counted on it,
    so that points at its border still count."""
    min_height_m: float = 0.1
    """Points lower than this above the floor are floor, not object, and are not counted."""
    score_threshold: float = 0.8
    """A counted pixel is a goal pixel when the segmenter scores it as the goal category at
    or above this (the mapper's default :attr:`fsenav.mapping.semantic_map.MapperConfig.
    category_score_threshold` is 0.8)."""
    min_goal_pixels: int = 800
    """Goal-scored pixels (pooled over the views) needed to confirm, stated at a 160x120
    processing resolution (the default: 640x480 frames, every 4th pixel) and scaled by the pixel
    count of other sizes (:func:`confirms`). Chosen on the homes tune split (20 houses x 6
    episodes) by ``fsenav tune verify`` (RESULTS.md, "Verification before STOP"): 113 STOPs of
    frontier with the homes segmenter recorded with both thresholds 0, of which 86 at true goals
    and 27 at false detections; 800 pixels with a 0.03 share at score 0.8 keeps 85 of the true
    goals and confirms 4 false detections (the earlier 600 and 0.08, chosen on the zoned tune
    split, keep 85 and confirm 6 there; on the zoned recording both pairs keep 60 of 62 and
    confirm 1 of 19)."""
    min_goal_share: float = 0.03
    """Share of goal-scored pixels among the counted ones needed to confirm (same choice; at
    800 pixels every share from 0 to 0.12 sorts the homes recording alike, and 0.03 is the
    lower middle of that band; a small object before a wall has a low share, as the wall's
    points fall on the dilated component too)."""
    max_steps: int = 12
    """Actions the phase may take (turns and its STOP included); a phase that would need
    more rejects the component."""

    def __post_init__(self) -> None:
        checks = [
            (self.max_distance_m > 0, "max_distance_m must be > 0"),
            (self.views >= 1, "views must be >= 1"),
            (0 < self.view_max_bearing_deg <= 180, "view_max_bearing_deg not in (0, 180]"),
            (self.dilate_cells >= 0, "dilate_cells must be >= 0"),
            (self.min_goal_pixels >= 0, "min_goal_pixels must be >= 0"),
            (0.0 <= self.min_goal_share <= 1.0, "min_goal_share not in [0, 1]"),
            (0.0 < self.score_threshold <= 1.0, "score_threshold not in (0, 1]"),
            (self.max_steps >= 1, "max_steps must be >= 1"),
        ]
        for ok, message in checks:
            if not ok:
                raise VerifyConfigError(f"VerifyConfig: {message}")


SCORE_LADDER: tuple[float, ...] = (0.8, 0.9, 0.95, 0.98, 0.99)
"""Scores at which every view also counts the component's goal pixels
(:attr:`ViewEvidence.goal_pixels_by_score`): the candidates of ``fsenav tune verify``'s score
threshold, from the mapper's default up."""


@dataclass(frozen=True)
class ViewEvidence:
    """What one frame shows of a component.

    Attributes:
        component_pixels: pixels whose back-projected point falls on the dilated component.
        goal_pixels: those scored as the goal category at or above the score threshold.
        goal_pixels_by_score: those scored at or above each score of :data:`SCORE_LADDER`.
    """

    component_pixels: int
    goal_pixels: int
    goal_pixels_by_score: tuple[int, ...] = (0,) * len(SCORE_LADDER)

    def __add__(self, other: ViewEvidence) -> ViewEvidence:
        return ViewEvidence(
            self.component_pixels + other.component_pixels,
            self.goal_pixels + other.goal_pixels,
            tuple(
                a + b
                for a, b in zip(self.goal_pixels_by_score, other.goal_pixels_by_score, strict=True)
            ),
        )


@dataclass(frozen=True)
class Verdict:
    """The end of one verification phase.

    Attributes:
        confirmed: the rule confirmed the component (the agent called STOP).
        evidence: the views' pooled evidence (zero when the phase ended before any view).
        views: frames counted.
        steps: actions the phase took (its STOP included).
    """

    confirmed: bool
    evidence: ViewEvidence
    views: int
    steps: int


def dilate_mask(mask: NDArray[np.bool_], cells: int) -> NDArray[np.bool_]:
    """``mask`` grown by a (2 * cells + 1)-cell square (no wrap-around at the borders).

    A square, not the planner's disk (:func:`fsenav.planning.local_planner.dilate_mask`): a
    point beside the component's corner cell still falls on it."""
    if cells <= 0:
        return mask.copy()
    kernel = np.ones((2 * cells + 1, 2 * cells + 1), np.uint8)
    return cv2.dilate(np.ascontiguousarray(mask).view(np.uint8), kernel).astype(bool)


def view_evidence(
    depth_m: NDArray[np.floating],
    goal_scores: NDArray[np.floating],
    pose: Pose2D,
    intrinsics: CameraIntrinsics,
    grid: GridSpec,
    component: NDArray[np.bool_],
    score_threshold: float,
    camera_height_m: float,
    max_depth_m: float,
    vision_range_m: float,
    min_height_m: float,
) -> ViewEvidence:
    """Count one frame's pixels on a component and the goal-scored ones among them.

    Args:
        depth_m: (H, W) depth in metres (0 or ``>= max_depth_m``: no return).
        goal_scores: (H, W) the segmenter's scores of the goal category.
        pose: the agent's map-frame pose at the frame.
        intrinsics: the camera of the frame (W x H).
        grid: the grid ``component`` lies on (the mapper's global grid).
        component: (G, G) bool, the (already dilated) component cells on ``grid``.
        score_threshold: a pixel is goal-scored when its score is at least this.
        camera_height_m: camera height above the floor.
        max_depth_m: readings at or above this are no return.
        vision_range_m: points farther (ground plane) are not counted, as the mapper drops them.
        min_height_m: points lower than this above the floor are not counted.
    """
    points = frame_points(depth_m, pose, intrinsics, camera_height_m, max_depth_m)
    xy = np.stack([points.x_m, points.y_m], axis=1)
    ij = grid.xy_array_to_ij(xy)
    n = grid.size_cells
    inside = (ij >= 0).all(axis=1) & (ij < n).all(axis=1)
    inside &= (points.range_m <= vision_range_m) & (points.height_m >= min_height_m)
    on = np.zeros(len(ij), bool)
    on[inside] = component[ij[inside, 0], ij[inside, 1]]
    scores = np.asarray(goal_scores).reshape(-1)[points.pixel[on]]
    return ViewEvidence(
        int(on.sum()),
        int((scores >= score_threshold).sum()),
        tuple(int((scores >= s).sum()) for s in SCORE_LADDER),
    )


REFERENCE_FRAME_PIXELS = 160 * 120
"""The processing resolution :attr:`VerifyConfig.min_goal_pixels` is stated at (640x480 frames
processed at every 4th pixel)."""


def confirms(
    evidence: ViewEvidence, config: VerifyConfig, frame_pixels: int = REFERENCE_FRAME_PIXELS
) -> bool:
    """The confirmation rule on the views' pooled evidence (see the module docstring).

    ``frame_pixels`` is the pixel count of the processed frames: the pixel threshold, stated
    at 160x120, scales with it (a 40x30 frame needs a sixteenth), so that the same object at
    the same distance passes at every camera size.
    """
    if evidence.component_pixels == 0:
        return False
    share = evidence.goal_pixels / evidence.component_pixels
    min_pixels = math.ceil(config.min_goal_pixels * frame_pixels / REFERENCE_FRAME_PIXELS)
    return evidence.goal_pixels >= min_pixels and share >= config.min_goal_share


def bearing_error_rad(pose: Pose2D, x_m: float, y_m: float) -> float:
    """Angle from the agent's heading to the point ``(x_m, y_m)``, in ``(-pi, pi]`` (positive:
    to the left, where TURN_LEFT turns)."""
    error = math.atan2(y_m - pose.y_m, x_m - pose.x_m) - pose.yaw_rad
    return math.atan2(math.sin(error), math.cos(error))


@dataclass(eq=False)
class VerifyPhase:
    """The verification of one goal component in progress (in the agent's episode state).

    Attributes:
        cells_global_ij: (n, 2) global cells of the component being verified.
        component: (G, G) bool, those cells dilated by ``dilate_cells`` (what pixels are
            counted on, and what is marked rejected).
        centroid_xy: map-frame metres of the component's centroid (what the agent faces).
        steps: actions the phase returned so far.
        views: frames counted so far.
        evidence: their pooled evidence.
    """

    cells_global_ij: NDArray[np.int64]
    component: NDArray[np.bool_]
    centroid_xy: tuple[float, float]
    steps: int = 0
    views: int = 0
    evidence: ViewEvidence = ViewEvidence(0, 0)

    def verdict(self, confirmed: bool) -> Verdict:
        """This phase's result so far, ended as ``confirmed``."""
        return Verdict(confirmed, self.evidence, self.views, self.steps)

    @classmethod
    def start(
        cls, cells_global_ij: NDArray[np.int64], grid: GridSpec, dilate_cells: int
    ) -> VerifyPhase:
        """The phase for the component ``cells_global_ij`` of ``grid``: nothing seen yet."""
        cells = np.asarray(cells_global_ij, np.int64).reshape(-1, 2)
        mask = np.zeros((grid.size_cells, grid.size_cells), bool)
        mask[cells[:, 0], cells[:, 1]] = True
        i, j = cells.mean(axis=0)
        return cls(cells, dilate_mask(mask, dilate_cells), grid.ij_to_xy(float(i), float(j)))
