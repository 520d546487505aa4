"""Segmenters: RGB-D (or ground-truth) frames -> per-category score images.

Every segmenter implements one method, :meth:`Segmenter.segment`::

    segment(observations: Mapping[str, np.ndarray]) -> np.ndarray  # (C, H, W) float32 in [0, 1]

where ``C = NUM_CATEGORIES``, channel ``c`` scores category id ``c + 1`` (see
:mod:`fsenav.core.categories`), and ``H, W`` is the size of ``observations["rgb"]``. The
mapper counts a pixel for category ``c + 1`` where the score is positive (the paper's pipeline
thresholds the network's confidences before projecting them onto the map).

Implementations, chosen by :func:`load_segmenter` from one spec string:

* ``"gt"``: :class:`GroundTruthSegmenter`, one-hot of ``observations["semantic"]`` (the paper's
  ablation "with ground-truth segmentation").
* ``"learned"``: :class:`LearnedSegmenter` with the committed checkpoint trained in the
  episodes' world (:func:`default_checkpoint`; :data:`CHECKPOINTS`), a RedNet-style RGB-D
  network (:mod:`fsenav.perception.rednet`); softmax scores, those below
  ``confidence_threshold`` set to 0. A path to a ``.pt`` file made by ``fsenav seg train``
  works too.
* ``"package.module:name"``: a user-supplied segmenter. ``name`` is looked up in the imported
  module and may be

  - an object with a ``segment(observations)`` method,
  - a function ``segment(observations) -> scores`` (exactly one required parameter), or
  - a class or factory callable with no required parameters returning such an object.

  Its output is checked on every call (shape (C, H, W), float32, finite, in [0, 1]); a wrong
  output raises :class:`SegmenterOutputError` naming the spec.

Inputs the learned segmenter reads (Habitat conventions): ``rgb`` uint8
(H, W, 3); ``depth`` float32 (H, W, 1), by default normalised to [0, 1] over
``[min_depth_m, max_depth_m]`` and de-normalised as ``min + d * (max - min)`` (not SemExp's
``min + d * max``), or metres with ``DepthFormat(normalized=False)``.
"""

from __future__ import annotations

import importlib
import inspect
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812
from numpy.typing import NDArray

from fsenav.core.categories import CATEGORIES, NUM_CATEGORIES
from fsenav.core.errors import FsenavError
from fsenav.core.habitat import MAX_DEPTH_M, MIN_DEPTH_M
from fsenav.io.tensor_files import UnreadableTensorFileError, load_tensors
from fsenav.perception.rednet import RedNet, RedNetConfig
from fsenav.sim.houses import DEFAULT_WORLD, canonical_world

ScoreArray = NDArray[np.float32]

WEIGHTS_DIR: Path = Path(__file__).resolve().parent / "weights"
"""Where the committed segmenter checkpoints live (``weights/README.md`` says how each was made)."""

CHECKPOINTS: dict[str, Path] = {
    "homes": WEIGHTS_DIR / "rednet_homes.pt",
    "simple": WEIGHTS_DIR / "rednet_cpu.pt",
}
"""The committed checkpoints by the world (:data:`fsenav.sim.houses.WORLDS`) whose houses they
were trained on. A network sees only the furniture, materials and look-alikes of its own
world's generator well (the simple world's calls 40% of the homes world's chair pixels couch),
so ``--seg learned`` takes the one of the episodes' world."""

FALLBACK_WORLD: str = "simple"
"""The world whose checkpoint runs on worlds with none of their own (``large`` and ``zoned``
draw the simple world's furniture and materials)."""

DEFAULT_CHECKPOINT: Path = CHECKPOINTS[DEFAULT_WORLD]
"""The checkpoint ``load_segmenter("learned")`` uses where no world is named: the default
world's (what a robot in a real home or Habitat's scans get)."""


def default_checkpoint(world: str | None = None) -> Path:
    """The committed checkpoint for episodes of ``world`` (None: :data:`DEFAULT_WORLD`): its
    own if there is one, else :data:`FALLBACK_WORLD`'s."""
    name = canonical_world(world) if world is not None else DEFAULT_WORLD
    return CHECKPOINTS.get(name, CHECKPOINTS[FALLBACK_WORLD])


def checkpoint_world(checkpoint: str | Path) -> str | None:
    """The world a committed checkpoint was trained in; None for any other file."""
    path = Path(checkpoint).resolve()
    return next((w for w, p in CHECKPOINTS.items() if p.resolve() == path), None)


