"""MaskablePPO with our network: masked actions get probability 0; log-prob shapes are (B,)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from fsenav.policy.architecture import build_policy
from fsenav.policy.networks import PolicyNetConfig, count_parameters
from fsenav.policy.policy_io import PolicyIOConfig

IO = PolicyIOConfig(local_size_cells=160, pool=4)


def _batch(b: int, seed: int = 0) -> tuple[dict[str, torch.Tensor], np.ndarray]:
    rng = np.random.default_rng(seed)
    obs = {
        "map": torch.as_tensor((rng.random((b, 24, 40, 40)) < 0.2).astype(np.float32)),
        "goal": torch.as_tensor(rng.integers(0, 6, b)),
        "orientation": torch.as_tensor(rng.integers(0, 72, b)),
    }
    masks = rng.random((b, 4)) < 0.5
    masks[:, 0] |= ~masks.any(axis=1)
    return obs, masks


@pytest.fixture(scope="module")
def policy():  # type: ignore[no-untyped-def]
    torch.manual_seed(0)
    return build_policy(IO.observation_space(), IO.action_space(), PolicyNetConfig.preset("debug"))


def test_masked_actions_have_zero_probability_and_are_never_sampled(policy) -> None:  # type: ignore[no-untyped-def]
    """Probabilities of masked actions are exactly 0 and 200 sampled actions are all valid."""
    obs, masks = _batch(16)
    with torch.no_grad():
        pre = policy.obs_to_tensor({k: v.numpy() for k, v in obs.items()})[0]
        dist = policy.get_distribution(pre, action_masks=masks)
        probs = dist.distribution.probs.numpy()
        assert (probs[~masks] == 0).all()
        np.testing.assert_allclose(probs.sum(axis=1), 1.0, rtol=1e-5)
        for _ in range(200):
            actions = dist.sample().numpy()
            assert masks[np.arange(16), actions].all()


def test_evaluate_actions_log_prob_is_per_sample(policy) -> None:  # type: ignore[no-untyped-def]
    """evaluate_actions on a batch returns values (B, 1), log_prob (B,) and entropy (B,), and
    log_prob[b] equals the value computed for sample b alone: no (B, 1) x (B,) broadcast into
    (B, B) (the reference code's defect)."""
    b = 8
    obs, masks = _batch(b, seed=1)
    actions = torch.as_tensor([int(np.flatnonzero(m)[0]) for m in masks])
    with torch.no_grad():
        pre = policy.obs_to_tensor({k: v.numpy() for k, v in obs.items()})[0]
        values, log_prob, entropy = policy.evaluate_actions(pre, actions, action_masks=masks)
        assert values.shape == (b, 1) and log_prob.shape == (b,) and entropy.shape == (b,)
        for k in range(b):
            one = {key: v[k : k + 1] for key, v in pre.items()}
            _, lp, _ = policy.evaluate_actions(
                one, actions[k : k + 1], action_masks=masks[k : k + 1]
            )
            assert lp.shape == (1,)
            assert float(lp[0]) == pytest.approx(float(log_prob[k]), abs=1e-5)


def test_network_presets_build_with_the_right_sizes() -> None:
    """Features: paper 256-d after 2048-d conv features (~16 M parameters at 24x240x240), cpu
    64-d (< 1 M at 24x120x120), debug 16-d; the extractor's output width matches."""
    from fsenav.policy.networks import MapFeaturesExtractor

    cases = [("paper", 2, 256, (14e6, 18e6)), ("cpu", 4, 64, (1e5, 1e6))]
    for name, pool, dim, (lo, hi) in cases:
        io = PolicyIOConfig(pool=pool)
        net = PolicyNetConfig.preset(name)
        extractor = MapFeaturesExtractor(io.observation_space(), net)
        p = io.policy_size_cells
        out = extractor(
            {
                "map": torch.zeros(2, 24, p, p),
                "goal": torch.eye(6)[[0, 5]],
                "orientation": torch.eye(72)[[3, 71]],
            }
        )
        assert out.shape == (2, dim) == (2, net.features_dim)
        assert lo < count_parameters(extractor) < hi
