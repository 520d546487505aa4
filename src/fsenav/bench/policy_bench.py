"""``fsenav bench policy``: the wall time of one global-policy decision on the CPU."""

from __future__ import annotations

import statistics
import time

import numpy as np
import torch
from gymnasium import spaces

from fsenav.policy.architecture import build_policy
from fsenav.policy.networks import PolicyNetConfig, count_parameters


def benchmark_policy(
    net: PolicyNetConfig,
    observation_space: spaces.Dict,
    action_space: spaces.Discrete,
    repeats: int = 30,
    threads: int = 1,
    seed: int = 0,
) -> dict[str, float | int | str]:
    """Median wall time of one masked deterministic decision (``policy.predict``) on CPU.

    Returns:
        ``policy_ms`` (median), ``policy_p90_ms``, ``parameters``, ``preset``, ``threads``.
    """
    previous = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        policy = build_policy(observation_space, action_space, net)
        rng = np.random.default_rng(seed)
        obs = {k: v for k, v in observation_space.sample().items()}
        obs["map"] = (rng.random(obs["map"].shape) < 0.1).astype(np.float32)
        mask = np.ones(int(action_space.n), bool)
        mask[1::2] = False
        times = []
        for k in range(repeats + 3):
            t0 = time.perf_counter()
            policy.predict(obs, deterministic=True, action_masks=mask)
            if k >= 3:
                times.append(1e3 * (time.perf_counter() - t0))
    finally:
        torch.set_num_threads(previous)
    times.sort()
    return {
        "policy_ms": statistics.median(times),
        "policy_p90_ms": times[int(0.9 * (len(times) - 1))],
        "parameters": count_parameters(policy),
        "preset": net.name,
        "threads": threads,
    }