def resolve_spec(spec: str, world: str | None) -> str:
    """``spec`` with ``learned`` replaced by the path of :func:`default_checkpoint` of
    ``world``, so that what a run records names the network that ran."""
    return str(default_checkpoint(world)) if spec == "learned" else spec


CHECKPOINT_FORMAT = "fsenav-rednet-1"
MIN_FRAME_PX = 16


class ObservationError(FsenavError, ValueError):
    """An observation a segmenter cannot read (missing key, wrong shape, dtype or size)."""


class CheckpointError(FsenavError):
    """A segmentation checkpoint that is missing, unreadable or made for other categories."""


class SegmenterOutputError(FsenavError):
    """A (user-supplied) segmenter returned scores of the wrong shape, dtype or range."""


@runtime_checkable
class Segmenter(Protocol):
    """Anything that turns an observation dict into per-category scores."""

    def segment(self, observations: Mapping[str, np.ndarray]) -> ScoreArray:
        """Per-category scores.

        Args:
            observations: Habitat-style observations; at least ``rgb`` (H, W, 3) uint8.

        Returns:
            (C, H, W) float32 in [0, 1], channel ``c`` for category id ``c + 1``.
        """
        ...


# ----------------------------------------------------------------------------- input checks


def _frame_size(observations: Mapping[str, np.ndarray]) -> tuple[int, int]:
    """``(H, W)`` of ``observations["rgb"]``, checked to be a (H, W, 3) uint8 image."""
    rgb = observations.get("rgb")
    if rgb is None:
        raise ObservationError("observations have no 'rgb' entry")
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ObservationError(f"'rgb' must be (H, W, 3), got shape {rgb.shape}")
    if rgb.dtype != np.uint8:
        raise ObservationError(f"'rgb' must be uint8, got {rgb.dtype}")
    h, w = rgb.shape[:2]
    if h < MIN_FRAME_PX or w < MIN_FRAME_PX:
        raise ObservationError(f"'rgb' is {w}x{h}; frames must be at least {MIN_FRAME_PX} px")
    return h, w


def _single_channel(observations: Mapping[str, np.ndarray], key: str, hw: tuple[int, int]) -> Any:
    """``observations[key]`` as (H, W), accepting (H, W, 1) or (H, W) of the rgb's size."""
    value = observations.get(key)
    if value is None:
        raise ObservationError(f"observations have no {key!r} entry")
    arr = np.asarray(value)
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[..., 0]
    if arr.ndim != 2:
        raise ObservationError(f"{key!r} must be (H, W, 1), got shape {np.asarray(value).shape}")
    if arr.shape != hw:
        raise ObservationError(
            f"{key!r} is {arr.shape[1]}x{arr.shape[0]} but 'rgb' is {hw[1]}x{hw[0]}"
        )
    return arr


def check_scores(scores: Any, hw: tuple[int, int], source: str) -> ScoreArray:
    """Return ``scores`` if it is a valid (C, H, W) float32 score array in [0, 1], else raise."""
    expected = (NUM_CATEGORIES, *hw)
    if not isinstance(scores, np.ndarray) or scores.shape != expected:
        shape = getattr(scores, "shape", type(scores).__name__)
        raise SegmenterOutputError(f"segmenter {source} returned {shape}, expected {expected}")
    if scores.dtype != np.float32:
        raise SegmenterOutputError(f"segmenter {source} returned {scores.dtype}, expected float32")
    if not np.all(np.isfinite(scores)) or scores.min() < 0.0 or scores.max() > 1.0:
        raise SegmenterOutputError(f"segmenter {source} returned scores outside [0, 1]")
    return scores


# ----------------------------------------------------------------------------- ground truth


class GroundTruthSegmenter:
    """One-hot scores from ``observations["semantic"]`` ((H, W, 1) int, 1-based category ids)."""

    def segment(self, observations: Mapping[str, np.ndarray]) -> ScoreArray:
        """(C, H, W) float32 one-hot: 1 where the semantic id is ``c + 1``, 0 elsewhere."""
        hw = _frame_size(observations)
        sem = _single_channel(observations, "semantic", hw)
        if not np.issubdtype(sem.dtype, np.integer):
            raise ObservationError(f"'semantic' must hold integer ids, got {sem.dtype}")
        if sem.size and (sem.min() < 0 or sem.max() > NUM_CATEGORIES):
            raise ObservationError(
                f"'semantic' ids must be in 0..{NUM_CATEGORIES}, got {sem.min()}..{sem.max()}"
            )
        ids = np.arange(1, NUM_CATEGORIES + 1, dtype=sem.dtype)[:, None, None]
        return (sem[None] == ids).astype(np.float32)


