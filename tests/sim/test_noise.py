"""Depth noise claims: seeded, unbiased, growing with distance, pure, and shape-preserving."""

from __future__ import annotations

import numpy as np
import pytest

from fsenav.sim.noise import DepthNoiseConfig, apply_depth_noise, axial_sigma_m, depth_edges

GAUSS_ONLY = DepthNoiseConfig(dropout_prob=0.0, edge_dropout_prob=0.0)


def flat(depth_m: float, shape: tuple[int, int] = (200, 300)) -> np.ndarray:
    return np.full(shape, depth_m, dtype=np.float32)


def test_same_seed_same_noise_other_seed_other_noise() -> None:
    """Seeded generators make the model deterministic."""
    depth = flat(2.0)
    a = apply_depth_noise(depth, np.random.default_rng(3))
    b = apply_depth_noise(depth, np.random.default_rng(3))
    c = apply_depth_noise(depth, np.random.default_rng(4))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_input_is_not_mutated() -> None:
    """apply_depth_noise returns a new array and leaves its input alone."""
    depth = flat(1.5)
    depth[10:20, 10:20] = 0.0
    before = depth.copy()
    out = apply_depth_noise(depth, np.random.default_rng(0))
    np.testing.assert_array_equal(depth, before)
    assert out is not depth and not np.shares_memory(out, depth)


@pytest.mark.parametrize("depth_m", [1.0, 3.0, 5.0])
def test_noise_is_unbiased_with_the_model_sigma(depth_m: float) -> None:
    """The mean stays at the true depth and the spread matches sigma(z) within 3 %."""
    n = 60_000
    out = apply_depth_noise(flat(depth_m, (200, 300)), np.random.default_rng(1), GAUSS_ONLY)
    sigma = float(axial_sigma_m(np.array([depth_m]), GAUSS_ONLY)[0])
    assert abs(float(out.mean()) - depth_m) < 4.0 * sigma / np.sqrt(n)
    assert float(out.std()) == pytest.approx(sigma, rel=0.03)


def test_sigma_grows_quadratically_as_the_cited_fit() -> None:
    """sigma(z) = 1.2 mm + 1.9 mm/m^2 (z - 0.4 m)^2: ~1.9 mm at 1 m, ~4.1 cm at 5 m."""
    sigma = axial_sigma_m(np.array([1.0, 5.0]), DepthNoiseConfig())
    assert sigma[0] == pytest.approx(0.0012 + 0.0019 * 0.36, rel=1e-5)
    assert sigma[1] == pytest.approx(0.0012 + 0.0019 * 4.6**2, rel=1e-5)


def test_invalid_pixels_stay_invalid() -> None:
    """Pixels without a reading (0) stay 0; dropouts only add zeros."""
    depth = flat(2.0)
    depth[:, :50] = 0.0
    out = apply_depth_noise(depth, np.random.default_rng(2))
    assert np.all(out[:, :50] == 0.0)
    assert np.all(out >= 0.0)


def test_random_dropout_rate_matches_its_probability() -> None:
    """About dropout_prob of a flat image (no edges) is lost."""
    cfg = DepthNoiseConfig(dropout_prob=0.05, edge_dropout_prob=0.0)
    out = apply_depth_noise(flat(2.0), np.random.default_rng(5), cfg)
    assert float((out == 0.0).mean()) == pytest.approx(0.05, abs=0.005)


def test_edge_dropouts_hit_discontinuities_only() -> None:
    """On a step from 1 m to 3 m only pixels next to the step are lost, at about the rate set."""
    depth = flat(1.0, (400, 100))
    depth[:, 50:] = 3.0
    edges = depth_edges(depth, 0.1)
    assert edges[:, 49].all() and edges[:, 50].all()
    assert edges.sum() == 2 * 400
    cfg = DepthNoiseConfig(dropout_prob=0.0, edge_dropout_prob=0.5)
    lost = apply_depth_noise(depth, np.random.default_rng(6), cfg) == 0.0
    assert not lost[:, :49].any() and not lost[:, 51:].any()
    assert float(lost[:, 49:51].mean()) == pytest.approx(0.5, abs=0.05)


def test_shape_and_dtype_are_kept() -> None:
    """(H, W, 1) float32 in, (H, W, 1) float32 out; other shapes are refused."""
    out = apply_depth_noise(flat(2.0)[..., None], np.random.default_rng(0))
    assert out.shape == (200, 300, 1) and out.dtype == np.float32
    with pytest.raises(ValueError):
        apply_depth_noise(np.zeros((2, 3, 4), np.float32), np.random.default_rng(0))


def test_noiseless_config_returns_an_equal_copy() -> None:
    """DepthNoiseConfig.noiseless() switches every effect off."""
    depth = flat(2.0)
    depth[:, 100:] = 4.0
    out = apply_depth_noise(depth, np.random.default_rng(0), DepthNoiseConfig.noiseless())
    np.testing.assert_array_equal(out, depth)
