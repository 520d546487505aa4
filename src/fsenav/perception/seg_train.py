"""Training and evaluation of the RedNet-style segmenter.

Training (:func:`train`), top to bottom: config -> seeding -> data (one dataset folder held in
memory as uint8/uint16) -> model, AdamW, class weights -> epochs of shuffled mini-batches with
augmentation -> class-weighted cross-entropy step -> logging (TensorBoard ``losses/...`` and
``charts/...``) -> checkpoints every ``checkpoint_every_steps`` and at the end.

Files in the output folder:

* ``model.pt``: the segmenter checkpoint (:func:`fsenav.perception.segmenter.save_checkpoint`,
  fp16 weights), loadable by :class:`~fsenav.perception.segmenter.LearnedSegmenter`;
* ``model.json``: the resolved training config, model config and dataset settings beside it;
* ``train_state.pt``: fp32 weights, optimiser, step, epoch and random state, for ``--resume``;
* ``tb/``: TensorBoard event files.

Evaluation (:func:`evaluate`): any :class:`~fsenav.perception.segmenter.Segmenter` on labelled
frames; a pixel's prediction is the highest-scoring category, or background where every score
is 0 (what the mapper sees after the confidence threshold). IoU per category from the summed
confusion matrix; ``miou`` averages over categories present in the ground truth, ``miou_goal``
over the goal categories among them. A frame is a *false positive* of a goal category when it
holds a blob of that category (8-connected predicted pixels, at least
:data:`FALSE_POSITIVE_MIN_SHARE` of the frame) without a single pixel of a true object of the
category: a detection of something that is not there, which is what puts a wrong goal on the map
(an IoU averages it away among the frame's true pixels; a prediction spilling over the edges of a
true object is not counted). A goal category is *visible* in a frame when its true pixels make
at least that share, and *missed* when fewer than that share of the frame are its true pixels
predicted as it: the frame adds no evidence of it to the map. The two per-frame rates the
map-level training env's perception noise takes (:class:`fsenav.rl.map_env.PerceptionNoiseConfig`)
are the missed share of visible goal frames and the share of frames that are a false positive of
any goal category (:meth:`SegEvalResult.perception_noise`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812
from numpy.typing import NDArray
from torch.utils.tensorboard import SummaryWriter
from tqdm import tqdm

from fsenav.core.categories import CATEGORIES, GOAL_CATEGORIES, NUM_CATEGORIES
from fsenav.core.errors import FsenavError
from fsenav.core.habitat import MAX_DEPTH_M, MIN_DEPTH_M
from fsenav.io.atomic import atomic_path, write_json_atomic
from fsenav.io.tensor_files import UnreadableTensorFileError, load_tensors
from fsenav.perception.rednet import RedNet, RedNetConfig
from fsenav.perception.seg_dataset import AugmentConfig, FrameBatch, augment_batch, load_dataset
from fsenav.perception.segmenter import DepthFormat, Segmenter, load_checkpoint, save_checkpoint

NUM_CLASSES = NUM_CATEGORIES + 1


@dataclass(frozen=True)
class SegTrainConfig:
    """Settings of ``fsenav seg train``."""

    preset: str = "cpu"
    """Network preset (:meth:`RedNetConfig.preset`): ``cpu``, ``cpu-large`` or ``paper``."""
    epochs: int = 40
    """Passes over the dataset."""
    max_minutes: float = 0.0
    """Wall-clock budget of this invocation in minutes (0: none); stops after the step."""
    batch_size: int = 16
    """Frames per optimisation step."""
    learning_rate: float = 2e-3
    """AdamW peak learning rate."""
    weight_decay: float = 1e-4
    """AdamW decoupled weight decay."""
    warmup_steps: int = 100
    """Linear learning-rate warm-up, then cosine decay to 5 % over the planned steps."""
    class_weighting: str = "enet"
    """Cross-entropy class weights: ``enet`` (1 / ln(1.02 + frequency)) or ``none``."""
    checkpoint_every_steps: int = 500
    """Write ``model.pt`` and ``train_state.pt`` this often (and at the end)."""
    log_every_steps: int = 25
    """TensorBoard scalars this often."""
    min_depth_m: float = MIN_DEPTH_M
    """Depth clip range of the sensor the segmenter will see (Habitat: 0.5 m) ..."""
    max_depth_m: float = MAX_DEPTH_M
    """... to 5.0 m; training depth is clipped to it exactly as inference de-normalises."""
    seed: int = 0
    """Seeds initialisation, shuffling and augmentation."""
    device: str = "cpu"
    """Torch device, e.g. ``cpu`` or ``cuda:0``."""
    num_threads: int = 2
    """Torch intra-op threads on the CPU."""
    augment: AugmentConfig = field(default_factory=AugmentConfig)
    """Augmentation of training batches."""
    init_checkpoint: str = ""
    """Start from this segmenter checkpoint's weights (fine-tuning; its network must be the
    preset's); empty: a fresh initialisation."""

    def __post_init__(self) -> None:
        if self.class_weighting not in ("enet", "none"):
            raise FsenavError(f"class_weighting must be enet or none, got {self.class_weighting}")
        if self.batch_size < 1 or self.epochs < 1:
            raise FsenavError("batch_size and epochs must be >= 1")
        RedNetConfig.preset(self.preset)  # validates the name

    @classmethod
    def preset_config(cls, name: str) -> SegTrainConfig:
        """``cpu`` (this machine), ``cpu-large`` (the wider network, a longer schedule),
        ``paper`` (ResNet-50 encoders, for a GPU) or ``debug``."""
        if name == "cpu":
            return cls()
        if name == "cpu-large":
            return cls(preset="cpu-large", epochs=60)
        if name == "paper":
            # Meant for a GPU: pass the device (e.g. --device cuda:0); nothing assumes one.
            return cls(preset="paper", batch_size=8, learning_rate=2e-4, num_threads=8)
        if name == "debug":
            return cls(epochs=2, batch_size=4, warmup_steps=2, checkpoint_every_steps=5)
        raise FsenavError(f"unknown training preset {name!r}; known: cpu, cpu-large, paper, debug")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @property
    def depth_format(self) -> DepthFormat:
        return DepthFormat(min_depth_m=self.min_depth_m, max_depth_m=self.max_depth_m)


