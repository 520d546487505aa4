"""GlobalPolicyEnv keeps the gymnasium contract; masks follow the frontiers; fallbacks hold."""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import replace

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from fsenav.agent import AgentConfig
from fsenav.policy.base import NoGoalAvailableError
from fsenav.policy.policy_io import PolicyIOConfig, action_mask, decode_action, max_pool
from fsenav.rl.global_env import (
    ActionGoalSelector,
    EpisodeSourceConfig,
    GlobalEnvConfig,
    GlobalPolicyEnv,
    TrainSplitError,
    load_training_episodes,
)


def test_check_env_passes(debug_config: GlobalEnvConfig) -> None:
    """gymnasium's env checker accepts the env (Dict observation, seeded resets)."""
    env = GlobalPolicyEnv(debug_config)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)
    env.close()


def test_observation_layout(fse_env: GlobalPolicyEnv) -> None:
    """fse: map (24, 40, 40) = 18 semantic + 2 location + 4 frontier channels pooled 160 -> 40;
    goal a task id, orientation a bin in 0..71; the frontier channels hold at most one 1 each."""
    obs, _ = fse_env.reset(seed=3)
    assert obs["map"].shape == (24, 40, 40) and obs["map"].dtype == np.float32
    assert fse_env.observation_space.contains(obs)
    frontier = obs["map"][20:]
    assert (frontier.reshape(4, -1).sum(axis=1) <= 1).all()


def _rollout(env: GlobalPolicyEnv, seed: int, steps: int) -> list[tuple]:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = []
    for _ in range(steps):
        mask = env.action_masks()
        action = int(rng.choice(np.flatnonzero(mask)))
        obs, reward, term, trunc, info = env.step(action)
        trace.append((action, reward, info["frames"], obs["map"].sum(), term, trunc))
        if term or trunc:
            obs, _ = env.reset()
    return trace


def test_same_seed_same_run(fse_env: GlobalPolicyEnv) -> None:
    """Two runs from the same seed give identical actions, rewards, frames and maps."""
    assert _rollout(fse_env, 11, 6) == _rollout(fse_env, 11, 6)


def test_masks_follow_frontier_validity_and_never_empty(fse_env: GlobalPolicyEnv) -> None:
    """action_masks() equals the candidates' validity mask when any is valid, else only action
    0; it is never all False; each step takes 1..25 frames."""
    fse_env.reset(seed=5)
    for _ in range(8):
        mask = fse_env.action_masks()
        cands = fse_env.agent.global_step_context().candidates
        assert mask.any()
        if cands.mask.any():
            np.testing.assert_array_equal(mask, cands.mask)
        else:
            np.testing.assert_array_equal(mask, [True, False, False, False])
        _, _, term, trunc, info = fse_env.step(int(np.flatnonzero(mask)[0]))
        assert 1 <= info["frames"] <= 25
        if term or trunc:
            fse_env.reset()


def test_no_valid_frontier_falls_back_to_a_random_free_goal(fse_env: GlobalPolicyEnv) -> None:
    """NoFrontier: with every candidate invalid, the mask keeps action 0 only and action 0 gives
    a random goal on the explored free map (kind "sample") inside the explored area."""
    fse_env.reset(seed=2)
    ctx = fse_env.agent.global_step_context()
    empty = replace(ctx.candidates, mask=np.zeros_like(ctx.candidates.mask))
    ctx = replace(ctx, candidates=empty)
    io = fse_env.io
    np.testing.assert_array_equal(action_mask(ctx, io), [True, False, False, False])
    goal = decode_action(0, ctx, io)
    assert goal is not None and goal.kind == "sample"
    li, lj = goal.cells_global_ij[0] - np.asarray(ctx.local_offset_ij)
    assert ctx.explored[li, lj] and not ctx.obstacle[li, lj]


