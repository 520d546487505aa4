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
observation, mask, the oracle's label, every candidate's true distance to the goal and the
discounted return that followed. :func:`clone_policy` then fits the actor by masked
cross-entropy (to the oracle's label, or to soft targets that share the probability among
near-equal candidates, :attr:`ImitationConfig.label_temperature_m`) and the critic to those
returns, and reports on held-out decisions its accuracy and *regret* (metres its choice
leaves between it and the goal beyond the best candidate) beside the top-1 rule's.

Files (resumable: a worker's finished shard is reused)::

    OUT/imitation/shard<k>.npz     the k-th 500 decisions (map bits packed)
    OUT/imitation/report.json      collection and cloning figures
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
from numpy.typing import NDArray
from tqdm import tqdm

from fsenav.core.errors import FsenavError
from fsenav.io.atomic import atomic_path, write_json_atomic
from fsenav.rl.global_env import GlobalEnvConfig, GlobalPolicyEnv
from fsenav.rl.headroom import candidate_goal_distances, oracle_action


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
    holdout_split: Literal["random", "tail"] = "random"
    """``random``: a random ``holdout`` fraction of the decisions (decisions a few global
    steps apart in one episode are near-duplicates, so this flatters the held-out figures);
    ``tail``: the last fraction in collection order, i.e. whole episodes (all but the one cut
    at the boundary) that no fitted decision comes from."""
    label_temperature_m: float = 0.0
    """0: the actor learns the oracle's single choice. > 0: it learns soft targets
    ``softmax(-(d - d_min) / T)`` over the valid candidates' goal distances ``d`` (metres), so
    two frontiers equally near the goal share the label and a far one gets almost none
    (decisions collected without distances fall back to the single choice)."""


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
    distances: NDArray[np.float32]
    """(N, A) true geodesic distance (m) from each candidate to the goal; ``inf`` for invalid
    or off-floor candidates, ``nan`` throughout for decisions collected before it was kept."""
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
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in _ARRAY_FIELDS if k in z.files}
            if "distances" not in arrays:  # shards written before distances were kept
                arrays["distances"] = np.full(z["mask"].shape, np.nan, np.float32)
            return cls(map_width=int(z["map_width"]), frames=int(z["frames"]), **arrays)

    def subset(self, index: NDArray[np.int64]) -> DecisionSet:
        """Decisions ``index`` (frames are not split: the subset keeps none)."""
        arrays = {k: getattr(self, k)[index] for k in _ARRAY_FIELDS}
        return DecisionSet(map_width=self.map_width, **arrays)

    @classmethod
    def concatenate(cls, parts: list[DecisionSet]) -> DecisionSet:
        arrays = {k: np.concatenate([getattr(p, k) for p in parts]) for k in _ARRAY_FIELDS}
        frames = sum(p.frames for p in parts)
        return cls(map_width=parts[0].map_width, frames=frames, **arrays)


_ARRAY_FIELDS = ("map_bits", "goal", "orientation", "mask", "label", "returns", "distances")
"""The per-decision arrays of :class:`DecisionSet` (what a shard file holds besides two
scalars)."""


_Row = tuple[dict[str, Any], NDArray[np.bool_], int, NDArray[np.float64]]
"""One decision while its episode plays: observation, mask, oracle label, goal distances."""


def soft_targets(
    distances: NDArray[np.floating[Any]],
    mask: NDArray[np.bool_],
    label: NDArray[np.int64],
    temperature_m: float,
) -> NDArray[np.float32]:
    """(N, A) target distributions: ``softmax(-(d - d_min) / T)`` over the valid candidates
    with a finite distance; one-hot on ``label`` where no distance is known or ``T <= 0``."""
    n, a = mask.shape
    out = np.zeros((n, a), np.float32)
    out[np.arange(n), label] = 1.0
    if temperature_m <= 0:
        return out
    known = mask & np.isfinite(distances)
    rows = known.any(axis=1)
    d = np.where(known, distances, np.inf)[rows]
    weight = np.exp(-(d - d.min(axis=1, keepdims=True)) / temperature_m)
    out[rows] = (weight / weight.sum(axis=1, keepdims=True)).astype(np.float32)
    return out


