"""The global policy's gymnasium environment (paper III.D): one step = one long-term goal.

:class:`GlobalPolicyEnv` wraps an :class:`~fsenav.sim.env.ObjectNavEnv` and a
:class:`~fsenav.agent.NavAgent` (ground-truth segmentation) whose goal selector is an
:class:`ActionGoalSelector`: it answers the agent's request for a long-term goal with the goal of
the policy's action; the agent's mapper, frontier map and local planner do the rest.
:func:`make_global_env` builds one from a picklable :class:`GlobalEnvConfig`;
:func:`fsenav.rl.map_env.make_env` (what training's ``SubprocVecEnv`` workers call) builds it or
the map-level env that shares its contract.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np
import torch
from numpy.typing import NDArray

from fsenav.agent import AgentConfig, NavAgent
from fsenav.core.categories import EXPLORED_CHANNEL
from fsenav.core.errors import FsenavError
from fsenav.core.observations import CameraConfig
from fsenav.mapping.semantic_map import MapperConfig
from fsenav.perception.segmenter import GroundTruthSegmenter
from fsenav.policy.base import GlobalStepContext, LongTermGoal, NoGoalAvailableError
from fsenav.policy.classical import RandomSampleSelector
from fsenav.policy.policy_io import (
    PAPER_POOL,
    PAPER_SEMEXP_GRID,
    Method,
    PolicyIOConfig,
    action_mask,
    build_observation,
    decode_action,
)
from fsenav.rl.reward import CoverageTracker, RewardConfig, StepReward, step_reward
from fsenav.sim import episodes as ep
from fsenav.sim.env import EnvConfig, FrameRenderer, ObjectNavEnv
from fsenav.sim.episode_generation import generate_scene_episodes
from fsenav.sim.episodes import ObjectNavEpisode, UnknownSceneError, scene_name_of
from fsenav.sim.houses import DEFAULT_WORLD, generate_house, world_config
from fsenav.sim.scene import Scene
from fsenav.verification import VerifyConfig

EnvPreset = Literal["paper", "cpu", "debug"]
FORBIDDEN_SPLITS = ("val", "test")
"""Splits a policy is never trained on (evaluation only)."""


class TrainSplitError(FsenavError):
    """Training was pointed at an evaluation split or an empty source."""


@dataclass(frozen=True)
class EpisodeSourceConfig:
    """Where training episodes come from: a dataset folder, or houses generated in memory."""

    dataset_dir: str | None = None
    """A folder written by ``fsenav dataset generate`` (holding ``split``); None = generate."""
    split: str = "train"
    """Split name (its house seeds when generating); ``val``/``test`` are refused."""
    num_scenes: int = 40
    """Houses to generate when ``dataset_dir`` is None."""
    episodes_per_scene: int = 10
    """Episodes asked per generated house."""
    seed: int = 0
    """Block of house seeds within the split (``fsenav.sim.episodes.scene_seeds``)."""
    world: str = DEFAULT_WORLD
    """House generator (:data:`fsenav.sim.houses.WORLDS`) when generating; a dataset folder's
    manifest names its own."""
    floors: int = 1
    """Storeys of each generated house (1-3; more than one: the homes world only,
    :func:`fsenav.sim.houses.world_config`); a dataset folder's houses have their own."""