def test_nothing_explored_gives_no_goal(fse_env: GlobalPolicyEnv) -> None:
    """NothingExplored: no frontier and no explored free cell -> no goal (the agent turns)."""
    fse_env.reset(seed=2)
    ctx = fse_env.agent.global_step_context()
    empty = replace(ctx.candidates, mask=np.zeros_like(ctx.candidates.mask))
    ctx = replace(ctx, candidates=empty, explored=np.zeros_like(ctx.explored))
    assert decode_action(0, ctx, fse_env.io) is None


def test_the_env_selector_uses_the_pending_action_once(fse_env: GlobalPolicyEnv) -> None:
    """The env's goal selector answers the agent's first request with the goal of the pending
    action, a later one in the same step with a random explored free cell ("sample"), and
    with NoGoalAvailableError when the action has no goal (the agent then turns)."""
    fse_env.reset(seed=5)
    ctx = fse_env.agent.global_step_context()
    selector = ActionGoalSelector(fse_env.io)
    action = int(np.flatnonzero(fse_env.action_masks())[0])
    expected = decode_action(action, ctx, fse_env.io)
    selector.pending_action = action
    goal = selector.select(ctx)
    assert expected is not None and goal.kind == "frontier" and goal.frontier_index == action
    np.testing.assert_array_equal(goal.cells_global_ij, expected.cells_global_ij)
    assert selector.pending_action is None
    assert selector.select(ctx).kind == "sample"
    empty = replace(ctx.candidates, mask=np.zeros_like(ctx.candidates.mask))
    nothing = replace(ctx, candidates=empty, explored=np.zeros_like(ctx.explored))
    selector.pending_action = 0
    with pytest.raises(NoGoalAvailableError):
        selector.select(nothing)


def test_semexp_layout(debug_config: GlobalEnvConfig) -> None:
    """semexp: 20 map channels (no frontier map), Discrete(8 * 8) goals, valid blocks have
    non-obstacle centres inside the window; the ablation keeps 4 frontier actions."""
    env = GlobalPolicyEnv(replace(debug_config, method="semexp"))
    obs, _ = env.reset(seed=0)
    assert obs["map"].shape == (20, 40, 40) and env.action_space.n == 64
    mask = env.action_masks()
    assert mask.any() and 0 < mask.sum() <= 64
    _, _, _, _, info = env.step(int(np.flatnonzero(mask)[0]))
    assert info["frames"] >= 1
    env.close()
    ablation = replace(debug_config, method="fse-no-frontier-map").io
    assert ablation.num_map_channels == 20 and ablation.num_actions == 4


def test_evaluation_splits_are_refused() -> None:
    """Training never reads the val or test split."""
    for split in ("val", "test"):
        with pytest.raises(TrainSplitError, match=split):
            load_training_episodes(EpisodeSourceConfig(split=split))


def test_the_policy_goal_is_followed_after_a_reached_goal(fse_env: GlobalPolicyEnv) -> None:
    """Every global step follows the frontier the action chose, also the step right after the
    previous goal was reached (a stale "reached" plan must not swap it for a random goal)."""
    fse_env.reset(seed=7)
    reached = followed_after_reached = 0
    for _ in range(30):
        mask = fse_env.action_masks()
        agent = fse_env.agent
        if not agent.request_new_goal() or not mask[1:].any():
            _, _, term, trunc, _ = fse_env.step(0)
        else:
            action = int(np.flatnonzero(mask)[-1])
            expected = decode_action(action, agent.global_step_context(), fse_env.io)
            was_reached = agent.snapshot.plan is not None and agent.snapshot.plan.reached_goal
            _, _, term, trunc, _ = fse_env.step(action)
            goal = fse_env.agent.snapshot.goal
            assert goal is not None and expected is not None
            if goal.kind != "object":
                np.testing.assert_array_equal(goal.cells_global_ij, expected.cells_global_ij)
                followed_after_reached += was_reached
        plan = fse_env.agent.snapshot.plan
        reached += plan is not None and plan.reached_goal
        if term or trunc:
            fse_env.reset()
    assert reached > 0 and followed_after_reached > 0


