"""Frames with ground-truth labels for training and evaluating the segmenter.

Rendering (:func:`render_house_frames`): for one procedural house, views from the agent's
camera at poses drawn three ways (40/30/30 % by default): short episode-like walks (from a
random navigable start, Habitat's actions: forward 0.25 m when the next position is navigable,
else a 30 degree turn; turns at random otherwise), views of a random object from 0.8-3.5 m
(as when approaching a goal), and independent random poses (a uniformly random navigable
position and heading); optionally also views of an object from 0.5-1.5 m
(:attr:`SegDatasetConfig.close_fraction`), and houses of several worlds in turn
(:attr:`SegDatasetConfig.worlds`). The label of a pixel is the 1-based category id of the
instance it shows (:meth:`fsenav.sim.scene.Scene.instance_to_category_ids`), 0 for structure.

On-disk format (:func:`write_dataset`), a folder holding

* ``meta.json``: the :class:`SegDatasetConfig` that made it, the category list and the format
  name; a folder is only ever resumed with the same settings;
* ``shard_<house seed, 7 digits>.npz`` (compressed), one per house: ``rgb`` (N, H, W, 3) uint8,
  ``depth_mm`` (N, H, W) uint16 z-depth in millimetres (0 where nothing was hit, saturating at
  65.535 m), ``label`` (N, H, W) uint8 category ids, ``position_xyz`` (N, 3) float32 metres,
  ``heading_rad`` (N,) float32, ``house_seed`` () int64.

Shards are written atomically, so a shard that exists is complete and an interrupted run
resumes by skipping them.

Augmentation (:func:`augment_batch`) runs on batches of torch tensors during training:
horizontal flips, colour jitter (brightness, contrast, saturation, a hue rotation about the
grey axis), multiplicative depth noise with dropped pixels, and random crops rescaled to the
frame size.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812
from numpy.typing import NDArray
from tqdm import tqdm

from fsenav.core.categories import CATEGORIES, NUM_CATEGORIES
from fsenav.core.errors import FsenavError
from fsenav.core.habitat import CAMERA_HEIGHT_M, HFOV_DEG
from fsenav.core.observations import CameraConfig
from fsenav.io.atomic import atomic_path, write_json_atomic
from fsenav.sim.episodes import scene_seeds
from fsenav.sim.houses import DEFAULT_WORLD, WORLDS, HouseConfig, generate_house
from fsenav.sim.navigability import NavGrid, NavGridConfig
from fsenav.sim.renderer import Renderer, RendererConfig

if TYPE_CHECKING:
    from fsenav.sim.scene import Scene

DATASET_FORMAT = "fsenav-segdata-1"
FORWARD_STEP_M = 0.25
TURN_RAD = math.radians(30.0)
OBJECT_VIEW_RANGE_M = (0.8, 3.5)
CLOSE_VIEW_RANGE_M = (0.5, 1.5)
OBJECT_VIEW_TRIES = 50


class DatasetError(FsenavError):
    """A dataset folder that is missing, malformed or made with other settings."""


@dataclass(frozen=True)
class SegDatasetConfig:
    """What ``fsenav seg dataset`` renders."""

    split: str = "train"
    """Which houses: a split name of :mod:`fsenav.sim.episodes` (``train``, ``val``, ...)."""
    num_houses: int = 20
    """Houses to render, the first ones of the split."""
    frames_per_house: int = 100
    """Frames per house (one shard each)."""
    width_px: int = 160
    """Frame width in pixels (the agent's processing resolution by default)."""
    height_px: int = 120
    """Frame height in pixels."""
    hfov_deg: float = HFOV_DEG
    """Horizontal field of view, degrees (Habitat's ObjectNav camera)."""
    camera_height_m: float = CAMERA_HEIGHT_M
    """Camera height above the floor, metres."""
    walk_fraction: float = 0.4
    """Share of frames taken along short walks (episode-like)."""
    object_fraction: float = 0.3
    """Share of frames looking at a random object from 0.8-3.5 m (as when approaching a goal);
    the rest come from independent random poses."""
    walk_length: int = 10
    """Frames per walk."""
    close_fraction: float = 0.0
    """Share of frames looking at a random object from 0.5-1.5 m (:data:`CLOSE_VIEW_RANGE_M`):
    the range from which the agent confirms a goal before STOP, where an object fills much of
    the frame and look-alike furniture is seen in detail (0 keeps older datasets' poses)."""
    worlds: tuple[str, ...] = (DEFAULT_WORLD,)
    """House generators (:data:`fsenav.sim.houses.WORLDS`) taken in turn: the split's k-th house
    is built by ``worlds[k % len(worlds)]``, so one dataset can mix the worlds' layouts. The
    default world, as in every other command; a folder whose ``meta.json`` names no worlds
    was made before the setting existed, in :data:`LEGACY_WORLDS`."""
    seed: int = 0
    """Seeds the poses (each house gets its own stream from this and its house seed)."""

    def __post_init__(self) -> None:
        if self.num_houses < 1 or self.frames_per_house < 1:
            raise DatasetError("need at least one house and one frame per house")
        if self.width_px < 16 or self.height_px < 16:
            raise DatasetError(f"frame size {self.width_px}x{self.height_px} is below 16x16")
        fractions = (self.walk_fraction, self.object_fraction, self.close_fraction)
        if min(fractions) < 0.0 or sum(fractions) > 1.0:
            raise DatasetError(
                "walk_fraction, object_fraction and close_fraction must be >= 0 and sum to "
                f"<= 1, got {fractions}"
            )
        if not self.worlds:
            raise DatasetError("worlds must name at least one world")
        for world in self.worlds:
            if world not in WORLDS:
                raise DatasetError(f"unknown world {world!r}; known: {', '.join(WORLDS)}")
        if self.walk_length < 1:
            raise DatasetError("walk_length must be >= 1")

    @property
    def frame_size_px(self) -> tuple[int, int]:
        """``(width, height)``."""
        return (self.width_px, self.height_px)


@dataclass
class FrameBatch:
    """Frames of one or more houses (arrays share the first axis N)."""

    rgb: NDArray[np.uint8]
    """(N, H, W, 3)."""
    depth_mm: NDArray[np.uint16]
    """(N, H, W) z-depth, millimetres, 0 = nothing hit."""
    label: NDArray[np.uint8]
    """(N, H, W) 1-based category ids, 0 = background."""
    position_xyz: NDArray[np.float32] = field(default_factory=lambda: np.zeros((0, 3), np.float32))
    """(N, 3) agent base positions, world metres."""
    heading_rad: NDArray[np.float32] = field(default_factory=lambda: np.zeros(0, np.float32))
    """(N,) headings."""

    def __len__(self) -> int:
        return int(self.rgb.shape[0])

    def depth_m(self) -> NDArray[np.float32]:
        """(N, H, W) depth in metres (0 where nothing was hit)."""
        return self.depth_mm.astype(np.float32) / np.float32(1000.0)


# ----------------------------------------------------------------------------- house seeds


def split_house_seeds(split: str, count: int) -> list[int]:
    """The first ``count`` house seeds of ``split`` (train and val come from disjoint ranges).

    The same houses as the split's episodes (:func:`fsenav.sim.episodes.scene_seeds`).

    Raises:
        FsenavError: an unknown split or a count outside the split's range.
    """
    return [int(s) for s in scene_seeds(split, count)]


# ----------------------------------------------------------------------------- rendering


def _walk_poses(
    nav: Any, rng: np.random.Generator, length: int
) -> list[tuple[NDArray[np.float64], float]]:
    """An episode-like walk: forward when the next position is navigable, else turn."""
    pos = nav.sample_navigable(rng)
    heading = float(rng.uniform(-math.pi, math.pi))
    poses = [(pos.copy(), heading)]
    while len(poses) < length:
        action = rng.choice(3, p=(0.6, 0.2, 0.2))
        if action == 0:
            nx = pos[0] - math.sin(heading) * FORWARD_STEP_M
            nz = pos[2] - math.cos(heading) * FORWARD_STEP_M
            if nav.is_navigable(nx, nz):
                pos = np.array([nx, pos[1], nz])
            else:
                heading += TURN_RAD if rng.random() < 0.5 else -TURN_RAD
        else:
            heading += TURN_RAD if action == 1 else -TURN_RAD
        poses.append((pos.copy(), heading))
    return poses


def _object_view(
    nav: Any,
    rng: np.random.Generator,
    centres_xz: NDArray[np.float64],
    range_m: tuple[float, float] = OBJECT_VIEW_RANGE_M,
) -> tuple[NDArray[np.float64], float]:
    """A navigable pose ``range_m`` from a random object, facing it (+-20 degrees); the last
    try's pose if none of :data:`OBJECT_VIEW_TRIES` falls in the range."""
    pos = nav.sample_navigable(rng)
    target = centres_xz[rng.integers(len(centres_xz))]
    for _ in range(OBJECT_VIEW_TRIES):
        dist_m = math.hypot(target[0] - pos[0], target[1] - pos[2])
        if range_m[0] <= dist_m <= range_m[1]:
            break
        pos = nav.sample_navigable(rng)
    dx, dz = target[0] - pos[0], target[1] - pos[2]
    heading = math.atan2(-dx, -dz) + float(rng.uniform(-1.0, 1.0)) * math.radians(20.0)
    return pos, heading


def sample_poses(
    nav: Any,
    rng: np.random.Generator,
    count: int,
    walk_fraction: float,
    walk_length: int,
    object_fraction: float = 0.0,
    object_centres_xz: NDArray[np.float64] | None = None,
    close_fraction: float = 0.0,
) -> list[tuple[NDArray[np.float64], float]]:
    """``count`` camera poses ``(position_xyz, heading_rad)``: walks, object views, random.

    Args:
        nav: a :class:`fsenav.sim.navigability.NavGrid` (``sample_navigable``,
            ``is_navigable``).
        rng: the random stream.
        count: poses wanted.
        walk_fraction: share of them taken along walks of ``walk_length`` poses.
        walk_length: poses per walk.
        object_fraction: share of them looking at one of ``object_centres_xz`` (M, 2) metres
            (none if the scene has no objects).
        object_centres_xz: object centres ``(x, z)``.
        close_fraction: share of them looking at one of the objects from
            :data:`CLOSE_VIEW_RANGE_M` (drawn after the other object views, so a dataset
            without them keeps its poses).
    """
    centres = np.zeros((0, 2)) if object_centres_xz is None else object_centres_xz
    n_walk = round(count * walk_fraction)
    n_object = round(count * object_fraction) if len(centres) else 0
    n_close = round(count * close_fraction) if len(centres) else 0
    poses: list[tuple[NDArray[np.float64], float]] = []
    while len(poses) < n_walk:
        poses += _walk_poses(nav, rng, min(walk_length, n_walk - len(poses)))
    while len(poses) < n_walk + n_object:
        poses.append(_object_view(nav, rng, centres))
    while len(poses) < n_walk + n_object + n_close:
        poses.append(_object_view(nav, rng, centres, CLOSE_VIEW_RANGE_M))
    while len(poses) < count:
        poses.append((nav.sample_navigable(rng), float(rng.uniform(-math.pi, math.pi))))
    return poses


def labels_from_instances(
    instance_id: NDArray[np.integer], lookup: NDArray[np.integer]
) -> NDArray[np.uint8]:
    """Category-id image from an instance-id image; ids outside ``lookup`` become 0."""
    ids = np.asarray(instance_id)
    valid = (ids >= 0) & (ids < lookup.shape[0])
    out = np.where(valid, lookup[np.clip(ids, 0, lookup.shape[0] - 1)], 0)
    return out.astype(np.uint8)


def render_house_frames(config: SegDatasetConfig, house_seed: int) -> FrameBatch:
    """Render ``config.frames_per_house`` labelled frames of the procedural house ``house_seed``.

    Poses come from a stream seeded by ``(config.seed, house_seed)``, so a shard is the same
    whichever order houses are rendered in.
    """
    rng = np.random.default_rng([config.seed, house_seed])
    return render_scene_frames(
        generate_house(house_seed, house_world(config, house_seed)), config, rng
    )


def house_world(config: SegDatasetConfig, house_seed: int) -> HouseConfig:
    """The generator of the split's house ``house_seed`` (:attr:`SegDatasetConfig.worlds`)."""
    seeds = split_house_seeds(config.split, config.num_houses)
    return WORLDS[config.worlds[seeds.index(house_seed) % len(config.worlds)]]


def render_scene_frames(
    scene: Scene, config: SegDatasetConfig, rng: np.random.Generator
) -> FrameBatch:
    """Render ``config.frames_per_house`` labelled frames of ``scene`` at poses drawn from ``rng``.

    Args:
        scene: any scene with navigable floor.
        config: frame size, camera and pose mix.
        rng: the random stream of the poses.
    """
    nav = NavGrid.from_scene(scene, NavGridConfig())
    centres = np.array([(o.center[0], o.center[2]) for o in scene.objects], np.float64)
    poses = sample_poses(
        nav,
        rng,
        config.frames_per_house,
        config.walk_fraction,
        config.walk_length,
        config.object_fraction,
        centres.reshape(-1, 2),
        config.close_fraction,
    )
    lookup = scene.instance_to_category_ids()
    camera = CameraConfig(
        width_px=config.width_px,
        height_px=config.height_px,
        hfov_deg=config.hfov_deg,
        camera_height_m=config.camera_height_m,
    )
    renderer_config = RendererConfig(camera)
    n, h, w = len(poses), config.height_px, config.width_px
    batch = FrameBatch(
        rgb=np.zeros((n, h, w, 3), np.uint8),
        depth_mm=np.zeros((n, h, w), np.uint16),
        label=np.zeros((n, h, w), np.uint8),
        position_xyz=np.array([p for p, _ in poses], np.float32),
        heading_rad=np.array([hd for _, hd in poses], np.float32),
    )
    with Renderer(renderer_config) as renderer:
        renderer.load_scene(scene)
        for k, (pos, heading) in enumerate(poses):
            frame = renderer.render(pos, heading)
            batch.rgb[k] = frame.rgb
            batch.depth_mm[k] = np.clip(np.rint(frame.depth_m * 1000.0), 0, 65535)
            batch.label[k] = labels_from_instances(frame.instance_id, lookup)
    return batch


# ----------------------------------------------------------------------------- on disk


def shard_path(out_dir: Path, house_seed: int) -> Path:
    return out_dir / f"shard_{house_seed:07d}.npz"


def write_shard(path: Path, batch: FrameBatch, house_seed: int) -> None:
    """Write one compressed shard atomically (see the module docstring for its arrays)."""
    with atomic_path(path, suffix=".npz") as tmp, open(tmp, "wb") as handle:
        np.savez_compressed(
            handle,
            rgb=batch.rgb,
            depth_mm=batch.depth_mm,
            label=batch.label,
            position_xyz=batch.position_xyz,
            heading_rad=batch.heading_rad,
            house_seed=np.int64(house_seed),
        )


def read_shard(path: Path) -> FrameBatch:
    """Read a shard written by :func:`write_shard`."""
    try:
        with np.load(path, allow_pickle=False) as data:
            batch = FrameBatch(
                rgb=data["rgb"],
                depth_mm=data["depth_mm"],
                label=data["label"],
                position_xyz=data["position_xyz"],
                heading_rad=data["heading_rad"],
            )
    except (OSError, KeyError, ValueError) as err:
        raise DatasetError(f"cannot read dataset shard {path}: {err}") from err
    if batch.label.size and int(batch.label.max()) > NUM_CATEGORIES:
        raise DatasetError(f"{path} holds label ids above {NUM_CATEGORIES}")
    return batch


def _meta(config: SegDatasetConfig) -> dict[str, Any]:
    """The folder's settings. ``close_fraction`` (added later) appears only where it is not 0,
    so older folders still resume under the settings they were made with; ``worlds`` always
    appears (its default changed, see :func:`_with_legacy_fields`)."""
    settings = asdict(config)
    if config.close_fraction == 0.0:
        del settings["close_fraction"]
    settings["worlds"] = list(config.worlds)
    return {"format": DATASET_FORMAT, "categories": list(CATEGORIES), "config": settings}


LEGACY_WORLDS: tuple[str, ...] = ("simple",)
"""The world of a dataset folder whose ``meta.json`` names none: before ``worlds`` was a
setting every dataset was rendered in the simple world, and until the default changed to
:data:`fsenav.sim.houses.DEFAULT_WORLD` a simple-world folder's meta left it out."""


def _with_legacy_fields(meta: dict[str, Any]) -> dict[str, Any]:
    """``meta`` with a missing ``worlds`` filled in as :data:`LEGACY_WORLDS`."""
    config = dict(meta.get("config") or {})
    config.setdefault("worlds", list(LEGACY_WORLDS))
    return {**meta, "config": config}


def write_meta(out_dir: Path, config: SegDatasetConfig) -> None:
    """Write ``meta.json``, or check that an existing one has the same settings."""
    path = out_dir / "meta.json"
    if path.exists():
        old = _with_legacy_fields(json.loads(path.read_text()))
        if old != _meta(config):
            raise DatasetError(
                f"{out_dir} holds a dataset made with other settings ({old.get('config')}); "
                "use another --out or the same settings to resume"
            )
        return
    write_json_atomic(path, _meta(config))


def read_meta(data_dir: Path) -> dict[str, Any]:
    """The ``meta.json`` of a dataset folder, checked for format and category list (a missing
    ``worlds`` filled in as :data:`LEGACY_WORLDS`)."""
    path = Path(data_dir) / "meta.json"
    if not path.is_file():
        raise DatasetError(f"{data_dir} is not a segmentation dataset (no meta.json)")
    meta: dict[str, Any] = json.loads(path.read_text())
    if meta.get("format") != DATASET_FORMAT:
        raise DatasetError(f"{path} has format {meta.get('format')!r}, not {DATASET_FORMAT}")
    if tuple(meta.get("categories", ())) != CATEGORIES:
        raise DatasetError(
            f"{data_dir} was labelled with categories [{', '.join(meta.get('categories', []))}] "
            f"but fsenav uses [{', '.join(CATEGORIES)}]"
        )
    return _with_legacy_fields(meta)


def write_dataset(config: SegDatasetConfig, out_dir: str | Path, progress: bool = True) -> Path:
    """Render and store a dataset, skipping shards already on disk (resumable).

    Returns:
        The folder written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_meta(out, config)
    seeds = split_house_seeds(config.split, config.num_houses)
    todo = [s for s in seeds if not shard_path(out, s).exists()]
    bar = tqdm(total=len(seeds), initial=len(seeds) - len(todo), unit="house", disable=not progress)
    with bar:
        for seed in todo:
            write_shard(shard_path(out, seed), render_house_frames(config, seed), seed)
            bar.update(1)
    return out


def load_dataset(data_dir: str | Path) -> tuple[dict[str, Any], FrameBatch]:
    """Every shard of a dataset folder concatenated, with its ``meta.json``."""
    data = Path(data_dir)
    meta = read_meta(data)
    shards = sorted(data.glob("shard_*.npz"))
    if not shards:
        raise DatasetError(f"{data} holds no shards; run `fsenav seg dataset --out {data}`")
    batches = [read_shard(p) for p in shards]
    return meta, FrameBatch(
        rgb=np.concatenate([b.rgb for b in batches]),
        depth_mm=np.concatenate([b.depth_mm for b in batches]),
        label=np.concatenate([b.label for b in batches]),
        position_xyz=np.concatenate([b.position_xyz for b in batches]),
        heading_rad=np.concatenate([b.heading_rad for b in batches]),
    )


def iter_split_frames(config: SegDatasetConfig) -> Iterator[FrameBatch]:
    """Render the houses of ``config.split`` one at a time, without storing them."""
    for seed in split_house_seeds(config.split, config.num_houses):
        yield render_house_frames(config, seed)


# ----------------------------------------------------------------------------- augmentation


@dataclass(frozen=True)
class AugmentConfig:
    """Training-time augmentation of RGB-D batches (all off with :meth:`none`)."""

    flip_prob: float = 0.5
    """Probability of a horizontal flip per frame."""
    brightness: float = 0.25
    """Brightness factor drawn from ``[1 - b, 1 + b]``."""
    contrast: float = 0.25
    """Contrast factor drawn from ``[1 - c, 1 + c]`` (about the frame's mean grey)."""
    saturation: float = 0.25
    """Saturation factor drawn from ``[1 - s, 1 + s]``."""
    hue_rad: float = 0.15
    """Largest rotation of colours about the grey axis, radians (a hue shift)."""
    depth_noise: float = 0.02
    """Standard deviation of multiplicative Gaussian depth noise (0.02 = 2 %)."""
    depth_dropout: float = 0.005
    """Share of depth pixels set to the minimum depth (sensor holes)."""
    crop_scale_min: float = 0.75
    """Random crops keep a side fraction in ``[crop_scale_min, 1]``, rescaled back."""
    crop_prob: float = 0.5
    """Probability of a crop per frame."""

    @classmethod
    def none(cls) -> AugmentConfig:
        return cls(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)


def _hue_rotation(angle: torch.Tensor) -> torch.Tensor:
    """(B, 3, 3) rotations of RGB about the grey axis (1, 1, 1)/sqrt(3) by ``angle`` (B,)."""
    k = torch.full((3,), 1.0 / math.sqrt(3.0), dtype=angle.dtype, device=angle.device)
    cross = torch.tensor(
        [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]],
        dtype=angle.dtype,
        device=angle.device,
    )
    c, s = torch.cos(angle)[:, None, None], torch.sin(angle)[:, None, None]
    eye = torch.eye(3, dtype=angle.dtype, device=angle.device)
    return c * eye + s * cross + (1 - c) * torch.outer(k, k)


def _jitter_colour(rgb: torch.Tensor, cfg: AugmentConfig, gen: torch.Generator) -> torch.Tensor:
    b = rgb.shape[0]

    def factor(amount: float) -> torch.Tensor:
        u = torch.rand(b, 1, 1, 1, generator=gen, device=gen.device)
        return (1.0 + amount * (2.0 * u - 1.0)).to(rgb.device)

    rgb = rgb * factor(cfg.brightness)
    mean = rgb.mean(dim=(1, 2, 3), keepdim=True)
    rgb = (rgb - mean) * factor(cfg.contrast) + mean
    grey = rgb.mean(dim=1, keepdim=True)
    rgb = (rgb - grey) * factor(cfg.saturation) + grey
    if cfg.hue_rad > 0:
        angle = cfg.hue_rad * (2.0 * torch.rand(b, generator=gen, device=gen.device) - 1.0)
        rot = _hue_rotation(angle.to(rgb.device))
        rgb = torch.einsum("bij,bjhw->bihw", rot, rgb)
    return rgb.clamp(0.0, 1.0)


def _crop_resize(
    x: torch.Tensor, box: tuple[int, int, int, int], size: tuple[int, int], mode: str
) -> torch.Tensor:
    top, left, h, w = box
    crop = x[:, top : top + h, left : left + w][None]
    if mode == "nearest":
        return F.interpolate(crop, size=size, mode="nearest")[0]
    return F.interpolate(crop, size=size, mode=mode, align_corners=False)[0]


def _random_crops(
    rgb: torch.Tensor,
    depth: torch.Tensor,
    label: torch.Tensor,
    cfg: AugmentConfig,
    gen: torch.Generator,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    _, _, H, W = rgb.shape
    rgb, depth, label = rgb.clone(), depth.clone(), label.clone()
    for i in range(rgb.shape[0]):
        if torch.rand((), generator=gen, device=gen.device).item() >= cfg.crop_prob:
            continue
        u = torch.rand(3, generator=gen, device=gen.device).tolist()
        scale = cfg.crop_scale_min + (1.0 - cfg.crop_scale_min) * u[0]
        h, w = max(1, round(H * scale)), max(1, round(W * scale))
        box = (int(u[1] * (H - h + 1)) % (H - h + 1), int(u[2] * (W - w + 1)) % (W - w + 1), h, w)
        rgb[i] = _crop_resize(rgb[i], box, (H, W), "bilinear")
        depth[i] = _crop_resize(depth[i], box, (H, W), "nearest")
        label[i] = _crop_resize(label[i][None].float(), box, (H, W), "nearest")[0].long()
    return rgb, depth, label


def augment_batch(
    rgb: torch.Tensor,
    depth_m: torch.Tensor,
    label: torch.Tensor,
    config: AugmentConfig,
    generator: torch.Generator,
    min_depth_m: float = 0.5,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Augment a training batch; inputs are not modified.

    Args:
        rgb: (B, 3, H, W) float in [0, 1].
        depth_m: (B, 1, H, W) float metres.
        label: (B, H, W) int64 class ids.
        config: what to apply.
        generator: the random stream (a CPU generator).
        min_depth_m: the value dropped-out depth pixels take.

    Returns:
        ``(rgb, depth_m, label)`` of the same shapes and dtypes.
    """
    b = rgb.shape[0]
    flip = torch.rand(b, generator=generator) < config.flip_prob
    if flip.any():
        idx = flip.to(rgb.device)
        rgb = torch.where(idx[:, None, None, None], rgb.flip(-1), rgb)
        depth_m = torch.where(idx[:, None, None, None], depth_m.flip(-1), depth_m)
        label = torch.where(idx[:, None, None], label.flip(-1), label)
    rgb = _jitter_colour(rgb, config, generator)
    if config.depth_noise > 0 or config.depth_dropout > 0:
        noise = torch.randn(depth_m.shape, generator=generator).to(depth_m.device)
        depth_m = depth_m * (1.0 + config.depth_noise * noise)
        drop = torch.rand(depth_m.shape, generator=generator).to(depth_m.device)
        depth_m = torch.where(drop < config.depth_dropout, min_depth_m, depth_m)
    if config.crop_prob > 0 and config.crop_scale_min < 1.0:
        rgb, depth_m, label = _random_crops(rgb, depth_m, label, config, generator)
    return rgb, depth_m, label
