"""A warm start for the global policy: behaviour cloning of the oracle frontier chooser.

PPO from scratch needs millions of frames before the choice among the top-4 frontiers moves
away from chance (the paper trains 10 M); on a 2-core CPU a run sees ~1e5. Imitation first,
reinforcement after, is the usual remedy in ObjectNav (Habitat-Web, PIRLNav): here the teacher
is :mod:`fsenav.rl.headroom`'s oracle, the valid frontier nearest the goal by true geodesic
distance. The teacher is privileged only while training; the cloned policy sees exactly the
observation PPO sees (map crop, goal, heading), so at test time nothing changes.

Stages: :func:`collect_decisions` plays the training env (behaviour: the oracle with
probability ``oracle_prob``, else a random valid frontier, so that states off the oracle's path
are labelled too, as in DAgger) and keeps every decision with two or more valid frontiers:
observation, mask, the oracle's label and the discounted return that followed.
:func:`clone_policy` then fits the actor by masked cross-entropy and the critic to those
returns, and reports held-out accuracy beside the "always top-1" rule's.

Files (resumable: a worker's finished shard is reused)::

    OUT/imitation/shard<k>.npz     the k-th 500 decisions (map bits packed)
    OUT/imitation/report.json      collection and cloning figures
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fsenav.io.atomic import atomic_path, write_json_atomic
from fsenav.rl.global_env import GlobalEnvConfig, GlobalPolicyEnv
from fsenav.rl.headroom import oracle_action


@dataclass(frozen=True)
class ImitationConfig:
    """Oracle decisions to collect and how to clone them (``decisions = 0``: no warm start,
    pure PPO as in the paper)."""

    decisions: int = 0
    """Labelled global decisions to collect, over all workers."""
    oracle_prob: float = 0.5
    """Probability that the behaviour follows the oracle (else a random valid frontier)."""
    epochs: int = 8
    """Passes over the collected decisions."""
    batch_size: int = 64
    """Decisions per gradient step."""
    learning_rate: float = 5e-4
    """Adam step size of the cloning (PPO keeps its own afterwards)."""
    value_coef: float = 0.5
    """Weight of the critic's regression to the observed returns (fitted after the actor,
    on its layers only; 0 skips it)."""
    holdout: float = 0.1
    """Fraction of decisions kept out of the fit to measure accuracy."""


@dataclass
class DecisionSet:
    """Collected decisions (arrays share the first axis)."""

    map_bits: NDArray[np.uint8]
    """(N, C, P, ceil(P / 8)) the map crop, bit-packed along the last axis."""
    map_width: int
    goal: NDArray[np.int64]
    orientation: NDArray[np.int64]
    mask: NDArray[np.bool_]
    label: NDArray[np.int64]
    """The oracle's action."""
    returns: NDArray[np.float32]
    """Discounted return from this decision on (gamma per global step)."""
    frames: int = 0
    """Low-level frames played to collect them."""

    def __len__(self) -> int:
        return len(self.label)

    def observations(self, index: NDArray[np.int64]) -> dict[str, NDArray[Any]]:
        """The observation dict (as the env gives it) of decisions ``index``."""
        maps = np.unpackbits(self.map_bits[index], axis=-1, count=self.map_width)
        return {
            "map": maps.astype(np.float32),
            "goal": self.goal[index],
            "orientation": self.orientation[index],
        }

    def save(self, path: Path) -> None:
        with atomic_path(path, ".npz") as tmp:
            arrays = {k: getattr(self, k) for k in _ARRAY_FIELDS}
            np.savez_compressed(tmp, map_width=self.map_width, frames=self.frames, **arrays)

    @classmethod
    def load(cls, path: Path) -> DecisionSet:
        with np.load(path) as z:
            arrays = {k: z[k] for k in _ARRAY_FIELDS}
            return cls(map_width=int(z["map_width"]), frames=int(z["frames"]), **arrays)

    @classmethod
    def concatenate(cls, parts: list[DecisionSet]) -> DecisionSet:
        arrays = {k: np.concatenate([getattr(p, k) for p in parts]) for k in _ARRAY_FIELDS}
        frames = sum(p.frames for p in parts)
        return cls(map_width=parts[0].map_width, frames=frames, **arrays)


_ARRAY_FIELDS = ("map_bits", "goal", "orientation", "mask", "label", "returns")
"""The per-decision arrays of :class:`DecisionSet` (what a shard file holds besides two
scalars)."""