@dataclass(frozen=True)
class GlobalEnvConfig:
    """Everything one :class:`GlobalPolicyEnv` needs (picklable, saved with checkpoints).

    The defaults are the ``cpu`` preset (:meth:`preset`).
    """

    method: Method = "fse"
    """``fse``, ``semexp`` or ``fse-no-frontier-map`` (see :mod:`fsenav.policy.policy_io`)."""
    pool: int = 4
    """Max-pooling of the ``L x L`` crop: 480 cells -> 120 (``cpu``; the paper's 240:
    :data:`~fsenav.policy.policy_io.PAPER_POOL`)."""
    semexp_grid: int = 12
    """``G`` of SemExp's ``G x G`` goal grid (``cpu``; the paper's:
    :data:`~fsenav.policy.policy_io.PAPER_SEMEXP_GRID`)."""
    sim: EnvConfig = field(
        default_factory=lambda: EnvConfig(
            camera=CameraConfig(width_px=160, height_px=120), semantic_sensor=True
        )
    )
    """The simulator: training renders at the processing resolution 160x120."""
    mapper: MapperConfig = field(default_factory=MapperConfig)
    """The agent's semantic map (the policy's window is its local window)."""
    reward: RewardConfig = field(default_factory=RewardConfig)
    """Reward scale factors."""
    episodes: EpisodeSourceConfig = field(default_factory=EpisodeSourceConfig)
    """Training episodes."""
    global_step_interval: int = AgentConfig.global_step_interval
    """Low-level steps per global step at most (the agent's default, the paper's 25)."""

    @classmethod
    def preset(cls, name: EnvPreset, method: Method = "fse") -> GlobalEnvConfig:
        """``paper`` (240x240 input), ``cpu`` (120x120) or ``debug`` (tiny map, 64x48 frames)."""
        if name == "paper":
            return cls(method=method, pool=PAPER_POOL, semexp_grid=PAPER_SEMEXP_GRID)
        if name == "cpu":
            return cls(method=method)
        if name == "debug":
            return cls(
                method=method,
                semexp_grid=8,
                sim=EnvConfig(
                    camera=CameraConfig(width_px=64, height_px=48),
                    semantic_sensor=True,
                    max_steps=100,
                ),
                mapper=MapperConfig(global_size_m=16.0, local_size_m=8.0, recenter_margin_m=2.0),
                episodes=EpisodeSourceConfig(num_scenes=1, episodes_per_scene=4),
            )
        raise FsenavError(f"unknown env preset {name!r}; known: paper, cpu, debug")

    @property
    def input_cell_m(self) -> float:
        """Edge of one cell of the policy's ``map`` input: the mapper's cell times ``pool``."""
        return self.mapper.cell_m * self.pool

    @property
    def io(self) -> PolicyIOConfig:
        """The observation/action layout of this env."""
        return PolicyIOConfig.for_mapper(self.method, self.mapper, self.pool, self.semexp_grid)

    @property
    def agent(self) -> AgentConfig:
        """The agent: frames at the simulator's size, processed as they come (downsample 1),
        without verification before STOP: with the training env's ground-truth segmentation
        every goal component is a true one, so the phase would only add turns to each episode."""
        return AgentConfig(
            camera=self.sim.camera,
            downsample=1,
            global_step_interval=self.global_step_interval,
            mapper=self.mapper,
            verify=VerifyConfig(enabled=False),
        )


# --------------------------------------------------------------------------- episode sources


class _HouseLoader:
    """``scene_id -> Scene`` regenerating procedural houses from their seeds (picklable)."""

    def __init__(
        self, seeds_by_name: dict[str, int], world: str = DEFAULT_WORLD, floors: int = 1
    ) -> None:
        self.seeds_by_name = seeds_by_name
        self.world = world
        self.floors = floors

    def __call__(self, scene_id: str) -> Scene:
        name = scene_name_of(scene_id)
        if name not in self.seeds_by_name:
            raise UnknownSceneError(f"scene {name!r} is not one of the generated training houses")
        config = world_config(self.world, self.floors)
        return generate_house(self.seeds_by_name[name], config, scene_id=name)


def load_training_episodes(
    source: EpisodeSourceConfig,
) -> tuple[list[ObjectNavEpisode], Callable[[str], Scene]]:
    """Episodes and a scene loader for training (never an evaluation split).

    Raises:
        TrainSplitError: ``split`` is ``val`` or ``test``, or no episode was found.
    """
    if source.split in FORBIDDEN_SPLITS:
        raise TrainSplitError(
            f"refusing to train on the {source.split!r} split; use 'train' (or 'tune')"
        )
    if source.dataset_dir is not None:
        episodes = ep.load_split(source.dataset_dir, source.split)
        loader: Callable[[str], Scene] = ep.DatasetSceneLoader(source.dataset_dir, source.split)
    else:
        episodes, loader = _generate_episodes(source)
    if not episodes:
        raise TrainSplitError(f"no training episodes in {source}")
    return episodes, loader


def _generate_episodes(
    source: EpisodeSourceConfig,
) -> tuple[list[ObjectNavEpisode], Callable[[str], Scene]]:
    house_config = world_config(source.world, source.floors)
    seeds: dict[str, int] = {}
    episodes: list[ObjectNavEpisode] = []
    for house_seed in ep.scene_seeds(source.split, source.num_scenes, source.seed):
        name = ep.scene_id_for_seed(house_seed)
        scene = generate_house(house_seed, house_config, scene_id=name)
        rng = np.random.default_rng([house_seed, 0x0E715])
        found, _ = generate_scene_episodes(scene, source.episodes_per_scene, rng)
        episodes += found
        seeds[name] = house_seed
    return episodes, _HouseLoader(seeds, source.world, source.floors)


