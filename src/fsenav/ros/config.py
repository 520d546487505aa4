"""Settings of the ROS nodes, importable without ROS (the command line reads its defaults
here)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from fsenav.core.observations import CameraConfig
from fsenav.eval.runner import DEFAULT_DATASET_DIR


@dataclass(frozen=True)
class NodeConfig:
    """Settings of the ``fsenav`` node (``fsenav ros run``)."""

    target: str | None = None
    """Target category (a name of :data:`fsenav.core.categories.GOAL_CATEGORIES`); else the
    private parameter ``~target``, else the first ``/fsenav/target`` message."""
    method: str = "fse"
    """A method of :data:`fsenav.eval.methods.METHODS` with a map."""
    seg: str = "learned"
    """Segmenter spec (``gt`` reads :data:`SEMANTIC_TOPIC`, the simulator's ground truth)."""
    checkpoint: Path | None = None
    """Policy checkpoint of a learned method (default: the committed one)."""
    camera: CameraConfig = field(default_factory=lambda: CameraConfig(normalize_depth=False))
    """The agent's camera: incoming frames are resampled to it; depth in metres, as a
    RealSense reports it."""
    seed: int = 0
    """Seed of the agent's random choices (each new target resets the agent with it)."""
    sync_slop_s: float = 0.05
    """Largest stamp difference of an RGB, depth and odometry triple, seconds."""
    queue_size: int = 10
    """Messages per topic kept for pairing."""
    stale_after_s: float = 5.0
    """Without a frame for this long the status says so (and the log, once per period)."""


@dataclass(frozen=True)
class SimNodeConfig:
    """What ``fsenav ros sim`` plays."""

    split: str = "val"
    """Split name of ``dataset_dir``, or a dataset folder."""
    dataset_dir: Path = DEFAULT_DATASET_DIR
    """Dataset folder for bare split names."""
    episode: int = 0
    """Index of the episode within the split."""
    semantic: bool = False
    """Also publish the ground-truth semantic image (for a node run with ``--seg gt``)."""
    camera: CameraConfig = field(default_factory=lambda: CameraConfig(normalize_depth=False))
    """The simulated camera (depth published in metres, 32FC1)."""
    connect_timeout_s: float = 60.0
    """How long to wait for the node (its subscriptions and a status naming the target)."""
    action_timeout_s: float = 10.0
    """A frame unanswered for this long is published again."""
    max_repeats: int = 5
    """Unanswered repeats of one frame before the episode is given up."""
