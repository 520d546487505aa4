"""The headroom choosers: map cells land on the right world spot; the oracle reads true
geodesic distances; each chooser's run adds up."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fsenav.policy.policy_io import decode_action, raw_action_mask, valid_action_goals
from fsenav.rl.global_env import GlobalEnvConfig, GlobalPolicyEnv
from fsenav.rl.headroom import (
    HeadroomConfig,
    candidate_goal_distances,
    candidate_path_distances,
    format_table,
    global_cell_to_world,
    oracle_action,
    play_chooser,
)
from simple_world import debug_env, debug_train


def test_agent_cell_maps_back_to_its_world_position(fse_env: GlobalPolicyEnv) -> None:
    """After a few steps the agent's global map cell, taken back to the world, is where the
    simulator has the agent (within one map cell of 5 cm)."""
    fse_env.reset(seed=5)
    for action in (0, 0, 1):
        fse_env.step(action if fse_env.action_masks()[action] else 0)
        pose = fse_env.agent.mapper.agent_pose
        i, j = fse_env.agent.mapper.global_grid.xy_to_ij_float(pose.x_m, pose.y_m)
        x, z = global_cell_to_world(fse_env, i, j)
        truth = fse_env.sim.agent_state.position
        assert math.hypot(x - truth[0], z - truth[2]) < 0.05


def test_path_distances_add_the_walk_from_the_agent(fse_env: GlobalPolicyEnv) -> None:
    """agent -> candidate -> goal: at least the candidate's own goal distance plus the straight
    line from the agent to it, never shorter than the agent's own geodesic to the goal, inf for
    invalid actions; the path oracle takes the shortest walk."""
    fse_env.reset(seed=2)
    for _ in range(2):
        fse_env.step(int(np.flatnonzero(fse_env.action_masks())[0]))
    goal = candidate_goal_distances(fse_env)
    path = candidate_path_distances(fse_env)
    mask = fse_env.action_masks()
    assert np.isinf(path[~mask]).all()
    valid = np.flatnonzero(np.isfinite(path))
    assert len(valid) >= 1
    here = fse_env.sim.agent_state.position
    d_here = fse_env.sim.goal_distance_field.at(float(here[0]), float(here[2]))
    cells = fse_env.agent.snapshot.candidates_global_ij
    for a in valid:
        x, z = global_cell_to_world(fse_env, float(cells[a, 0]), float(cells[a, 1]))
        assert path[a] >= goal[a] + math.hypot(x - here[0], z - here[2]) - 0.1
        assert path[a] >= d_here - 0.1
    assert oracle_action(fse_env, path) == int(valid[np.argmin(path[valid])])


def test_candidate_distances_are_true_geodesics_of_valid_candidates(
    fse_env: GlobalPolicyEnv,
) -> None:
    """Valid candidates get a finite distance that matches the goal field at their cell;
    invalid ones get inf; the agent's own distance to the goal is not below the nearest
    candidate's minus the walk between them (triangle inequality on the geodesic)."""
    fse_env.reset(seed=2)
    mask = fse_env.action_masks()
    distances = candidate_goal_distances(fse_env)
    assert distances.shape == mask.shape
    assert np.isinf(distances[~mask]).all()
    valid = np.flatnonzero(mask & np.isfinite(distances))
    assert len(valid) >= 1
    cells = fse_env.agent.snapshot.candidates_global_ij
    here = fse_env.sim.agent_state.position
    d_here = fse_env.sim.goal_distance_field.at(float(here[0]), float(here[2]))
    for a in valid:
        x, z = global_cell_to_world(fse_env, float(cells[a, 0]), float(cells[a, 1]))
        assert distances[a] == pytest.approx(fse_env.sim.goal_distance_field.at(x, z))
        assert distances[a] + math.hypot(x - here[0], z - here[2]) >= d_here - 0.2


def test_choosers_play_every_episode(debug_config: GlobalEnvConfig) -> None:
    """Each chooser plays all episodes of the source; top1 never leaves the top frontier;
    outcomes are counted consistently; the table names the oracle's margin."""
    config = HeadroomConfig(env=replace(debug_config), seed=0)
    env = GlobalPolicyEnv(config.env)
    try:
        results = [play_chooser(c, config, env=env) for c in ("top1", "oracle", "random")]
    finally:
        env.close()
    n = len(env.sim.episodes)
    for r in results:
        assert r.episodes == n
        assert 0.0 <= r.spl <= r.success <= 1.0
        assert r.timeouts + r.wrong_stops == n - round(r.success * n)
        assert 0 < r.frames <= debug_config.sim.max_steps
    assert results[0].not_top1 == 0.0
    assert "oracle - top1: SR" in format_table(results)


