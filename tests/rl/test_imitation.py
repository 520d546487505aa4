"""The oracle warm start: decisions are labelled and stored faithfully; cloning fits them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from fsenav.rl import imitation
from fsenav.rl.global_env import GlobalEnvConfig, GlobalPolicyEnv
from fsenav.rl.imitation import (
    DecisionSet,
    ImitationConfig,
    choice_regret,
    clone_policy,
    collect_decisions,
    collect_shards,
    soft_targets,
)
from fsenav.rl.train import TrainConfig, _new_model
from simple_world import debug_env, debug_train


@pytest.fixture(scope="module")
def decisions(fse_env: GlobalPolicyEnv) -> DecisionSet:
    return collect_decisions(fse_env, 24, oracle_prob=0.5, gamma=0.99, seed=0)


def test_decisions_are_valid_and_round_trip(decisions: DecisionSet, tmp_path: Path) -> None:
    """Every kept decision has >= 2 valid frontiers and a valid oracle label; the packed map
    unpacks to the {0, 1} crop; a saved shard loads back identical."""
    assert len(decisions) >= 24 and decisions.frames > 0
    assert (decisions.mask.sum(axis=1) >= 2).all()
    assert decisions.mask[np.arange(len(decisions)), decisions.label].all()
    assert np.isfinite(decisions.returns).all()
    obs = decisions.observations(np.arange(3))
    assert obs["map"].shape[0] == 3 and set(np.unique(obs["map"])) <= {0.0, 1.0}
    assert obs["map"].shape[-1] == decisions.map_width
    decisions.save(tmp_path / "s.npz")
    back = DecisionSet.load(tmp_path / "s.npz")
    assert np.array_equal(back.map_bits, decisions.map_bits)
    assert np.array_equal(back.label, decisions.label) and back.frames == decisions.frames
    np.testing.assert_array_equal(back.distances, decisions.distances)


def test_stored_distances_agree_with_the_oracle_label(decisions: DecisionSet) -> None:
    """Each decision keeps its candidates' true goal distances: finite for valid on-floor
    candidates, inf for invalid ones, and the oracle's label is the nearest of them."""
    assert decisions.distances.shape == decisions.mask.shape
    assert np.isinf(decisions.distances[~decisions.mask]).all()
    finite = np.isfinite(decisions.distances).any(axis=1)
    assert finite.mean() > 0.8
    nearest = np.argmin(decisions.distances[finite], axis=1)
    np.testing.assert_array_equal(nearest, decisions.label[finite])
    assert (decisions.distances[np.isfinite(decisions.distances)] >= 0).all()


def test_old_shards_without_distances_still_load(decisions: DecisionSet, tmp_path: Path) -> None:
    """A shard written before distances were kept loads with nan distances, and then soft
    targets fall back to the oracle's single choice and regret is unknown."""
    arrays = {k: getattr(decisions, k) for k in imitation._ARRAY_FIELDS if k != "distances"}
    np.savez(tmp_path / "old.npz", map_width=decisions.map_width, frames=3, **arrays)
    old = DecisionSet.load(tmp_path / "old.npz")
    assert np.isnan(old.distances).all() and old.frames == 3
    targets = soft_targets(old.distances, old.mask, old.label, 1.0)
    np.testing.assert_array_equal(targets.argmax(axis=1), old.label)
    assert (targets.max(axis=1) == 1.0).all()
    assert np.isnan(choice_regret(old.distances, old.mask, old.label)).all()