# ----------------------------------------------------------------------------- checkpoints


@dataclass(frozen=True)
class Checkpoint:
    """A trained segmentation network and the facts needed to use it."""

    model_config: RedNetConfig
    categories: tuple[str, ...]
    state_dict: dict[str, torch.Tensor]
    frame_size_px: tuple[int, int] | None = None
    """``(width, height)`` the network was trained at, or None if unknown."""
    extra: Mapping[str, Any] | None = None
    """Training facts (step, train config, metrics), informational."""


def save_checkpoint(
    path: str | Path,
    model: RedNet,
    *,
    frame_size_px: tuple[int, int] | None = None,
    extra: Mapping[str, Any] | None = None,
    half: bool = True,
) -> Path:
    """Write a segmentation checkpoint atomically (``torch.save`` of a plain dict).

    The dict holds ``format``, ``config`` (the :class:`RedNetConfig` as a dict), ``categories``
    (the category list the class ids refer to), ``state_dict`` (floating tensors stored as
    fp16 when ``half``, to keep the cpu preset well under 10 MB), ``frame_size_px`` and
    ``extra``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {
        k: (v.detach().half() if half and v.is_floating_point() else v.detach()).cpu()
        for k, v in model.state_dict().items()
    }
    payload = {
        "format": CHECKPOINT_FORMAT,
        "config": model.config.to_dict(),
        "categories": list(CATEGORIES),
        "state_dict": state,
        "frame_size_px": list(frame_size_px) if frame_size_px else None,
        "extra": dict(extra or {}),
    }
    tmp = path.with_name(path.name + ".tmp")
    torch.save(payload, tmp)
    tmp.replace(path)
    return path


def load_checkpoint(path: str | Path) -> Checkpoint:
    """Read a checkpoint written by :func:`save_checkpoint`.

    Raises:
        CheckpointError: the file is missing or unreadable, or its category list differs
            from :data:`fsenav.core.categories.CATEGORIES` (the message names both lists).
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(
            f"no segmentation checkpoint at {path}; train one with `fsenav seg train` "
            "or use the ground-truth segmenter ('gt')"
        )
    try:
        payload = load_tensors(path)
    except UnreadableTensorFileError as err:
        raise CheckpointError(f"cannot read segmentation checkpoint {path}: {err}") from None
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path} is not an fsenav segmentation checkpoint")
    categories = tuple(payload["categories"])
    if categories != CATEGORIES:
        raise CheckpointError(
            f"{path} was trained for categories [{', '.join(categories)}] but fsenav uses "
            f"[{', '.join(CATEGORIES)}]; retrain it with `fsenav seg train`"
        )
    size = payload.get("frame_size_px")
    return Checkpoint(
        model_config=RedNetConfig.from_dict(payload["config"]),
        categories=categories,
        state_dict=payload["state_dict"],
        frame_size_px=(int(size[0]), int(size[1])) if size else None,
        extra=payload.get("extra") or {},
    )


def build_model(checkpoint: Checkpoint, device: str | torch.device = "cpu") -> RedNet:
    """The network of ``checkpoint`` in fp32, in eval mode, on ``device``."""
    model = RedNet(checkpoint.model_config)
    state = {k: v.float() if v.is_floating_point() else v for k, v in checkpoint.state_dict.items()}
    model.load_state_dict(state)
    return model.to(device).eval()


# ----------------------------------------------------------------------------- learned


@dataclass(frozen=True)
class DepthFormat:
    """How ``observations["depth"]`` encodes distance (Habitat's depth sensor settings)."""

    normalized: bool = True
    """True: values in [0, 1] over ``[min_depth_m, max_depth_m]``; False: metres."""
    min_depth_m: float = MIN_DEPTH_M
    """Habitat's ``MIN_DEPTH``: the distance a normalised 0 stands for."""
    max_depth_m: float = MAX_DEPTH_M
    """Habitat's ``MAX_DEPTH``: the distance a normalised 1 stands for."""

    def to_metres(self, depth: NDArray[np.floating]) -> NDArray[np.float32]:
        """Depth in metres, ``min + d * (max - min)`` for normalised input."""
        d = depth.astype(np.float32, copy=False)
        if not self.normalized:
            return d
        return np.float32(self.min_depth_m) + d * np.float32(self.max_depth_m - self.min_depth_m)