def test_choosers_play_the_map_level_env(debug_config: GlobalEnvConfig) -> None:
    """sim="map" plays the same episodes in the map-level env (no rendering); an unknown
    world is refused when the config is made."""
    from fsenav.rl.map_env import MapLevelEnv, UnknownSimError, make_env

    config = HeadroomConfig(env=debug_config, seed=0, sim="map")
    env = make_env(config.env, config.sim)
    assert isinstance(env, MapLevelEnv)
    try:
        top1 = play_chooser("top1", config, env=env)
        n = len(env.sim.episodes)
    finally:
        env.close()
    assert top1.episodes == n and top1.not_top1 == 0.0
    assert top1.timeouts + top1.wrong_stops == n - round(top1.success * n)
    with pytest.raises(UnknownSimError, match="expected one of: map, render"):
        HeadroomConfig(env=debug_config, sim="pixels")


def test_unknown_chooser_is_refused(debug_config: GlobalEnvConfig) -> None:
    with pytest.raises(ValueError, match="unknown chooser"):
        play_chooser("best", HeadroomConfig(env=debug_config))  # type: ignore[arg-type]


def test_policy_chooser_plays_an_exported_policy(
    debug_config: GlobalEnvConfig, tmp_path: Path
) -> None:
    """The ``policy`` chooser runs an exported policy (an untrained one of the debug layout)
    through the same selector that evaluation uses."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from fsenav.policy.checkpoint import export_policy
    from fsenav.rl.train import _new_model

    train_cfg = debug_train("fse", workers=1, progress=False)
    venv = DummyVecEnv([lambda: GlobalPolicyEnv(debug_config)])
    try:
        model = _new_model(train_cfg, venv)
        path = tmp_path / "policy.pt"
        export_policy(model.policy, debug_config.io, train_cfg.net, path, train_cfg.to_json())
    finally:
        venv.close()
    config = HeadroomConfig(env=debug_config, policy_checkpoint=str(path))
    env = GlobalPolicyEnv(config.env)
    try:
        result = play_chooser("policy", config, env=env)
    finally:
        env.close()
    assert result.episodes == len(env.sim.episodes) and 0.0 <= result.success <= 1.0
    with pytest.raises(ValueError, match="policy_checkpoint"):
        play_chooser("policy", HeadroomConfig(env=debug_config))


@pytest.fixture(scope="module")
def semexp_env() -> Iterator[GlobalPolicyEnv]:
    env = GlobalPolicyEnv(debug_env("semexp"))
    yield env
    env.close()


def test_semexp_oracle_reads_each_valid_block_centre(semexp_env: GlobalPolicyEnv) -> None:
    """On SemExp's goal grid every valid block gets the goal field's value at its centre
    (inf off the floor), invalid blocks inf, and the oracle takes the nearest block: after
    walking to it for one global step the agent is nearer the goal than before."""
    semexp_env.reset(seed=1)
    context = semexp_env.agent.global_step_context()
    mask = raw_action_mask(context, semexp_env.io)
    distances = candidate_goal_distances(semexp_env)
    assert distances.shape == (semexp_env.io.num_actions,)
    assert np.isinf(distances[~mask]).all()
    field = semexp_env.sim.goal_distance_field
    on_floor = np.flatnonzero(mask & np.isfinite(distances))
    assert len(on_floor) >= 3
    for a in on_floor[:: max(1, len(on_floor) // 5)]:
        goal = decode_action(int(a), context, semexp_env.io)
        assert goal is not None and goal.kind == "sample"
        i, j = goal.cells_global_ij[0]
        assert distances[a] == pytest.approx(field.at(*global_cell_to_world(semexp_env, i, j)))
    action = oracle_action(semexp_env, distances)
    assert distances[action] == distances[on_floor].min()
    before = field.at(*semexp_env.sim.agent_state.position[[0, 2]])
    _, _, _, _, info = semexp_env.step(action)
    assert info["distance_to_goal"] < before


def test_top1_has_no_meaning_on_the_goal_grid(semexp_env: GlobalPolicyEnv) -> None:
    """top1 is refused on SemExp's grid; the oracle plays every episode there, with no
    not-top-1 share (shown as '-')."""
    config = HeadroomConfig(env=semexp_env.config)
    with pytest.raises(ValueError, match="ranked frontier actions"):
        play_chooser("top1", config, env=semexp_env)
    result = play_chooser("oracle", config, env=semexp_env)
    assert result.episodes == len(semexp_env.sim.episodes) and result.success > 0
    assert math.isnan(result.not_top1)
    assert format_table([result]).splitlines()[2].endswith("| - |")


def test_valid_action_goals_are_the_decoded_goals(
    fse_env: GlobalPolicyEnv, semexp_env: GlobalPolicyEnv
) -> None:
    """For both action spaces the one-pass goal cells are exactly what decode_action gives
    each valid action, and the actions are those of the raw mask."""
    for env in (fse_env, semexp_env):
        env.reset(seed=3)
        context = env.agent.global_step_context()
        actions, cells = valid_action_goals(context, env.io)
        np.testing.assert_array_equal(actions, np.flatnonzero(raw_action_mask(context, env.io)))
        assert len(actions) >= 1 and cells.shape == (len(actions), 2)
        for a, cell in zip(actions, cells, strict=True):
            goal = decode_action(int(a), context, env.io)
            assert goal is not None
            np.testing.assert_array_equal(goal.cells_global_ij[0], cell)