def choice_regret(
    distances: NDArray[np.floating[Any]], mask: NDArray[np.bool_], choice: NDArray[np.int64]
) -> NDArray[np.float64]:
    """(N,) metres between the chosen candidate's goal distance and the best valid one's;
    ``nan`` where a valid candidate's distance is unknown (off the floor, or not recorded)."""
    d = np.where(mask, distances, np.inf).astype(np.float64)
    complete = np.isfinite(np.where(mask, distances, 0.0)).all(axis=1)
    picked = d[np.arange(len(choice)), choice]
    with np.errstate(invalid="ignore"):  # inf - inf on incomplete rows, masked out below
        return np.where(complete, picked - d.min(axis=1), np.nan)


def random_choice_regret(
    distances: NDArray[np.floating[Any]], mask: NDArray[np.bool_]
) -> NDArray[np.float64]:
    """(N,) the expected :func:`choice_regret` of a uniformly random valid candidate."""
    per_action = [
        choice_regret(distances, mask, np.full(len(mask), a, np.int64))
        for a in range(mask.shape[1])
    ]
    return np.where(mask, np.stack(per_action, axis=1), 0.0).sum(1) / mask.sum(1)


def top1_choices(mask: NDArray[np.bool_]) -> NDArray[np.int64]:
    """(N,) the first valid action of each decision: the top-1 frontier when the actions are
    frontiers ranked best cost-utility first."""
    return np.argmax(mask, axis=1).astype(np.int64)


def finite_mean(values: NDArray[np.floating[Any]]) -> float:
    """Mean of the finite entries (``nan`` when there is none): regrets are ``nan`` where a
    candidate's distance is unknown."""
    finite = values[np.isfinite(values)]
    return float(finite.mean()) if len(finite) else float("nan")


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
    rows: list[tuple[_Row, float]] = []
    frames = 0
    obs, _ = env.reset(seed=seed)
    while len(rows) < decisions:
        kept: list[tuple[_Row, int]] = []
        rewards: list[float] = []
        done = False
        while not done:
            mask = env.action_masks()
            valid = np.flatnonzero(mask)
            distances = candidate_goal_distances(env)
            label = oracle_action(env, distances)
            if len(valid) >= 2:  # a single valid frontier teaches nothing
                kept.append(((obs, mask, label, distances), len(rewards)))
            act = label if rng.random() < oracle_prob else int(rng.choice(valid))
            obs, reward, terminated, truncated, info = env.step(act)
            frames += int(info["frames"])
            rewards.append(float(reward))
            done = terminated or truncated
        discounted = np.zeros(len(rewards) + 1)
        for t in range(len(rewards) - 1, -1, -1):
            discounted[t] = rewards[t] + gamma * discounted[t + 1]
        rows += [(row, float(discounted[t])) for row, t in kept]
        obs, _ = env.reset()
    maps = np.stack([r[0]["map"] > 0.5 for r, _ in rows])
    return DecisionSet(
        map_bits=np.packbits(maps, axis=-1),
        map_width=maps.shape[-1],
        goal=np.array([int(r[0]["goal"]) for r, _ in rows], np.int64),
        orientation=np.array([int(r[0]["orientation"]) for r, _ in rows], np.int64),
        mask=np.stack([r[1] for r, _ in rows]),
        label=np.array([r[2] for r, _ in rows], np.int64),
        returns=np.array([ret for _, ret in rows], np.float32),
        distances=np.stack([r[3] for r, _ in rows]).astype(np.float32),
        frames=frames,
    )


SHARD_DECISIONS = 500
"""Decisions per shard file: the unit of resumption (~5-10 minutes of one worker)."""

_worker_env: GlobalPolicyEnv | None = None


def _init_worker(env_config: GlobalEnvConfig) -> None:
    """Build one env per worker process (its houses are generated once, not per shard)."""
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
    """Held-out decisions where the oracle chose the top-1 frontier (the rule to beat; ``nan``
    for SemExp's unranked grid)."""
    train_accuracy: float
    value_mse: float
    seconds: float
    regret_m: float = float("nan")
    """Held-out mean of :func:`choice_regret` for the policy's most likely action."""
    top1_regret_m: float = float("nan")
    """The same for always taking the top-1 frontier (``nan`` for SemExp's unranked grid)."""
    random_regret_m: float = float("nan")
    """The same, in expectation, for a uniformly random valid frontier."""


