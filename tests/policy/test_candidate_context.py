"""The candidate-context head: exact box counts, its scores are the actor's logits, it learns
which candidate lies beside the goal's furniture, and it round-trips through checkpoints."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
import torch

from fsenav.core.categories import GOAL_CATEGORIES, category_id, map_channel
from fsenav.core.errors import FsenavError
from fsenav.policy.architecture import build_policy
from fsenav.policy.candidate_context import CandidateScoringPolicy, box_context, candidate_cells
from fsenav.policy.checkpoint import export_policy, load_policy
from fsenav.policy.networks import PolicyNetConfig
from fsenav.policy.policy_io import PolicyIOConfig
from fsenav.rl.global_env import GlobalEnvConfig
from fsenav.rl.imitation import DecisionSet, ImitationConfig, clone_policy
from fsenav.rl.train import TrainConfig, TrainError
from simple_world import debug_train

IO = PolicyIOConfig(method="fse", local_size_cells=160, pool=4)
"""The debug preset's layout: 24 x 40 x 40 crops, 4 frontier actions."""
NET = PolicyNetConfig.preset("debug").with_context_radii((1, 3, 8))


def test_box_counts_by_hand() -> None:
    """A 3x3 block of ones in a 6x6 map: full, partial and corner-clipped boxes count exactly."""
    maps = torch.zeros(1, 1, 6, 6)
    maps[0, 0, 1:4, 1:4] = 1.0
    centres = torch.tensor([[[2, 2], [0, 0], [5, 5]]])
    out = box_context(maps, centres, (1, 2))
    counts = torch.expm1(out * torch.tensor([math.log1p(9), math.log1p(25)]))
    assert torch.allclose(counts[0], torch.tensor([[9.0, 9.0], [1.0, 4.0], [0.0, 1.0]]), atol=1e-4)


def test_context_radii_are_metres_whatever_the_input_cell() -> None:
    """The cpu input's 20 cm cells give the committed checkpoint's radii; the paper's 10 cm
    cells twice as many cells for the same metres."""
    cpu = PolicyNetConfig.preset("cpu")
    cpu_cell, paper_cell = (GlobalEnvConfig.preset(p).input_cell_m for p in ("cpu", "paper"))
    assert cpu.with_candidate_context(cpu_cell).context_radii == (2, 5, 12, 25)
    assert cpu.with_candidate_context(paper_cell).context_radii == (4, 10, 24, 50)
    with pytest.raises(FsenavError, match="input_cell_m"):
        cpu.with_candidate_context(0.0)


def test_candidate_cells_find_each_dot_and_flag_the_missing() -> None:
    frontiers = torch.zeros(1, 4, 10, 10)
    frontiers[0, 0, 3, 7] = 1.0
    frontiers[0, 2, 9, 0] = 1.0
    cells, drawn = candidate_cells(frontiers)
    assert cells[0, 0].tolist() == [3, 7] and cells[0, 2].tolist() == [9, 0]
    assert drawn[0].tolist() == [True, False, True, False]