def collect_decisions(
    env: GlobalPolicyEnv,
    decisions: int,
    oracle_prob: float,
    gamma: float,
    seed: int,
) -> DecisionSet:
    """Play ``env`` from a reset with ``seed`` until ``decisions`` labelled decisions are
    collected. Episodes run to their end even past the count (returns need the whole
    episode)."""
    rng = np.random.default_rng(seed)
    rows: list[tuple[dict[str, Any], NDArray[np.bool_], int, float]] = []
    frames = 0
    obs, _ = env.reset(seed=seed)
    while len(rows) < decisions:
        kept: list[tuple[dict[str, Any], NDArray[np.bool_], int, int]] = []
        rewards: list[float] = []
        done = False
        while not done:
            mask = env.action_masks()
            valid = np.flatnonzero(mask)
            label = oracle_action(env)
            if len(valid) >= 2:  # a single valid frontier teaches nothing
                kept.append((obs, mask, label, len(rewards)))
            act = label if rng.random() < oracle_prob else int(rng.choice(valid))
            obs, reward, terminated, truncated, info = env.step(act)
            frames += int(info["frames"])
            rewards.append(float(reward))
            done = terminated or truncated
        discounted = np.zeros(len(rewards) + 1)
        for t in range(len(rewards) - 1, -1, -1):
            discounted[t] = rewards[t] + gamma * discounted[t + 1]
        rows += [(o, m, label, float(discounted[t])) for o, m, label, t in kept]
        obs, _ = env.reset()
    maps = np.stack([r[0]["map"] > 0.5 for r in rows])
    return DecisionSet(
        map_bits=np.packbits(maps, axis=-1),
        map_width=maps.shape[-1],
        goal=np.array([int(r[0]["goal"]) for r in rows], np.int64),
        orientation=np.array([int(r[0]["orientation"]) for r in rows], np.int64),
        mask=np.stack([r[1] for r in rows]),
        label=np.array([r[2] for r in rows], np.int64),
        returns=np.array([r[3] for r in rows], np.float32),
        frames=frames,
    )


SHARD_DECISIONS = 500
"""Decisions per shard file: the unit of resumption (~5-10 minutes of one worker)."""

_worker_env: GlobalPolicyEnv | None = None


def _init_worker(env_config: GlobalEnvConfig) -> None:
    """Build one env per worker process (its houses are generated once, not per shard)."""
    import torch

    global _worker_env
    torch.set_num_threads(1)
    _worker_env = GlobalPolicyEnv(env_config)


def _collect_shard(args: tuple[int, float, float, int, str]) -> int:
    n, oracle_prob, gamma, seed, path = args
    assert _worker_env is not None, "_init_worker was not called"
    data = collect_decisions(_worker_env, n, oracle_prob, gamma, seed)
    data.save(Path(path))
    return len(data)


