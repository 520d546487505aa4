"""A seeded noise model for depth images, in the style of a structured-light RGB-D sensor.

Rendered depth is exact; real sensors are not. This model adds the three effects that matter
most to a mapper fed by a Kinect-like camera (a model choice, documented rather than fitted):

1. Axial Gaussian noise whose standard deviation grows with the square of the distance,
   ``sigma(z) = a + b * (z - z0)**2`` metres, with ``a = 1.2 mm``, ``b = 1.9 mm / m**2`` and
   ``z0 = 0.4 m``, the fit that Nguyen, Izadi and Lovell report for the Kinect v1 ("Modeling
   Kinect Sensor Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT 2012): about
   2 mm at 1 m, 1.3 cm at 3 m, 4 cm at 5 m. Zero-mean, so the depth stays unbiased.
2. Random dropouts: isolated pixels with no reading.
3. Edge dropouts: pixels on a depth discontinuity (a jump to a 4-neighbour larger than a
   fraction of the depth), where a structured-light projector casts a shadow, are lost with
   some probability.

Lost pixels read 0.0, the renderer's value for "nothing hit". The model works on metric
z-depth before clipping and normalisation (the env applies those afterwards). Cost on a 2-core
CPU: about 5 ms for a 640x480 image (most of it drawing the Gaussians), 0.3 ms for 160x120.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class DepthNoiseConfig:
    """Parameters of :func:`apply_depth_noise` (defaults: Kinect-v1-like, see the module)."""

    sigma_base_m: float = 0.0012
    """Constant part ``a`` of the axial standard deviation, metres."""
    sigma_quadratic_per_m: float = 0.0019
    """Quadratic coefficient ``b`` of the axial standard deviation, metres per square metre."""
    sigma_offset_m: float = 0.4
    """Depth ``z0`` at which the quadratic term vanishes, metres."""
    dropout_prob: float = 0.002
    """Probability that any valid pixel is lost."""
    edge_dropout_prob: float = 0.3
    """Probability that a pixel on a depth discontinuity is lost."""
    edge_jump_fraction: float = 0.1
    """A jump to a 4-neighbour above this fraction of the pixel's depth marks a discontinuity."""

    def __post_init__(self) -> None:
        for name in ("dropout_prob", "edge_dropout_prob"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"DepthNoiseConfig.{name} must lie in [0, 1], got {value}")
        if self.sigma_base_m < 0 or self.sigma_quadratic_per_m < 0:
            raise ValueError("DepthNoiseConfig noise coefficients must be non-negative")

    @classmethod
    def noiseless(cls) -> DepthNoiseConfig:
        """A configuration that changes nothing (useful to switch noise off by config)."""
        return cls(
            sigma_base_m=0.0, sigma_quadratic_per_m=0.0, dropout_prob=0.0, edge_dropout_prob=0.0
        )


def axial_sigma_m(depth_m: NDArray[np.floating], config: DepthNoiseConfig) -> NDArray[np.float32]:
    """Standard deviation of the axial noise at each depth, metres (same shape as ``depth_m``)."""
    z = np.asarray(depth_m, np.float32)
    offset = z - np.float32(config.sigma_offset_m)
    return np.float32(config.sigma_base_m) + np.float32(config.sigma_quadratic_per_m) * offset**2


def depth_edges(depth_m: NDArray[np.floating], jump_fraction: float) -> NDArray[np.bool_]:
    """(H, W) True where a valid pixel differs from a 4-neighbour by > ``jump_fraction`` x depth.

    Invalid neighbours (depth 0) count as a jump, so silhouettes against nothing are edges;
    the image border is not.
    """
    z = np.asarray(depth_m, np.float32)
    limit = jump_fraction * z
    edges = np.zeros(z.shape, dtype=bool)
    dv = np.abs(np.diff(z, axis=0))
    dh = np.abs(np.diff(z, axis=1))
    edges[:-1] |= dv > limit[:-1]
    edges[1:] |= dv > limit[1:]
    edges[:, :-1] |= dh > limit[:, :-1]
    edges[:, 1:] |= dh > limit[:, 1:]
    return edges & (z > 0)


def apply_depth_noise(
    depth_m: NDArray[np.floating],
    rng: np.random.Generator,
    config: DepthNoiseConfig = DepthNoiseConfig(),
) -> NDArray[np.float32]:
    """A noisy copy of a metric depth image; the input is never modified.

    Every call draws the same amount of randomness from ``rng`` whatever the configuration,
    so a seeded generator gives the same noise for the same image.

    Args:
        depth_m: (H, W) or (H, W, 1) z-depth in metres, 0 where there is no reading.
        rng: the source of randomness (e.g. the env's ``np_random``).
        config: noise parameters.

    Returns:
        float32 array of the input's shape: ``depth + N(0, sigma(depth)**2)`` on valid
        pixels, 0.0 on pixels that were invalid or dropped.
    """
    depth = np.asarray(depth_m)
    if not (depth.ndim == 2 or (depth.ndim == 3 and depth.shape[-1] == 1)):
        raise ValueError(f"depth must be (H, W) or (H, W, 1), got shape {depth.shape}")
    z = depth.reshape(depth.shape[:2]).astype(np.float32)  # a copy: the input stays intact
    gauss = np.asarray(rng.standard_normal(z.shape, dtype=np.float32))
    uniform = np.asarray(rng.random(z.shape, dtype=np.float32))

    gauss *= axial_sigma_m(z, config)
    at_edge = depth_edges(z, config.edge_jump_fraction)
    np.add(z, gauss, out=z, where=z > 0)
    # An edge pixel survives only if neither the random nor the edge dropout takes it.
    p_edge = 1.0 - (1.0 - config.dropout_prob) * (1.0 - config.edge_dropout_prob)
    p_lost = np.where(at_edge, np.float32(p_edge), np.float32(config.dropout_prob))
    np.copyto(z, np.float32(0.0), where=uniform < p_lost)
    np.maximum(z, 0.0, out=z)
    return z.reshape(depth.shape)