def test_max_pool_keeps_every_blocks_maximum() -> None:
    """Pooling by 4 equals the maximum over each 4 x 4 block, channel by channel; pool 1 is
    the identity."""
    rng = np.random.default_rng(0)
    maps = rng.random((3, 16, 24)).astype(np.float32)
    pooled = max_pool(maps, 4)
    assert pooled.shape == (3, 4, 6) and pooled.dtype == np.float32
    for c, i, j in [(0, 0, 0), (1, 3, 5), (2, 2, 1)]:
        assert pooled[c, i, j] == maps[c, 4 * i : 4 * i + 4, 4 * j : 4 * j + 4].max()
    assert max_pool(maps, 1) is maps


PINNED_ROLLOUTS: dict[str, tuple[tuple[int, ...], list[int], float, str]] = {
    "fse": (
        (3, 8, 13, 21),
        [14, 8, 14, 4, 21, 3, 16, 15, 5, 12, 9, 1, 22, 8, 18, 19, 12, 11, 25, 20, 24, 8, 7, 10]
        + [7, 25, 25, 25, 1],
        25.849714,
        "023374806ba5bdba",
    ),
    "semexp": ((4, 9), [25, 21, 25, 1, 18, 10, 25, 25, 24], 12.713316, "41fe6166c1eb5c00"),
}
"""Per method: reset seeds, frames of every step, the summed reward and a digest of every
observation, mask, action, reward, reward term and episode end, recorded before the env
drove the agent through a goal selector."""


@pytest.mark.parametrize("method", sorted(PINNED_ROLLOUTS))
def test_pinned_rollouts(debug_config: GlobalEnvConfig, method: str) -> None:
    """Whole debug episodes (seeded resets, seeded random valid actions) give exactly the
    recorded observations, masks, rewards and episode ends (a refactoring guard)."""
    seeds, expected_frames, expected_reward, expected_digest = PINNED_ROLLOUTS[method]
    env = GlobalPolicyEnv(replace(debug_config, method=method))
    digest = hashlib.sha256()
    frames: list[int] = []
    total = 0.0
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(30):
            mask = env.action_masks()
            digest.update(obs["map"].tobytes())
            digest.update(mask.tobytes())
            digest.update(repr((int(obs["goal"]), int(obs["orientation"]))).encode())
            action = int(rng.choice(np.flatnonzero(mask)))
            obs, reward, term, trunc, info = env.step(action)
            terms = sorted(info["reward_terms"].items())
            digest.update(repr((action, reward, term, trunc, info["frames"], terms)).encode())
            frames.append(info["frames"])
            total += reward
            if term or trunc:
                break
        digest.update(obs["map"].tobytes())
    env.close()
    assert frames == expected_frames
    assert round(total, 6) == expected_reward
    assert digest.hexdigest()[:16] == expected_digest


def test_presets_read_the_shared_defaults() -> None:
    """The global step interval is the agent's (25); the paper preset's pooling and goal grid
    are the policy layout's defaults (2, 16); the defaults are the cpu preset (4, 12)."""
    cpu, paper = GlobalEnvConfig.preset("cpu"), GlobalEnvConfig.preset("paper")
    assert cpu.global_step_interval == AgentConfig().global_step_interval == 25
    assert cpu.agent.global_step_interval == 25
    assert (paper.pool, paper.semexp_grid) == (PolicyIOConfig().pool, PolicyIOConfig().semexp_grid)
    assert (paper.pool, paper.semexp_grid) == (2, 16)
    assert cpu == GlobalEnvConfig() and (cpu.pool, cpu.semexp_grid) == (4, 12)
    assert paper.io == PolicyIOConfig(method="fse", pool=2, semexp_grid=16)