def test_soft_targets_and_regret_by_hand() -> None:
    """Candidates 2 m and 3 m from the goal (the others invalid) at T = 1 m share the target
    as e^0 : e^-1; T = 0 is one-hot on the label; choosing the 3 m one regrets 1 m."""
    d = np.array([[2.0, 3.0, np.inf, np.inf], [5.0, 4.0, 9.0, np.inf]])
    mask = np.array([[True, True, False, False], [True, True, True, False]])
    label = np.array([0, 1])
    t = soft_targets(d, mask, label, 1.0)
    np.testing.assert_allclose(t[0], [1 / (1 + np.e**-1), np.e**-1 / (1 + np.e**-1), 0, 0], 1e-6)
    np.testing.assert_allclose(t.sum(axis=1), 1.0, 1e-6)
    assert t[1, 1] > t[1, 0] > t[1, 2] > 0 and t[1, 3] == 0
    np.testing.assert_array_equal(soft_targets(d, mask, label, 0.0), np.eye(4)[label])
    np.testing.assert_allclose(choice_regret(d, mask, np.array([1, 2])), [1.0, 5.0])


def test_top1_choice_and_finite_mean_by_hand() -> None:
    """The top-1 choice is each decision's first valid action; the mean skips nan and inf
    (unknown regrets) and is nan when nothing is left."""
    from fsenav.rl.imitation import finite_mean, top1_choices

    mask = np.array([[False, True, True, False], [True, False, False, True]])
    np.testing.assert_array_equal(top1_choices(mask), [1, 0])
    assert finite_mean(np.array([1.0, np.nan, np.inf, 3.0])) == 2.0
    assert np.isnan(finite_mean(np.array([np.nan, np.inf])))


def test_first_observation_matches_the_env(debug_config: GlobalEnvConfig) -> None:
    """The first stored decision of a seeded collection is the env's observation after the
    same seeded reset (this seed starts with two or more valid frontiers)."""
    env = GlobalPolicyEnv(debug_config)
    data = collect_decisions(env, 1, oracle_prob=1.0, gamma=0.99, seed=4)
    obs, _ = env.reset(seed=4)
    mask = env.action_masks()
    env.close()
    assert mask.sum() >= 2
    stored = data.observations(np.array([0]))
    assert np.array_equal(stored["map"][0], obs["map"])
    assert int(stored["goal"][0]) == int(obs["goal"])
    assert data.mask[0].tolist() == mask.tolist()


def test_cloning_fits_the_labels(debug_config: GlobalEnvConfig, decisions: DecisionSet) -> None:
    """With enough epochs the actor reproduces the oracle's choices on the decisions it was
    fitted to (they are few: it memorises them), well above the always-first-valid rule."""
    cfg = debug_train("fse", workers=1, progress=False)
    venv = DummyVecEnv([lambda: GlobalPolicyEnv(debug_config)])
    try:
        model = _new_model(cfg, venv)
        report = clone_policy(
            model.policy, decisions, ImitationConfig(epochs=150, holdout=0.0, batch_size=32), 0
        )
    finally:
        venv.close()
    assert report.decisions == len(decisions)
    first_valid = np.array([np.flatnonzero(m)[0] for m in decisions.mask])
    assert report.train_accuracy >= 0.9
    assert report.train_accuracy > float(np.mean(first_valid == decisions.label))


def test_soft_label_cloning_leaves_less_regret_than_the_first_valid_rule(
    debug_config: GlobalEnvConfig, decisions: DecisionSet
) -> None:
    """Fitted to soft targets, the actor's choices on its own decisions leave less distance to
    the goal than always taking the first valid frontier does."""
    import torch

    cfg = debug_train("fse", workers=1, progress=False)
    venv = DummyVecEnv([lambda: GlobalPolicyEnv(debug_config)])
    try:
        model = _new_model(cfg, venv)
        icfg = ImitationConfig(epochs=150, holdout=0.0, batch_size=32, label_temperature_m=0.5)
        report = clone_policy(model.policy, decisions, icfg, 0)
        obs, _ = model.policy.obs_to_tensor(decisions.observations(np.arange(len(decisions))))
        with torch.no_grad():
            dist = model.policy.get_distribution(obs, action_masks=decisions.mask)
        choice = dist.distribution.probs.argmax(dim=1).numpy()
    finally:
        venv.close()
    first_valid = np.array([np.flatnonzero(m)[0] for m in decisions.mask])
    first_regret = np.nanmean(choice_regret(decisions.distances, decisions.mask, first_valid))
    policy_regret = np.nanmean(choice_regret(decisions.distances, decisions.mask, choice))
    assert first_regret > 0.1
    assert policy_regret < 0.5 * first_regret
    assert np.isnan(report.regret_m)  # no held-out decisions to report on


