"""What a choice among the top-k frontiers can win in a world: fixed choosers, one oracle.

FSE's global policy only picks one of the top-4 cost-utility frontiers; the agent's mapper,
planner and STOP rule do the rest. So before training, ask the world how much that choice
matters. :func:`run_headroom` plays the global-policy env (the training env) with three fixed
choosers and reports SR / SPL / frames of each:

* ``top1``: always the best cost-utility frontier (FSE without the policy);
* ``random``: a uniformly random valid frontier (what an untrained policy does, roughly);
* ``policy``: a trained policy's choice (``--checkpoint PATH``), to see where it lies between;
* ``oracle``: the valid frontier with the shortest *true* geodesic distance to the goal. It
  reads the simulator's goal distance field, which no policy sees, so a learned chooser can
  approach it but not beat it by more than chance: ``oracle - top1`` bounds what the learned
  policy can add in this world, and ``oracle`` bounds its SR;
* ``oracle-path``: the valid frontier on the shortest true walk *from the agent* to the goal
  (agent -> frontier -> goal). ``oracle`` ignores how far the frontier is, so when the frontier
  nearest the goal changes between global steps it may cross the house back and forth;
  ``oracle-path`` does not, so the better of the two is the tighter bound.

In a ``semexp`` env the actions are SemExp's ``G x G`` goal grid instead: ``random`` is a
random valid block (a random sample on the local map), ``oracle`` the block nearest the goal
(the teacher of a cloned SemExp policy), and ``top1`` has no meaning (blocks are not ranked).
"""

from __future__ import annotations

import math
import multiprocessing as mp
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
import torch
from numpy.typing import NDArray

from fsenav.core.geometry import episodic_to_world
from fsenav.policy.learned import LearnedFrontierSelector, LearnedSemExpSelector
from fsenav.policy.policy_io import valid_action_goals
from fsenav.rl.global_env import EpisodeSourceConfig, GlobalEnvConfig, GlobalPolicyEnv
from fsenav.rl.map_env import check_sim, make_env
from fsenav.sim.navigability import NavGrid

Chooser = Literal["top1", "random", "oracle", "oracle-path", "policy"]
CHOOSERS: tuple[Chooser, ...] = ("top1", "random", "oracle", "oracle-path", "policy")


@dataclass(frozen=True)
class HeadroomConfig:
    """Which env and episodes :func:`run_headroom` plays."""

    env: GlobalEnvConfig = field(default_factory=lambda: GlobalEnvConfig.preset("cpu"))
    """The global-policy env (its ``episodes`` say which houses; never val/test)."""
    choosers: tuple[Chooser, ...] = ("top1", "random", "oracle")
    """Choosers to run, each over every episode of the source."""
    policy_checkpoint: str | None = None
    """An exported policy of the env's method for the ``policy`` chooser (its argmax over the
    valid actions), to set a trained policy beside the fixed choosers."""
    seed: int = 0
    """Seed of the random chooser and of the env resets."""
    sim: str = "render"
    """The world played: ``render`` (the rendering env) or ``map`` (the map-level training
    env, :class:`~fsenav.rl.map_env.MapLevelEnv`: several times cheaper, so a policy trained
    there is quickly set beside the fixed choosers in the world it learned in)."""

    def __post_init__(self) -> None:
        check_sim(self.sim)


@dataclass(frozen=True)
class ChooserResult:
    """Mean outcome of one chooser over the episodes."""

    chooser: str
    episodes: int
    success: float
    spl: float
    frames: float
    timeouts: int
    wrong_stops: int
    not_top1: float
    """Fraction of its decisions that were not the top-1 frontier (``nan`` on SemExp's
    unranked goal grid)."""