class LearnedSegmenter:
    """Softmax scores of a RedNet-style network; scores below a threshold become 0.

    Args:
        checkpoint_path: a file written by ``fsenav seg train`` (:func:`save_checkpoint`).
        confidence_threshold: scores below this are set to 0 (0 keeps every score).
        device: torch device to run on, e.g. ``"cpu"`` or ``"cuda:0"``.
        depth_format: how the observation's depth is encoded.
        processing_size_px: ``(width, height)`` to run the network at; frames of another size
            are resized to it and the scores resized back. Default: the size the checkpoint
            was trained at (or the frame's own size if the checkpoint does not say).

    Raises:
        CheckpointError: see :func:`load_checkpoint`.
    """

    def __init__(
        self,
        checkpoint_path: str | Path,
        confidence_threshold: float = 0.5,
        device: str | torch.device = "cpu",
        depth_format: DepthFormat | None = None,
        processing_size_px: tuple[int, int] | None = None,
    ) -> None:
        checkpoint = load_checkpoint(checkpoint_path)
        self._init(
            build_model(checkpoint, device),
            confidence_threshold,
            depth_format or DepthFormat(),
            processing_size_px or checkpoint.frame_size_px,
        )
        self.checkpoint_path: Path | None = Path(checkpoint_path)

    @classmethod
    def from_model(
        cls,
        model: RedNet,
        confidence_threshold: float = 0.5,
        depth_format: DepthFormat | None = None,
        processing_size_px: tuple[int, int] | None = None,
    ) -> LearnedSegmenter:
        """Wrap an in-memory network (switched to eval mode, kept on its device)."""
        seg = cls.__new__(cls)
        seg._init(
            model.eval(), confidence_threshold, depth_format or DepthFormat(), processing_size_px
        )
        return seg

    def _init(
        self,
        model: RedNet,
        confidence_threshold: float,
        depth_format: DepthFormat,
        processing_size_px: tuple[int, int] | None,
    ) -> None:
        if not 0.0 <= confidence_threshold <= 1.0:
            raise FsenavError(f"confidence_threshold must be in [0, 1], got {confidence_threshold}")
        if model.config.num_classes != NUM_CATEGORIES + 1:
            raise CheckpointError(
                f"network has {model.config.num_classes} classes, expected {NUM_CATEGORIES + 1}"
            )
        self.model = model
        self.device = next(model.parameters()).device
        self.confidence_threshold = float(confidence_threshold)
        self.depth_format = depth_format
        self.processing_size_px = processing_size_px
        self.checkpoint_path = None

    def _inputs(self, observations: Mapping[str, np.ndarray]) -> tuple[torch.Tensor, torch.Tensor]:
        hw = _frame_size(observations)
        depth = _single_channel(observations, "depth", hw)
        if not np.issubdtype(depth.dtype, np.floating):
            raise ObservationError(f"'depth' must be float, got {depth.dtype}")
        depth_m = self.depth_format.to_metres(depth)
        rgb = torch.from_numpy(np.ascontiguousarray(observations["rgb"]))
        rgb_t = rgb.to(self.device).permute(2, 0, 1)[None].float().div_(255.0)
        depth_t = torch.from_numpy(np.ascontiguousarray(depth_m)).to(self.device)[None, None]
        return rgb_t, depth_t

    def segment(self, observations: Mapping[str, np.ndarray]) -> ScoreArray:
        """(C, H, W) float32 softmax scores in [0, 1], below-threshold scores set to 0."""
        rgb, depth_m = self._inputs(observations)
        hw = rgb.shape[-2:]
        with torch.inference_mode():
            probs = self.probabilities(rgb, depth_m)[0, 1:]
            if probs.shape[-2:] != hw:
                probs = F.interpolate(probs[None], size=hw, mode="bilinear", align_corners=False)[0]
            if self.confidence_threshold > 0.0:
                probs = probs.masked_fill(probs < self.confidence_threshold, 0.0)
            probs = probs.clamp_(0.0, 1.0).cpu()
        scores: ScoreArray = probs.numpy().astype(np.float32, copy=False)
        return scores

    def probabilities(self, rgb: torch.Tensor, depth_m: torch.Tensor) -> torch.Tensor:
        """Softmax over background + categories, (B, C + 1, h, w) at the processing size.

        Args:
            rgb: (B, 3, H, W) float in [0, 1] on the segmenter's device.
            depth_m: (B, 1, H, W) float metres.
        """
        if self.processing_size_px is not None:
            size = (self.processing_size_px[1], self.processing_size_px[0])
            _check_aspect(self.processing_size_px, (rgb.shape[-1], rgb.shape[-2]), self)
            if tuple(rgb.shape[-2:]) != size:
                rgb = F.interpolate(rgb, size=size, mode="bilinear", align_corners=False)
                depth_m = F.interpolate(depth_m, size=size, mode="nearest")
        return torch.softmax(self.model(rgb, depth_m), dim=1)