def test_shards_resume_where_the_collection_stopped(
    debug_config: GlobalEnvConfig, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """7 decisions in shards of 3 give files of 3, 3 and 1 (two workers); after one shard is
    lost only that one is played again, and the others are loaded untouched."""
    monkeypatch.setattr(imitation, "SHARD_DECISIONS", 3)
    cfg = ImitationConfig(decisions=7)
    first = collect_shards(replace(debug_config), cfg, 0.99, tmp_path, workers=2, seed=1)
    shards = sorted(tmp_path.glob("shard*.npz"))
    assert [p.name for p in shards] == ["shard000.npz", "shard001.npz", "shard002.npz"]
    assert len(first) >= 7
    stamps = [p.stat().st_mtime_ns for p in shards]
    shards[1].unlink()
    again = collect_shards(debug_config, cfg, 0.99, tmp_path, workers=1, seed=1)
    assert shards[0].stat().st_mtime_ns == stamps[0] and shards[2].stat().st_mtime_ns == stamps[2]
    assert np.array_equal(first.label, again.label)  # the lost shard replays identically


def test_training_with_a_warm_start_writes_its_report(
    tmp_path: Path, warm_start_config: Callable[[int], TrainConfig]
) -> None:
    """`train` with imitation clones first (report with both accuracies), then runs PPO to
    the frame budget and exports; a resume does not collect again."""
    import json

    from fsenav.rl.train import train

    cfg = warm_start_config(2)
    state = train(cfg)
    report = json.loads((tmp_path / "imitation" / "report.json").read_text())
    assert report["decisions"] >= 6 and 0.0 <= report["accuracy"] <= 1.0
    assert 0.0 <= report["top1_accuracy"] <= 1.0
    for key in ("regret_m", "top1_regret_m", "random_regret_m"):  # metres; NaN: not measurable
        assert report[key] >= 0 or np.isnan(report[key]), key
    assert state.frames_done >= 40 and (tmp_path / "policy.pt").is_file()
    stamp = (tmp_path / "imitation" / "report.json").stat().st_mtime_ns
    train(replace(cfg, frames=80), resume=True)
    assert (tmp_path / "imitation" / "report.json").stat().st_mtime_ns == stamp


def test_decisions_command_scores_choosers_on_a_shard_range(
    decisions: DecisionSet, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`fsenav decisions` on the second of two shards: top-1's and a random choice's match
    rates and regrets computed by hand, and an exported policy scored as its own choices."""
    import json

    from fsenav.cli import main
    from fsenav.policy.architecture import build_policy
    from fsenav.policy.checkpoint import export_policy, load_policy
    from fsenav.policy.networks import PolicyNetConfig
    from fsenav.rl.imitation import policy_choices, random_choice_regret

    io = GlobalEnvConfig.preset("debug", "fse").io
    half = len(decisions) // 2
    for k, part in enumerate((np.arange(half), np.arange(half, len(decisions)))):
        sub = decisions.subset(part)
        sub.save(tmp_path / f"shard{k:03d}.npz")
    net = PolicyNetConfig.preset("debug")
    policy = build_policy(io.observation_space(), io.action_space(), net)
    export_policy(policy, io, net, tmp_path / "p.pt")
    args = ["decisions", "--shards", str(tmp_path), "--first-shard", "1", "--checkpoint"]
    assert main([*args, str(tmp_path / "p.pt"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    second = np.arange(half, len(decisions))
    mask, label, dist = decisions.mask[second], decisions.label[second], decisions.distances[second]
    top1 = np.array([np.flatnonzero(m)[0] for m in mask])
    assert doc["decisions"] == len(second)
    assert doc["choosers"]["top1"]["accuracy"] == pytest.approx(np.mean(top1 == label))
    top1_regret = np.nanmean(choice_regret(dist, mask, top1))
    assert doc["choosers"]["top1"]["regret_m"] == pytest.approx(top1_regret)
    assert doc["choosers"]["random"]["accuracy"] == pytest.approx(np.mean(1 / mask.sum(1)))
    assert doc["choosers"]["random"]["regret_m"] == pytest.approx(
        np.nanmean(random_choice_regret(dist, mask))
    )
    reloaded = DecisionSet.load(tmp_path / "shard001.npz")
    exported = load_policy(tmp_path / "p.pt", ("fse",)).policy  # fp16 weights, as scored
    own = policy_choices(exported, reloaded, np.arange(len(reloaded)))
    mine = doc["choosers"][str(tmp_path / "p.pt")]["accuracy"]
    assert mine == pytest.approx(np.mean(own == reloaded.label))
    semexp_io = GlobalEnvConfig.preset("debug", "semexp").io  # 64 goal blocks, not 4 frontiers
    semexp = build_policy(semexp_io.observation_space(), semexp_io.action_space(), net)
    export_policy(semexp, semexp_io, net, tmp_path / "s.pt")
    assert main([*args, str(tmp_path / "s.pt")]) == 2
    assert "semexp policy of 64 actions" in capsys.readouterr().err


def test_semexp_decisions_are_labelled_on_its_goal_grid() -> None:
    """SemExp's oracle labels the valid block nearest the goal; cloned on those decisions its
    actor fits them (memorised: few decisions), and the top-1 figures, meaningless on an
    unranked grid, are left out (nan)."""
    config = debug_env("semexp")
    env = GlobalPolicyEnv(config)
    try:
        data = collect_decisions(env, 12, oracle_prob=0.5, gamma=0.99, seed=3)
    finally:
        env.close()
    assert data.mask.shape[1] == config.io.num_actions == config.semexp_grid**2
    assert data.mask[np.arange(len(data)), data.label].all()
    finite = np.isfinite(data.distances).any(axis=1)
    assert finite.mean() > 0.8
    np.testing.assert_array_equal(np.argmin(data.distances[finite], axis=1), data.label[finite])
    cfg = debug_train("semexp", workers=1, progress=False)
    venv = DummyVecEnv([lambda: GlobalPolicyEnv(config)])
    try:
        model = _new_model(cfg, venv)
        icfg = ImitationConfig(epochs=150, holdout=0.25, batch_size=32)
        report = clone_policy(model.policy, data, icfg, 0, ranked=False)
    finally:
        venv.close()
    assert np.isnan(report.top1_accuracy) and np.isnan(report.top1_regret_m)
    assert report.train_accuracy >= 0.8


def test_tail_holdout_reports_on_the_last_decisions_collected(
    debug_config: GlobalEnvConfig, decisions: DecisionSet
) -> None:
    """With ``holdout_split="tail"`` the held-out figures are those of the last quarter of
    the decisions in collection order (the cloned policy's own choices there, and top-1's)."""
    from fsenav.rl.imitation import policy_choices, score_choices

    cfg = debug_train("fse", workers=1, progress=False)
    venv = DummyVecEnv([lambda: GlobalPolicyEnv(debug_config)])
    try:
        model = _new_model(cfg, venv)
        icfg = ImitationConfig(epochs=3, holdout=0.25, holdout_split="tail", value_coef=0.0)
        report = clone_policy(model.policy, decisions, icfg, 0)
        n = len(decisions)
        tail = np.arange(n - round(0.25 * n), n)
        accuracy, _ = score_choices(decisions, tail, policy_choices(model.policy, decisions, tail))
    finally:
        venv.close()
    top1 = np.array([np.flatnonzero(m)[0] for m in decisions.mask[tail]])
    assert report.accuracy == pytest.approx(accuracy)
    assert report.top1_accuracy == pytest.approx(float(np.mean(top1 == decisions.label[tail])))