def _synthetic_decisions(n: int, seed: int) -> DecisionSet:
    """Crops with 4 candidate dots and a 3x3 piece of furniture beside each; the one beside the
    goal category's furniture is the oracle's choice (0 m), the others are 5 m worse."""
    rng = np.random.default_rng(seed)
    c, p = IO.num_map_channels, IO.policy_size_cells
    maps = np.zeros((n, c, p, p), np.uint8)
    goals = rng.integers(0, len(GOAL_CATEGORIES), n)
    labels = rng.integers(0, 4, n)
    distances = np.full((n, 4), 5.0, np.float32)
    distances[np.arange(n), labels] = 0.0
    for i in range(n):
        picks = rng.choice((p // 8) ** 2, size=4, replace=False)
        cells = np.stack(np.divmod(picks, p // 8), axis=1) * 8 + 3
        others = [g for g in range(len(GOAL_CATEGORIES)) if g != goals[i]]
        for k, (row, col) in enumerate(cells):
            maps[i, c - 4 + k, row, col] = 1
            cat = goals[i] if k == labels[i] else rng.choice(others)
            channel = map_channel(category_id(GOAL_CATEGORIES[cat]))
            maps[i, channel, row - 1 : row + 2, col + 1 : col + 4] = 1
        maps[i, 1] = 1  # all explored
    return DecisionSet(
        map_bits=np.packbits(maps, axis=-1),
        map_width=p,
        goal=goals.astype(np.int64),
        orientation=np.zeros(n, np.int64),
        mask=np.ones((n, 4), bool),
        label=labels.astype(np.int64),
        returns=np.zeros(n, np.float32),
        distances=distances,
    )


@pytest.fixture
def one_thread() -> Iterator[None]:
    """Small nets train ~30x slower when torch's threads fight pytest-xdist's workers."""
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


@pytest.mark.usefixtures("one_thread")
def test_the_head_learns_which_candidate_lies_beside_the_goal_furniture() -> None:
    """200 synthetic decisions teach it: held-out accuracy well above chance (0.25) and above
    the paper's network cloned the same way, whose dots are one cell in 40x40 maps."""
    data = _synthetic_decisions(200, seed=0)
    config = ImitationConfig(
        epochs=4, batch_size=32, learning_rate=2e-3, holdout=0.2, value_coef=0.0
    )
    torch.manual_seed(0)
    head = build_policy(IO.observation_space(), IO.action_space(), NET)
    with_head = clone_policy(head, data, config, seed=0)
    torch.manual_seed(0)
    plain = build_policy(IO.observation_space(), IO.action_space(), PolicyNetConfig.preset("debug"))
    without = clone_policy(plain, data, config, seed=0)
    assert with_head.accuracy >= 0.8
    assert with_head.accuracy > without.accuracy + 0.2
    assert with_head.regret_m < 0.25 * with_head.random_regret_m


def test_scores_are_the_masked_logits() -> None:
    """The actor's logits are the extractor's last 4 columns; masked actions get no mass."""
    policy = build_policy(IO.observation_space(), IO.action_space(), NET)
    assert isinstance(policy, CandidateScoringPolicy)
    data = _synthetic_decisions(3, seed=1)
    obs, _ = policy.obs_to_tensor(data.observations(np.arange(3)))
    mask = np.array([[True, False, True, True]] * 3)
    with torch.no_grad():
        features = policy.extract_features(obs, policy.pi_features_extractor)
        dist = policy.get_distribution(obs, action_masks=mask).distribution
    assert features.shape == (3, NET.features_dim)
    valid = torch.as_tensor(mask)
    expected = torch.log_softmax(features[:, -4:].masked_fill(~valid, -1e8), dim=1)
    assert torch.allclose(dist.logits[valid], expected[valid], atol=1e-5)
    assert (dist.probs[:, 1] == 0).all()


def test_the_head_round_trips_through_an_export(tmp_path: Path) -> None:
    policy = build_policy(IO.observation_space(), IO.action_space(), NET)
    path = tmp_path / "policy.pt"
    export_policy(policy, IO, NET, path)
    loaded = load_policy(path, ("fse",))
    assert isinstance(loaded.policy, CandidateScoringPolicy) and loaded.net == NET
    data = _synthetic_decisions(2, seed=2)
    obs, _ = policy.obs_to_tensor(data.observations(np.arange(2)))
    with torch.no_grad():
        a = policy.get_distribution(obs).distribution.probs
        b = loaded.policy.get_distribution(obs).distribution.probs
    assert torch.allclose(a, b, atol=2e-3)  # fp16 weights


def test_the_head_is_refused_where_there_are_no_frontier_channels() -> None:
    semexp = PolicyIOConfig(method="semexp", local_size_cells=160, pool=4, semexp_grid=8)
    with pytest.raises(FsenavError, match="scores 4 frontiers"):
        build_policy(semexp.observation_space(), semexp.action_space(), NET)
    base = debug_train("fse-no-frontier-map")
    with pytest.raises(TrainError, match="frontier channels"):
        TrainConfig(method=base.method, preset="debug", env=base.env, net=NET)


def test_training_with_the_head_clones_runs_ppo_and_resumes(
    tmp_path: Path, warm_start_config: Callable[[int], TrainConfig]
) -> None:
    """MaskablePPO builds, saves and reloads the head's policy class; a resume without the
    flag is refused rather than silently mixing networks."""
    from dataclasses import replace

    from sb3_contrib import MaskablePPO

    from fsenav.rl.train import train

    base = warm_start_config(1)
    config = replace(base, net=base.net.with_context_radii((1, 3, 8)))
    state = train(config)
    resumed = train(replace(config, frames=80), resume=True)
    assert resumed.frames_done >= 80 > state.frames_done
    model = MaskablePPO.load(str(tmp_path / "checkpoints" / "latest.zip"))
    assert isinstance(model.policy, CandidateScoringPolicy)
    assert isinstance(load_policy(tmp_path / "policy.pt", ("fse",)).policy, CandidateScoringPolicy)
    with pytest.raises(TrainError, match="with --candidate-context"):
        train(replace(base, frames=120), resume=True)