def global_cell_to_world(env: GlobalPolicyEnv, i: float, j: float) -> tuple[float, float]:
    """World ``(x, z)`` metres of global map cell ``(i, j)`` in the env's current episode.

    The map frame is the episode's start frame (``x`` forward, ``y`` left; Habitat's ``gps``
    is ``[forward, right]``), so this inverts :func:`fsenav.core.geometry.world_to_episodic`.
    """
    x, y = env.agent.mapper.global_grid.ij_to_xy(i, j)
    episode = env.sim.episode
    start = list(episode.start_position)
    world, _ = episodic_to_world([x, -y], 0.0, start, episode.start_heading_rad)
    return float(world[0]), float(world[2])


def candidate_goal_distances(env: GlobalPolicyEnv) -> NDArray[np.float64]:
    """(A,) true geodesic distance (m) from each valid action's goal to the object goal.

    ``fse`` / ``fse-no-frontier-map``: each valid frontier candidate's cell; ``semexp``: each
    valid block centre of the goal grid (its teacher is the block nearest the object, seen or
    not). Invalid actions and goals off the navigable floor get ``inf``. Privileged: it reads
    the simulator's episode and goal distance field.
    """
    out = np.full(env.io.num_actions, np.inf)
    actions, cells = valid_action_goals(env.agent.global_step_context(), env.io)
    if len(actions):
        xz = [global_cell_to_world(env, float(i), float(j)) for i, j in cells]
        out[actions] = env.sim.goal_distance_field.at_many(np.asarray(xz, np.float64))
    return out


def candidate_path_distances(env: GlobalPolicyEnv) -> NDArray[np.float64]:
    """(A,) true geodesic length (m) of the walk agent -> each valid candidate -> object goal.

    :func:`candidate_goal_distances` plus the geodesic from the agent's true position to the
    candidate on the storey's navigable grid (``inf`` where either leg has no path).
    Privileged, like it.
    """
    out = candidate_goal_distances(env)
    actions, cells = valid_action_goals(env.agent.global_step_context(), env.io)
    if len(actions):
        here = env.sim.agent_state.position
        grid = env.sim.walkable
        if not isinstance(grid, NavGrid):
            grid = grid.levels[env.sim.floor]
        field = grid.distance_field_to_points(
            np.asarray([[float(here[0]), float(here[2])]]), snap_m=0.5
        )
        xz = [global_cell_to_world(env, float(i), float(j)) for i, j in cells]
        out[actions] += field.at_many(np.asarray(xz, np.float64))
    return out


def _choose(chooser: Chooser, env: GlobalPolicyEnv, rng: np.random.Generator, policy: Any) -> int:
    valid = np.flatnonzero(env.action_masks())
    if chooser == "top1":
        return int(valid[0])
    if chooser == "random":
        return int(rng.choice(valid))
    if chooser == "policy":
        return int(policy.action(env.agent.global_step_context()))
    if chooser == "oracle-path":
        return oracle_action(env, candidate_path_distances(env))
    return oracle_action(env)


def oracle_action(env: GlobalPolicyEnv, distances: NDArray[np.float64] | None = None) -> int:
    """The valid frontier nearest the goal by true geodesic distance (the first valid action
    if no candidate is on the navigable floor); ``distances`` saves recomputing
    :func:`candidate_goal_distances`."""
    if distances is None:
        distances = candidate_goal_distances(env)
    if np.isfinite(distances).any():
        return int(np.argmin(distances))
    return int(np.flatnonzero(env.action_masks())[0])


