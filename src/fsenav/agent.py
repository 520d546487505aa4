"""NavAgent: perception -> semantic map -> global goal every N steps -> local planner.

The agent speaks habitat.Agent's interface exactly (``reset()``, ``act(observations) ->
action id``) and reads only Habitat ObjectNav observations, so the same object runs in the
embedded simulator, in Habitat (through :mod:`fsenav.adapters`) or on a robot that produces
the same dictionary.

One step (paper III.C-III.D):

1. check the observation (a clear error naming a bad field, never a silently wrong map);
2. sample the frames at the processing resolution (every ``downsample``-th pixel);
3. segment them into per-category scores (:mod:`fsenav.perception`);
4. fuse depth + scores + pose (``gps``/``compass``) into the semantic map;
5. if the target category is on the map, its largest connected component is the goal (and
   STOP once it is reached); otherwise, every ``global_step_interval`` steps, or when the last
   goal was reached or became unreachable, the goal selector picks a long-term goal from the
   frontier candidates;
6. the Fast Marching local planner turns the goal into one discrete action.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray

from fsenav.core.actions import Action
from fsenav.core.categories import (
    EXPLORED_CHANNEL,
    OBSTACLE_CHANNEL,
    category_id,
    goal_category_name,
    map_channel,
)
from fsenav.core.geometry import CameraIntrinsics, Pose2D, pose_from_gps_compass
from fsenav.core.grid import shift_cells
from fsenav.core.observations import CameraConfig, ObservationSpec, check_observations
from fsenav.frontier import FrontierConfig, extract_frontiers, frontier_candidates, score_frontiers
from fsenav.mapping import MapperConfig, SemanticMapper
from fsenav.perception.segmenter import Segmenter
from fsenav.planning import (
    EmptyGoalError,
    GoalUnreachableError,
    LocalPlanner,
    PlannerConfig,
    PlanStep,
)
from fsenav.policy.base import GlobalStepContext, GoalSelector, LongTermGoal, NoGoalAvailableError
from fsenav.policy.classical import RandomSampleSelector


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


def _largest_component(mask: NDArray[np.bool_]) -> NDArray[np.int64]:
    """(N, 2) cells of the largest 8-connected component of ``mask``."""
    count, labels, stats, _ = cv2.connectedComponentsWithStats(
        mask.astype(np.uint8), connectivity=8
    )
    if count <= 1:
        return np.zeros((0, 2), np.int64)
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return np.argwhere(labels == best).astype(np.int64)


class NavAgent:
    """The map-based ObjectNav agent (habitat.Agent interface).

    Args:
        selector: picks long-term goals (a baseline of :mod:`fsenav.policy` or a learned one).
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
        self._episodes = 0
        self.reset()

    # ------------------------------------------------------------------ habitat.Agent API

    def reset(self, seed: int | None = None) -> None:
        """Start a new episode: empty map, no goal, fresh collision map.

        Args:
            seed: seed of this episode's random choices; by default ``config.seed`` plus the
                number of earlier episodes (habitat.Agent calls ``reset()`` without one).
        """
        self.mapper.reset()
        self.planner.reset(self.mapper.global_grid)
        self.selector.reset()
        episode_seed = self.config.seed + self._episodes if seed is None else seed
        self.rng = np.random.default_rng(episode_seed)
        self._episodes += 1
        self._step = 0
        self._goal: LongTermGoal | None = None
        self._goal_age = 0
        self._prev_pose: Pose2D | None = None
        self._last_action: int | None = None
        self._plan: PlanStep | None = None
        self._cands_global_ij = np.full((self.config.frontier.top_k, 2), -1, np.int64)
        self._cands_mask = np.zeros(self.config.frontier.top_k, bool)
        self._trajectory: list[tuple[float, float]] = []
        self._pose_now: Pose2D | None = None
        self._cat_id = 0
        self._map_version = 0
        self._context: GlobalStepContext | None = None
        self._context_version = -1
        g = self.config.mapper.global_size_cells
        self._excluded = np.zeros((g, g), bool)

    def act(self, observations: Mapping[str, np.ndarray]) -> int:
        """One discrete action (Habitat id) for the current observation.

        Equivalent to :meth:`observe` followed by :meth:`decide`.
        """
        self.observe(observations)
        return self.decide()

    # ------------------------------------------------------------------ driven from outside

    def observe(self, observations: Mapping[str, np.ndarray]) -> None:
        """Steps 1-4 of :meth:`act`: check, segment and fuse one observation into the map.

        A host that chooses long-term goals itself (the global-policy training env) calls
        ``observe``, then reads :meth:`needs_global_goal` / :meth:`global_step_context`,
        may call :meth:`set_long_term_goal`, and finally :meth:`decide`.
        """
        spec = self.config.observation_spec
        check_observations(observations, spec)
        small = self._downsample(observations)
        pose = pose_from_gps_compass(
            np.asarray(observations["gps"]).reshape(-1),
            float(np.asarray(observations["compass"]).reshape(-1)[0]),
        )
        if self._prev_pose is not None and self._last_action is not None:
            self.planner.observe_step(self._prev_pose, pose, self._last_action)
        scores = self.segmenter.segment(small)
        self.mapper.update(self._depth_metres(small["depth"]), scores, pose, self._intrinsics)
        self._trajectory.append((pose.x_m, pose.y_m))
        task = int(np.asarray(observations["objectgoal"]).reshape(-1)[0])
        self._pose_now = pose
        self._cat_id = category_id(goal_category_name(task))
        self._map_version += 1

    def decide(self) -> int:
        """Steps 5-6 of :meth:`act` on the last observed map: the next discrete action.

        Raises:
            RuntimeError: :meth:`observe` was not called since the last decision.
        """
        pose = self._require_observed()
        action = self._decide(self._cat_id, pose)
        self._prev_pose, self._last_action = pose, int(action)
        self._pose_now = None
        self._step += 1
        self._goal_age += 1
        return int(action)

    def needs_global_goal(self) -> bool:
        """Whether the next :meth:`decide` would ask the goal selector for a goal.

        False while the target category is on the map (the agent then heads for it whatever
        the selector says, paper III.D); otherwise True when there is no goal, the goal was
        reached, or ``global_step_interval`` decisions have passed since it was set.
        """
        self._require_observed()
        return self._object_goal(self._cat_id) is None and self._needs_new_goal()

    def target_on_map(self) -> bool:
        """Whether the target category is on the local map (the agent heads for it)."""
        self._require_observed()
        return self._object_goal(self._cat_id) is not None

    def global_step_context(self) -> GlobalStepContext:
        """What a goal selector sees now: local map, frontiers, top-k candidates (cached per
        observation, so a host and :meth:`decide` share one frontier computation)."""
        pose = self._require_observed()
        if self._context is not None and self._context_version == self._map_version:
            return self._context
        explored, obstacle = self._local_masks()
        agent_ij = self.mapper.agent_local_ij()
        cfg = self.config.frontier
        clusters = extract_frontiers(explored, obstacle, cfg)
        scored = [
            f
            for f in score_frontiers(clusters, explored, obstacle, agent_ij, cfg)
            if not self._is_excluded(f.candidate_ij)
        ]
        cands = frontier_candidates(scored, explored.shape, cfg.top_k, "cost_utility")
        self._cands_global_ij = shift_cells(cands.cells_ij, self.mapper.local_offset_ij, +1)
        self._cands_mask = cands.mask.copy()
        self._context = GlobalStepContext(
            local_map=self.mapper.local_map,
            explored=explored,
            obstacle=obstacle,
            local_grid=self.mapper.local_grid,
            local_offset_ij=self.mapper.local_offset_ij,
            agent_local_ij=agent_ij,
            agent_yaw_rad=pose.yaw_rad,
            goal_category_id=self._cat_id,
            frontiers=scored,
            candidates=cands,
            rng=self.rng,
        )
        self._context_version = self._map_version
        return self._context

    def set_long_term_goal(self, goal: LongTermGoal | None) -> None:
        """Replace the long-term goal (global cells) chosen by a host; restarts its age.

        ``None`` clears it: the next :meth:`decide` then asks the selector (and turns in
        place if that finds nothing). A target on the map still takes precedence.
        """
        self._goal = goal
        self._goal_age = 0
        self._plan = None  # the last plan's "reached" was about the old goal

    def _require_observed(self) -> Pose2D:
        if self._pose_now is None:
            raise RuntimeError("NavAgent: call observe() before decide() / global_step_context()")
        return self._pose_now

    # ------------------------------------------------------------------ state for viz

    @property
    def snapshot(self) -> AgentSnapshot:
        return AgentSnapshot(
            step=self._step,
            goal=self._goal,
            candidates_global_ij=self._cands_global_ij.copy(),
            candidates_mask=self._cands_mask.copy(),
            plan=self._plan,
            trajectory_xy=np.asarray(self._trajectory, np.float64).reshape(-1, 2),
        )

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
        return np.where(valid, metres, 0.0).astype(np.float32)

    def _local_masks(self) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        local = self.mapper.local_map
        return local[EXPLORED_CHANNEL] > 0, local[OBSTACLE_CHANNEL] > 0

    def _object_goal(self, cat_id: int) -> LongTermGoal | None:
        channel = self.mapper.local_map[map_channel(cat_id)] > 0
        if int(channel.sum()) < self.config.target_min_cells:
            return None
        cells = _largest_component(channel)
        if len(cells) < self.config.target_min_cells:
            return None
        offset = np.asarray(self.mapper.local_offset_ij, np.int64)
        return LongTermGoal(cells + offset, "object")

    def _select(self, cat_id: int, pose: Pose2D) -> LongTermGoal | None:
        context = self.global_step_context()
        try:
            return self.selector.select(context)
        except NoGoalAvailableError:
            pass
        try:  # no frontier left: the map is explored, wander to random explored places
            return self._fallback.select(context)
        except NoGoalAvailableError:
            return None

    def _is_excluded(self, local_ij: tuple[int, int]) -> bool:
        gi, gj = self.mapper.local_to_global_ij(*local_ij)
        return bool(self._excluded[gi, gj])

    def _exclude(self, goal: LongTermGoal) -> None:
        """Never choose again the cells around a reached or unreachable exploration goal."""
        r = max(1, round(self.config.reached_goal_exclusion_m / self.config.mapper.cell_m))
        disk = cv2.circle(np.zeros((2 * r + 1, 2 * r + 1), np.uint8), (r, r), r, 1, -1) > 0
        g = self._excluded.shape[0]
        for i, j in goal.cells_global_ij[:1]:
            i0, i1, j0, j1 = max(i - r, 0), min(i + r + 1, g), max(j - r, 0), min(j + r + 1, g)
            self._excluded[i0:i1, j0:j1] |= disk[i0 - i + r : i1 - i + r, j0 - j + r : j1 - j + r]
        self._context = None  # the cached frontiers may hold the excluded one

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
        reached (it was excluded when reached, in :meth:`_decide`), or its time is up."""
        if self._goal is None or self._goal.kind == "object":
            return True
        if self._plan is not None and self._plan.reached_goal:
            return True
        return self._goal_age >= self.config.global_step_interval

    def _decide(self, cat_id: int, pose: Pose2D) -> Action:
        target = self._object_goal(cat_id)
        if target is not None:
            self._goal = target
        elif self._needs_new_goal():
            self._goal = self._select(cat_id, pose)
            self._goal_age = 0
        for _ in range(2):
            if self._goal is None:
                break
            try:
                self._plan = self._plan_towards(self._goal, pose)
                if self._plan.reached_goal and self._goal.kind != "object":
                    self._exclude(self._goal)  # never chosen again, whoever asks next
                return self._plan.action
            except (GoalUnreachableError, EmptyGoalError):
                # An unreachable object or frontier: explore elsewhere, else turn in place.
                if self._goal.kind != "object":
                    self._exclude(self._goal)
                self._goal = self._select(cat_id, pose)
                self._goal_age = 0
        self._plan = None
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
