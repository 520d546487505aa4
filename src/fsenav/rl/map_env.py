"""The map-level training env: :class:`GlobalPolicyEnv` without rendering (2-D visibility sweep).

Design (chosen by measurement, ``fsenav bench train``). A profile of the rendering env (cpu
preset, 160x120 frames, 400 low-level steps under cProfile, one process) puts its time per
low-level step at: local planner 36 % (Fast Marching 22 %, traversable map and collision
window 14 %), rendering 16 %, the mapper's projection 13 %, the smooth-coverage reward 10 % (the
explored area of the whole global map, every step), the target check 7 %, the global step's
frontiers and observation 11 %. A ray-cast renderer for the unchanged mapper (design "a")
could remove at most the 16 %; a sweep written straight into the map (design "b", this
module) removes frame and projection (29 %) and keeps every rule downstream of the map
(frontiers, masks, planner, collisions, reward) literally the same code. On top of it the
env keeps the coverage reward's explored area per changed block (the same rewards, 10 % less),
sweeps each ray only until no row is open or a few samples past its wall (the same evidence),
and lets its planner keep its traversable map (and so its distance field) for up to
:attr:`MapEnvConfig.rebuild_every_steps` plans while no obstacle within
:attr:`MapEnvConfig.rebuild_near_m` of the agent changed. With the sweep in numpy the same
profile of this env put its time per low-level step at: the sweep 39 %, the planner 26 % (Fast
Marching 16 %), the global step's frontiers and observation 15 %, the simulator's step 6 %,
fusion 5 %, the reward 4 %; the sweep is now a compiled loop (:mod:`fsenav.rl.sweep`, 3-4x
less, the same evidence bit for bit), and the rest is the agent's own work, the same code as
in the rendering env: that is why the map-level env costs a few times less CPU per frame than
the rendering env, not 20 times; figures in BENCHMARKS.md.

What the agent sees each low-level step is :func:`fsenav.rl.sweep.sweep_frame`'s 2-D
visibility sweep over the house's :class:`~fsenav.sim.top_down.TopDownLayers` (one ray per
image column), a :class:`~fsenav.mapping.projection.FrameProjection` that
:meth:`fsenav.agent.NavAgent.observe_projection` fuses with the mapper's rules (max over time,
the category evidence rule of ``category_min_frames``).

Motion, collisions, episodes, metrics, reward and episode ends are the rendering env's own:
the simulator (:class:`~fsenav.sim.env.ObjectNavEnv`) runs with a renderer that draws
nothing (:class:`BlankRenderer`), and :class:`MapLevelEnv` overrides only how an observation
reaches the agent and, by default, when its planner rebuilds its map. Simplifications
against rendered frames, each one a difference in the maps or the trajectories:

* the layers' (:mod:`fsenav.sim.top_down`): one occupant per cell, the tallest, solid from
  its base to its top: no floor seen under tables or between chair legs, nothing seen over
  a crown; overhead structure left out; see-through objects hide nothing (a shelf in the
  middle of a room would show what is behind it);
* a cell's face is its tallest vertical face only (a box's corner cell has two), the ray's
  other samples (floor, tops) bin their points where they lie, within 2.5 cm of the surface;
* ground-truth segmentation only;
* the planner keeps its traversable map for up to ``rebuild_every_steps`` (25) plans unless
  the goal or the local window changes, it collides, or an obstacle cell within
  ``rebuild_near_m`` (1 m) of the agent changes: walls seen farther away wait for the next
  rebuild (the trajectories part from the rendering env's sooner; measured by the
  same-action IoU and the SR of ``fsenav bench train``).

Same poses as the rendering env (``fsenav bench train``, 6 tune episodes): explored IoU
0.98, obstacle 0.86 (median).

Optional perception noise (:class:`PerceptionNoiseConfig`, off by default; ``fsenav train
--perception-noise`` takes its rates from ``fsenav seg eval --json``) drops goal-category
evidence and adds persistent false-positive spots.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
from numpy.typing import NDArray

from fsenav.agent import AgentConfig
from fsenav.core.categories import EXPLORED_CHANNEL, category_id, goal_category_name
from fsenav.core.errors import FsenavError
from fsenav.core.geometry import pose_from_gps_compass
from fsenav.core.observations import CameraConfig
from fsenav.mapping.projection import CellBox, FrameProjection
from fsenav.rl.global_env import GlobalEnvConfig, GlobalPolicyEnv
from fsenav.rl.sweep import SweepSamples, camera_rays, sweep_frame
from fsenav.sim.episodes import ObjectNavEpisode
from fsenav.sim.navigability import NavGrid
from fsenav.sim.renderer import RenderedFrame
from fsenav.sim.scene import Scene
from fsenav.sim.top_down import TopDownLayers

SimKind = Literal["map", "render"]
SIM_KINDS: tuple[SimKind, ...] = ("map", "render")
"""The training worlds of ``fsenav train --sim``: ``map`` (this module) or ``render``."""


class UnknownSimError(FsenavError, ValueError):
    """A training world name that is not one of :data:`SIM_KINDS`, or one that cannot hold
    the houses asked for (the map-level world and several storeys)."""


@dataclass(frozen=True)
class PerceptionNoiseConfig:
    """Segmentation errors of the map-level env (defaults: none).

    ``fsenav train --perception-noise`` takes both rates from a ``fsenav seg eval --json``
    output (:meth:`fsenav.perception.seg_train.SegEvalResult.perception_noise`): measured on
    sampled views of houses, not along the agent's path, and one rate for every goal category.
    The committed segmenter on the zoned tune split: goal miss 0.186, false-positive frames
    0.158. The second overstates what reaches the map: a frame's false blob is mostly a
    one-view error that the mapper's ``category_min_frames`` rule drops, while this model's
    spots persist; matching the false goals per episode on the learned agent's maps is the
    calibration still to do.
    """

    goal_miss_rate: float = 0.0
    """Probability that one frame's category points of the episode's goal category are lost
    (measured: the share of frames showing a goal category that the segmenter misses)."""
    false_positive_rate: float = 0.0
    """Probability per frame of a new false-positive spot of a random goal category on a
    random visible floor sample; a spot is drawn again in every later frame that sees it
    (measured: the share of frames that are a false positive of any goal category)."""
    false_positive_radius_cells: int = 2
    """Half-size of a false-positive blob (a square of ``2 r + 1`` cells)."""

    def __post_init__(self) -> None:
        for name in ("goal_miss_rate", "false_positive_rate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise FsenavError(f"PerceptionNoiseConfig.{name} must lie in [0, 1]")

    @property
    def enabled(self) -> bool:
        return self.goal_miss_rate > 0.0 or self.false_positive_rate > 0.0


@dataclass(frozen=True)
class MapEnvConfig:
    """Settings of the sweep (the env's other settings are its :class:`GlobalEnvConfig`)."""

    columns: int | None = None
    """Rays per frame; None = one per image column of the camera (its width)."""
    step_cells: float = 0.5
    """Ray sampling step along the ground, in map cells; at most one layer cell
    (``1 / layer_subcells``), or rays step over thin walls."""
    layer_subcells: int = 2
    """House layer cells per map cell edge (2: 2.5 cm layer cells for 5 cm map cells).
    Finer layers keep chair legs and a cell's occupant nearer its true outline: same-pose
    obstacle IoU 0.71 with 1, 0.83 with 2 on 4 tune episodes, at the same ray samples."""
    rebuild_every_steps: int = 25
    """The agent's planner rebuilds its traversable map every this many plans
    (:attr:`fsenav.planning.PlannerConfig.rebuild_every_steps`; 1: every plan, as in the
    rendering env), and sooner where :attr:`rebuild_near_m` says so. Fast Marching after
    each rebuild was the largest cost once frames were gone. With 5 and no near check, the
    committed fse policy ran out of its 500 steps on tune episode house_3000000_001 (reached
    in 433 with 1); 25 with the 1 m check reaches all 4 SR episodes of ``fsenav bench
    train``, as 1 does."""
    rebuild_near_m: float | None = 1.0
    """Between rebuilds, the planner rebuilds all the same once an obstacle cell within this
    distance of the agent (Chebyshev) changed
    (:attr:`fsenav.planning.PlannerConfig.rebuild_near_m`; None: only every
    ``rebuild_every_steps``): what the agent is about to walk into is never ignored, walls
    seen far away wait for the next rebuild."""
    see_through_categories: tuple[str, ...] = ("bookshelf",)
    """Objects whose insides the camera sees into (open shelves): their cells add points to
    every row still open but hide nothing behind them (the shelf's back stands at a wall).
    Same-pose obstacle IoU of the one tune episode of 6 facing a bookshelf 0.83 -> 0.86."""
    noise: PerceptionNoiseConfig = field(default_factory=PerceptionNoiseConfig)
    """Optional segmentation errors."""

    def __post_init__(self) -> None:
        for name in self.see_through_categories:
            try:
                category_id(name)
            except ValueError:
                raise FsenavError(
                    f"MapEnvConfig.see_through_categories: unknown category {name!r}"
                ) from None
        if self.layer_subcells < 1:
            raise FsenavError(
                f"MapEnvConfig.layer_subcells must be >= 1, got {self.layer_subcells}"
            )
        if not 0.0 < self.step_cells * self.layer_subcells <= 1.0:
            raise FsenavError(
                f"MapEnvConfig.step_cells must lie in (0, 1 / layer_subcells = "
                f"{1.0 / self.layer_subcells:g}] map cells, got {self.step_cells}"
            )
        if self.rebuild_every_steps < 1:
            raise FsenavError(
                f"MapEnvConfig.rebuild_every_steps must be >= 1, got {self.rebuild_every_steps}"
            )
        if self.rebuild_near_m is not None and self.rebuild_near_m < 0.0:
            raise FsenavError(
                f"MapEnvConfig.rebuild_near_m must be >= 0 or None, got {self.rebuild_near_m}"
            )


class BlankRenderer:
    """A :class:`~fsenav.sim.env.FrameRenderer` that draws nothing (all-zero frames).

    The map-level env never reads the frames; the simulator still returns them, at the
    camera's size, so its observation space and checks hold.
    """

    def __init__(self, camera: CameraConfig) -> None:
        h, w = camera.height_px, camera.width_px
        self._frame = RenderedFrame(
            rgb=np.zeros((h, w, 3), np.uint8),
            depth_m=np.zeros((h, w), np.float32),
            instance_id=np.zeros((h, w), np.int32),
        )
        for arr in (self._frame.rgb, self._frame.depth_m, self._frame.instance_id):
            arr.flags.writeable = False

    def load_scene(self, scene: Scene) -> None:
        """Nothing to upload."""

    def render(
        self, position_xyz: tuple[float, float, float] | NDArray[np.floating], heading_rad: float
    ) -> RenderedFrame:
        return self._frame


def _apply_noise(
    frame: FrameProjection,
    samples: SweepSamples,
    goal_index: int,
    noise: PerceptionNoiseConfig,
    rng: np.random.Generator,
    spots: list[tuple[int, int, int]],
) -> FrameProjection:
    """Drop the goal category's evidence and/or add false-positive blobs (copies).

    A false positive is a spot (global cell and category) made on a random visible floor
    sample at ``false_positive_rate`` per frame and kept in ``spots`` for the episode: a
    misclassified place stays misclassified each time it is seen again, so it can pass the
    mapper's evidence rule as the learned segmenter's persistent errors do.
    """
    categories = frame.categories
    present = set(frame.present_categories)
    box = frame.box
    if noise.goal_miss_rate > 0 and goal_index in present and rng.random() < noise.goal_miss_rate:
        categories = categories.copy()
        categories[goal_index] = False
        present.discard(goal_index)
    if noise.false_positive_rate > 0 and rng.random() < noise.false_positive_rate:
        visible = samples.floor_cells
        if visible.size:
            cell = int(visible[rng.integers(visible.size)])
            ci, cj = divmod(cell, box.shape[1])
            goals = [category_id(goal_category_name(k)) - 1 for k in range(6)]
            spots.append((box.i0 + ci, box.j0 + cj, int(rng.choice(goals))))
    r = noise.false_positive_radius_cells
    for gi, gj, c in spots:
        li, lj = gi - box.i0, gj - box.j0
        if not (0 <= li < box.shape[0] and 0 <= lj < box.shape[1] and frame.explored[li, lj]):
            continue
        if categories is frame.categories:
            categories = categories.copy()
        categories[c, max(li - r, 0) : li + r + 1, max(lj - r, 0) : lj + r + 1] = True
        present.add(c)
    if categories is frame.categories:
        return frame
    return FrameProjection(
        frame.box, frame.obstacle, frame.explored, categories, tuple(sorted(present))
    )


class MapLevelEnv(GlobalPolicyEnv):
    """:class:`GlobalPolicyEnv` whose agent sees a 2-D visibility sweep instead of frames.

    Same observation space, action space, masks, reward terms, episode ends, houses, episodes,
    dynamics and collisions as :class:`GlobalPolicyEnv` (it is one, with a
    :class:`BlankRenderer` and its own :meth:`_perceive`); what the map holds after each step
    is computed as the module docstring describes. See :class:`GlobalPolicyEnv` for the
    gymnasium sections.

    Args:
        config: the env settings (those of the rendering env; the camera's size sets the rays).
        episodes / scene_loader: explicit episodes (tests); by default from ``config.episodes``.
        map_config: the sweep's settings.
    """

    def __init__(
        self,
        config: GlobalEnvConfig | None = None,
        episodes: Sequence[ObjectNavEpisode] | None = None,
        scene_loader: Callable[[str], Scene] | None = None,
        map_config: MapEnvConfig | None = None,
    ) -> None:
        config = config if config is not None else GlobalEnvConfig()
        self.map_config = map_config if map_config is not None else MapEnvConfig()
        super().__init__(config, episodes, scene_loader, BlankRenderer(config.sim.camera))
        mapper = self.config.mapper
        self._projection = mapper.projection
        intrinsics = self.config.agent.processing_intrinsics
        columns = self.map_config.columns or intrinsics.width_px
        camera = self.config.sim.camera
        self.rays = camera_rays(  # one per image column (or ``map_config.columns``)
            intrinsics,
            columns,
            mapper.vision_range_m,
            self.map_config.step_cells * mapper.cell_m,
            camera.min_depth_m,
            mapper.max_depth_m,
        )
        self._layers: dict[str, TopDownLayers] = {}
        self.see_through_ids = tuple(
            category_id(name) for name in self.map_config.see_through_categories
        )  # 1-based category ids
        n = self.coverage.counts.shape[0]
        self._area_m2 = np.zeros((n, n), np.float64)
        self._changed: CellBox | None = None
        self._false_spots: list[tuple[int, int, int]] = []

    def _agent_config(self) -> AgentConfig:
        """The rendering env's agent with this env's planner rebuild interval (the agent's
        own planner from its first episode on: a planner swapped in after construction would
        be undone by the agent's reset)."""
        agent = self.config.agent
        planner = replace(
            agent.planner,
            rebuild_every_steps=self.map_config.rebuild_every_steps,
            rebuild_near_m=self.map_config.rebuild_near_m,
        )
        return replace(agent, planner=planner)

    def layers(self) -> TopDownLayers:
        """The current house's top-down layers (built once per house)."""
        scene = self.sim.scene
        found = self._layers.get(scene.scene_id)
        if found is None:
            navgrid: NavGrid = self.sim.navgrid
            found = TopDownLayers.from_scene(
                scene,
                navgrid,
                self._projection.obstacle_max_height_m,
                self.map_config.layer_subcells,
            )
            self._layers[scene.scene_id] = found
            while len(self._layers) > self.config.sim.scene_cache_size:
                self._layers.pop(next(iter(self._layers)))
        return found

    def _perceive(self, obs: dict[str, Any]) -> None:
        pose = pose_from_gps_compass(
            np.asarray(obs["gps"]).reshape(-1), float(np.asarray(obs["compass"]).reshape(-1)[0])
        )
        episode = self.sim.episode
        start = episode.start_position
        frame, samples = sweep_frame(
            self.layers(),
            (float(start[0]), float(start[2])),
            episode.start_heading_rad,
            pose,
            self.rays,
            self.agent.mapper.global_grid,
            self._projection,
            self.config.mapper.num_categories,
            open_ids=self.see_through_ids,
        )
        if self.agent.state.map_version == 0:  # a new episode: the map was reset
            self._area_m2.fill(0.0)
            self._false_spots.clear()
        task = int(np.asarray(obs["objectgoal"]).reshape(-1)[0])
        noise = self.map_config.noise
        if noise.enabled:
            goal_index = category_id(goal_category_name(task)) - 1
            frame = _apply_noise(
                frame, samples, goal_index, noise, self.np_random, self._false_spots
            )
        self.agent.observe_projection(frame, pose, task)
        self._changed = frame.box

    def _coverage_gain(self) -> float:
        """The rendering env's coverage gain, with the explored area per coarse cell updated
        only where this step's frame could change it (the same numbers, without summing the
        whole global map every step)."""
        box = self._changed
        if box is not None:
            b = self.coverage.block_cells
            bi0, bj0 = box.i0 // b, box.j0 // b
            bi1, bj1 = -(-box.i1 // b), -(-box.j1 // b)
            explored = self.agent.mapper.global_map[EXPLORED_CHANNEL]
            part = explored[bi0 * b : bi1 * b, bj0 * b : bj1 * b] > 0
            blocks = part.reshape(bi1 - bi0, b, bj1 - bj0, b).sum(axis=(1, 3))
            self._area_m2[bi0:bi1, bj0:bj1] = blocks * self.coverage.map_cell_m**2
            self._changed = None
        pose = self.agent.mapper.agent_pose
        return self.coverage.update_with_area(self._area_m2, pose.x_m, pose.y_m, pose.yaw_rad)


def make_env(
    config: GlobalEnvConfig,
    sim: str = "render",
    episodes_dir: Path | str | None = None,
    map_config: MapEnvConfig | None = None,
) -> GlobalPolicyEnv:
    """The training env of world ``sim`` (what ``SubprocVecEnv`` workers call; 1 torch thread).

    Raises:
        UnknownSimError: ``sim`` is not one of :data:`SIM_KINDS`.
    """
    check_sim(sim)
    torch.set_num_threads(1)
    if episodes_dir is not None:
        config = replace(config, episodes=replace(config.episodes, dataset_dir=str(episodes_dir)))
    if sim == "map":
        return MapLevelEnv(config, map_config=map_config)
    return GlobalPolicyEnv(config)


def check_sim(sim: str, floors: int = 1) -> SimKind:
    """``sim`` as a :data:`SimKind`, or a one-line error naming the choices (or, for houses of
    ``floors`` storeys in the map-level env, which draws one storey's layers, naming
    ``--sim render``)."""
    if sim == "render":
        return "render"
    if sim != "map":
        raise UnknownSimError(f"unknown training world --sim {sim!r}; expected one of: map, render")
    if floors != 1:
        raise UnknownSimError(
            f"--floors {floors}: the map-level world (--sim map) draws one storey's top-down "
            "layers; use --sim render for multi-storey houses"
        )
    return "map"