# --------------------------------------------------------------------------- the env


class ActionGoalSelector:
    """The training env's goal selector: the goal of the action the policy chose.

    The env sets :attr:`pending_action` at each of its steps; the agent's next request for a
    goal decodes it (:func:`~fsenav.policy.policy_io.decode_action`) and uses it up. A request
    with no action pending (the agent re-choosing within the step because its goal turned out
    unreachable) gets a random explored free cell, like the agent's own fallback.

    Args:
        io: the env's observation/action layout.
    """

    def __init__(self, io: PolicyIOConfig) -> None:
        self.io = io
        self.pending_action: int | None = None
        self._sample = RandomSampleSelector()

    def reset(self) -> None:
        self.pending_action = None

    def select(self, context: GlobalStepContext) -> LongTermGoal:
        action, self.pending_action = self.pending_action, None
        if action is None:
            return self._sample.select(context)
        goal = decode_action(action, context, self.io)
        if goal is None:
            raise NoGoalAvailableError(f"action {action}: no frontier and nothing explored")
        return goal


class GlobalPolicyEnv(gym.Env[dict[str, Any], np.int64]):
    """Choose the next long-term goal of a map-based ObjectNav agent (FSE's global policy).

    ## Description
    Each step hands one long-term goal to a :class:`~fsenav.agent.NavAgent` (ground-truth
    segmentation, Fast Marching local planner) that then acts in the embedded simulator for up
    to ``global_step_interval`` (25) low-level steps. Once the target category is on the map the
    agent heads for it (and STOPs there) whatever the action (paper III.D).

    ## Action Space
    ``fse`` / ``fse-no-frontier-map``: ``Discrete(4)``, the frontier channel (best cost-utility
    first). ``semexp``: ``Discrete(G * G)``, a block of the crop. :meth:`action_masks` gives the
    valid actions (True = valid) and never has zero valid ones: with no valid goal, action 0
    alone is valid and sends the agent to a random explored free cell (or, when there is none,
    lets it turn in place until the next step). An invalid action passed anyway acts like that
    fallback. Layout: :mod:`fsenav.policy.policy_io`.

    ## Observation Space
    ``Dict``: ``map`` (C, P, P) float32 in {0, 1} (the agent-centred crop of the semantic map,
    location channels and, for ``fse``, the 4 frontier channels, max-pooled to ``P``), ``goal``
    ``Discrete(6)`` task id, ``orientation`` ``Discrete(72)`` heading bin.

    ## Rewards
    Summed over the step's low-level steps: ``alpha_d * (d_{t-1} - d_t)`` (geodesic distance
    gained, metres) ``+ alpha_e * (C_t - C_{t-1})`` (smooth coverage gained, m2)
    ``- 0.001`` per low-level step, ``+ success_bonus`` on success (:mod:`fsenav.rl.reward`).
    ``info["reward_terms"]`` holds the step's four sums.

    ## Starting State
    An episode of the training source, its start pose, and the map of the first frame. A reset
    with a seed reseeds the simulator (which then starts its episode cycle at that seed) and
    every later agent seed comes from ``self.np_random``, so the same seed replays the same run.

    ## Episode End
    Terminated when the agent calls STOP (at the target, or wrongly); truncated when the
    simulator's step limit (500 low-level steps) is reached. ``info`` carries the simulator's
    metrics (``success``, ``spl``, ``distance_to_goal``, ...), ``frames`` (low-level steps of
    this step) and ``episode_frames``.

    ## Arguments
    * ``config``: a :class:`GlobalEnvConfig`.
    * ``episodes`` / ``scene_loader``: explicit episodes (tests); by default from
      ``config.episodes``.
    * ``renderer``: a renderer for the simulator (tests); by default its own.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012

    def __init__(
        self,
        config: GlobalEnvConfig | None = None,
        episodes: Sequence[ObjectNavEpisode] | None = None,
        scene_loader: Callable[[str], Scene] | None = None,
        renderer: FrameRenderer | None = None,
    ) -> None:
        self.config = config if config is not None else GlobalEnvConfig()
        if episodes is None or scene_loader is None:
            episodes, scene_loader = load_training_episodes(self.config.episodes)
        self.io = self.config.io
        self.sim = ObjectNavEnv(episodes, scene_loader, self.config.sim, renderer)
        self.selector = ActionGoalSelector(self.io)
        self.agent = NavAgent(self.selector, GroundTruthSegmenter(), self._agent_config())
        grid = self.agent.mapper.global_grid
        self.coverage = CoverageTracker(
            grid.size_cells, grid.cell_m, (grid.origin_x_m, grid.origin_y_m), self.config.reward
        )
        self.observation_space = self.io.observation_space()
        self.action_space = self.io.action_space()
        self._mask = np.ones(self.io.num_actions, bool)
        self._distance_m = 0.0
        self._done = True

    # -- gymnasium API ------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode (``options`` are passed to :meth:`ObjectNavEnv.reset`)."""
        super().reset(seed=seed)
        sim_seed = int(self.np_random.integers(2**31)) if seed is not None else None
        obs, info = self.sim.reset(seed=sim_seed, options=options)
        self.agent.reset(seed=int(self.np_random.integers(2**31)))
        self._perceive(obs)
        self.coverage.reset()
        self._coverage_gain()
        self._distance_m = float(info["distance_to_goal"])
        self._done = False
        return self._observation(), {**info, "frames": 0, "episode_frames": 0}

    def step(
        self, action: np.int64 | int
    ) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Hand ``action`` to the agent's selector and let the agent act until it needs the
        next global decision (or the step's frames are used up, or the episode ends)."""
        if self._done:
            raise RuntimeError("the episode has ended; call reset()")
        if self.agent.request_new_goal():  # False: the target is on the map, the agent heads there
            self.selector.pending_action = int(action)
        sums = np.zeros(4)
        terminated = truncated = False
        info: dict[str, Any] = {}
        frames = 0
        while frames < self.config.global_step_interval:
            obs, _, terminated, truncated, info = self.sim.step(self.agent.decide())
            frames += 1
            self._perceive(obs)
            terms = self._low_level_reward(info, terminated)
            sums += (terms.distance, terms.coverage, terms.time, terms.success)
            if terminated or truncated or self.agent.needs_global_goal():
                break
        self._done = terminated or truncated
        info = {**info, "frames": frames, "episode_frames": int(info["steps"])}
        info["reward_terms"] = dict(
            zip(("distance", "coverage", "time", "success"), sums.tolist(), strict=True)
        )
        return self._observation(), float(sums.sum()), terminated, truncated, info

    def action_masks(self) -> NDArray[np.bool_]:
        """(A,) bool valid actions of the current observation (at least one True)."""
        return self._mask.copy()

    def close(self) -> None:
        self.sim.close()

    # -- internals ----------------------------------------------------------------------------

    def _agent_config(self) -> AgentConfig:
        """The agent's settings (:attr:`GlobalEnvConfig.agent`; the map-level env changes its
        planner's)."""
        return self.config.agent

    def _perceive(self, obs: dict[str, Any]) -> None:
        """Hand the simulator's observation to the agent (the map-level env overrides it)."""
        self.agent.observe(obs)

    def _observation(self) -> dict[str, Any]:
        context = self.agent.global_step_context()
        self._mask = action_mask(context, self.io)
        return build_observation(context, self.io)

    def _coverage_gain(self) -> float:
        pose = self.agent.mapper.agent_pose
        explored = self.agent.mapper.global_map[EXPLORED_CHANNEL]
        return self.coverage.update(explored, pose.x_m, pose.y_m, pose.yaw_rad)

    def _low_level_reward(self, info: dict[str, Any], terminated: bool) -> StepReward:
        distance = float(info["distance_to_goal"])
        terms = step_reward(
            self.config.reward,
            self._distance_m,
            distance,
            self._coverage_gain(),
            bool(terminated and info["success"]),
        )
        self._distance_m = distance
        return terms


def make_global_env(
    config: GlobalEnvConfig, episodes_dir: Path | str | None = None
) -> GlobalPolicyEnv:
    """A :class:`GlobalPolicyEnv` (sets 1 torch thread, as a ``SubprocVecEnv`` worker should).

    Args:
        config: the env settings.
        episodes_dir: overrides ``config.episodes.dataset_dir``.
    """
    torch.set_num_threads(1)
    if episodes_dir is not None:
        config = replace(config, episodes=replace(config.episodes, dataset_dir=str(episodes_dir)))
    return GlobalPolicyEnv(config)