ASPECT_TOLERANCE = 0.02
"""Relative difference of width/height beyond which a frame is not resized to the network's
input size: the picture would be stretched, and the network never saw stretched frames."""


def _check_aspect(
    trained_px: tuple[int, int], frame_px: tuple[int, int], segmenter: LearnedSegmenter
) -> None:
    """Raise :class:`CheckpointError` naming both sizes unless the frame's shape matches the
    network's input up to a uniform scale (``(width, height)`` each)."""
    trained, frame = trained_px[0] / trained_px[1], frame_px[0] / frame_px[1]
    if abs(frame / trained - 1.0) > ASPECT_TOLERANCE:
        source = segmenter.checkpoint_path or "the segmenter"
        gcd = math.gcd(*trained_px)
        raise CheckpointError(
            f"{source} runs on {trained_px[0]}x{trained_px[1]} frames but the frames are "
            f"{frame_px[0]}x{frame_px[1]} (another aspect ratio); crop the camera to "
            f"{trained_px[0] // gcd}:{trained_px[1] // gcd} or retrain at the camera's size"
        )


# ----------------------------------------------------------------------------- user-supplied


class _CheckedSegmenter:
    """Wraps a user-supplied segmenter and validates each of its outputs."""

    def __init__(self, inner: Segmenter, spec: str) -> None:
        self.inner = inner
        self.spec = spec

    def segment(self, observations: Mapping[str, np.ndarray]) -> ScoreArray:
        hw = _frame_size(observations)
        return check_scores(self.inner.segment(observations), hw, repr(self.spec))


class _FunctionSegmenter:
    """Adapts a plain function ``segment(observations) -> scores`` to :class:`Segmenter`."""

    def __init__(self, fn: Any) -> None:
        self.fn = fn

    def segment(self, observations: Mapping[str, np.ndarray]) -> ScoreArray:
        result: ScoreArray = self.fn(observations)
        return result


def _required_params(fn: Any) -> int:
    try:
        params = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):
        return 0
    kinds = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return sum(1 for p in params if p.default is inspect.Parameter.empty and p.kind in kinds)


def _user_segmenter(spec: str) -> Segmenter:
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise FsenavError(f"cannot import segmenter module {module_name!r}: {err}") from err
    target: Any = getattr(module, attr, None)
    if target is None:
        raise FsenavError(f"module {module_name!r} has no attribute {attr!r}")
    if inspect.isclass(target):
        target = target()
    elif not hasattr(target, "segment") and callable(target):
        target = target() if _required_params(target) == 0 else _FunctionSegmenter(target)
    if not callable(getattr(target, "segment", None)):
        raise FsenavError(f"{spec!r} is not a segmenter (no segment(observations) method)")
    return _CheckedSegmenter(target, spec)


def load_segmenter(
    spec: str,
    *,
    confidence_threshold: float = 0.5,
    device: str | torch.device = "cpu",
    world: str | None = None,
) -> Segmenter:
    """A segmenter by name: ``gt``, ``learned``, a checkpoint path, or ``module:callable``.

    See the module docstring for what each spec means. ``confidence_threshold`` and
    ``device`` apply to learned segmenters only; ``world`` picks the committed checkpoint of
    ``learned`` (:func:`default_checkpoint`).
    """
    if spec == "gt":
        return GroundTruthSegmenter()
    if spec == "learned":
        return LearnedSegmenter(default_checkpoint(world), confidence_threshold, device)
    if spec.endswith(".pt"):
        return LearnedSegmenter(spec, confidence_threshold, device)
    if ":" in spec:
        return _user_segmenter(spec)
    raise FsenavError(
        f"unknown segmenter {spec!r}; use 'gt', 'learned', a .pt checkpoint or 'module:callable'"
    )
