"""ObjectNav episodes: Habitat's ObjectNav-v1 data model, file format, splits and scene loading.

Dataset folder layout (``DIR``, one sub-folder per split, Habitat's "content" format)::

    DIR/<split>/<split>.json.gz          top level: category maps, "episodes": [] (written last)
    DIR/<split>/content/<scene>.json.gz  per scene: episodes, goals_by_category, category maps
    DIR/<split>/scenes.json              manifest: scene id -> generator seed, scenes folder
    DIR/scenes/<scene>.glb               the houses, when saved (else regenerated from seeds)

Episodes name their scene ``<scene>.glb`` relative to the scenes folder. Every file is
written atomically (temporary file + :func:`os.replace`), and the top-level file only after
every content file and the manifest, so an interrupted run never leaves a split that loads
half-written.

Positions are Habitat world coordinates (``x`` right, ``y`` up, ``z`` backwards, metres, agent
positions on the floor ``y = 0``); rotations are ``[x, y, z, w]`` quaternions about ``+y``.

Generation lives in :mod:`fsenav.sim.episode_generation`.
"""

from __future__ import annotations

import gzip
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from fsenav.core.categories import (
    GOAL_CATEGORIES,
    UnknownCategoryError,
    canonical_category,
    category_id,
    task_id,
)
from fsenav.core.errors import FsenavError
from fsenav.core.geometry import quaternion_to_heading
from fsenav.io.atomic import write_json_atomic
from fsenav.sim.gltf_io import load_scene
from fsenav.sim.houses import (
    DEFAULT_WORLD,
    GENERATOR_VERSION,
    UNNAMED_WORLD,
    generate_house,
    world_config,
)
from fsenav.sim.scene import Scene

SPLIT_SEED_BASES: Final[dict[str, int]] = {
    "train": 0,
    "val": 1_000_000,
    "test": 2_000_000,
    "tune": 3_000_000,
}
"""First house seed of each split; each split owns ``[base, base + 1_000_000)``."""

SPLIT_SEED_RANGE: Final[int] = 1_000_000
"""Number of house seeds each split owns."""

SEED_BLOCK: Final[int] = 10_000
"""Houses per ``seed`` value: ``generate_split(seed=s)`` uses seeds ``base + s * 10_000 + k``."""

SCENES_FOLDER: Final[str] = "scenes"
"""Name of the folder beside the split folders that holds the ``.glb`` houses."""

MANIFEST_NAME: Final[str] = "scenes.json"

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


class EpisodeFileError(FsenavError):
    """An episode file is missing, unreadable or lacks a field; the message names it."""


class UnknownSplitError(FsenavError):
    """A split name without a seed range, or a dataset folder without that split."""


class UnknownSceneError(FsenavError):
    """A scene that is neither on disk nor listed with a seed in the split's manifest."""


# --------------------------------------------------------------------------------------------
# Data model (Habitat ObjectNav-v1)


@dataclass(frozen=True)
class ViewPoint:
    """A pose from which a goal object is seen: ``agent_state {position, rotation}`` + ``iou``.

    ``iou`` is fsenav's visibility proxy in [0, 1]: the fraction of a 3 x 3 grid of points on
    the object's footprint that are in line of sight at camera height and inside the camera's
    vertical field of view (Habitat's files store a rendered intersection-over-union).
    """

    position: Vec3
    rotation: Quat
    iou: float


@dataclass(frozen=True)
class ObjectGoal:
    """One goal object (Habitat's ``ObjectGoal``); ``position`` is its bounding-box centre."""

    position: Vec3
    object_id: int
    object_name: str
    object_category: str
    view_points: tuple[ViewPoint, ...]
    radius: float | None = None
    object_name_id: int | None = None
    room_id: str | None = None
    room_name: str | None = None