def collect_shards(
    env_config: GlobalEnvConfig,
    config: ImitationConfig,
    gamma: float,
    folder: Path,
    workers: int,
    seed: int,
    progress: bool = False,
) -> DecisionSet:
    """:func:`collect_decisions` in shards of :data:`SHARD_DECISIONS`, played by ``workers``
    processes; shards already in ``folder`` are reused, so an interrupted collection resumes
    where it stopped."""
    global _worker_env
    from tqdm import tqdm

    folder.mkdir(parents=True, exist_ok=True)
    sizes = [SHARD_DECISIONS] * (config.decisions // SHARD_DECISIONS)
    if config.decisions % SHARD_DECISIONS:
        sizes.append(config.decisions % SHARD_DECISIONS)
    paths = [folder / f"shard{k:03d}.npz" for k in range(len(sizes))]
    todo = [
        (n, config.oracle_prob, gamma, seed + 7919 * k, str(p))
        for k, (n, p) in enumerate(zip(sizes, paths, strict=True))
        if not p.exists()
    ]
    bar = tqdm(
        total=config.decisions,
        initial=config.decisions - sum(job[0] for job in todo),
        unit="decision",
        desc="oracle decisions",
        disable=not progress,
    )
    try:
        if todo and (workers == 1 or len(todo) == 1):
            _init_worker(env_config)
            try:
                for job in todo:
                    _collect_shard(job)
                    bar.update(job[0])
            finally:
                assert _worker_env is not None
                _worker_env.close()
                _worker_env = None
        elif todo:
            ctx = mp.get_context("forkserver")
            with ctx.Pool(min(workers, len(todo)), _init_worker, (env_config,)) as pool:
                for job, _ in zip(todo, pool.imap(_collect_shard, todo), strict=True):
                    bar.update(job[0])
    finally:
        bar.close()
    return DecisionSet.concatenate([DecisionSet.load(p) for p in paths])


@dataclass(frozen=True)
class CloneReport:
    """What cloning achieved (accuracies on the held-out decisions)."""

    decisions: int
    frames: int
    accuracy: float
    """Held-out decisions where the policy's most likely action is the oracle's."""
    top1_accuracy: float
    """Held-out decisions where the oracle chose the top-1 frontier (the rule to beat)."""
    train_accuracy: float
    value_mse: float
    seconds: float


def clone_policy(policy: Any, data: DecisionSet, config: ImitationConfig, seed: int) -> CloneReport:
    """Fit an SB3 maskable actor-critic ``policy`` to the oracle's labels and the returns."""
    import torch

    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(data))
    n_hold = max(1, round(config.holdout * len(data))) if config.holdout > 0 else 0
    hold, fit = order[:n_hold], order[n_hold:]
    policy.set_training_mode(True)
    # Actor first (features + policy head); the critic's returns (~1-10) would otherwise
    # swamp the shared features' gradients. Then the critic's own layers on those features.
    actor = torch.optim.Adam(policy.parameters(), lr=config.learning_rate)
    critic_params = [*policy.mlp_extractor.value_net.parameters(), *policy.value_net.parameters()]
    critic = torch.optim.Adam(critic_params, lr=config.learning_rate)
    for phase in ("actor", "critic"):
        if phase == "critic" and config.value_coef <= 0:
            break
        for _ in range(config.epochs):
            rng.shuffle(fit)
            for start in range(0, len(fit), config.batch_size):
                idx = fit[start : start + config.batch_size]
                obs, _ = policy.obs_to_tensor(data.observations(idx))
                if phase == "actor":
                    actions = torch.as_tensor(data.label[idx], device=policy.device)
                    masks = torch.as_tensor(data.mask[idx], device=policy.device)
                    _, log_prob, _ = policy.evaluate_actions(obs, actions, action_masks=masks)
                    loss, optimizer = -log_prob.mean(), actor
                else:
                    target = torch.as_tensor(data.returns[idx], device=policy.device)
                    with torch.no_grad():  # only the critic's own layers learn here
                        features = policy.extract_features(obs, policy.vf_features_extractor)
                    latent = policy.mlp_extractor.forward_critic(features)
                    values = policy.value_net(latent).flatten()
                    loss, optimizer = config.value_coef * ((values - target) ** 2).mean(), critic
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
    policy.set_training_mode(False)

    def accuracy(idx: NDArray[np.int64]) -> tuple[float, float]:
        if len(idx) == 0:
            return float("nan"), float("nan")
        hits, sq = 0, 0.0
        with torch.no_grad():
            for start in range(0, len(idx), 256):
                part = idx[start : start + 256]
                obs, _ = policy.obs_to_tensor(data.observations(part))
                dist = policy.get_distribution(obs, action_masks=data.mask[part])
                best = dist.distribution.probs.argmax(dim=1).cpu().numpy()
                hits += int((best == data.label[part]).sum())
                values = policy.predict_values(obs).flatten().cpu().numpy()
                sq += float(((values - data.returns[part]) ** 2).sum())
        return hits / len(idx), sq / len(idx)

    held, mse = accuracy(hold)
    train_acc, _ = accuracy(fit[: max(len(hold), 256)])
    top1 = np.array([int(np.flatnonzero(m)[0]) for m in data.mask[hold]])
    return CloneReport(
        decisions=len(data),
        frames=data.frames,
        accuracy=held,
        top1_accuracy=float(np.mean(top1 == data.label[hold])) if len(hold) else float("nan"),
        train_accuracy=train_acc,
        value_mse=mse,
        seconds=time.perf_counter() - t0,
    )


def warm_start(
    policy: Any,
    env_config: GlobalEnvConfig,
    config: ImitationConfig,
    gamma: float,
    folder: Path,
    workers: int,
    seed: int,
    progress: bool = False,
) -> CloneReport:
    """Collect (or reuse) the oracle decisions in ``folder`` and clone them into ``policy``;
    writes ``folder/report.json``."""
    t0 = time.perf_counter()
    data = collect_shards(env_config, config, gamma, folder, workers, seed, progress)
    collected_s = time.perf_counter() - t0
    report = clone_policy(policy, data, config, seed)
    write_json_atomic(
        folder / "report.json",
        {**asdict(report), "collect_seconds": collected_s, "config": asdict(config)},
    )
    return report
