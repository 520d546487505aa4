"""NavAgent: perception -> semantic map -> global goal every N steps -> local planner.

The agent speaks habitat.Agent's interface exactly (``reset()``, ``act(observations) ->
action id``) and reads only Habitat ObjectNav observations, so the same object runs in the
embedded simulator, in Habitat (through :mod:`fsenav.adapters`) or on a robot that produces
the same dictionary.

One step (paper III.C-III.D):

1. check the observation (a clear error naming a bad field, never a silently wrong map):
   every field's type, shape, dtype and range, and a pose on the map that the last action
   can have reached (see :meth:`NavAgent.observe` for the rule);
2. sample the frames at the processing resolution (every ``downsample``-th pixel);
3. segment them into per-category scores (:mod:`fsenav.perception`);
4. fuse depth + scores + pose (``gps``/``compass``) into the semantic map;
5. if the target category is on the map, its largest connected component is the goal (and
   STOP once it is reached); otherwise, every ``global_step_interval`` steps, or when the last
   goal was reached or became unreachable, the goal selector picks a long-term goal from the
   frontier candidates;
6. the Fast Marching local planner turns the goal into one discrete action.

What the agent knows about the current episode lives in one :class:`EpisodeState`, replaced
at each ``reset()``; the frontiers a selector sees come from
:func:`fsenav.frontier.global_step_frontiers`, which also drops the goals already reached or
found unreachable. A host that runs its own global steps (the global-policy training env)
plugs in its own goal selector and drives ``act()`` in its two halves, :meth:`NavAgent.observe`
and :meth:`NavAgent.decide`.

Storeys (only when the observations carry the optional ``elevation``, the agent's height above
its start; Habitat's ObjectNav has none, and then nothing below happens): the agent keeps one
:class:`StoreyMaps` per storey (semantic map, collision map, exclusions, stair surfaces), takes
the storey's up again when it comes back (:mod:`fsenav.mapping.floors` says when the storey
changes), takes no cell of the semantic map's categories for stairs (furniture rises in
steps too), never counts stairs as obstacles, heads for the top (bottom) of seen stairs to a
storey it never entered once it has spent ``new_storey_after_steps`` steps on its storey, and
when a storey has no frontier left heads for its stairs, or, with none seen yet, surveys the
explored places farthest from its path, turning round on each (stairs walled at the sides
are seen only from their foot). Gps and compass stay 2-D: every storey's map shares the
episode's frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from fsenav.core.actions import Action
from fsenav.core.categories import (
    EXPLORED_CHANNEL,
    FIRST_CATEGORY_CHANNEL,
    OBSTACLE_CHANNEL,
    category_id,
    goal_category_name,
    map_channel,
)
from fsenav.core.geometry import CameraIntrinsics, Pose2D, pose_from_gps_compass
from fsenav.core.grid import largest_component_cells, shift_cells
from fsenav.core.observations import (
    ELEVATION_KEY,
    CameraConfig,
    ObservationSpec,
    PoseCheckConfig,
    check_elevation_step,
    check_observations,
    check_pose_on_grid,
    check_pose_step,
)
from fsenav.frontier import (
    FrontierConfig,
    exclude_disk,
    exclusion_radius_cells,
    global_step_frontiers,
)
from fsenav.mapping import (
    DepthFilterConfig,
    FrameProjection,
    MapperConfig,
    SemanticMapper,
    remove_flying_pixels,
)
from fsenav.mapping.floors import (
    FloorConfig,
    refine_floor,
    seen_box,
    stairs_and_furniture,
    stairway_cells,
    storey_at,
    surface_heights,
)
from fsenav.mapping.projection import (
    CellBox,
    FramePoints,
    ProjectionConfig,
    frame_points,
    vision_box,
)
from fsenav.perception.segmenter import GroundTruthSegmenter, Segmenter
from fsenav.planning import (
    EmptyGoalError,
    GoalUnreachableError,
    LocalPlanner,
    PlannerConfig,
    PlanStep,
)
from fsenav.policy.base import GlobalStepContext, GoalSelector, LongTermGoal, NoGoalAvailableError
from fsenav.policy.classical import RandomSampleSelector
from fsenav.verification import (
    Verdict,
    VerifyConfig,
    VerifyPhase,
    bearing_error_rad,
    confirms,
    view_evidence,
)

ArrayT = TypeVar("ArrayT", bound=np.generic)
"""The element type of a grid :meth:`NavAgent._local` views."""


@dataclass(frozen=True)
class AgentConfig:
    """Settings of :class:`NavAgent` (defaults: Habitat's ObjectNav agent, the paper's FSE)."""

    camera: CameraConfig = field(default_factory=CameraConfig)
    """The camera of the incoming frames: their size, field of view, depth range and encoding
    (the simulator's :attr:`fsenav.sim.env.EnvConfig.camera`)."""
    downsample: int = 4
    """Frames are processed at every ``downsample``-th pixel (640x480 -> 160x120)."""
    global_step_interval: int = 25
    """Low-level steps between two decisions of the goal selector (paper: 25)."""
    target_min_cells: int = 2
    """Target cells needed on the map before the agent heads for the object."""
    reached_goal_exclusion_m: float = 1.0
    """A frontier or sampled goal that was reached or found unreachable is never chosen again
    within this radius. The camera cannot see the floor closer than ~1.4 m (its vertical field
    of view), so a reached frontier often stays a frontier; without this the agent would pick
    it forever."""
    seed: int = 0
    """Seed of the agent's random choices (per episode: ``seed + episode counter``)."""
    mapper: MapperConfig = field(default_factory=MapperConfig)
    """The semantic mapper."""
    frontier: FrontierConfig = field(default_factory=FrontierConfig)
    """Frontier extraction and cost-utility scoring."""
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    """The Fast Marching local planner."""
    verify: VerifyConfig = field(default_factory=VerifyConfig)
    """Verification of a goal component before STOP (:mod:`fsenav.verification`; on by
    default, off for the paper's pipeline)."""
    pose_check: PoseCheckConfig = field(default_factory=PoseCheckConfig)
    """How far one step may move the observed pose before the observation is refused."""
    depth_filter: DepthFilterConfig = field(default_factory=DepthFilterConfig)
    """Removal of isolated depth readings (a stereo camera's flying pixels) before mapping
    (:mod:`fsenav.mapping.depth_filter`; off by default)."""
    floors: FloorConfig = field(default_factory=FloorConfig)
    """Storeys and stairs (:mod:`fsenav.mapping.floors`), used only when the observations
    carry ``elevation``."""

    @property
    def processing_intrinsics(self) -> CameraIntrinsics:
        """The camera as the mapper sees it, after downsampling."""
        return self.camera.intrinsics.scaled(self.downsample)

    @property
    def observation_spec(self) -> ObservationSpec:
        """What :func:`~fsenav.core.observations.check_observations` verifies of each input."""
        return ObservationSpec(self.camera)


@dataclass(frozen=True, eq=False)
class AgentSnapshot:
    """What the agent last decided, for pictures and logs (read-only copies).

    Attributes:
        step: low-level steps taken in this episode.
        goal: the current long-term goal, if any.
        candidates_global_ij: (k, 2) global cells of the frontier candidates of the last global
            step (global, so that they stay put when the local window re-centres; -1 = none).
        candidates_mask: (k,) their validity.
        plan: the last local-planner decision.
        trajectory_xy: (T, 2) map-frame positions visited.
    """

    step: int
    goal: LongTermGoal | None
    candidates_global_ij: NDArray[np.int64]
    candidates_mask: NDArray[np.bool_]
    plan: PlanStep | None
    trajectory_xy: NDArray[np.float64]


@dataclass(eq=False)
class StoreyMaps:
    """What the agent knows of one storey: its map, collision map, exclusions and surfaces.

    Attributes:
        mapper: the storey's semantic map.
        planner: its local planner (the collision map is the storey's).
        excluded_global: (G, G) bool exploration goals never offered again on this storey.
        surface_m: (G, G) float32 surface heights above the storey's floor (NaN = unseen;
            :func:`fsenav.mapping.floors.surface_heights`).
        tall: (G, G) bool cells that held a vertical face (never stairs).
        stairs_excluded: (G, G) bool stair cells around reached or unreachable stairway
            goals (frontier goals do not exclude stairs: the stairs are often seen from
            the frontiers beside their foot, which the agent has reached).
        stairs: (G, G) int8 stairs (+1 up, -1 down; :func:`fsenav.mapping.floors.stairs_cells`),
            brought up to date for ``stairs_version`` (see :meth:`NavAgent._stairs_local`).
        stairs_version: the episode's ``map_version`` of ``stairs`` (-1 = none).
        stairs_floor_m: the storey's floor ``stairs`` was judged against (None = never).
        stairs_box: the cells whose surfaces changed since ``stairs_version`` (the vision
            boxes of the frames fused since, as one rectangle; None = none).
        seen: the box of every cell with a surface (None = none yet): no stairs outside.
        below: (G, G) bool stairwell cues: cells where a point was seen more than
            ``cue_depth_m`` below the floor from the floor.
        stairwell_goals: stairwell goals chosen on this storey.
    """

    mapper: SemanticMapper
    planner: LocalPlanner
    excluded_global: NDArray[np.bool_]
    surface_m: NDArray[np.float32]
    tall: NDArray[np.bool_]
    stairs_excluded: NDArray[np.bool_]
    stairs: NDArray[np.int8]
    stairs_version: int = -1
    stairs_floor_m: float | None = None
    stairs_box: CellBox | None = None
    seen: CellBox | None = None
    below: NDArray[np.bool_] | None = None
    stairwell_goals: int = 0


@dataclass(eq=False)
class EpisodeState:
    """Everything :class:`NavAgent` knows about the current episode (a fresh one per reset).

    Attributes:
        rng: the episode's random generator (selectors draw from it through the context).
        excluded_global: (G, G) bool global cells around reached or unreachable exploration
            goals, never offered again (:func:`fsenav.frontier.exclude_disk`).
        candidates_global_ij: (k, 2) global cells of the last global step's frontier
            candidates (-1 = none).
        candidates_mask: (k,) their validity.
        step: low-level decisions taken.
        goal: the current long-term goal, if any.
        goal_age: decisions since the goal was chosen.
        goal_requested: a host asked for a new goal at the next decision
            (:meth:`NavAgent.request_new_goal`).
        prev_pose: the pose of the last decision (with ``last_action``, what the planner's
            collision check compares the next pose with).
        last_action: the last action returned.
        plan: the last local-planner decision.
        trajectory_xy: map-frame ``(x, y)`` metres of every observed pose.
        pose_now: the pose of an observation not yet decided on (None after a decision).
        category_id: 1-based id of the target category.
        map_version: observations fused so far (what the cached context belongs to).
        context: the cached context of the selectors.
        context_version: the ``map_version`` of ``context`` (-1 = none).
        goal_category_seen: the target category was on the map at some decision of this
            episode (what makes the agent head for it; read by the evaluation's outcome
            taxonomy through :attr:`NavAgent.goal_category_seen`).
        rejected_global: (G, G) bool global cells of goal components that verification
            rejected, never part of an object goal again (the map keeps their category);
            None until the first rejection.
        verify_phase: the verification in progress, if any.
        verdicts: each finished verification's result, in order.
        frame_depth_m: (h, w) depth in metres of the last observed frame, kept only while
            verification is enabled (None after :meth:`NavAgent.observe_projection`).
        frame_scores: (C, h, w) its segmenter scores (same rule).
        elevation_m: the last accepted ``elevation`` observation (None: the observations
            carry none, and storeys are not followed).
        storey: the storey the agent stands on (0 = the start's; negative below it).
        storeys: each storey's maps, the current one included (empty until the first
            ``elevation``); the agent's ``mapper`` and ``planner`` are the current storey's.
        storey_floors_m: each known storey's floor elevation, metres.
        guesses: per storey but the start's, its first guessed floor and the floor of the
            storey it was reached from (:func:`fsenav.mapping.floors.refine_floor`).
        entered_way: +1 / -1 when the agent came to its storey from below / above, 0 on the
            start's until it leaves it.
        level_steps: consecutive level forward steps (what refines a storey's floor).
        storey_visits: times each storey was entered (the start's counts its start).
        storey_changes: ``(step, storey)`` for each change of storey, ``step`` being the
            decisions taken before the observation that showed it.
        look_turns: turns left of a look round (on a reached survey goal, on arrival on a
            new storey, on the stairs with no flight seen onward).
        look_spots: ``(storey, x, y)`` metres of each look round begun (none is begun
            within ``look_spot_m`` of an earlier one on the same storey).
        arrival_look: a storey was entered for the first time and the agent has not yet
            looked round on its floor.
        floor_xy: map-frame ``(x, y)`` metres of the last observation on a storey's floor
            (where the agent last stepped onto stairs from).
        object_goal_memo: ``(map_version, category id, object goal)`` of the last target
            check (the map and the rejections unchanged since, its answer holds).
    """

    rng: np.random.Generator
    excluded_global: NDArray[np.bool_]
    candidates_global_ij: NDArray[np.int64]
    candidates_mask: NDArray[np.bool_]
    step: int = 0
    goal: LongTermGoal | None = None
    goal_age: int = 0
    goal_requested: bool = False
    prev_pose: Pose2D | None = None
    last_action: int | None = None
    plan: PlanStep | None = None
    trajectory_xy: list[tuple[float, float]] = field(default_factory=list)
    pose_now: Pose2D | None = None
    category_id: int = 0
    map_version: int = 0
    context: GlobalStepContext | None = None
    context_version: int = -1
    goal_category_seen: bool = False
    rejected_global: NDArray[np.bool_] | None = None
    verify_phase: VerifyPhase | None = None
    verdicts: list[Verdict] = field(default_factory=list)
    frame_depth_m: NDArray[np.float32] | None = None
    frame_scores: NDArray[np.floating] | None = None
    elevation_m: float | None = None
    storey: int = 0
    storeys: dict[int, StoreyMaps] = field(default_factory=dict)
    storey_floors_m: dict[int, float] = field(default_factory=dict)
    guesses: dict[int, tuple[float, float]] = field(default_factory=dict)
    entered_way: int = 0
    level_steps: int = 0
    storey_visits: dict[int, int] = field(default_factory=lambda: {0: 1})
    storey_changes: list[tuple[int, int]] = field(default_factory=list)
    look_turns: int = 0
    look_spots: list[tuple[int, float, float]] = field(default_factory=list)
    arrival_look: bool = False
    floor_xy: tuple[float, float] | None = None
    object_goal_memo: tuple[int, int, LongTermGoal | None] | None = None

    @classmethod
    def fresh(cls, seed: int, global_size_cells: int, top_k: int) -> EpisodeState:
        """The state at an episode's start: nothing observed, nothing excluded, no goal."""
        return cls(
            rng=np.random.default_rng(seed),
            excluded_global=np.zeros((global_size_cells, global_size_cells), bool),
            candidates_global_ij=np.full((top_k, 2), -1, np.int64),
            candidates_mask=np.zeros(top_k, bool),
        )


class NavAgent:
    """The map-based ObjectNav agent (habitat.Agent interface).

    Args:
        selector: picks long-term goals (a baseline of :mod:`fsenav.policy`, a learned one,
            or a host's, as the global-policy training env does).
        segmenter: turns observations into per-category scores.
        config: the agent's settings.
    """

    def __init__(
        self, selector: GoalSelector, segmenter: Segmenter, config: AgentConfig | None = None
    ) -> None:
        self.config = config if config is not None else AgentConfig()
        self.selector = selector
        self.segmenter = segmenter
        self.mapper = SemanticMapper(self.config.mapper)
        self.planner = LocalPlanner(self.config.planner)
        self._intrinsics = self.config.processing_intrinsics
        self._fallback = RandomSampleSelector()
        self._exclusion_radius_cells = exclusion_radius_cells(
            self.config.reached_goal_exclusion_m, self.config.mapper.cell_m
        )
        self._episodes = 0
        self._base_maps = (self.mapper, self.planner)
        self.reset()

    # ------------------------------------------------------------------ habitat.Agent API

    def reset(self, seed: int | None = None) -> None:
        """Start a new episode: empty map, fresh collision map, a fresh :class:`EpisodeState`.

        Args:
            seed: seed of this episode's random choices; by default ``config.seed`` plus the
                number of earlier episodes (habitat.Agent calls ``reset()`` without one).
        """
        self.mapper, self.planner = self._base_maps  # the start storey's, if it had others
        self.mapper.reset()
        self.planner.reset(self.mapper.global_grid)
        self.selector.reset()
        episode_seed = self.config.seed + self._episodes if seed is None else seed
        self._episodes += 1
        self.state = EpisodeState.fresh(
            episode_seed, self.config.mapper.global_size_cells, self.config.frontier.top_k
        )

    def act(self, observations: Mapping[str, np.ndarray]) -> int:
        """One discrete action (Habitat id) for the current observation.

        Equivalent to :meth:`observe` followed by :meth:`decide`.
        """
        self.observe(observations)
        return self.decide()

    # ------------------------------------------------------------------ act() in two halves

    def observe(self, observations: Mapping[str, np.ndarray]) -> None:
        """Steps 1-4 of :meth:`act`: check, segment and fuse one observation into the map.

        A host that runs its own global steps (the global-policy training env) calls
        ``observe``, reads :meth:`global_step_context` / :meth:`needs_global_goal`, may call
        :meth:`request_new_goal`, and then :meth:`decide`; the goals themselves always come
        from the agent's selector.

        Raises:
            ObservationFieldError: a malformed field or an implausible pose (the message
                names the field and what was expected); the agent's state, map and collision
                map are as before the call, so the next valid observation acts as if this one
                had never come.
        """
        self._check(observations)
        small = self._downsample(observations)
        pose = pose_from_gps_compass(
            np.asarray(observations["gps"]).reshape(-1),
            float(np.asarray(observations["compass"]).reshape(-1)[0]),
        )
        scores = self.segmenter.segment(small)
        elevation_m = self._elevation(observations)
        if elevation_m is not None:
            self._follow_storey(elevation_m, pose)
        self._observe_motion(pose)
        depth_m = self._depth_metres(small["depth"])
        projection, points = None, None
        if elevation_m is not None:  # stairs mapped; other storeys' points left out
            projection = self._stairs_projection()
            camera_m = (projection or self.config.mapper.projection).camera_height_m
            depth_m, points = self._map_surface(depth_m, pose, camera_m)
        self.mapper.update(depth_m, scores, pose, self._intrinsics, projection, points)
        if self.config.verify.enabled:  # what a verification view re-reads
            self.state.frame_depth_m, self.state.frame_scores = depth_m, scores
        self._observed(pose, int(np.asarray(observations["objectgoal"]).reshape(-1)[0]))

    def _check(self, observations: Mapping[str, np.ndarray]) -> None:
        """Step 1: raise :class:`~fsenav.core.observations.ObservationFieldError` naming the
        field unless the observation is well formed and its pose plausible; nothing changes.

        The pose rule: it must lie on the global map, and after the first observation of an
        episode it must be reachable from the last acted-on pose by the action returned
        there (:class:`~fsenav.core.observations.PoseCheckConfig`: the action's step plus a
        tolerance). A jump is refused, not taken as a relocalisation: the map is drawn in the
        frame of the poses, and a frame fused at a wrong pose writes walls where there are
        none, for good, while a refused frame costs one observation. Observations stay refused
        until one agrees with the last acted-on pose again; a host whose robot really was
        relocalised starts a new map with :meth:`reset`.
        """
        spec = self.config.observation_spec
        if isinstance(self.segmenter, GroundTruthSegmenter):  # it reads the semantic sensor
            spec = ObservationSpec(spec.camera, needs_semantic=True)
        check_observations(observations, spec)
        pose = pose_from_gps_compass(
            np.asarray(observations["gps"], np.float64).reshape(-1),
            float(np.asarray(observations["compass"], np.float64).reshape(-1)[0]),
        )
        check_pose_on_grid(pose, self.mapper.global_grid)
        state = self.state
        if state.prev_pose is not None and state.last_action is not None:
            check_pose_step(state.prev_pose, pose, state.last_action, self.config.pose_check)
        elevation_m = self._elevation(observations)
        if elevation_m is not None and state.elevation_m is not None:
            check_elevation_step(
                state.elevation_m, elevation_m, self.config.floors.min_storey_height_m
            )

    def observe_projection(self, frame: FrameProjection, pose: Pose2D, task_id: int) -> None:
        """:meth:`observe` with the frame's per-cell evidence already made (no images).

        The map-level training env computes ``frame`` from the house's top-down layers; the
        mapper fuses it by its own rules and everything after (collision map, frontiers,
        planner) is unchanged.

        Args:
            frame: evidence on the mapper's global grid.
            pose: the agent's map-frame pose (``pose_from_gps_compass`` of the observation).
            task_id: the ``objectgoal`` task id.
        """
        self._observe_motion(pose)
        self.mapper.fuse_projection(frame, pose)
        self.state.frame_depth_m = self.state.frame_scores = None  # no pixels to verify on
        self._observed(pose, task_id)

    def _observe_motion(self, pose: Pose2D) -> None:
        state = self.state
        if state.prev_pose is not None and state.last_action is not None:
            self.planner.observe_step(state.prev_pose, pose, state.last_action)

    def _observed(self, pose: Pose2D, task: int) -> None:
        state = self.state
        state.trajectory_xy.append((pose.x_m, pose.y_m))
        state.pose_now = pose
        state.category_id = category_id(goal_category_name(task))
        state.map_version += 1

    def decide(self) -> int:
        """Steps 5-6 of :meth:`act` on the last observed map: the next discrete action.

        Raises:
            RuntimeError: :meth:`observe` was not called since the last decision.
        """
        pose = self._require_observed()
        state = self.state
        action = self._decide(state.category_id, pose)
        state.prev_pose, state.last_action = pose, int(action)
        state.pose_now = None
        state.step += 1
        state.goal_age += 1
        return int(action)

    def needs_global_goal(self) -> bool:
        """Whether the next :meth:`decide` would ask the goal selector for a goal.

        False while the target category is on the map (the agent then heads for it whatever
        the selector says, paper III.D); otherwise True when there is no goal, the goal was
        reached, ``global_step_interval`` decisions have passed since it was set, or a new
        one was requested.
        """
        self._require_observed()
        return self._object_goal(self.state.category_id) is None and self._needs_new_goal()

    def request_new_goal(self) -> bool:
        """Make the next :meth:`decide` ask the selector for a new goal, however young the
        current one (a host's own global step); idempotent until that decision.

        Returns:
            Whether the selector will be asked: False while the target category is on the
            map (the agent heads for it, paper III.D), and the request is then dropped.
        """
        self._require_observed()
        self.state.goal_requested = self._object_goal(self.state.category_id) is None
        return self.state.goal_requested

    def global_step_context(self) -> GlobalStepContext:
        """What a goal selector sees now: local map, frontiers, top-k candidates (cached per
        observation, so a host and :meth:`decide` share one frontier computation)."""
        pose = self._require_observed()
        state = self.state
        if state.context is not None and state.context_version == state.map_version:
            return state.context
        explored, obstacle = self._local_masks()
        agent_ij = self.mapper.agent_local_ij()
        frontiers = global_step_frontiers(
            explored,
            obstacle,
            agent_ij,
            self.mapper.local_offset_ij,
            state.excluded_global,
            self.config.frontier,
        )
        state.candidates_global_ij = frontiers.candidates_global_ij
        state.candidates_mask = frontiers.candidates.mask.copy()
        state.context = GlobalStepContext(
            local_map=self.mapper.local_map,
            explored=explored,
            obstacle=obstacle,
            local_grid=self.mapper.local_grid,
            local_offset_ij=self.mapper.local_offset_ij,
            agent_local_ij=agent_ij,
            agent_yaw_rad=pose.yaw_rad,
            goal_category_id=state.category_id,
            frontiers=frontiers.frontiers,
            candidates=frontiers.candidates,
            rng=state.rng,
        )
        state.context_version = state.map_version
        return state.context

    def _require_observed(self) -> Pose2D:
        if self.state.pose_now is None:
            raise RuntimeError("NavAgent: call observe() before decide() / global_step_context()")
        return self.state.pose_now

    # ------------------------------------------------------------------ state for viz

    @property
    def snapshot(self) -> AgentSnapshot:
        state = self.state
        return AgentSnapshot(
            step=state.step,
            goal=state.goal,
            candidates_global_ij=state.candidates_global_ij.copy(),
            candidates_mask=state.candidates_mask.copy(),
            plan=state.plan,
            trajectory_xy=np.asarray(state.trajectory_xy, np.float64).reshape(-1, 2),
        )

    @property
    def goal_category_seen(self) -> bool:
        """Whether the target category was on the map at some decision of this episode.

        "On the map" is the test that makes the agent head for the object (a connected
        component of at least ``target_min_cells`` cells in the local window), so with a
        learned segmenter it may be a false detection. A read-only query: it changes nothing.
        """
        return self.state.goal_category_seen

    # ------------------------------------------------------------------ internals

    def _downsample(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        d = self.config.downsample
        h, w = self._intrinsics.height_px, self._intrinsics.width_px
        out: dict[str, np.ndarray] = {}
        for key in ("rgb", "depth", "semantic"):
            if key in observations:
                arr = np.asarray(observations[key])
                out[key] = np.ascontiguousarray(arr[d // 2 :: d, d // 2 :: d][:h, :w])
        return out

    def _depth_metres(self, depth: NDArray[np.floating]) -> NDArray[np.float32]:
        """Habitat depth -> metres; readings at the clipping limits mean no return (0)."""
        cam = self.config.camera
        d = depth[..., 0].astype(np.float32)
        if cam.normalize_depth:
            valid = d > 1e-4
            metres = cam.min_depth_m + d * (cam.max_depth_m - cam.min_depth_m)
        else:
            valid = d > cam.min_depth_m + 1e-4
            metres = d
        return remove_flying_pixels(np.where(valid, metres, 0.0), self.config.depth_filter)

    def _local(self, grid: NDArray[ArrayT]) -> NDArray[ArrayT]:
        """The local window's view of a global-frame grid (the mapper's window moves; storey
        grids and the exclusion masks stay in the global frame)."""
        (i0, j0), n = self.mapper.local_offset_ij, self.config.mapper.local_size_cells
        return grid[i0 : i0 + n, j0 : j0 + n]

    def _local_goal(self, cells_ij: NDArray[np.integer], kind: str) -> LongTermGoal:
        """A goal of ``kind`` on local-window cells ``cells_ij`` ((N, 2) or one (2,) cell),
        kept in global-map cells (the window may move before it is reached)."""
        return LongTermGoal(shift_cells(cells_ij, self.mapper.local_offset_ij, +1), kind)

    def _local_masks(self) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """Explored and obstacle cells of the local window; stairs are never obstacles (the
        depth sees their treads rise through the obstacle band, the agent climbs them)."""
        local = self.mapper.local_map
        explored, obstacle = local[EXPLORED_CHANNEL] > 0, local[OBSTACLE_CHANNEL] > 0
        stairs = self._stairs_local()
        if stairs is not None:
            obstacle &= stairs == 0
        return explored, obstacle

    # ------------------------------------------------------------------ storeys

    def _elevation(self, observations: Mapping[str, np.ndarray]) -> float | None:
        if ELEVATION_KEY not in observations:
            return None
        return float(np.asarray(observations[ELEVATION_KEY], np.float64).reshape(-1)[0])

    def _follow_storey(self, elevation_m: float, pose: Pose2D) -> None:
        """Refine the storey's floor and change storey maps when ``elevation_m`` says so
        (:func:`fsenav.mapping.floors.storey_at`).

        On a change the current storey's maps are put aside untouched and the other
        storey's taken up again (fresh ones the first time), and the goal is dropped: its
        cells belong to the other storey's map.
        """
        state, floors = self.state, self.config.floors
        if not state.storeys:
            state.storeys[0] = self._storey_maps(self.mapper, self.planner, state.excluded_global)
            state.storey_floors_m[0] = elevation_m
        if state.elevation_m is not None and state.trajectory_xy and state.storey in state.guesses:
            x0, y0 = state.trajectory_xy[-1]
            level = (
                abs(elevation_m - state.elevation_m) <= floors.level_tolerance_m
                and math.hypot(pose.x_m - x0, pose.y_m - y0) >= floors.min_advance_m
            )
            state.level_steps = state.level_steps + 1 if level else 0
            if state.level_steps >= floors.level_steps:
                guess_m, entry_m = state.guesses[state.storey]
                state.storey_floors_m[state.storey] = refine_floor(
                    elevation_m, guess_m, state.storey_floors_m[state.storey], entry_m, floors
                )
        storey = storey_at(elevation_m, state.storey_floors_m, floors, state.storey)
        if storey != state.storey:
            if storey not in state.storeys:
                entry_m = state.storey_floors_m[state.storey]
                guess_m = entry_m + floors.storey_height_m * (1 if storey > state.storey else -1)
                state.guesses[storey] = (guess_m, entry_m)
                state.storey_floors_m[storey] = guess_m
                mapper = SemanticMapper(self.config.mapper)
                planner = LocalPlanner(self.config.planner)
                planner.reset(mapper.global_grid)
                excluded = np.zeros_like(state.excluded_global)
                state.storeys[storey] = self._storey_maps(mapper, planner, excluded)
                state.arrival_look = True
            maps = state.storeys[storey]
            self.mapper, self.planner = maps.mapper, maps.planner
            state.excluded_global = maps.excluded_global
            state.entered_way = 1 if storey > state.storey else -1
            state.storey_visits[storey] = state.storey_visits.get(storey, 0) + 1
            state.storey = storey
            state.storey_changes.append((state.step, storey))
            state.goal, state.plan, state.verify_phase, state.context = None, None, None, None
            state.goal_age = 0
        state.elevation_m = elevation_m
        if abs(elevation_m - state.storey_floors_m[state.storey]) <= floors.floor_tolerance_m:
            state.floor_xy = (pose.x_m, pose.y_m)

    def _stairs_projection(self) -> ProjectionConfig | None:
        """The mapper's projection on stairs: heights above the storey's floor, not the feet
        (the camera ``rise`` higher), and while that floor is a guess the obstacle band
        starting ``floor_search_m`` higher (the floor ahead, seen from the flight, may be that
        much above the guess); None on a known floor (the config's, as without storeys).

        Within ``floor_tolerance_m`` of a guessed floor the agent may still be on the flight:
        the homes world's storeys are 2.68-3.18 m apart, so the guess (2.7 m) is often met
        two risers below the floor, and with the config's band the real floor, 0.36 m up,
        would be mapped as one wall round the top of the stairs (no frontier beyond it).
        """
        rise_m, floors = self._rise_m(), self.config.floors
        guessed = self._floor_guessed()
        if abs(rise_m) <= floors.floor_tolerance_m and not guessed:
            return None
        base = self.config.mapper.projection
        lowest_m = base.obstacle_min_height_m
        if guessed:
            lowest_m += floors.floor_search_m
        return replace(
            base,
            camera_height_m=base.camera_height_m + rise_m,
            obstacle_min_height_m=min(lowest_m, base.obstacle_max_height_m),
        )

    def _floor_guessed(self) -> bool:
        """Whether the agent's storey's floor is still the first guess (never walked on)."""
        state = self.state
        guess = state.guesses.get(state.storey)
        return guess is not None and state.storey_floors_m[state.storey] == guess[0]

    def _rise_m(self) -> float:
        """The agent's height above its storey's floor (on stairs: not 0), metres."""
        state = self.state
        assert state.elevation_m is not None
        return state.elevation_m - state.storey_floors_m[state.storey]

    def _storey_maps(
        self, mapper: SemanticMapper, planner: LocalPlanner, excluded: NDArray[np.bool_]
    ) -> StoreyMaps:
        g = self.config.mapper.global_size_cells
        surface = np.full((g, g), np.nan, np.float32)
        return StoreyMaps(
            mapper,
            planner,
            excluded,
            surface,
            np.zeros((g, g), bool),
            np.zeros((g, g), bool),
            np.zeros((g, g), np.int8),
        )

    def _map_surface(
        self, depth_m: NDArray[np.float32], pose: Pose2D, mapper_camera_m: float
    ) -> tuple[NDArray[np.float32], FramePoints]:
        """Fuse the frame's surface heights into the current storey's (stairs detection);
        the depth with other storeys' pixels set to "no return", and its points as the
        mapper projects them (its camera ``mapper_camera_m`` above the storey's floor: the
        frame's points are made once).

        Surface heights are elevations (above the start; a refined floor leaves them right);
        the cut is by the height above the storey's floor. Points
        more than ``min_storey_height_m`` below the floor, or above it while the agent is on
        stairs (the next storey's floor and objects, seen up the stairwell), belong to another
        storey and never reach this storey's map; on its floor the agent maps what it sees as
        without storeys (its ceiling included).
        """
        mapper, floors = self.config.mapper, self.config.floors
        grid = self.mapper.global_grid
        rise_m = self._rise_m()
        assert self.state.elevation_m is not None
        camera_m = mapper.camera_height_m + self.state.elevation_m
        points = frame_points(depth_m, pose, self._intrinsics, camera_m, mapper.max_depth_m)
        i = np.floor((points.y_m - grid.origin_y_m) / grid.cell_m).astype(np.int64)
        j = np.floor((points.x_m - grid.origin_x_m) / grid.cell_m).astype(np.int64)
        g = grid.size_cells
        keep = (points.range_m <= mapper.vision_range_m) & (i >= 0) & (i < g) & (j >= 0) & (j < g)
        maps = self.state.storeys[self.state.storey]
        fused = surface_heights(points, camera_m, keep, (i, j), maps.surface_m, maps.tall, floors)
        if fused is not None:
            maps.seen = fused.union(maps.seen)
        maps.stairs_box = vision_box(grid, pose, mapper.vision_range_m).union(maps.stairs_box)
        above_m = points.height_m - self.state.storey_floors_m[self.state.storey]
        if abs(rise_m) <= floors.floor_tolerance_m:  # a stairwell cue, seen from the floor
            cue = keep & (above_m < -floors.cue_depth_m)
            if cue.any():
                if maps.below is None:
                    maps.below = np.zeros((g, g), bool)
                maps.below[i[cue], j[cue]] = True
        other = above_m < -floors.min_storey_height_m
        if abs(rise_m) > floors.floor_tolerance_m:
            other |= above_m > floors.min_storey_height_m
        if not other.any():
            return depth_m, points.under_camera(mapper_camera_m)
        cut = depth_m.copy()
        cut.reshape(-1)[points.pixel[other]] = 0.0
        return cut, points.under_camera(mapper_camera_m, ~other)

    def _stairs_local(self) -> NDArray[np.int8] | None:
        """The current storey's stairs in the local window (None without ``elevation``; a
        read-only view of :attr:`StoreyMaps.stairs`).

        Only cells a frame can change are judged again: those of the vision boxes fused
        since the last call, each judged with the cells within ``stairs_context_m`` around
        them (a flight crossing the box's edge keeps its foot and treads beyond it); the
        others keep their labels, as their surfaces did not change. A refined floor (every
        height above it changes) judges every seen cell again.
        """
        state = self.state
        maps = state.storeys.get(state.storey)
        if maps is None:
            return None
        if maps.stairs_version != state.map_version:
            floor_m = state.storey_floors_m[state.storey]
            box = maps.stairs_box
            if maps.stairs_floor_m != floor_m:
                box = maps.seen
            if box is not None:
                self._judge_stairs(maps, box, floor_m)
            maps.stairs_floor_m, maps.stairs_box = floor_m, None
            maps.stairs_version = state.map_version
        return self._local(maps.stairs)

    def _judge_stairs(self, maps: StoreyMaps, box: CellBox, floor_m: float) -> None:
        """Label the cells of ``box`` in ``maps.stairs``, judged on ``box`` grown by
        ``stairs_context_m`` (:func:`fsenav.mapping.floors.stairs_and_furniture`).

        A set of cells touching one the semantic map gives a category, or holding a flat
        patch, is furniture, never stairs, and loses its labels in the whole grown box: a
        couch's seat and arms, a bed's frame, mattress and pillows rise from the floor in
        steps of a riser's height, and in the homes world's two-storey houses were taken for
        stairs and sent the agent to them (on the top storey too, where no stairs go up);
        stairs are structure, of no category, and no tread is as wide as a mattress.
        """
        floors = self.config.floors
        grow = math.ceil(floors.stairs_context_m / self.config.mapper.cell_m)
        if maps.seen is None:
            return
        # seen cells only: the others hold no stairs and join no set (the same labels)
        judged = box.grown(grow, maps.stairs.shape).intersection(maps.seen)
        if judged is None:
            return
        i0, j0 = judged.i0, judged.j0
        surface = maps.surface_m[judged.slices] - floor_m
        labels, furniture = stairs_and_furniture(
            surface,
            maps.tall[judged.slices],
            floors,
            self._categories(maps, judged),
            maps.stairs[judged.slices] != 0,  # the labels a furniture set loses
        )
        inner = box.intersection(judged)
        if inner is not None:
            maps.stairs[inner.slices] = labels[inner.shifted(-i0, -j0).slices]
        maps.stairs[judged.slices][furniture] = 0  # a bed seen whole: no stair label anywhere

    @staticmethod
    def _categories(maps: StoreyMaps, box: CellBox) -> NDArray[np.float32]:
        """(C, h, w) view of the storey's category channels on ``box`` (a cell any of them
        marks is furniture, never stairs)."""
        first = FIRST_CATEGORY_CHANNEL
        categories = maps.mapper.global_map[first : first + maps.mapper.config.num_categories]
        return categories[:, box.i0 : box.i1, box.j0 : box.j1]

    def _marked(
        self, maps: StoreyMaps, surface_m: NDArray[np.floating], offset_ij: tuple[int, int]
    ) -> NDArray[np.bool_]:
        """Off-floor cells of ``surface_m`` (a crop of the storey's surfaces at ``offset_ij``,
        heights above its floor) that the semantic map gives a category (furniture)."""
        marked = np.zeros(surface_m.shape, bool)
        off_i, off_j = np.nonzero(np.abs(surface_m) > self.config.floors.floor_tolerance_m)
        first = FIRST_CATEGORY_CHANNEL
        categories = maps.mapper.global_map[first : first + maps.mapper.config.num_categories]
        if len(off_i) and len(categories):
            i, j = off_i + offset_ij[0], off_j + offset_ij[1]
            marked[off_i, off_j] = categories[:, i, j].max(axis=0) > 0
        return marked

    def _off_stairs(self, context: GlobalStepContext) -> GlobalStepContext:
        """``context`` with the stairs as obstacles, for the random wander of an explored
        storey: a sampled goal on the stairs carries the agent to the other storey, whose
        sample may carry it back, for good."""
        stairs = self._stairs_local()
        if stairs is None or not stairs.any():
            return context
        return replace(context, obstacle=context.obstacle | (stairs != 0))

    def _new_storey_goal(self) -> LongTermGoal | None:
        """Seen stairs to a storey never entered, once the agent has spent
        ``new_storey_after_steps`` steps on this one (None without ``elevation``, before, or
        with no such stairs seen): exploration goes on upstairs (downstairs) before this
        storey's frontiers run out."""
        state = self.state
        if not state.storeys:
            return None
        entered = state.storey_changes[-1][0] if state.storey_changes else 0
        if state.step - entered < self.config.floors.new_storey_after_steps:
            return None
        stairway = self._stairway_goal(limit=1)
        if stairway is not None or state.storey_visits.get(state.storey - 1, 0) > 0:
            return stairway
        return self._stairwell_goal()

    def _stairwell_goal(self) -> LongTermGoal | None:
        """A free explored cell within ``cue_view_m`` of a stairwell cue, the nearest the
        agent (None: no cue, ``cue_goals`` chosen already, or no such cell).

        From the upper storey a stairwell's treads are seen only from about 1.5 m beside it
        (the camera looks at most 31.7 deg down), its far wall below the floor line from
        2-3 m: the cue, which brings the agent near enough to see the treads (it looks round
        on arrival) and so the stairs down.
        """
        state, floors = self.state, self.config.floors
        maps = state.storeys[state.storey]
        if maps.below is None or maps.stairwell_goals >= floors.cue_goals:
            return None
        below = self._local(maps.below)
        if not below.any():
            return None
        explored, obstacle = self._local_masks()
        cell_m = self.config.mapper.cell_m
        near = ndimage.distance_transform_edt(~below) * cell_m <= floors.cue_view_m
        free = explored & ~obstacle & near & ~self._local(state.excluded_global)
        stairs = self._stairs_local()
        if stairs is not None:
            free &= stairs == 0
        cells = np.argwhere(free)
        if len(cells) == 0:
            return None
        ai, aj = self.mapper.agent_local_ij()
        best = cells[np.argmin(np.hypot(cells[:, 0] + 0.5 - ai, cells[:, 1] + 0.5 - aj))]
        maps.stairwell_goals += 1
        return self._local_goal(best, "stairwell")

    def _stairway_goal(self, direction: int = 0, limit: int | None = None) -> LongTermGoal | None:
        """The stair cells farthest from the floor, not excluded (None: no stairs seen);
        ``direction`` +1 / -1: only stairs going up / down.

        Stairs to a storey entered ``limit`` times already (by default ``max_storey_visits``)
        are not offered: two storeys without frontiers would otherwise send the agent up and
        down for good.
        """
        stairs = self._stairs_local()
        if stairs is None:
            return None
        state = self.state
        if limit is None:
            limit = self.config.floors.max_storey_visits
        ways = [
            w
            for w in (1, -1)
            if direction in (0, w) and state.storey_visits.get(state.storey + w, 0) < limit
        ]
        if not ways:
            return None
        direction = ways[0] if len(ways) == 1 else 0
        maps = state.storeys[state.storey]
        allowed = ~self._local(maps.stairs_excluded)
        floor_m = state.storey_floors_m[state.storey]
        window = self._local(maps.surface_m) - floor_m
        agent_ij = self.mapper.agent_local_ij()
        cells = stairway_cells(window, stairs, allowed, self.config.floors, agent_ij, direction)
        if len(cells) == 0:
            return None
        return self._local_goal(cells, "stairs")

    def _storey_select(self) -> tuple[bool, LongTermGoal | None]:
        """The storey rules that come before the frontiers: ``(True, goal)`` when one
        applies (``goal`` None: a look round begun), else ``(False, None)``.

        On the stairs away from the storey: the flight onward, else a look round; on the
        stairs that brought it to its storey: ahead to the floor; on the floor of a storey
        entered for the first time, once walked on (the floor no longer a guess): a look
        round.
        """
        state, floors = self.state, self.config.floors
        rise_m = self._rise_m()
        if abs(rise_m) > floors.floor_tolerance_m:
            way = 1 if rise_m > 0 else -1
            if state.entered_way in (0, way):  # on the stairs away from this storey: go on
                onward = self._onward_goal(way, rise_m)
                if onward is not None:
                    return True, onward
                if self._begin_look():  # a landing: the next flight may turn off unseen
                    return True, None
                along = self._along_goal()  # looked round here: on the way it came
                if along is not None:
                    return True, along
            else:  # on the stairs that brought it here: on to this storey's floor
                ahead = self._ahead_goal()
                if ahead is not None:
                    return True, ahead
        elif state.arrival_look and not self._floor_guessed():
            state.arrival_look = False  # on a new storey's floor: see where it goes
            if self._begin_look():
                return True, None
        return False, None

    def _begin_look(self) -> bool:
        """Begin a look round here (``survey_turns`` turns, this decision's the first) unless
        one was begun within ``look_spot_m`` on this storey; whether it was begun."""
        state, floors = self.state, self.config.floors
        pose = self.mapper.agent_pose
        for storey, x_m, y_m in state.look_spots:
            near = math.hypot(pose.x_m - x_m, pose.y_m - y_m) < floors.look_spot_m
            if storey == state.storey and near:
                return False
        state.look_spots.append((state.storey, pose.x_m, pose.y_m))
        state.look_turns = floors.survey_turns - 1
        return True

    def _onward_goal(self, way: int, rise_m: float) -> LongTermGoal | None:
        """On the stairs away from the storey, heading ``way`` (+1 up, -1 down): the stair
        cells farthest along that lie beyond the agent (None: none seen).

        Two judgements: the storey's stairs (:attr:`StoreyMaps.stairs`) and stairs judged
        from the agent's own height (``rise_m``), which finds the flight leaving a landing,
        too far from the storey's floor to be a flight of its own there. Cells no farther
        from the floor than the agent are left out: the flight it came down by is behind it
        (once it has passed their farthest seen tread, the storey's stairs would send the
        agent back up).
        """
        state, floors = self.state, self.config.floors
        mapper_cell_m = self.config.mapper.cell_m
        maps = state.storeys[state.storey]
        n = self.config.mapper.local_size_cells
        window = self._local(maps.surface_m) - state.storey_floors_m[state.storey]
        stored = self._stairs_local()
        assert stored is not None
        relative = self._stairs_from(maps, window, rise_m)
        stairs = np.where((stored == way) | (relative == way), way, 0).astype(np.int8)
        beyond = (
            way * np.where(np.isfinite(window), window, 0.0)
            > abs(rise_m) + floors.floor_tolerance_m
        )
        agent_ij = self.mapper.agent_local_ij()
        rows, cols = np.ogrid[:n, :n]
        away_m = np.hypot(rows + 0.5 - agent_ij[0], cols + 0.5 - agent_ij[1]) * mapper_cell_m
        beyond &= away_m > 2 * floors.stairs_exclusion_m  # not reached where it stands
        allowed = beyond & ~self._local(maps.stairs_excluded)
        cells = stairway_cells(window, stairs, allowed, floors, agent_ij, way)
        if len(cells) == 0:
            return None
        return self._local_goal(cells, "stairs")

    def _stairs_from(
        self, maps: StoreyMaps, window_m: NDArray[np.floating], rise_m: float
    ) -> NDArray[np.int8]:
        """The stairs of the local window judged ``rise_m`` above the storey's floor
        (``window_m``: its heights above the floor), on the box of its seen cells only: the
        same labels as on the whole window (no set reaches an unseen cell), at a fraction of
        its cells. Cells off the storey's floor that the semantic map marks are furniture."""
        labels = np.zeros(window_m.shape, np.int8)
        seen = seen_box(window_m)
        if seen is None:
            return labels
        grid = seen.shifted(*self.mapper.local_offset_ij)
        crop_m = window_m[seen.slices]
        labels[seen.slices], _ = stairs_and_furniture(
            crop_m - rise_m,
            maps.tall[grid.slices],
            self.config.floors,
            self._marked(maps, crop_m, (grid.i0, grid.j0)),
            np.zeros(seen.shape, bool),  # labels only: no furniture to clear
        )
        return labels

    def _along_goal(self) -> LongTermGoal | None:
        """On the stairs away from the storey with no flight seen onward and a look round
        done: the cell ``arrival_ahead_m`` on along the way from where the agent left the
        floor (:attr:`EpisodeState.floor_xy`) through where it stands (a straight flight goes
        on; its next treads, right below the camera, may be unseen); None when that cell lies
        outside the local window, was excluded (reached or unreachable once), or the agent
        is less than 0.2 m from where it left the floor."""
        state = self.state
        if state.floor_xy is None:
            return None
        pose, n = self.mapper.agent_pose, self.config.mapper.local_size_cells
        dx_m, dy_m = pose.x_m - state.floor_xy[0], pose.y_m - state.floor_xy[1]
        run_m = math.hypot(dx_m, dy_m)
        if run_m < 0.2:
            return None
        ahead_m = self.config.floors.arrival_ahead_m / run_m
        i, j = self.mapper.local_grid.xy_to_ij(pose.x_m + ahead_m * dx_m, pose.y_m + ahead_m * dy_m)
        if not (0 <= i < n and 0 <= j < n):
            return None
        if self._local(state.storeys[state.storey].stairs_excluded)[i, j]:
            return None
        return self._local_goal(np.array([i, j]), "stairs")

    def _ahead_goal(self) -> LongTermGoal | None:
        """The cell ``arrival_ahead_m`` straight ahead, for an agent on the stairs that
        brought it to its storey (None when it lies outside the local window).

        The storey changes on the stairs (:func:`fsenav.mapping.floors.storey_at`), with the
        agent facing along the flight, and the new storey's map holds only what was seen
        since: its stairs are seldom judged yet (a floor still guessed puts the floor beyond
        them off the floor too), and its frontiers may lie back down the stairs. Walking on
        along the flight reaches the floor, where the floor is refined and exploring goes on.
        """
        pose, n = self.mapper.agent_pose, self.config.mapper.local_size_cells
        ahead_m = self.config.floors.arrival_ahead_m
        x_m = pose.x_m + ahead_m * math.cos(pose.yaw_rad)
        y_m = pose.y_m + ahead_m * math.sin(pose.yaw_rad)
        i, j = self.mapper.local_grid.xy_to_ij(x_m, y_m)
        if not (0 <= i < n and 0 <= j < n):
            return None
        return self._local_goal(np.array([i, j]), "stairs")

    def _survey_goal(self) -> LongTermGoal | None:
        """An explored free cell farthest from the agent's path, to turn round on (None
        without ``elevation``, or when every such cell is within ``survey_min_m`` of it).

        A frontier agent marks a floor explored from afar (the view wedge), and stairs are
        often seen only from in front of their foot (flights walled at the sides): the storey
        is exhausted before its stairs are seen. Looking round at the places the agent has not
        been is what finds them; the cell keeps ``survey_clearance_m`` from obstacles.
        """
        state, floors = self.state, self.config.floors
        if not state.storeys:
            return None
        explored, obstacle = self._local_masks()
        n = self.config.mapper.local_size_cells
        cell_m = self.config.mapper.cell_m
        visited = self.mapper.local_map[self.config.mapper.visited_channel] > 0
        clear_m = ndimage.distance_transform_edt(~obstacle) * cell_m
        free = explored & (clear_m >= floors.survey_clearance_m)
        free &= ~self._local(state.excluded_global)
        stairs = self._stairs_local()
        if stairs is not None:  # not a place to look round from (see _off_stairs)
            free &= stairs == 0
        away_m = np.where(free, ndimage.distance_transform_edt(~visited) * cell_m, 0.0)
        best = int(np.argmax(away_m))
        if away_m.flat[best] < floors.survey_min_m:
            return None
        return self._local_goal(np.array(divmod(best, n)), "survey")

    def _object_goal(self, cat_id: int) -> LongTermGoal | None:
        """The target category's largest component on the local map (None: too small or
        none), checked once per fused observation (a decision and a host ask again)."""
        state = self.state
        memo = state.object_goal_memo
        if memo is not None and memo[:2] == (state.map_version, cat_id):
            return memo[2]
        goal = self._find_object_goal(cat_id)
        state.object_goal_memo = (state.map_version, cat_id, goal)
        return goal

    def _find_object_goal(self, cat_id: int) -> LongTermGoal | None:
        channel = self.mapper.local_map[map_channel(cat_id)] > 0
        rejected = self.state.rejected_global
        if rejected is not None:  # components that verification rejected are no goal
            channel &= ~self._local(rejected)
        if int(channel.sum()) < self.config.target_min_cells:
            return None
        cells = largest_component_cells(channel)
        if len(cells) < self.config.target_min_cells:
            return None
        return self._local_goal(cells, "object")

    def _select(self) -> LongTermGoal | None:
        """The next exploration goal; None to turn left once (a look round begun, or
        nothing to head for)."""
        state = self.state
        if state.storeys:
            applies, goal = self._storey_select()
            if applies:
                return goal
        early = self._new_storey_goal()
        if early is not None:
            return early
        context = self.global_step_context()
        try:
            return self.selector.select(context)
        except NoGoalAvailableError:
            pass
        stairway = self._stairway_goal()  # no frontier left: the other storey, if any
        if stairway is not None:
            return stairway
        survey = self._survey_goal()  # no stairs seen yet: look round where it has not been
        if survey is not None:
            return survey
        try:  # no frontier left: the map is explored, wander to random explored places
            return self._fallback.select(self._off_stairs(context))
        except NoGoalAvailableError:
            return None

    def _exclude(self, goal: LongTermGoal) -> None:
        """Never choose again the cells around a reached or unreachable exploration goal."""
        i, j = goal.cells_global_ij[0]
        if goal.kind == "stairs":  # stairs have their own, smaller exclusions
            maps = self.state.storeys[self.state.storey]
            radius = exclusion_radius_cells(
                self.config.floors.stairs_exclusion_m, self.config.mapper.cell_m
            )
            exclude_disk(maps.stairs_excluded, (int(i), int(j)), radius)
            return
        exclude_disk(self.state.excluded_global, (int(i), int(j)), self._exclusion_radius_cells)
        self.state.context = None  # the cached frontiers may hold the excluded one

    def _goal_mask(self, goal: LongTermGoal) -> NDArray[np.bool_]:
        n = self.config.mapper.local_size_cells
        mask = np.zeros((n, n), bool)
        local = shift_cells(goal.cells_global_ij, self.mapper.local_offset_ij, -1)
        inside = (local >= 0).all(axis=1) & (local < n).all(axis=1)
        mask[local[inside, 0], local[inside, 1]] = True
        return mask

    def _plan_towards(self, goal: LongTermGoal, pose: Pose2D) -> PlanStep:
        _, obstacle = self._local_masks()
        return self.planner.plan(
            obstacle,
            self._goal_mask(goal),
            self.mapper.local_grid,
            pose,
            stop_at_goal=goal.kind == "object",
        )

    def _needs_new_goal(self) -> bool:
        """A pure query: no goal, an object goal (re-checked every step), the exploration goal
        reached (it was excluded when reached, in :meth:`_decide`), its time is up, or a host
        requested a new one."""
        state = self.state
        if state.goal is None or state.goal.kind == "object" or state.goal_requested:
            return True
        if state.plan is not None and state.plan.reached_goal:
            return True
        return state.goal_age >= self.config.global_step_interval

    def _decide(self, cat_id: int, pose: Pose2D) -> Action:
        """Today's decision, with the verification phase around a STOP when enabled."""
        if self.state.verify_phase is not None:
            verdict = self._verify_step(pose)
            if verdict is not None:
                return verdict
        action = self._decide_plan(cat_id, pose)
        goal = self.state.goal
        if (
            action == Action.STOP
            and goal is not None
            and goal.kind == "object"
            and self.config.verify.enabled
            and self.state.frame_depth_m is not None
        ):
            self.state.verify_phase = VerifyPhase.start(
                goal.cells_global_ij, self.mapper.global_grid, self.config.verify.dilate_cells
            )
            verdict = self._verify_step(pose)
            if verdict is not None:
                return verdict
            return self._decide_plan(cat_id, pose)  # rejected at once: explore on
        return action

    def _verify_step(self, pose: Pose2D) -> Action | None:
        """One decision of the verification phase: an action, or None once the component was
        rejected (the caller then decides as if it had never been a goal).

        The phase rejects once it has returned ``max_steps`` actions (its STOP included), or
        when there is no frame to look at (:meth:`observe_projection`).
        """
        state, cfg = self.state, self.config.verify
        phase = state.verify_phase
        assert phase is not None
        action = None
        if phase.steps < cfg.max_steps and state.frame_depth_m is not None:
            action = self._verify_action(phase, pose)
        if action is None:
            self._reject(phase)
            return None
        phase.steps += 1
        if action == Action.STOP:
            state.verify_phase = None
            state.verdicts.append(phase.verdict(True))
        return action

    def _verify_action(self, phase: VerifyPhase, pose: Pose2D) -> Action | None:
        """The phase's next action, or None where it rejects the component.

        Walk towards the component while farther than ``max_distance_m``; turn towards its
        centroid while it is beyond ``view_max_bearing_deg``; otherwise count this frame as a
        view and turn one step towards the centroid for the next one. After ``views`` views
        the rule of :func:`fsenav.verification.confirms` says STOP or None.
        """
        state, cfg = self.state, self.config.verify
        grid = self.mapper.global_grid
        cells_xy = (phase.cells_global_ij[:, ::-1] + 0.5) * grid.cell_m + np.array(
            [grid.origin_x_m, grid.origin_y_m]
        )
        nearest_m = float(np.hypot(*(cells_xy - [pose.x_m, pose.y_m]).T).min())
        if nearest_m > cfg.max_distance_m:
            try:
                step = self._plan_towards(LongTermGoal(phase.cells_global_ij, "frontier"), pose)
            except (GoalUnreachableError, EmptyGoalError):
                return None
            state.plan = step
            if step.action != Action.STOP:
                return step.action
        error = bearing_error_rad(pose, *phase.centroid_xy)
        towards = Action.TURN_LEFT if error >= 0.0 else Action.TURN_RIGHT
        if abs(error) > math.radians(cfg.view_max_bearing_deg):
            return towards
        assert state.frame_depth_m is not None and state.frame_scores is not None
        mapper = self.config.mapper
        phase.evidence += view_evidence(
            state.frame_depth_m,
            state.frame_scores[state.category_id - 1],
            pose,
            self._intrinsics,
            grid,
            phase.component,
            cfg.score_threshold,
            mapper.camera_height_m,
            mapper.max_depth_m,
            mapper.vision_range_m,
            cfg.min_height_m,
        )
        phase.views += 1
        if phase.views < cfg.views:
            return towards
        return Action.STOP if confirms(phase.evidence, cfg, state.frame_depth_m.size) else None

    def _reject(self, phase: VerifyPhase) -> None:
        """Mark the component rejected (never an object goal again) and end the phase."""
        state = self.state
        if state.rejected_global is None:
            state.rejected_global = np.zeros_like(phase.component)
        state.rejected_global |= phase.component
        state.object_goal_memo = None  # the rejected component is no goal any more
        state.verify_phase = None
        state.verdicts.append(phase.verdict(False))
        state.goal = None
        state.plan = None

    def _decide_plan(self, cat_id: int, pose: Pose2D) -> Action:
        """Steps 5-6 as without verification: head for the object or explore."""
        state = self.state
        target = self._object_goal(cat_id)
        if target is None and state.look_turns > 0:  # turning round on a survey goal
            state.look_turns -= 1
            return Action.TURN_LEFT
        if target is not None:
            state.goal = target
            state.goal_category_seen = True
        elif self._needs_new_goal():
            state.goal = self._select()
            state.goal_age = 0
        state.goal_requested = False
        for _ in range(2):
            if state.goal is None:
                break
            try:
                state.plan = self._plan_towards(state.goal, pose)
                if state.plan.reached_goal and state.goal.kind != "object":
                    self._exclude(state.goal)  # never chosen again, whoever asks next
                    if state.goal.kind in ("survey", "stairwell"):
                        state.look_turns = self.config.floors.survey_turns
                return state.plan.action
            except (GoalUnreachableError, EmptyGoalError):
                # An unreachable object or frontier: explore elsewhere, else turn in place.
                if state.goal.kind != "object":
                    self._exclude(state.goal)
                state.goal = self._select()
                state.goal_age = 0
        state.plan = None
        return Action.TURN_LEFT


class RandomWalkAgent:
    """The paper's random-walking baseline: a uniform action from the action space each step.

    The action space includes STOP, as the paper's text defines it, so most episodes end
    early; under Habitat's success rule this agent practically never succeeds.
    """

    def __init__(self, seed: int = 0) -> None:
        self._seed = seed
        self._episodes = 0
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(self._seed + self._episodes if seed is None else seed)
        self._episodes += 1

    def act(self, observations: Mapping[str, np.ndarray]) -> int:
        return int(self.rng.integers(len(Action)))