@dataclass(frozen=True)
class EpisodeInfo:
    """``info`` of an episode: distances from the start to the nearest goal view point, metres.

    ``euclidean_distance`` is measured in the ground plane to the nearest view point. In a
    house with several storeys ``start_floor`` and ``goal_floor`` (0 = ground) say where the
    start and the nearest goal view point lie (a *cross-floor* episode when they differ);
    both are None, and not written, for one storey.
    """

    geodesic_distance: float
    euclidean_distance: float
    closest_goal_object_id: int
    start_floor: int | None = None
    goal_floor: int | None = None

    @property
    def cross_floor(self) -> bool:
        """Whether the nearest goal lies on another storey than the start."""
        return self.start_floor is not None and self.start_floor != self.goal_floor


@dataclass(frozen=True)
class ObjectNavEpisode:
    """One ObjectNav episode (Habitat's ``ObjectGoalNavEpisode``).

    Attributes:
        episode_id: unique within the split.
        scene_id: ``<scene>.glb``, relative to the scenes folder.
        start_position: ``[x, y, z]`` world metres, on the floor.
        start_rotation: ``[x, y, z, w]`` quaternion about ``+y``.
        info: start distances and the closest goal.
        object_category: the goal category (fsenav's name, e.g. ``potted_plant``).
        goals: every instance of the category in the scene (from ``goals_by_category``).
        start_room: always None (Habitat's field).
        shortest_paths: always None (Habitat's field).
    """

    episode_id: str
    scene_id: str
    start_position: Vec3
    start_rotation: Quat
    info: EpisodeInfo
    object_category: str
    goals: tuple[ObjectGoal, ...] = ()
    start_room: str | None = None
    shortest_paths: list[Any] | None = None

    @property
    def start_heading_rad(self) -> float:
        """Heading of :attr:`start_rotation` (0 faces ``-z``, positive turns left)."""
        return quaternion_to_heading(self.start_rotation)

    @property
    def scene_name(self) -> str:
        """The scene's id without folder or ``.glb`` (e.g. ``house_1000003``)."""
        return scene_name_of(self.scene_id)

    @property
    def goal_task_id(self) -> int:
        """The ``objectgoal`` observation: 0-based task id of :attr:`object_category`."""
        return task_id(self.object_category)

    def view_point_positions(self) -> NDArray[np.float64]:
        """(N, 3) world positions of every view point of every goal."""
        pts = [vp.position for g in self.goals for vp in g.view_points]
        return np.asarray(pts, dtype=np.float64).reshape(-1, 3)


def scene_name_of(scene_id: str) -> str:
    """``a/b/house_1.glb`` -> ``house_1``."""
    name = os.path.basename(scene_id)
    return name[: -len(".glb")] if name.endswith(".glb") else name


def goals_key(scene_id: str, category: str) -> str:
    """Habitat's ``goals_by_category`` key: ``<scene file basename>_<category>``."""
    return f"{os.path.basename(scene_id)}_{category}"


# --------------------------------------------------------------------------------------------
# JSON (de)serialisation


def _r(values: Sequence[float], digits: int = 4) -> list[float]:
    return [round(float(v), digits) for v in values]


def view_point_to_json(vp: ViewPoint) -> dict[str, Any]:
    """Habitat's view point dict."""
    return {
        "agent_state": {"position": _r(vp.position), "rotation": _r(vp.rotation, 5)},
        "iou": round(float(vp.iou), 4),
    }


def goal_to_json(goal: ObjectGoal) -> dict[str, Any]:
    """Habitat's ObjectGoal dict (every field, in Habitat's names)."""
    return {
        "position": _r(goal.position),
        "radius": goal.radius,
        "object_id": goal.object_id,
        "object_name": goal.object_name,
        "object_name_id": goal.object_name_id,
        "object_category": goal.object_category,
        "room_id": goal.room_id,
        "room_name": goal.room_name,
        "view_points": [view_point_to_json(vp) for vp in goal.view_points],
    }


def _floor_fields(info: EpisodeInfo) -> dict[str, int]:
    if info.start_floor is None or info.goal_floor is None:
        return {}
    return {"start_floor": info.start_floor, "goal_floor": info.goal_floor}


def _optional_floor(info: dict[str, Any], key: str) -> int | None:
    value = info.get(key)
    return None if value is None else int(value)