def play_chooser(
    chooser: Chooser,
    config: HeadroomConfig,
    progress: Callable[[], None] | None = None,
    env: GlobalPolicyEnv | None = None,
) -> ChooserResult:
    """Play every episode of ``config.env.episodes`` with one chooser.

    Args:
        chooser: ``top1``, ``random`` or ``oracle``.
        config: env and seed.
        progress: called after each episode.
        env: an env to use instead of building one from ``config.env`` (tests).
    """
    if chooser not in CHOOSERS:
        raise ValueError(f"unknown chooser {chooser!r}; known: {', '.join(CHOOSERS)}")
    if chooser == "top1" and config.env.method == "semexp":
        raise ValueError("the top1 chooser needs ranked frontier actions; semexp has a goal grid")
    policy = None
    if chooser == "policy":
        if config.policy_checkpoint is None:
            raise ValueError("the policy chooser needs HeadroomConfig.policy_checkpoint")
        semexp = config.env.method == "semexp"
        policy = (LearnedSemExpSelector if semexp else LearnedFrontierSelector)(
            config.policy_checkpoint
        )
    own = env is None
    env = make_env(config.env, config.sim) if env is None else env
    rng = np.random.default_rng(config.seed)
    success, spl, frames = [], [], []
    timeouts = wrong = decisions = not_top1 = 0
    try:
        for k in range(len(env.sim.episodes)):
            env.reset(seed=config.seed + k, options={"episode_index": k})
            done = False
            info: dict[str, object] = {}
            while not done:
                action = _choose(chooser, env, rng, policy)
                decisions += 1
                not_top1 += int(action != int(np.flatnonzero(env.action_masks())[0]))
                _, _, terminated, truncated, info = env.step(action)
                done = terminated or truncated
            success.append(float(info["success"]))  # type: ignore[arg-type]
            spl.append(float(info["spl"]))  # type: ignore[arg-type]
            frames.append(float(info["episode_frames"]))  # type: ignore[arg-type]
            timeouts += int(truncated and not terminated)
            wrong += int(terminated and not info["success"])
            if progress is not None:
                progress()
    finally:
        if own:
            env.close()
    return ChooserResult(
        chooser=chooser,
        episodes=len(success),
        success=float(np.mean(success)),
        spl=float(np.mean(spl)),
        frames=float(np.mean(frames)),
        timeouts=timeouts,
        wrong_stops=wrong,
        not_top1=not_top1 / max(decisions, 1) if env.io.uses_frontier_actions else float("nan"),
    )


def _play_in_worker(args: tuple[Chooser, HeadroomConfig]) -> ChooserResult:
    torch.set_num_threads(1)
    return play_chooser(*args)


def run_headroom(config: HeadroomConfig, processes: int = 2) -> list[ChooserResult]:
    """Every chooser of ``config``, one per subprocess (at most ``processes`` at a time)."""
    jobs = [(c, config) for c in config.choosers]
    if processes <= 1 or len(jobs) == 1:
        return [play_chooser(c, config) for c, _ in jobs]
    with mp.get_context("spawn").Pool(min(processes, len(jobs))) as pool:
        return list(pool.imap(_play_in_worker, jobs))


def headroom_env(
    source: EpisodeSourceConfig, base: GlobalEnvConfig | None = None
) -> GlobalEnvConfig:
    """The ``cpu`` training env on other episodes (what ``fsenav headroom`` plays)."""
    env = base if base is not None else GlobalEnvConfig.preset("cpu")
    return replace(env, episodes=source)


def format_table(results: Sequence[ChooserResult]) -> str:
    """A Markdown table of the results, with the oracle's margin over top-1 below it."""
    lines = [
        "| chooser | episodes | SR | SPL | frames | time-outs | wrong STOPs | not top-1 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(
            f"| {r.chooser} | {r.episodes} | {r.success:.3f} | {r.spl:.3f} | {r.frames:.0f} "
            f"| {r.timeouts} | {r.wrong_stops} | "
            f"{'-' if math.isnan(r.not_top1) else f'{r.not_top1:.2f}'} |"
        )
    by = {r.chooser: r for r in results}
    for name in ("oracle", "oracle-path"):
        if name in by and "top1" in by:
            o, t = by[name], by["top1"]
            lines.append(
                f"\n{name} - top1: SR {o.success - t.success:+.3f}, SPL {o.spl - t.spl:+.3f}, "
                f"frames {o.frames - t.frames:+.0f}"
            )
    return "\n".join(lines)