@dataclass(frozen=True)
class TrainSummary:
    """What a :func:`train` call did."""

    steps: int
    epochs_done: int
    first_loss: float
    last_loss: float
    minutes: float
    checkpoint_path: Path


# ----------------------------------------------------------------------------- tensors


def batch_tensors(
    frames: FrameBatch, idx: NDArray[np.int64] | slice, depth: DepthFormat, device: torch.device
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Network inputs of frames ``idx``: rgb (B,3,H,W) in [0,1], depth (B,1,H,W) m, label (B,H,W).

    Depth is clipped to ``[min_depth_m, max_depth_m]``, as the sensor the segmenter will see
    reports it (pixels where nothing was hit take the minimum).
    """
    rgb = torch.from_numpy(np.ascontiguousarray(frames.rgb[idx])).to(device)
    rgb = rgb.permute(0, 3, 1, 2).float().div_(255.0)
    depth_m = torch.from_numpy(_depth_m(frames, idx)).to(device)
    depth_m = depth_m.clamp_(depth.min_depth_m, depth.max_depth_m)[:, None]
    label = torch.from_numpy(np.ascontiguousarray(frames.label[idx])).to(device).long()
    return rgb, depth_m, label


def _depth_m(frames: FrameBatch, idx: NDArray[np.int64] | slice) -> NDArray[np.float32]:
    return np.ascontiguousarray(frames.depth_mm[idx]).astype(np.float32) / np.float32(1000.0)


def class_weights(labels: NDArray[np.uint8], scheme: str) -> torch.Tensor:
    """(NUM_CLASSES,) cross-entropy weights; ``enet``: 1 / ln(1.02 + pixel frequency)."""
    if scheme == "none":
        return torch.ones(NUM_CLASSES)
    counts = np.bincount(labels.reshape(-1), minlength=NUM_CLASSES)[:NUM_CLASSES]
    freq = counts / max(1, counts.sum())
    weights = 1.0 / np.log(1.02 + freq)
    return torch.tensor(weights / weights[counts > 0].mean(), dtype=torch.float32)


def _lr_factor(step: int, warmup: int, total: int) -> float:
    if step < warmup:
        return (step + 1) / max(1, warmup)
    progress = min(1.0, (step - warmup) / max(1, total - warmup))
    return 0.05 + 0.95 * 0.5 * (1.0 + math.cos(math.pi * progress))


# ----------------------------------------------------------------------------- training


@dataclass
class _State:
    """Mutable progress of a run (saved in ``train_state.pt``)."""

    step: int = 0
    epoch: int = 0
    position: int = 0
    """Batches of the current epoch's permutation already used."""
    permutation: torch.Tensor | None = None
    first_loss: float = float("nan")
    last_loss: float = float("nan")


@dataclass
class _Run:
    """Everything one training run holds."""

    config: SegTrainConfig
    out: Path
    frames: FrameBatch
    meta: dict[str, Any]
    model: RedNet
    optimizer: torch.optim.Optimizer
    scheduler: torch.optim.lr_scheduler.LambdaLR
    weights: torch.Tensor
    generator: torch.Generator
    device: torch.device
    state: _State
    steps_per_epoch: int


def _setup(data_dir: Path, out: Path, config: SegTrainConfig) -> _Run:
    torch.manual_seed(config.seed)
    meta, frames = load_dataset(data_dir)
    device = torch.device(config.device)
    model = RedNet(RedNetConfig.preset(config.preset))
    if config.init_checkpoint:
        _load_init(model, config.init_checkpoint, config.preset)
    model = model.to(device)
    optimizer = torch.optim.AdamW(
        model.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay
    )
    steps_per_epoch = max(1, len(frames) // config.batch_size)
    total = steps_per_epoch * config.epochs
    scheduler = torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda s: _lr_factor(s, config.warmup_steps, total)
    )
    generator = torch.Generator().manual_seed(config.seed)
    weights = class_weights(frames.label, config.class_weighting).to(device)
    return _Run(
        config, out, frames, meta, model, optimizer, scheduler, weights, generator, device,
        _State(), steps_per_epoch,
    )  # fmt: skip


def _load_init(model: RedNet, path: str, preset: str) -> None:
    """Copy a checkpoint's weights into ``model`` (one-line error when the networks differ)."""
    init = load_checkpoint(path)
    if init.model_config != model.config:
        raise FsenavError(
            f"--init {path} holds a {init.model_config.name} network, not the "
            f"{preset!r} preset's; pass --preset {init.model_config.name}"
        )
    model.load_state_dict(
        {k: v.float() if v.is_floating_point() else v for k, v in init.state_dict.items()}
    )


def _save(run: _Run) -> Path:
    cfg = run.config
    size = (int(run.frames.rgb.shape[2]), int(run.frames.rgb.shape[1]))
    resolved = {
        "train": cfg.to_dict(),
        "model": run.model.config.to_dict(),
        "dataset": run.meta.get("config"),
        "step": run.state.step,
        "epoch": run.state.epoch,
        "last_loss": run.state.last_loss,
    }
    path = save_checkpoint(run.out / "model.pt", run.model, frame_size_px=size, extra=resolved)
    write_json_atomic(run.out / "model.json", resolved)
    train_state = {
        "model": run.model.state_dict(),
        "optimizer": run.optimizer.state_dict(),
        "scheduler": run.scheduler.state_dict(),
        "generator": run.generator.get_state(),
        "state": asdict(run.state),
        "config": cfg.to_dict(),
    }
    with atomic_path(run.out / "train_state.pt", suffix=".pt") as tmp:
        torch.save(train_state, tmp)
    return path


def _restore(run: _Run) -> None:
    path = run.out / "train_state.pt"
    if not path.is_file():
        raise FsenavError(f"--resume given but {path} does not exist")
    try:
        saved = load_tensors(path, run.device)
    except UnreadableTensorFileError as err:
        raise FsenavError(f"{path}: {err}; start a fresh run without --resume") from None
    if saved["config"]["preset"] != run.config.preset:
        raise FsenavError(
            f"{path} is a {saved['config']['preset']} run, not {run.config.preset}; "
            "resume with the same --preset"
        )
    run.model.load_state_dict(saved["model"])
    run.optimizer.load_state_dict(saved["optimizer"])
    run.scheduler.load_state_dict(saved["scheduler"])
    run.generator.set_state(saved["generator"].cpu())
    state = saved["state"]
    if state["permutation"] is not None:
        state["permutation"] = state["permutation"].cpu()
    run.state = _State(**state)


def _next_batch(run: _Run) -> NDArray[np.int64]:
    """Indices of the next mini-batch; a new permutation at each epoch start."""
    st, bs = run.state, run.config.batch_size
    if st.permutation is None or st.position >= run.steps_per_epoch:
        if st.permutation is not None:
            st.epoch += 1
        st.permutation = torch.randperm(len(run.frames), generator=run.generator)
        st.position = 0
    idx = st.permutation[st.position * bs : (st.position + 1) * bs]
    st.position += 1
    return np.sort(idx.numpy())


def _train_step(run: _Run, idx: NDArray[np.int64]) -> tuple[float, float]:
    """One AdamW step on frames ``idx``; returns (loss, pixel accuracy)."""
    cfg = run.config
    rgb, depth, label = batch_tensors(run.frames, idx, cfg.depth_format, run.device)
    rgb, depth, label = augment_batch(
        rgb, depth, label, cfg.augment, run.generator, min_depth_m=cfg.min_depth_m
    )
    run.model.train()
    logits = run.model(rgb, depth)
    loss = F.cross_entropy(logits, label, weight=run.weights)
    run.optimizer.zero_grad(set_to_none=True)
    loss.backward()
    run.optimizer.step()
    run.scheduler.step()
    accuracy = (logits.detach().argmax(1) == label).float().mean().item()
    return float(loss.item()), accuracy


def _finished(run: _Run, start: float) -> bool:
    st = run.state
    if st.epoch >= run.config.epochs - 1 and st.position >= run.steps_per_epoch:
        return True
    budget_s = 60.0 * run.config.max_minutes
    return budget_s > 0 and time.perf_counter() - start >= budget_s


def train(
    data_dir: str | Path,
    out_dir: str | Path,
    config: SegTrainConfig = SegTrainConfig(),
    resume: bool = False,
    progress: bool = True,
) -> TrainSummary:
    """Train a segmenter on a dataset folder (see the module docstring for the outputs).

    Args:
        data_dir: a folder written by :func:`fsenav.perception.seg_dataset.write_dataset`.
        out_dir: where checkpoints and logs go.
        config: training settings.
        resume: continue from ``out_dir/train_state.pt``; without it an existing run in
            ``out_dir`` is an error (nothing is overwritten by accident).
        progress: show a tqdm bar.
    """
    out = Path(out_dir)
    if not resume and (out / "train_state.pt").exists():
        raise FsenavError(f"{out} already holds a training run; pass --resume or another --out")
    out.mkdir(parents=True, exist_ok=True)
    previous_threads = torch.get_num_threads()
    torch.set_num_threads(config.num_threads)
    try:
        run = _setup(Path(data_dir), out, config)
        if resume:
            _restore(run)
        total = run.steps_per_epoch * config.epochs
        start = time.perf_counter()
        with (
            SummaryWriter(str(out / "tb")) as writer,
            tqdm(total=total, initial=run.state.step, unit="step", disable=not progress) as bar,
        ):
            _loop(run, writer, bar, start)
        path = _save(run)
    finally:
        torch.set_num_threads(previous_threads)
    st = run.state
    return TrainSummary(
        st.step, st.epoch + 1, st.first_loss, st.last_loss, (time.perf_counter() - start) / 60, path
    )


def _loop(run: _Run, writer: Any, bar: Any, start: float) -> None:
    cfg, st = run.config, run.state
    window: list[float] = []
    frames_seen, t0 = 0, time.perf_counter()
    while not _finished(run, start):
        idx = _next_batch(run)
        loss, accuracy = _train_step(run, idx)
        st.step += 1
        frames_seen += len(idx)
        window.append(loss)
        if math.isnan(st.first_loss):
            st.first_loss = loss
        bar.update(1)
        bar.set_postfix(loss=f"{loss:.3f}", epoch=st.epoch)
        if st.step % cfg.log_every_steps == 0:
            st.last_loss = float(np.mean(window))
            window.clear()
            fps = frames_seen / max(1e-9, time.perf_counter() - t0)
            writer.add_scalar("losses/cross_entropy", st.last_loss, st.step)
            writer.add_scalar("charts/pixel_accuracy", accuracy, st.step)
            writer.add_scalar("charts/learning_rate", run.scheduler.get_last_lr()[0], st.step)
            writer.add_scalar("charts/frames_per_second", fps, st.step)
            writer.add_scalar("charts/epoch", st.epoch, st.step)
        if st.step % cfg.checkpoint_every_steps == 0:
            _save(run)
    if window:
        st.last_loss = float(np.mean(window))


# ----------------------------------------------------------------------------- evaluation

FALSE_POSITIVE_MIN_SHARE = 0.002
"""Smallest blob counted as a false positive, as a share of the frame's pixels (38 at 160x120,
~a 6x6 blob): about the smallest blob whose depth points pass the mapper's per-frame evidence
minimum."""


@dataclass(frozen=True)
class SegEvalResult:
    """Segmentation quality on a set of labelled frames."""

    miou: float
    """Mean IoU over the categories present in the ground truth (NaN if none)."""
    miou_goal: float
    """Mean IoU over the goal categories present in the ground truth (NaN if none)."""
    pixel_accuracy: float
    """Share of pixels (background included) whose predicted class is right."""
    per_category_iou: dict[str, float | None]
    """IoU of every category; None where the category is absent from the ground truth."""
    frames: int
    false_positive_frames: dict[str, int] = field(default_factory=dict)
    """Per goal category, the frames that are false positives of it (module docstring)."""
    confusion: NDArray[np.int64] | None = None
    """(K, K) pixel counts, row = true class id, column = predicted (0 = background)."""
    visible_frames: dict[str, int] = field(default_factory=dict)
    """Per goal category, the frames in which it is visible (module docstring)."""
    missed_frames: dict[str, int] = field(default_factory=dict)
    """Per goal category, the frames in which it is visible and missed."""
    any_false_positive_frames: int = 0
    """Frames that are a false positive of at least one goal category."""

    def perception_noise(self) -> dict[str, float | None]:
        """The per-frame rates of the map-level env's perception noise (module docstring):
        ``goal_miss_rate`` (missed over visible goal frames, all goal categories together) and
        ``false_positive_rate`` (frames with a false positive of any goal category over all
        frames); None without frames."""
        visible = sum(self.visible_frames.values())
        missed = sum(self.missed_frames.values())
        return {
            "goal_miss_rate": missed / visible if visible else None,
            "false_positive_rate": (
                self.any_false_positive_frames / self.frames if self.frames else None
            ),
        }

    def goal_confusion(self) -> dict[str, dict[str, float]]:
        """Row-normalised confusion of the goal categories and of the background.

        Rows: each goal category and ``background`` (structure and the homes world's
        uncategorised clutter, :mod:`fsenav.sim.clutter`), as true classes; columns: the same
        and ``other`` (every non-goal category), as predictions; each row sums to 1 (rows of
        absent classes are left out). The look-alike confusions a mIoU hides (an armchair
        called a couch, a stool called a chair) are the off-diagonal goal cells and the
        background row.
        """
        if self.confusion is None:
            return {}
        ids = {name: CATEGORIES.index(name) + 1 for name in GOAL_CATEGORIES}
        ids["background"] = 0
        goal_cols = set(ids.values())
        out: dict[str, dict[str, float]] = {}
        for row_name, r in ids.items():
            counts = self.confusion[r].astype(np.float64)
            total = counts.sum()
            if total == 0:
                continue
            row = {name: round(float(counts[c] / total), 4) for name, c in ids.items()}
            other = sum(counts[c] for c in range(len(counts)) if c not in goal_cols)
            row["other"] = round(float(other / total), 4)
            out[row_name] = row
        return out

    def false_positive_rate(self) -> dict[str, float | None]:
        """Per goal category, false-positive frames over all frames (None without frames)."""
        return {
            name: (self.false_positive_frames.get(name, 0) / self.frames if self.frames else None)
            for name in GOAL_CATEGORIES
        }

    def to_json_dict(self) -> dict[str, Any]:
        def clean(v: float) -> float | None:
            return None if math.isnan(v) else round(v, 4)

        return {
            "miou": clean(self.miou),
            "miou_goal": clean(self.miou_goal),
            "pixel_accuracy": clean(self.pixel_accuracy),
            "per_category_iou": {
                k: None if v is None else round(v, 4) for k, v in self.per_category_iou.items()
            },
            "frames": self.frames,
            "false_positive_frames": {
                n: self.false_positive_frames.get(n, 0) for n in GOAL_CATEGORIES
            },
            "false_positive_rate": {
                k: None if v is None else round(v, 4) for k, v in self.false_positive_rate().items()
            },
            "goal_confusion": self.goal_confusion(),
            "visible_frames": {n: self.visible_frames.get(n, 0) for n in GOAL_CATEGORIES},
            "missed_frames": {n: self.missed_frames.get(n, 0) for n in GOAL_CATEGORIES},
            "perception_noise": {
                k: None if v is None else round(v, 4) for k, v in self.perception_noise().items()
            },
        }


def confusion_matrix(
    pred: NDArray[np.integer], label: NDArray[np.integer], num_classes: int = NUM_CLASSES
) -> NDArray[np.int64]:
    """(K, K) counts, row = true class, column = predicted class."""
    flat = label.reshape(-1).astype(np.int64) * num_classes + pred.reshape(-1).astype(np.int64)
    return np.bincount(flat, minlength=num_classes * num_classes).reshape(num_classes, -1)


def false_positive_categories(
    pred: NDArray[np.integer],
    label: NDArray[np.integer],
    min_share: float = FALSE_POSITIVE_MIN_SHARE,
) -> list[str]:
    """The goal categories of which the frame (pred, label: (H, W) class ids) is a false
    positive: a blob of at least ``min_share`` of its pixels predicted as the category that
    touches no true pixel of it (the module docstring)."""
    min_pixels = max(1, math.ceil(min_share * pred.size))
    out = []
    for name in GOAL_CATEGORIES:
        cid = CATEGORIES.index(name) + 1
        mask = (pred == cid).astype(np.uint8)
        if int(mask.sum()) < min_pixels:
            continue
        n, blobs, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        true_pixels = np.bincount(blobs[label == cid].reshape(-1), minlength=n)
        large = stats[1:, cv2.CC_STAT_AREA] >= min_pixels
        if np.any(large & (true_pixels[1:] == 0)):
            out.append(name)
    return out


def missed_categories(
    pred: NDArray[np.integer],
    label: NDArray[np.integer],
    min_share: float = FALSE_POSITIVE_MIN_SHARE,
) -> tuple[list[str], list[str]]:
    """The goal categories visible in the frame (pred, label: (H, W) class ids) and those of
    them it misses (module docstring)."""
    min_pixels = max(1, math.ceil(min_share * pred.size))
    visible, missed = [], []
    for name in GOAL_CATEGORIES:
        cid = CATEGORIES.index(name) + 1
        true = label == cid
        if int(np.count_nonzero(true)) < min_pixels:
            continue
        visible.append(name)
        if int(np.count_nonzero(true & (pred == cid))) < min_pixels:
            missed.append(name)
    return visible, missed


def _per_goal() -> dict[str, int]:
    return dict.fromkeys(GOAL_CATEGORIES, 0)


@dataclass
class _FrameCounts:
    """Per-frame counts of an evaluation (goal categories' false positives and misses)."""

    frames: int = 0
    false_positive: dict[str, int] = field(default_factory=_per_goal)
    visible: dict[str, int] = field(default_factory=_per_goal)
    missed: dict[str, int] = field(default_factory=_per_goal)
    any_false_positive: int = 0

    def add(self, pred: NDArray[np.integer], label: NDArray[np.integer]) -> None:
        self.frames += 1
        wrong = false_positive_categories(pred, label)
        for name in wrong:
            self.false_positive[name] += 1
        self.any_false_positive += bool(wrong)
        visible, missed = missed_categories(pred, label)
        for name in visible:
            self.visible[name] += 1
        for name in missed:
            self.missed[name] += 1

    def result(self, confusion: NDArray[np.int64]) -> SegEvalResult:
        """The evaluation of these frames whose pixels summed to ``confusion``."""
        return replace(
            iou_from_confusion(confusion, self.frames, self.false_positive),
            visible_frames=self.visible,
            missed_frames=self.missed,
            any_false_positive_frames=self.any_false_positive,
        )


def iou_from_confusion(
    confusion: NDArray[np.int64],
    frames: int = 0,
    false_positive_frames: dict[str, int] | None = None,
) -> SegEvalResult:
    """IoU per category (class ids 1..C), ``miou`` over present ones, ``miou_goal`` likewise."""
    tp = np.diag(confusion).astype(np.float64)
    gt = confusion.sum(axis=1).astype(np.float64)
    union = gt + confusion.sum(axis=0) - tp
    per: dict[str, float | None] = {}
    for c, name in enumerate(CATEGORIES, start=1):
        per[name] = float(tp[c] / union[c]) if gt[c] > 0 else None
    present = [v for v in per.values() if v is not None]
    goal = [per[n] for n in GOAL_CATEGORIES if per[n] is not None]
    total = confusion.sum()
    return SegEvalResult(
        miou=float(np.mean(present)) if present else float("nan"),
        miou_goal=float(np.mean([g for g in goal if g is not None])) if goal else float("nan"),
        pixel_accuracy=float(tp.sum() / total) if total else float("nan"),
        per_category_iou=per,
        frames=frames,
        false_positive_frames=dict(false_positive_frames or {}),
        confusion=confusion,
    )


def predict_labels(scores: NDArray[np.float32]) -> NDArray[np.uint8]:
    """(C, H, W) scores -> (H, W) class ids: best category, or 0 where all scores are 0."""
    best = scores.argmax(axis=0)
    return np.where(scores.max(axis=0) > 0.0, best + 1, 0).astype(np.uint8)


def frame_observations(
    frames: FrameBatch, k: int, depth: DepthFormat | None = None
) -> dict[str, np.ndarray]:
    """Habitat-style observations of frame ``k``: ``rgb``, ``depth`` (H, W, 1), ``semantic``.

    Depth is clipped to the sensor range and, if ``depth.normalized``, normalised to [0, 1]
    (default: Habitat's 0.5-5.0 m, normalised).
    """
    depth = depth or DepthFormat()
    d = np.clip(
        frames.depth_mm[k].astype(np.float32) / 1000.0, depth.min_depth_m, depth.max_depth_m
    )
    if depth.normalized:
        d = (d - depth.min_depth_m) / (depth.max_depth_m - depth.min_depth_m)
    return {
        "rgb": frames.rgb[k],
        "depth": d[..., None].astype(np.float32),
        "semantic": frames.label[k][..., None].astype(np.int32),
    }


def evaluate(
    segmenter: Segmenter,
    batches: Iterable[FrameBatch],
    depth: DepthFormat | None = None,
    progress: bool = False,
) -> SegEvalResult:
    """IoU of ``segmenter`` on labelled frames (see the module docstring for the rules)."""
    confusion = np.zeros((NUM_CLASSES, NUM_CLASSES), np.int64)
    counts = _FrameCounts()
    for frames in tqdm(batches, unit="house", disable=not progress):
        for k in range(len(frames)):
            scores = segmenter.segment(frame_observations(frames, k, depth))
            pred = predict_labels(scores)
            confusion += confusion_matrix(pred, frames.label[k])
            counts.add(pred, frames.label[k])
    return counts.result(confusion)