def episode_to_json(ep: ObjectNavEpisode) -> dict[str, Any]:
    """Habitat's episode dict; ``goals`` is written empty (goals live in goals_by_category)."""
    return {
        "episode_id": ep.episode_id,
        "scene_id": ep.scene_id,
        "start_position": _r(ep.start_position),
        "start_rotation": _r(ep.start_rotation, 6),
        "info": {
            "geodesic_distance": round(ep.info.geodesic_distance, 4),
            "euclidean_distance": round(ep.info.euclidean_distance, 4),
            "closest_goal_object_id": ep.info.closest_goal_object_id,
            **_floor_fields(ep.info),
        },
        "goals": [],
        "start_room": ep.start_room,
        "shortest_paths": ep.shortest_paths,
        "object_category": ep.object_category,
    }


def category_maps() -> dict[str, dict[str, int]]:
    """The two category maps of every file: task ids (0-based) and semantic ids (1-based)."""
    return {
        "category_to_task_category_id": {c: task_id(c) for c in GOAL_CATEGORIES},
        "category_to_scene_annotation_category_id": {c: category_id(c) for c in GOAL_CATEGORIES},
    }


def content_to_json(
    episodes: Sequence[ObjectNavEpisode], goals_by_category: dict[str, list[ObjectGoal]]
) -> dict[str, Any]:
    """A content file's dict: episodes, goals_by_category and the category maps."""
    return {
        "episodes": [episode_to_json(ep) for ep in episodes],
        **category_maps(),
        "goals_by_category": {
            key: [goal_to_json(g) for g in goals] for key, goals in goals_by_category.items()
        },
    }