def clone_policy(
    policy: Any, data: DecisionSet, config: ImitationConfig, seed: int, ranked: bool = True
) -> CloneReport:
    """Fit an SB3 maskable actor-critic ``policy`` to the oracle's labels and the returns.

    ``ranked``: the actions are frontiers best cost-utility first, so the top-1 rule is the
    baseline to report; ``False`` (SemExp's goal grid) leaves the top-1 figures ``nan``.
    """
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    n_hold = max(1, round(config.holdout * len(data))) if config.holdout > 0 else 0
    if config.holdout_split == "tail":
        order = np.arange(len(data))
        hold, fit = order[len(data) - n_hold :], order[: len(data) - n_hold]
    else:
        order = rng.permutation(len(data))
        hold, fit = order[:n_hold], order[n_hold:]
    targets = soft_targets(data.distances, data.mask, data.label, config.label_temperature_m)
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
                    target = torch.as_tensor(targets[idx], device=policy.device)
                    dist = policy.get_distribution(obs, action_masks=data.mask[idx])
                    log_probs = torch.log_softmax(dist.distribution.logits, dim=1)
                    loss = -(target * log_probs.clamp(min=-1e4)).sum(dim=1).mean()
                    optimizer = actor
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

    def value_mse(idx: NDArray[np.int64]) -> float:
        """The critic's squared error against the observed returns on ``idx``."""
        sq = 0.0
        with torch.no_grad():
            for start in range(0, len(idx), 256):
                part = idx[start : start + 256]
                obs, _ = policy.obs_to_tensor(data.observations(part))
                values = policy.predict_values(obs).flatten().cpu().numpy()
                sq += float(((values - data.returns[part]) ** 2).sum())
        return sq / len(idx) if len(idx) else float("nan")

    train_part = fit[: max(len(hold), 256)]
    held_accuracy, held_regret = score_choices(data, hold, policy_choices(policy, data, hold))
    top1_accuracy, top1_regret = (
        score_choices(data, hold, top1_choices(data.mask[hold])) if ranked else (np.nan, np.nan)
    )
    train_accuracy, _ = score_choices(data, train_part, policy_choices(policy, data, train_part))
    return CloneReport(
        decisions=len(data),
        frames=data.frames,
        accuracy=held_accuracy,
        top1_accuracy=top1_accuracy,
        train_accuracy=train_accuracy,
        value_mse=value_mse(hold),
        seconds=time.perf_counter() - t0,
        regret_m=held_regret,
        top1_regret_m=top1_regret,
        random_regret_m=finite_mean(random_choice_regret(data.distances[hold], data.mask[hold])),
    )


def policy_choices(policy: Any, data: DecisionSet, index: NDArray[np.int64]) -> NDArray[np.int64]:
    """(len(index),) an SB3 maskable ``policy``'s most likely valid action on those decisions."""
    best = []
    with torch.no_grad():
        for start in range(0, len(index), 256):
            part = index[start : start + 256]
            obs, _ = policy.obs_to_tensor(data.observations(part))
            dist = policy.get_distribution(obs, action_masks=data.mask[part])
            best.append(dist.distribution.probs.argmax(dim=1).cpu().numpy())
    return np.concatenate(best).astype(np.int64) if best else np.zeros(0, np.int64)


def score_choices(
    data: DecisionSet, index: NDArray[np.int64], choice: NDArray[np.int64]
) -> tuple[float, float]:
    """How often ``choice`` on decisions ``index`` is the oracle's, and its mean
    :func:`choice_regret` in metres (``nan`` where no distances were recorded)."""
    regret = choice_regret(data.distances[index], data.mask[index], choice)
    accuracy = float(np.mean(choice == data.label[index])) if len(index) else float("nan")
    return accuracy, finite_mean(regret)


def load_shards(folder: Path, first: int = 0, last: int | None = None) -> DecisionSet:
    """Shards ``first..last`` (inclusive, by their order in ``folder``) of a collection.

    Raises:
        FsenavError: no shard in that range.
    """
    paths = sorted(folder.glob("shard*.npz"))[first : None if last is None else last + 1]
    if not paths:
        raise FsenavError(f"{folder}: no decision shards (shard*.npz) in range {first}..{last}")
    return DecisionSet.concatenate([DecisionSet.load(p) for p in paths])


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
    report = clone_policy(policy, data, config, seed, env_config.io.uses_frontier_actions)
    write_json_atomic(
        folder / "report.json",
        {**asdict(report), "collect_seconds": collected_s, "config": asdict(config)},
    )
    return report