class _Reader:
    """Typed field access that names the file and field in its errors."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, where: str, what: str) -> EpisodeFileError:
        return EpisodeFileError(f"{self.path}: {where}: {what}")

    def get(self, obj: Any, key: str, kind: type | tuple[type, ...], where: str) -> Any:
        if not isinstance(obj, dict) or key not in obj:
            raise self.fail(where, f"missing field {key!r}")
        value = obj[key]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
            raise self.fail(f"{where}.{key}", f"expected {_kind_name(kind)}, got {value!r:.60}")
        return value

    def vec(self, obj: Any, key: str, n: int, where: str) -> tuple[float, ...]:
        value = self.get(obj, key, list, where)
        if len(value) != n or not all(isinstance(v, int | float) for v in value):
            raise self.fail(f"{where}.{key}", f"expected {n} numbers, got {value!r:.60}")
        return tuple(float(v) for v in value)

    def optional(
        self, obj: dict[str, Any], key: str, kind: type | tuple[type, ...], where: str
    ) -> Any:
        if obj.get(key) is None:
            return None
        return self.get(obj, key, kind, where)

    def category(self, name: str, where: str) -> str:
        try:
            return canonical_category(name)
        except UnknownCategoryError as exc:
            raise self.fail(where, str(exc)) from None


def _kind_name(kind: type | tuple[type, ...]) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    return " or ".join(k.__name__ for k in kinds)


def _parse_view_point(rd: _Reader, obj: Any, where: str) -> ViewPoint:
    state = rd.get(obj, "agent_state", dict, where)
    pos = rd.vec(state, "position", 3, f"{where}.agent_state")
    rot = rd.vec(state, "rotation", 4, f"{where}.agent_state")
    iou = float(rd.get(obj, "iou", (int, float), where))
    return ViewPoint((pos[0], pos[1], pos[2]), (rot[0], rot[1], rot[2], rot[3]), iou)


def _parse_goal(rd: _Reader, obj: Any, where: str) -> ObjectGoal:
    pos = rd.vec(obj, "position", 3, where)
    vps = rd.get(obj, "view_points", list, where)
    radius = rd.optional(obj, "radius", (int, float), where)
    room_id = rd.optional(obj, "room_id", (str, int), where)
    return ObjectGoal(
        position=(pos[0], pos[1], pos[2]),
        object_id=int(rd.get(obj, "object_id", (int, str), where)),
        object_name=str(rd.get(obj, "object_name", str, where)),
        object_category=rd.category(
            rd.get(obj, "object_category", str, where), f"{where}.object_category"
        ),
        view_points=tuple(
            _parse_view_point(rd, vp, f"{where}.view_points[{k}]") for k, vp in enumerate(vps)
        ),
        radius=None if radius is None else float(radius),
        object_name_id=rd.optional(obj, "object_name_id", int, where),
        room_id=None if room_id is None else str(room_id),
        room_name=rd.optional(obj, "room_name", str, where),
    )


def _parse_episode(
    rd: _Reader, obj: Any, where: str, goals_by_category: dict[str, tuple[ObjectGoal, ...]]
) -> ObjectNavEpisode:
    scene_id = str(rd.get(obj, "scene_id", str, where))
    category = rd.category(rd.get(obj, "object_category", str, where), f"{where}.object_category")
    info = rd.get(obj, "info", dict, where)
    pos = rd.vec(obj, "start_position", 3, where)
    rot = rd.vec(obj, "start_rotation", 4, where)
    key = goals_key(scene_id, category)
    raw_key = goals_key(scene_id, str(obj["object_category"]))
    goals = goals_by_category.get(key, goals_by_category.get(raw_key))
    if goals is None:
        raise rd.fail(f"{where}", f"goals_by_category has no key {key!r}")
    return ObjectNavEpisode(
        episode_id=str(rd.get(obj, "episode_id", (str, int), where)),
        scene_id=scene_id,
        start_position=(pos[0], pos[1], pos[2]),
        start_rotation=(rot[0], rot[1], rot[2], rot[3]),
        info=EpisodeInfo(
            geodesic_distance=float(rd.get(info, "geodesic_distance", (int, float), "info")),
            euclidean_distance=float(rd.get(info, "euclidean_distance", (int, float), "info")),
            closest_goal_object_id=int(
                rd.get(info, "closest_goal_object_id", (int, str), f"{where}.info")
            ),
            start_floor=_optional_floor(info, "start_floor"),
            goal_floor=_optional_floor(info, "goal_floor"),
        ),
        object_category=category,
        goals=goals,
    )


def _read_json_gz(path: Path) -> Any:
    try:
        with gzip.open(path, "rt", encoding="utf-8") as handle:
            return json.load(handle)
    except FileNotFoundError:
        raise EpisodeFileError(f"{path}: no such episode file") from None
    except (OSError, EOFError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise EpisodeFileError(f"{path}: not a gzipped JSON episode file ({msg})") from None


def read_episode_file(path: Path | str) -> list[ObjectNavEpisode]:
    """Episodes of one ObjectNav-v1 file (``.json.gz``), goals filled from goals_by_category.

    Raises:
        EpisodeFileError: the file is missing, not gzipped JSON, or lacks a field (the
            message names the file and field); also for an unknown category.
    """
    file = Path(path)
    rd = _Reader(file)
    data = _read_json_gz(file)
    raw_episodes = rd.get(data, "episodes", list, "top level")
    raw_goals = data.get("goals_by_category", {}) if isinstance(data, dict) else {}
    if not isinstance(raw_goals, dict):
        raise rd.fail("goals_by_category", "expected an object")
    goals = {
        key: tuple(
            _parse_goal(rd, g, f"goals_by_category[{key!r}][{k}]")
            for k, g in enumerate(rd.get(raw_goals, key, list, "goals_by_category"))
        )
        for key in raw_goals
    }
    return [_parse_episode(rd, ep, f"episodes[{k}]", goals) for k, ep in enumerate(raw_episodes)]


def write_episode_file(
    path: Path | str,
    episodes: Sequence[ObjectNavEpisode],
    goals_by_category: dict[str, list[ObjectGoal]] | None = None,
) -> None:
    """Write an ObjectNav-v1 content file atomically.

    Args:
        path: destination ``.json.gz``.
        episodes: the episodes; their goals go to ``goals_by_category`` unless given.
        goals_by_category: Habitat's goal table; built from the episodes' goals when None.
    """
    if goals_by_category is None:
        goals_by_category = {}
        for ep in episodes:
            goals_by_category.setdefault(goals_key(ep.scene_id, ep.object_category), list(ep.goals))
    write_json_atomic(path, content_to_json(episodes, goals_by_category), indent=None)


def split_dir(dataset_dir: Path | str, split: str) -> Path:
    """``DIR/<split>``."""
    return Path(dataset_dir) / split


def load_split(path_or_dir: Path | str, split: str | None = None) -> list[ObjectNavEpisode]:
    """All episodes of a split, in scene then file order.

    Args:
        path_or_dir: a dataset folder (``DIR``, then ``split`` is required) or a single
            ``.json.gz`` episode file.
        split: the split's name (a sub-folder of ``DIR``).

    Raises:
        UnknownSplitError: ``DIR`` has no such split.
        EpisodeFileError: a file is malformed.
    """
    path = Path(path_or_dir)
    if path.is_file() or str(path).endswith(".json.gz"):
        return _load_file_with_content(path)
    if split is None:
        raise UnknownSplitError(f"{path}: a dataset folder needs a split name")
    top = split_dir(path, split) / f"{split}.json.gz"
    if not top.exists():
        found = sorted(p.name for p in path.glob("*/") if (p / f"{p.name}.json.gz").exists())
        known = ", ".join(found) or "none"
        raise UnknownSplitError(f"{path} has no split {split!r} (no {top.name}); found: {known}")
    return _load_file_with_content(top)


def _load_file_with_content(top: Path) -> list[ObjectNavEpisode]:
    episodes = read_episode_file(top)
    content = top.parent / "content"
    if episodes or not content.is_dir():
        return episodes
    for scene in _content_scenes(top.parent):
        episodes.extend(read_episode_file(content / f"{scene}.json.gz"))
    return episodes


def _content_scenes(folder: Path) -> list[str]:
    """Scenes of a split folder: the manifest's list, else every content file."""
    manifest = folder / MANIFEST_NAME
    if manifest.exists():
        return list(read_manifest(folder).scene_seeds)
    return sorted(scene_name_of(p.name[: -len(".json.gz")]) for p in folder.glob("content/*.gz"))


# --------------------------------------------------------------------------------------------
# Scene seeds, manifest and scene loading


def scene_seeds(split: str, num_scenes: int, seed: int = 0) -> list[int]:
    """House seeds of ``split``: ``SPLIT_SEED_BASES[split] + seed * SEED_BLOCK + k``.

    Raises:
        UnknownSplitError: ``split`` has no seed range.
        FsenavError: ``num_scenes`` or ``seed`` would leave the split's range.
    """
    if split not in SPLIT_SEED_BASES:
        known = ", ".join(SPLIT_SEED_BASES)
        raise UnknownSplitError(f"unknown split {split!r}; known: {known}")
    if not 0 <= num_scenes <= SEED_BLOCK:
        raise FsenavError(f"--houses must lie in 0..{SEED_BLOCK}, got {num_scenes}")
    if not 0 <= seed < SPLIT_SEED_RANGE // SEED_BLOCK:
        raise FsenavError(f"--seed must lie in 0..{SPLIT_SEED_RANGE // SEED_BLOCK - 1}, got {seed}")
    first = SPLIT_SEED_BASES[split] + seed * SEED_BLOCK
    return list(range(first, first + num_scenes))


def scene_id_for_seed(house_seed: int) -> str:
    """The scene id of a generated house: ``house_<seed, 7 digits>``."""
    return f"house_{house_seed:07d}"


@dataclass(frozen=True)
class SceneManifest:
    """``DIR/<split>/scenes.json``: where a split's houses come from.

    Attributes:
        scene_seeds: scene id -> house generator seed.
        scenes_dir: folder of the ``.glb`` files (absolute, resolved on read).
        generator_version: :data:`fsenav.sim.houses.GENERATOR_VERSION` that made the houses.
        path: the manifest file.
        world: the :data:`fsenav.sim.houses.WORLDS` entry that made the houses
            (:data:`~fsenav.sim.houses.UNNAMED_WORLD` when the file names none).
        floors: storeys of each house (:attr:`fsenav.sim.houses.HouseConfig.floors`).
    """

    scene_seeds: dict[str, int]
    scenes_dir: Path
    generator_version: int = GENERATOR_VERSION
    path: Path | None = None
    world: str = UNNAMED_WORLD
    floors: int = 1


def write_manifest(
    folder: Path,
    scene_seeds_by_id: dict[str, int],
    split: str,
    seed: int,
    world: str = DEFAULT_WORLD,
    floors: int = 1,
) -> None:
    """Write ``folder/scenes.json`` atomically (scenes folder stored relative to ``folder``).

    The ``world`` key is written unless it is :data:`~fsenav.sim.houses.UNNAMED_WORLD` and
    ``floors`` only above 1, so manifests written under the old name stay as they were.
    """
    doc: dict[str, Any] = {
        "split": split,
        "seed": seed,
        "generator": "fsenav.sim.houses.generate_house",
        "generator_version": GENERATOR_VERSION,
        "scenes_dir": os.path.join("..", SCENES_FOLDER),
        "scenes": scene_seeds_by_id,
    }
    if world != UNNAMED_WORLD:
        doc["world"] = world
    if floors != 1:
        doc["floors"] = floors
    write_json_atomic(folder / MANIFEST_NAME, doc)


def read_manifest(folder: Path | str) -> SceneManifest:
    """Read ``folder/scenes.json``.

    Raises:
        EpisodeFileError: it is missing or malformed.
    """
    path = Path(folder) / MANIFEST_NAME
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        scenes = {str(k): int(v) for k, v in doc["scenes"].items()}
        scenes_dir = (path.parent / str(doc.get("scenes_dir", f"../{SCENES_FOLDER}"))).resolve()
        version = int(doc.get("generator_version", 1))
        world = str(doc.get("world", UNNAMED_WORLD))
        floors = int(doc.get("floors", 1))
    except FileNotFoundError:
        raise EpisodeFileError(f"{path}: no such scene manifest") from None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise EpisodeFileError(f"{path}: malformed scene manifest ({exc!r:.80})") from None
    return SceneManifest(scenes, scenes_dir, version, path, world, floors)


def load_or_generate_scene(
    scene_id: str,
    scenes_dir: Path | str,
    house_seed: int | None = None,
    world: str = UNNAMED_WORLD,
    floors: int = 1,
) -> Scene:
    """A scene from ``scenes_dir/<scene>.glb`` if present, else regenerated from its seed.

    Args:
        scene_id: ``<scene>.glb`` (or the bare name) relative to ``scenes_dir``.
        scenes_dir: folder of ``.glb`` files.
        house_seed: the generator seed (from the manifest); None if unknown.
        world: the generator settings (from the manifest).
        floors: storeys (from the manifest).

    Raises:
        UnknownSceneError: no file and no seed.
        UnknownWorldError: ``world`` is not known.
    """
    name = scene_name_of(scene_id)
    glb = Path(scenes_dir) / f"{name}.glb"
    if glb.exists():
        return load_scene(glb)
    if house_seed is None:
        raise UnknownSceneError(f"scene {name!r}: no {glb} and no generator seed in a manifest")
    return generate_house(house_seed, world_config(world, floors), scene_id=name)


class DatasetSceneLoader:
    """Callable ``scene_id -> Scene`` for one split of a dataset folder (uses its manifest).

    Args:
        dataset_dir: the dataset folder ``DIR``.
        split: the split whose manifest lists the houses.
    """

    def __init__(self, dataset_dir: Path | str, split: str) -> None:
        folder = split_dir(dataset_dir, split)
        if not folder.is_dir():
            raise UnknownSplitError(f"{dataset_dir} has no split {split!r}")
        self.manifest = read_manifest(folder)
        if self.manifest.generator_version != GENERATOR_VERSION:
            raise EpisodeFileError(
                f"{self.manifest.path}: houses made by generator version "
                f"{self.manifest.generator_version}, this fsenav generates version "
                f"{GENERATOR_VERSION}; regenerate the split with `fsenav dataset generate`"
            )

    def __call__(self, scene_id: str) -> Scene:
        name = scene_name_of(scene_id)
        return load_or_generate_scene(
            name,
            self.manifest.scenes_dir,
            self.manifest.scene_seeds.get(name),
            self.manifest.world,
            self.manifest.floors,
        )
