"""Procedural houses: footprint, typed rooms, walls with doorways, floors, ceilings, furniture.

:func:`generate_house` is the entry point. For one seed it is deterministic: every random
choice comes from one ``np.random.default_rng(seed)``, in a fixed order.

Layout (world frame: x right, y up, z backwards; metres; floor at ``y = 0``):

1. Footprint: a rectangle or an L (a rectangle less one corner) of 60-250 m2, snapped to a
   0.1 m grid.
2. Cells: the footprint is cut into 4-12 axis-aligned rectangles by binary space partition,
   each side at least :attr:`HouseConfig.min_room_side_m`. Walls run centred on the cell
   boundaries, :attr:`HouseConfig.wall_thickness_m` thick; a room is its cell shrunk by half a
   wall on every side (:class:`~fsenav.sim.scene.Room` holds that inner rectangle).
3. Room types: living room (largest), kitchen, bedroom and bathroom always; further bedrooms,
   bathrooms, dining room, office, hallway, storage by chance, matched to cells by size. Zoned
   worlds (:attr:`HouseConfig.zoned`) instead put a day wing at one end and a night wing with a
   hallway at the other.
4. Doorways: a random spanning tree over the graph of cells that share a wall long enough for a
   door (bathrooms and storage preferably leaves; in zoned houses few doors between the wings,
   through the hallway where it can), plus some extra doors. So all rooms connect.
5. Structure mesh (instance id 0): per-room floor, ceiling and the four inner wall faces with
   the doorway openings cut out, door jambs, lintels and thresholds, and the outer walls.
6. Furniture by room-type rules (:mod:`fsenav.sim.placement`), instance ids 1..N.

The ``homes`` world (:attr:`HouseConfig.homes`) replaces steps 1-4 by a plan organised like a
home (:func:`fsenav.sim.homes.plan_home`: foyer, public zone, hallway, private rooms, its
doorways and open-plan openings); steps 5 and 6 are the same.

Homes of two or three storeys (:attr:`HouseConfig.floors`, :func:`generate_storeys`) stack
the storeys of one plan, living zone below and bedrooms above with a bathroom on each, joined
by straight or L-shaped stairs (:mod:`fsenav.sim.stairs`) in stair halls the plan adds to its
private zone.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Final

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

from fsenav.core.categories import canonical_category
from fsenav.core.errors import FsenavError
from fsenav.sim.clutter import CLUTTER, ClutterConfig, furnish_clutter
from fsenav.sim.furniture import models_mesh
from fsenav.sim.homes import STAIR_ROOM_TYPE, HomesConfig, plan_home
from fsenav.sim.materials import floor_look, sample_lighting, sample_look, wall_look
from fsenav.sim.placement import (
    PlacedObject,
    PlacementConfig,
    RoomRuleAfter,
    door_side,
    furnish_house,
)
from fsenav.sim.primitives import Appearance, boxes_mesh, quads_mesh
from fsenav.sim.scene import (
    STRUCTURE_INSTANCE_ID,
    Door,
    ObjectInstance,
    Room,
    Scene,
    SceneMesh,
    Staircase,
)
from fsenav.sim.stairs import (
    StairFrame,
    StairsConfig,
    hole_edges,
    make_staircase,
    rect_minus,
    stair_mesh,
    stairwell_guards,
)

Rect = tuple[float, float, float, float]  # (x0, z0, x1, z1), metres
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class HouseConfig:
    """Ranges and constants of the house generator (metres, m2; ranges are inclusive)."""

    area_m2: tuple[float, float] = (60.0, 250.0)
    """Footprint area range (outer cell area, walls included)."""
    rooms: tuple[int, int] = (4, 12)
    """Room count range."""
    mean_room_area_m2: tuple[float, float] = (15.0, 22.0)
    """Range of the average room size that sets the room count for an area."""
    wall_height_m: tuple[float, float] = (2.4, 3.0)
    """Ceiling height range (one height per house)."""
    door_width_m: tuple[float, float] = (0.8, 1.0)
    """Doorway opening width range."""
    door_height_m: tuple[float, float] = (2.0, 2.1)
    """Doorway opening height range (the lintel's underside)."""
    wall_thickness_m: float = 0.1
    """Thickness of every wall, centred on the cell boundaries."""
    min_room_side_m: float = 2.4
    """Smallest cell side the partition may produce."""
    grid_m: float = 0.1
    """Snap of footprint and partition coordinates."""
    l_shape_prob: float = 0.4
    """Probability of an L-shaped footprint instead of a rectangle."""
    extra_door_prob: float = 0.3
    """Probability that a wall shared by two rooms off the spanning tree gets a door."""
    max_layout_tries: int = 100
    """Layouts drawn before giving up (one that fails a check is redrawn)."""
    zoned: bool = False
    """Zone the house as most homes are: a *day wing* (living room, kitchen, dining room,
    office) at one end of the footprint and a *night wing* (bedrooms, bathrooms, entered from a
    hallway) at the other, with few doors between them. Off by default: room types then go
    by size alone and doors by a random spanning tree (see :func:`_zoned_room_types`)."""
    placement: PlacementConfig = field(default_factory=PlacementConfig)
    """Furnishing clearances and counts."""
    clutter: ClutterConfig | None = None
    """When set, each room gets clutter and look-alikes after its furniture
    (:mod:`fsenav.sim.clutter`); None (every world but ``homes``) adds nothing."""
    homes: HomesConfig | None = None
    """When set, plans are drawn by :func:`fsenav.sim.homes.plan_home` from these tables
    (entrance, public and private zones, hallway, en-suites, open plans) instead of the
    partition above; ``area_m2``, ``rooms`` and ``zoned`` are then unused."""
    floors: int = 1
    """Storeys (1-3). More than one needs :attr:`homes`: the storeys share the plan's
    footprint and walls, living zone below, bedrooms above, a bathroom on each, joined by
    stairs (:func:`generate_storeys`). One storey gives the houses of before, seed for seed."""
    stairs: StairsConfig = field(default_factory=StairsConfig)
    """Stair dimensions (building-code figures) of houses with several storeys."""

    def __post_init__(self) -> None:
        if not 1 <= self.floors <= 3:
            raise FloorsSettingError(f"floors must be 1, 2 or 3, not {self.floors}")
        if self.floors > 1 and self.homes is None:
            raise FloorsSettingError(
                "houses with several floors are built in the homes world only (--world homes)"
            )


class FloorsSettingError(FsenavError, ValueError):
    """A ``floors`` setting the house generator cannot build."""


_SIMPLE = HouseConfig()

WORLDS: dict[str, HouseConfig] = {
    "homes": HouseConfig(homes=HomesConfig(), clutter=ClutterConfig()),
    "simple": _SIMPLE,
    "large": HouseConfig(area_m2=(200.0, 400.0), rooms=(8, 16)),
    "zoned": HouseConfig(area_m2=(200.0, 400.0), rooms=(8, 16), zoned=True),
    "default": _SIMPLE,
}
"""Named house generators ("worlds"), the default (:data:`DEFAULT_WORLD`) first.
``homes`` draws plans organised like homes (:mod:`fsenav.sim.homes`: foyer, public zone with
open or closed kitchen, hallway serving bedrooms and bathrooms, en-suites), its sizes and
counts calibrated against published scene statistics (DATASETS.md); it made the committed val
split ``data/objectnav-homes``. ``simple`` made ``data/objectnav`` and the worlds of the
committed policies and segmenter; ``default`` is its old name (:data:`UNNAMED_WORLD`), the one
its manifests, runs and results already carry: the two are one generator, seed for seed.
``large`` has bigger houses with more rooms, where the order in which rooms are explored
decides more episodes within Habitat's 500 steps (RESULTS.md measures what that does to each
method); ``zoned`` has the large world's sizes with day and night wings, so what the map has
seen of one wing says where the other wing's objects are (the layout prior a learned policy
can use). A dataset's manifest records its world, so its houses regenerate with the same
settings."""

DEFAULT_WORLD: Final[str] = "homes"
"""The world of every command and config that is not told one: houses organised like the
scans of real homes, so that figures measured by default are figures on such houses."""

UNNAMED_WORLD: Final[str] = "default"
"""The world of a manifest, run or checkpoint that names none: it was written before the
worlds had names, by the generator now called ``simple``, under this, its old name."""


def canonical_world(name: str) -> str:
    """``name``, or ``simple`` for its old name :data:`UNNAMED_WORLD` (one generator, so two
    runs are of the same world when their names' canonical forms are equal)."""
    return "simple" if name == UNNAMED_WORLD else name


class UnknownWorldError(FsenavError, ValueError):
    """A world name that is not in :data:`WORLDS`."""


def world_config(name: str, floors: int = 1) -> HouseConfig:
    """The house generator settings of world ``name`` with ``floors`` storeys.

    Raises:
        UnknownWorldError: the name is not known (the message lists the known ones).
        FloorsSettingError: ``floors`` is outside 1-3, or above 1 outside the homes world.
    """
    if name not in WORLDS:
        raise UnknownWorldError(f"unknown world {name!r}; known: {', '.join(WORLDS)}")
    if floors == 1:
        return WORLDS[name]
    return replace(WORLDS[name], floors=floors)


class HouseGenerationError(RuntimeError):
    """No valid layout was found within :attr:`HouseConfig.max_layout_tries` (a config bug)."""


@dataclass(frozen=True)
class Layout:
    """Rooms and doorways of a house before any geometry is built."""

    cells: tuple[Rect, ...]
    rooms: tuple[Room, ...]
    doors: tuple[Door, ...]


GENERATOR_VERSION = 1
"""Version of the house generator's output. Bump it whenever a change makes some seed give a
different house: dataset manifests record it, and houses are only regenerated from seeds by
the same version (episodes would otherwise point at objects that are no longer there)."""


def generate_house(
    seed: int, config: HouseConfig = HouseConfig(), scene_id: str | None = None
) -> Scene:
    """Generate one furnished house.

    Args:
        seed: the seed of the house's only random generator; the same seed gives the same house.
        config: ranges and clearances.
        scene_id: the scene's name; ``f"house_{seed:06d}"`` by default.

    Returns:
        A :class:`Scene` with structure (instance 0) and objects (instances 1..N), rooms, doors,
        lighting, ``wall_height_m`` and ``seed``.
    """
    if config.floors > 1:
        return generate_storeys(seed, config, scene_id)
    rng = np.random.default_rng(seed)
    clutter = _clutter_rule(config)
    wall_h = _round(float(rng.uniform(*config.wall_height_m)))
    door_h = _round(float(rng.uniform(*config.door_height_m)))
    layout = make_layout(rng, config)
    structure = structure_mesh(layout, rng, config, wall_h, door_h)
    everything = furnish_house(layout.rooms, layout.doors, rng, config.placement, None, clutter)
    placed, extra = split_clutter(everything)
    ids = list(range(1, len(placed) + 1))
    objects = []
    for iid, p in zip(ids, placed, strict=True):
        lo, hi = p.model.bbox
        objects.append(
            ObjectInstance(
                instance_id=iid,
                category=canonical_category(p.category),
                room_id=p.room_id,
                bbox_min=lo,
                bbox_max=hi,
                front_xz=p.model.front_xz,
            )
        )
    decor = wall_decor(layout, everything, rng, wall_h)
    mesh = instance_contiguous(
        SceneMesh.concatenate([structure, decor, objects_mesh(placed, ids, extra)])
    )
    return Scene(
        scene_id=scene_id if scene_id is not None else f"house_{seed:06d}",
        mesh=mesh,
        rooms=layout.rooms,
        doors=layout.doors,
        objects=tuple(objects),
        lighting=sample_lighting(rng),
        wall_height_m=wall_h,
        seed=seed,
        clutter_boxes=tuple(p.model.bbox for p in extra),
    )


def _clutter_rule(config: HouseConfig) -> RoomRuleAfter | None:
    """The homes world's clutter rule run after each room's furniture (None: no clutter)."""
    cfg = config.clutter
    if cfg is None:
        return None
    return lambda f: furnish_clutter(f, cfg)


def _lifted(box: tuple[Vec3, Vec3], y: float) -> tuple[Vec3, Vec3]:
    (x0, y0, z0), (x1, y1, z1) = box
    return (x0, y0 + y, z0), (x1, y1 + y, z1)


def split_clutter(placed: list[PlacedObject]) -> tuple[list[PlacedObject], list[PlacedObject]]:
    """``(objects, clutter)``: categorised objects (instances, goals) and uncategorised clutter."""
    objects = [p for p in placed if p.category != CLUTTER]
    return objects, [p for p in placed if p.category == CLUTTER]


def objects_mesh(
    placed: list[PlacedObject], instance_ids: list[int], clutter: list[PlacedObject]
) -> SceneMesh:
    """The objects' mesh, each tagged with its instance id, and the clutter's as structure (0)."""
    return SceneMesh.concatenate(
        [
            models_mesh([p.model for p in placed], instance_ids),
            models_mesh([p.model for p in clutter], [STRUCTURE_INSTANCE_ID] * len(clutter)),
        ]
    )


def instance_contiguous(mesh: SceneMesh) -> SceneMesh:
    """The same mesh with vertices and faces reordered (stably) by instance id.

    Each instance then occupies one contiguous vertex range and face range, structure first,
    which is also the order :func:`fsenav.sim.gltf_io.load_scene` returns.
    """
    order = np.argsort(mesh.instance_ids, kind="stable")
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    faces = inverse[mesh.faces]
    faces = faces[np.argsort(mesh.instance_ids[mesh.faces[:, 0]], kind="stable")]
    return SceneMesh(
        positions=mesh.positions[order],
        normals=mesh.normals[order],
        colors=mesh.colors[order],
        colors2=mesh.colors2[order],
        pattern=mesh.pattern[order],
        instance_ids=mesh.instance_ids[order],
        faces=faces.astype(np.int32),
    )


def _round(v: float) -> float:
    return round(v, 4)


# --------------------------------------------------------------------------------------------
# Layout
# --------------------------------------------------------------------------------------------


def make_layout(rng: np.random.Generator, cfg: HouseConfig) -> Layout:
    """Draw footprints and partitions (or home plans) until one gives a valid layout."""
    if cfg.homes is not None:
        return _home_layout(rng, cfg, cfg.homes)
    for _ in range(cfg.max_layout_tries):
        area = float(rng.uniform(cfg.area_m2[0] + 1.0, cfg.area_m2[1] - 2.0))
        n_rooms = int(np.clip(round(area / rng.uniform(*cfg.mean_room_area_m2)), *cfg.rooms))
        parts = _footprint(rng, area, cfg)
        if parts is None:
            continue
        cells = _partition(rng, parts, n_rooms, cfg)
        total = sum((c[2] - c[0]) * (c[3] - c[1]) for c in cells)
        if not (cfg.rooms[0] <= len(cells) <= cfg.rooms[1]) or not (
            cfg.area_m2[0] <= total <= cfg.area_m2[1]
        ):
            continue
        edges = _adjacency(cells, cfg)
        if not _connected(len(cells), [(a, b) for a, b, *_ in edges]):
            continue
        types = (
            _zoned_room_types(rng, cells, edges) if cfg.zoned else _room_types(rng, cells, edges)
        )
        doors = _doors(rng, cells, types, edges, cfg)
        rooms = tuple(
            Room(i, types[i], _inner(c, cfg)[:2], _inner(c, cfg)[2:]) for i, c in enumerate(cells)
        )
        return Layout(tuple(cells), rooms, doors)
    raise HouseGenerationError(
        f"no valid layout in {cfg.max_layout_tries} tries; check HouseConfig ranges"
    )


def _home_layout(
    rng: np.random.Generator,
    cfg: HouseConfig,
    homes: HomesConfig,
    stair_widths_m: tuple[tuple[float, float], ...] = (),
) -> Layout:
    """Draw home plans until one has a wall long enough for each of its doorways."""
    for _ in range(cfg.max_layout_tries):
        plan = plan_home(rng, homes, stair_widths_m)
        if plan is None:
            continue
        cells = list(plan.cells)
        walls = {(e[0], e[1]): e for e in _adjacency(cells, cfg)}
        links = [(walls.get((min(k.a, k.b), max(k.a, k.b))), k) for k in plan.links]
        if any(e is None for e, _ in links):
            continue
        doors = tuple(
            _opening_on(rng, e, cfg, homes) if k.open_plan else _door_on(rng, e, cfg)
            for e, k in links
            if e is not None
        )
        rooms = tuple(
            Room(i, plan.room_types[i], _inner(c, cfg)[:2], _inner(c, cfg)[2:])
            for i, c in enumerate(cells)
        )
        return Layout(tuple(cells), rooms, doors)
    raise HouseGenerationError(
        f"no valid home plan in {cfg.max_layout_tries} tries; check HomesConfig ranges"
    )


def _opening_on(rng: np.random.Generator, edge: Edge, cfg: HouseConfig, homes: HomesConfig) -> Door:
    """An open-plan opening: a doorway as wide as a drawn share of the shared wall."""
    a, b, axis, line, o0, o1 = edge
    usable = o1 - o0 - cfg.wall_thickness_m - 0.3
    width = _round(
        min(usable * float(rng.uniform(*homes.open_width_fraction)), homes.open_width_max_m)
    )
    width = max(width, cfg.door_width_m[1])
    half = width / 2
    lo, hi = (
        o0 + cfg.wall_thickness_m / 2 + 0.15 + half,
        o1 - cfg.wall_thickness_m / 2 - 0.15 - half,
    )
    c = _round(float(rng.uniform(lo, hi)) if hi > lo else (o0 + o1) / 2)
    center = (_round(line), c) if axis == "z" else (c, _round(line))
    return Door(room_a=a, room_b=b, center_xz=center, width_m=width, axis=axis)


def _snap(v: float, grid: float) -> float:
    return round(round(v / grid) * grid, 6)


def _footprint(rng: np.random.Generator, area: float, cfg: HouseConfig) -> list[Rect] | None:
    """The footprint as one or two rectangles (an L), origin-centred, on the snap grid."""
    g, m = cfg.grid_m, cfg.min_room_side_m
    aspect = float(rng.uniform(1.0, 1.7))
    if rng.random() >= cfg.l_shape_prob:
        w = _snap(np.sqrt(area * aspect), g)
        d = _snap(area / w, g)
        rects = [(0.0, 0.0, w, d)]
    else:
        fw, fd = float(rng.uniform(0.3, 0.5)), float(rng.uniform(0.3, 0.5))
        full = area / (1.0 - fw * fd)
        w, d = _snap(np.sqrt(full * aspect), g), 0.0
        d = _snap(full / w, g)
        cut_x, cut_z = _snap(w * (1 - fw), g), _snap(d * (1 - fd), g)
        rects = [(0.0, 0.0, w, cut_z), (0.0, cut_z, cut_x, d)]
        if rng.random() < 0.5:  # mirror in x
            rects = [(w - r[2], r[1], w - r[0], r[3]) for r in rects]
        if rng.random() < 0.5:  # mirror in z
            rects = [(r[0], d - r[3], r[2], d - r[1]) for r in rects]
    if any(min(r[2] - r[0], r[3] - r[1]) < m for r in rects):
        return None
    cx, cz = _snap(w / 2, g), _snap(d / 2, g)
    return [
        (_snap(r[0] - cx, g), _snap(r[1] - cz, g), _snap(r[2] - cx, g), _snap(r[3] - cz, g))
        for r in rects
    ]


def _partition(
    rng: np.random.Generator, parts: list[Rect], n_rooms: int, cfg: HouseConfig
) -> list[Rect]:
    """Binary space partition of the footprint rectangles into up to ``n_rooms`` cells."""
    cells = list(parts)
    m, g = cfg.min_room_side_m, cfg.grid_m
    while len(cells) < n_rooms:
        sizes = np.array([(c[2] - c[0], c[3] - c[1]) for c in cells])
        splittable = sizes.max(axis=1) >= 2 * m
        if not splittable.any():
            break
        weight = np.where(splittable, (sizes[:, 0] * sizes[:, 1]) ** 1.5, 0.0)
        i = int(rng.choice(len(cells), p=weight / weight.sum()))
        x0, z0, x1, z1 = cells[i]
        along_x = (x1 - x0) >= (z1 - z0)
        if min(x1 - x0, z1 - z0) >= 2 * m and rng.random() < 0.25:
            along_x = not along_x
        lo, hi = (x0, x1) if along_x else (z0, z1)
        cut = _snap(lo + (hi - lo) * float(rng.uniform(0.3, 0.7)), g)
        cut = min(max(cut, _snap(lo + m, g)), _snap(hi - m, g))
        if cut - lo < m - 1e-9 or hi - cut < m - 1e-9:
            cut = _snap((lo + hi) / 2, g)
        a, b = (
            ((x0, z0, cut, z1), (cut, z0, x1, z1))
            if along_x
            else ((x0, z0, x1, cut), (x0, cut, x1, z1))
        )
        cells[i : i + 1] = [a, b]
    return cells


Edge = tuple[int, int, str, float, float, float]  # a, b, door axis, wall coordinate, overlap lo, hi


def _adjacency(cells: list[Rect], cfg: HouseConfig) -> list[Edge]:
    """Pairs of cells sharing a wall stretch long enough for the widest door with margins."""
    need = cfg.door_width_m[1] + cfg.wall_thickness_m + 0.4
    edges: list[Edge] = []
    for a in range(len(cells)):
        for b in range(a + 1, len(cells)):
            ca, cb = cells[a], cells[b]
            for axis, k in (("z", 0), ("x", 1)):
                # axis "z": shared line x = const (opening spans z); "x": z = const.
                lo_i, hi_i = (1, 3) if k == 0 else (0, 2)
                line = next(
                    (v for v, w in ((ca[k + 2], cb[k]), (cb[k + 2], ca[k])) if abs(v - w) < 1e-6),
                    None,
                )
                if line is None:
                    continue
                o0, o1 = max(ca[lo_i], cb[lo_i]), min(ca[hi_i], cb[hi_i])
                if o1 - o0 >= need:
                    edges.append((a, b, axis, line, o0, o1))
    return edges


def _connected(n: int, pairs: list[tuple[int, int]]) -> bool:
    """Whether the ``n`` cells form one component through the undirected edges ``pairs``."""
    if n <= 1 or not pairs:
        return n <= 1
    a, b = np.array(pairs, dtype=np.int64).T
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    count, _ = connected_components(graph, directed=False)
    return int(count) == 1


_SIZE_RANK = {
    "living_room": 1.0,
    "dining_room": 0.72,
    "bedroom": 0.62,
    "kitchen": 0.58,
    "office": 0.45,
    "bathroom": 0.2,
    "storage": 0.1,
}
_EXTRAS = (
    ("bedroom", 3.0, 3),
    ("bathroom", 1.2, 2),
    ("dining_room", 1.5, 1),
    ("office", 1.2, 1),
    ("hallway", 1.0, 1),
    ("storage", 0.8, 1),
)


def _type_list(rng: np.random.Generator, n: int) -> list[str]:
    """Room types of a house of ``n`` rooms: the four essentials, then weighted extras."""
    types = ["living_room", "kitchen", "bedroom", "bathroom"]
    counts = {name: 0 for name, _, _ in _EXTRAS}
    while len(types) < n:
        avail = [(name, w) for name, w, cap in _EXTRAS if counts[name] < cap]
        if not avail:
            avail = [("bedroom", 1.0)]
        p = np.array([w for _, w in avail])
        name = avail[int(rng.choice(len(avail), p=p / p.sum()))][0]
        counts[name] = counts.get(name, 0) + 1
        types.append(name)
    return types


def _room_types(rng: np.random.Generator, cells: list[Rect], edges: list[Edge]) -> list[str]:
    """Match types to cells: a hallway takes the best-connected cell, the rest go by size."""
    types = _type_list(rng, len(cells))
    out = [""] * len(cells)
    area = np.array([(c[2] - c[0]) * (c[3] - c[1]) for c in cells])
    free = list(range(len(cells)))
    if "hallway" in types:
        degree = np.zeros(len(cells))
        for a, b, *_ in edges:
            degree[a] += 1
            degree[b] += 1
        biggest = int(np.argmax(area))
        hall = max((i for i in free if i != biggest), key=lambda i: (degree[i], -area[i]))
        out[hall] = "hallway"
        free.remove(hall)
        types.remove("hallway")
    ranked = sorted(types, key=lambda t: -(_SIZE_RANK[t] + rng.uniform(-0.08, 0.08)))
    by_area = sorted(free, key=lambda i: -area[i])
    for i, t in zip(by_area, ranked, strict=True):
        out[i] = t
    return out


DAY_TYPES = ("living_room", "kitchen", "dining_room", "office", "storage")
"""Room types of a zoned house's day wing; the night wing holds bedrooms, bathrooms, hallway."""
_DAY_EXTRAS = ("dining_room", "office", "storage", "living_room", "office", "storage")


def _zoned_room_types(rng: np.random.Generator, cells: list[Rect], edges: list[Edge]) -> list[str]:
    """Room types for a zoned house: a day wing grown from one end, a night wing at the other.

    The day wing starts at the cell farthest along a random direction of the footprint's long
    axis and grows through wall-sharing neighbours (nearest that end first) to 35-50% of the
    floor area or half the rooms, so it is contiguous. Its largest cell is the living room, the
    kitchen the largest cell next to it, then come dining room, office, storage, a second
    living room, then offices and storage rooms in turn. In the night wing the cell with the
    most neighbours among those touching the day wing becomes the hallway (wings of four or
    more cells), the smallest cells bathrooms (one per three rooms), the rest bedrooms.
    """
    n = len(cells)
    area = np.array([(c[2] - c[0]) * (c[3] - c[1]) for c in cells])
    centre = np.array([((c[0] + c[2]) / 2, (c[1] + c[3]) / 2) for c in cells])
    span = centre.max(axis=0) - centre.min(axis=0)
    axis = 0 if span[0] >= span[1] else 1
    along = centre[:, axis] * (1.0 if rng.random() < 0.5 else -1.0)
    neighbours: list[set[int]] = [set() for _ in range(n)]
    for a, b, *_ in edges:
        neighbours[a].add(b)
        neighbours[b].add(a)
    share = float(rng.uniform(0.35, 0.5))
    day = {int(np.argmin(along))}
    while (len(day) < 2 or area[list(day)].sum() < share * area.sum()) and len(day) < n // 2:
        border = {j for i in day for j in neighbours[i]} - day
        day.add(min(border, key=lambda j: along[j]))
    out = [""] * n
    day_cells = sorted(day, key=lambda i: -area[i])
    living = day_cells[0]
    out[living] = "living_room"
    rest = day_cells[1:]
    next_to_living = [i for i in rest if i in neighbours[living]]
    kitchen = next_to_living[0] if next_to_living else rest[0]
    out[kitchen] = "kitchen"
    rest.remove(kitchen)
    for k, i in enumerate(rest):
        out[i] = _DAY_EXTRAS[k if k < len(_DAY_EXTRAS) else 4 + k % 2]
    night = [i for i in range(n) if i not in day]
    if len(night) >= 4:
        gate = [i for i in night if neighbours[i] & day]
        hall = max(gate, key=lambda i: (len(neighbours[i] - day), -area[i]))
        out[hall] = "hallway"
        night.remove(hall)
    by_size = sorted(night, key=lambda i: area[i])
    baths = max(1, round(len(night) / 3))
    for k, i in enumerate(by_size):
        out[i] = "bathroom" if k < baths else "bedroom"
    return out


def _crosses_wings(types: list[str], a: int, b: int) -> bool:
    """True when a wall joins a zoned house's day wing to its night wing."""
    return (types[a] in DAY_TYPES) != (types[b] in DAY_TYPES)


_LEAF_TYPES = ("bathroom", "storage")


def _doors(
    rng: np.random.Generator,
    cells: list[Rect],
    types: list[str],
    edges: list[Edge],
    cfg: HouseConfig,
) -> tuple[Door, ...]:
    """Spanning tree (random Kruskal, bathrooms/storage as leaves where possible) + extras."""
    weight = []
    for a, b, *_ in edges:
        w = float(rng.random())
        w += sum(1.5 for i in (a, b) if types[i] in _LEAF_TYPES)
        w -= sum(0.5 for i in (a, b) if types[i] in ("hallway", "living_room"))
        if cfg.zoned and _crosses_wings(types, a, b):
            w += 1.0 if "hallway" in (types[a], types[b]) else 3.0
        weight.append(w)
    order = sorted(range(len(edges)), key=lambda j: weight[j])
    tree = _spanning_tree_positions(len(cells), [edges[e][:2] for e in order])
    chosen: list[Edge] = []
    for position, e in enumerate(order):
        a, b = edges[e][0], edges[e][1]
        if position in tree or (
            not any(types[i] in _LEAF_TYPES for i in (a, b))
            and not (cfg.zoned and _crosses_wings(types, a, b))
            and rng.random() < cfg.extra_door_prob
        ):
            chosen.append(edges[e])
    return tuple(_door_on(rng, e, cfg) for e in sorted(chosen))


def _spanning_tree_positions(n: int, ordered_pairs: list[tuple[int, int]]) -> set[int]:
    """Positions in ``ordered_pairs`` (cheapest first) of the minimum spanning tree's edges.

    The weights handed to scipy are the ranks 1..E, all distinct, so the tree is unique and is
    the one Kruskal's algorithm takes walking the list in order (ties of the caller's weights
    included: ``sorted`` keeps them in list order).
    """
    first: dict[tuple[int, int], int] = {}  # a repeated pair never joins two components
    for position, (a, b) in enumerate(ordered_pairs):
        first.setdefault((min(a, b), max(a, b)), position)
    if not first:
        return set()
    ends = np.array(list(first), dtype=np.int64).reshape(-1, 2)
    ranks = np.array(list(first.values()), dtype=np.float64) + 1.0
    tree = minimum_spanning_tree(coo_matrix((ranks, (ends[:, 0], ends[:, 1])), shape=(n, n)))
    return {int(r) - 1 for r in tree.tocoo().data}


def _door_on(rng: np.random.Generator, edge: Edge, cfg: HouseConfig) -> Door:
    a, b, axis, line, o0, o1 = edge
    width = _round(float(rng.uniform(*cfg.door_width_m)))
    margin = cfg.wall_thickness_m / 2 + 0.15 + width / 2
    lo, hi = o0 + margin, o1 - margin
    if rng.random() < 0.5:  # near one end of the wall, as most doors are
        c = lo if rng.random() < 0.5 else hi
        c += float(rng.uniform(-0.1, 0.1)) if lo < hi else 0.0
        c = min(max(c, lo), hi)
    else:
        c = float(rng.uniform(lo, hi))
    c = _round(c)
    center = (_round(line), c) if axis == "z" else (c, _round(line))
    return Door(room_a=a, room_b=b, center_xz=center, width_m=width, axis=axis)


def _inner(cell: Rect, cfg: HouseConfig) -> tuple[float, float, float, float]:
    h = cfg.wall_thickness_m / 2
    return (_round(cell[0] + h), _round(cell[1] + h), _round(cell[2] - h), _round(cell[3] - h))


# --------------------------------------------------------------------------------------------
# Structure geometry
# --------------------------------------------------------------------------------------------


SEAM_OVERLAP_M = 0.002
"""Structure quads overlap their neighbours by this much (hidden inside walls) so that
rasterised seams and T-junctions leave no pixel-wide cracks."""


def _grown(rect: Rect, by: float) -> Rect:
    return (rect[0] - by, rect[1] - by, rect[2] + by, rect[3] + by)


class _Quads:
    """Collects vertical/horizontal quads with their appearance, then meshes them at once."""

    def __init__(self) -> None:
        self.corners: list[NDArray[np.float64]] = []
        self.normals: list[tuple[float, float, float]] = []
        self.looks: list[Appearance] = []

    def add(
        self,
        corners: list[tuple[float, float, float]],
        normal: tuple[float, float, float],
        look: Appearance,
    ) -> None:
        self.corners.append(np.asarray(corners, np.float64))
        self.normals.append(normal)
        self.looks.append(look)

    def horizontal(self, rect: Rect, y: float, up: bool, look: Appearance) -> None:
        """A floor (``up``) or ceiling quad over ``rect`` at height ``y``."""
        x0, z0, x1, z1 = rect
        self.add(
            [(x0, y, z0), (x1, y, z0), (x1, y, z1), (x0, y, z1)],
            (0.0, 1.0 if up else -1.0, 0.0),
            look,
        )

    def vertical(
        self,
        axis: str,
        coord: float,
        span: tuple[float, float],
        ys: tuple[float, float],
        sign: float,
        look: Appearance,
    ) -> None:
        """A wall quad in the plane ``x = coord`` (axis "x") or ``z = coord`` (axis "z").

        ``span`` is the range along the other ground axis, ``ys`` the height range and ``sign``
        the direction of the normal along ``axis``.
        """
        (a, b), (y0, y1) = span, ys
        if b - a <= 1e-6 or y1 - y0 <= 1e-6:
            return
        if axis == "x":
            pts = [(coord, y0, a), (coord, y0, b), (coord, y1, b), (coord, y1, a)]
            normal = (sign, 0.0, 0.0)
        else:
            pts = [(a, y0, coord), (b, y0, coord), (b, y1, coord), (a, y1, coord)]
            normal = (0.0, 0.0, sign)
        self.add(pts, normal, look)

    def mesh(self) -> SceneMesh:
        n = len(self.looks)
        c1 = np.array([lk.color for lk in self.looks], np.float32)
        c2 = np.array([lk.color2 or lk.color for lk in self.looks], np.float32)
        pat = np.array([[float(lk.pattern), lk.pattern_scale_m] for lk in self.looks], np.float32)
        return quads_mesh(
            np.stack(self.corners),
            np.array(self.normals),
            c1,
            c2,
            pat,
            np.full(n, STRUCTURE_INSTANCE_ID),
        )


def structure_mesh(
    layout: Layout,
    rng: np.random.Generator,
    cfg: HouseConfig,
    wall_h: float,
    door_h: float,
    floor_holes: tuple[Rect, ...] = (),
    ceiling_holes: tuple[Rect, ...] = (),
) -> SceneMesh:
    """Floors, ceilings, inner wall faces with openings, door reveals and outer walls.

    ``floor_holes`` / ``ceiling_holes``: stairwells left open in the floor / the ceiling.
    """
    q = _Quads()
    ceiling = sample_look(rng, "ceiling")
    frame = sample_look(rng, "frame") if rng.random() < 0.6 else sample_look(rng, "wood")
    floors = []
    for room in layout.rooms:
        floors.append(floor_look(rng, room.room_type))
        rect = (room.min_xz[0], room.min_xz[1], room.max_xz[0], room.max_xz[1])
        rect = _grown(rect, SEAM_OVERLAP_M)
        for piece in _less(rect, floor_holes):
            q.horizontal(piece, 0.0, True, floors[-1])
        for piece in _less(rect, ceiling_holes):
            q.horizontal(piece, wall_h, False, ceiling)
        _room_walls(q, room, layout.doors, wall_look(rng, room.room_type), wall_h, door_h)
    for door in layout.doors:
        _door_reveal(q, door, cfg.wall_thickness_m, door_h, floors[door.room_a], frame)
    outer = sample_look(rng, "wall_plaster")
    for axis, coord, span, sign in _outer_walls(list(layout.cells), cfg.wall_thickness_m):
        q.vertical(axis, coord, span, (0.0, wall_h), sign, outer)
    return q.mesh()


def _less(rect: Rect, holes: tuple[Rect, ...]) -> list[Rect]:
    """``rect`` less every hole (``[rect]`` when there is none)."""
    pieces = [rect]
    for hole in holes:
        pieces = [p for piece in pieces for p in rect_minus(piece, hole)]
    return pieces


def _room_walls(
    q: _Quads, room: Room, doors: tuple[Door, ...], look: Appearance, wall_h: float, door_h: float
) -> None:
    """The four inner faces of a room, solid except for doorway openings."""
    x0, z0 = room.min_xz
    x1, z1 = room.max_xz
    # side: (plane axis, plane coordinate, span along the wall, inward normal sign)
    sides = {
        0: ("z", z0, (x0, x1), 1.0),
        1: ("x", x1, (z0, z1), -1.0),
        2: ("z", z1, (x0, x1), -1.0),
        3: ("x", x0, (z0, z1), 1.0),
    }
    openings: dict[int, list[tuple[float, float]]] = {s: [] for s in sides}
    for d in doors:
        if room.room_id in (d.room_a, d.room_b):
            c = d.center_xz[0] if d.axis == "x" else d.center_xz[1]
            openings[door_side(room, d)].append((c - d.width_m / 2, c + d.width_m / 2))
    e = SEAM_OVERLAP_M
    for s, (axis, coord, (a, b), sign) in sides.items():
        cursor = a - e
        for lo, hi in sorted(openings[s]):
            q.vertical(axis, coord, (cursor, lo + e), (0.0, wall_h), sign, look)
            q.vertical(axis, coord, (lo - e, hi + e), (door_h - e, wall_h), sign, look)
            cursor = hi - e
        q.vertical(axis, coord, (cursor, b + e), (0.0, wall_h), sign, look)


def _door_reveal(
    q: _Quads, door: Door, t: float, door_h: float, floor: Appearance, frame: Appearance
) -> None:
    """Jambs, lintel underside and threshold inside the wall's thickness at a doorway."""
    cx, cz = door.center_xz
    half = door.width_m / 2
    if door.axis == "x":  # wall along x at z = cz; opening spans x
        across = (cz - t / 2, cz + t / 2)
        q.vertical("x", cx - half, across, (0.0, door_h + SEAM_OVERLAP_M), 1.0, frame)
        q.vertical("x", cx + half, across, (0.0, door_h + SEAM_OVERLAP_M), -1.0, frame)
        rect = (cx - half, across[0], cx + half, across[1])
    else:  # wall along z at x = cx; opening spans z
        across = (cx - t / 2, cx + t / 2)
        q.vertical("z", cz - half, across, (0.0, door_h + SEAM_OVERLAP_M), 1.0, frame)
        q.vertical("z", cz + half, across, (0.0, door_h + SEAM_OVERLAP_M), -1.0, frame)
        rect = (across[0], cz - half, across[1], cz + half)
    rect = _grown(rect, SEAM_OVERLAP_M)
    q.horizontal(rect, 0.0, True, floor)
    q.horizontal(rect, door_h, False, frame)


def _subtract(
    span: tuple[float, float], cuts: list[tuple[float, float]]
) -> list[tuple[float, float]]:
    out, cursor = [], span[0]
    for lo, hi in sorted(cuts):
        if lo > cursor + 1e-6:
            out.append((cursor, min(lo, span[1])))
        cursor = max(cursor, hi)
    if span[1] > cursor + 1e-6:
        out.append((cursor, span[1]))
    return out


def _outer_walls(
    cells: list[Rect], t: float
) -> list[tuple[str, float, tuple[float, float], float]]:
    """Outward faces of the footprint outline, half a wall outside the cell boundaries."""
    out = []
    # (side index of the cell: coordinate index, span indices, outward sign, plane axis)
    specs = (
        (0, (1, 3), -1.0, "x"),
        (2, (1, 3), 1.0, "x"),
        (1, (0, 2), -1.0, "z"),
        (3, (0, 2), 1.0, "z"),
    )
    for i, c in enumerate(cells):
        for k, (s0, s1), sign, axis in specs:
            opposite = k + 2 if k < 2 else k - 2
            cuts = [
                (max(c[s0], o[s0]), min(c[s1], o[s1]))
                for j, o in enumerate(cells)
                if j != i and abs(o[opposite] - c[k]) < 1e-6
            ]
            for lo, hi in _subtract((c[s0], c[s1]), [cut for cut in cuts if cut[1] > cut[0]]):
                out.append((axis, c[k] + sign * t / 2, (lo - t / 2, hi + t / 2), sign))
    return out


# --------------------------------------------------------------------------------------------
# Wall decor: windows on outer walls, pictures inside (structure, instance id 0)
# --------------------------------------------------------------------------------------------


def _side_is_exterior(cells: tuple[Rect, ...], i: int, side: int) -> bool:
    """True when no other cell shares any stretch of cell ``i``'s ``side`` (0-3, as rooms)."""
    c = cells[i]
    k, opp, s0, s1 = ((1, 3, 0, 2), (2, 0, 1, 3), (3, 1, 0, 2), (0, 2, 1, 3))[side]
    for j, o in enumerate(cells):
        if j != i and abs(o[opp] - c[k]) < 1e-6 and min(c[s1], o[s1]) - max(c[s0], o[s0]) > 1e-6:
            return False
    return True


def _wall_box(
    room: Room, side: int, lat: tuple[float, float], ys: tuple[float, float], depth: float
) -> tuple[Vec3, Vec3]:
    """A box of ``depth`` standing off the inner face of ``side``, lateral range ``lat``."""
    x0, z0 = room.min_xz
    x1, z1 = room.max_xz
    (a, b), (y0, y1) = lat, ys
    if side == 0:
        return (a, y0, z0), (b, y1, z0 + depth)
    if side == 2:
        return (a, y0, z1 - depth), (b, y1, z1)
    if side == 1:
        return (x1 - depth, y0, a), (x1, y1, b)
    return (x0, y0, a), (x0 + depth, y1, b)


class _Decor:
    """Collects decor boxes, refusing any that touch furniture or a doorway."""

    def __init__(self, placed: list[PlacedObject]) -> None:
        self.obstacles = [(p.model.lo.min(axis=0), p.model.hi.max(axis=0)) for p in placed]
        self.lo: list[Vec3] = []
        self.hi: list[Vec3] = []
        self.looks: list[Appearance] = []

    def free(self, lo: Vec3, hi: Vec3, margin: float = 0.03) -> bool:
        a, b = np.asarray(lo) - margin, np.asarray(hi) + margin
        return not any(np.all(a < ohi) and np.all(olo < b) for olo, ohi in self.obstacles)

    def add(self, lo: Vec3, hi: Vec3, look: Appearance) -> None:
        self.lo.append(lo)
        self.hi.append(hi)
        self.looks.append(look)

    def mesh(self) -> SceneMesh:
        if not self.lo:
            return SceneMesh.empty()
        lk = self.looks
        return boxes_mesh(
            np.asarray(self.lo),
            np.asarray(self.hi),
            np.array([x.color for x in lk]),
            np.array([x.color2 or x.color for x in lk]),
            np.array([[float(x.pattern), x.pattern_scale_m] for x in lk]),
            np.zeros(len(lk), np.int32),
        )


def _framed(
    decor: _Decor,
    room: Room,
    side: int,
    lat: tuple[float, float],
    ys: tuple[float, float],
    frame: Appearance,
    inner: Appearance,
) -> bool:
    """A frame box with an inset panel 5 mm proud of it, if the spot is free."""
    lo, hi = _wall_box(room, side, lat, ys, 0.035)
    if not decor.free(lo, hi):
        return False
    decor.add(lo, hi, frame)
    m = 0.05
    lo2, hi2 = _wall_box(room, side, (lat[0] + m, lat[1] - m), (ys[0] + m, ys[1] - m), 0.04)
    decor.add(lo2, hi2, inner)
    return True


def wall_decor(
    layout: Layout, placed: list[PlacedObject], rng: np.random.Generator, wall_h: float
) -> SceneMesh:
    """Windows (pale glass in a frame) on outer walls and framed pictures on inner walls.

    Decor is structure (instance id 0), at least 0.8 m above the floor and within 4 cm of a
    wall, never in front of furniture or doorways.
    """
    decor = _Decor(placed)
    window_frame = sample_look(rng, "frame")
    for room in layout.rooms:
        doors = [d for d in layout.doors if room.room_id in (d.room_a, d.room_b)]
        for side in range(4):
            length = (
                (room.max_xz[0] - room.min_xz[0])
                if side % 2 == 0
                else (room.max_xz[1] - room.min_xz[1])
            )
            start = room.min_xz[0] if side % 2 == 0 else room.min_xz[1]
            blocked = [
                (
                    (d.center_xz[0] if d.axis == "x" else d.center_xz[1]) - d.width_m / 2 - 0.2,
                    (d.center_xz[0] if d.axis == "x" else d.center_xz[1]) + d.width_m / 2 + 0.2,
                )
                for d in doors
                if door_side(room, d) == side
            ]
            window = _side_is_exterior(layout.cells, room.room_id, side) and rng.random() < 0.65
            if not window and (room.room_type in ("bathroom", "storage") or rng.random() > 0.35):
                continue
            w = float(rng.uniform(0.8, 1.6)) if window else float(rng.uniform(0.4, 1.1))
            if length < w + 0.6:
                continue
            ys = (
                (float(rng.uniform(0.85, 1.0)), min(wall_h - 0.25, float(rng.uniform(2.0, 2.2))))
                if window
                else (float(rng.uniform(1.25, 1.5)), 0.0)
            )
            if not window:
                ys = (ys[0], ys[0] + float(rng.uniform(0.3, 0.7)))
            for _ in range(4):
                a = start + float(rng.uniform(0.3, length - w - 0.3))
                if any(a < hi and lo < a + w for lo, hi in blocked):
                    continue
                inner = _glass(rng) if window else sample_look(rng, "fabric")
                frame = window_frame if window else sample_look(rng, "wood")
                if _framed(decor, room, side, (a, a + w), ys, frame, inner):
                    break
    return decor.mesh()


def _glass(rng: np.random.Generator) -> Appearance:
    """Bright, slightly blue window glass (daylight seen through it)."""
    v = float(rng.uniform(0.85, 1.0))
    return Appearance((v * 0.86, v * 0.93, v), (v * 0.8, v * 0.88, v * 0.97))


# --------------------------------------------------------------------------------------------
# Houses with several storeys
# --------------------------------------------------------------------------------------------

GROUND_BEDROOMS: tuple[str, ...] = ("office", "living_room", "storage")
"""What the plan's bedrooms become on the ground floor, in turn (an office, a family room, a
storage room, an office, ...): bedrooms are upstairs only, as in most two-storey homes
(*chosen*). The ground floor keeps the plan's first bathroom (a guest bathroom); its other
bathrooms become storage (laundry) rooms."""

UPPER_RETYPE: dict[str, str] = {
    "living_room": "bedroom",
    "kitchen": "bedroom",
    "dining_room": "office",
}
"""Upper-floor room types of the plan's public rooms: bedrooms above the living zone, as in
most two-storey homes (*chosen*); the private rooms (bedrooms, bathrooms) stay."""


def _storey_types(types: list[str], floor: int) -> list[str]:
    """The room types of storey ``floor`` (stair halls become hallways)."""
    out = []
    bathrooms = bedrooms = 0
    for t in types:
        if t == STAIR_ROOM_TYPE:
            out.append("hallway")
        elif floor > 0:
            out.append(UPPER_RETYPE.get(t, t))
        elif t == "bathroom":
            out.append("bathroom" if bathrooms == 0 else "storage")
            bathrooms += 1
        elif t == "bedroom":
            out.append(GROUND_BEDROOMS[bedrooms % len(GROUND_BEDROOMS)])
            bedrooms += 1
        else:
            out.append(t)
    return out


def _stair_frame(room: Room, door: Door) -> tuple[StairFrame, float, float]:
    """The stairs' local frame in ``room`` (against the wall facing its door), and the room's
    extent along ``u`` and ``v``."""
    x0, z0 = room.min_xz
    x1, z1 = room.max_xz
    wall = (door_side(room, door) + 2) % 4
    if wall == 0:
        return StairFrame((x0, z0), "+x", "+z"), x1 - x0, z1 - z0
    if wall == 2:
        return StairFrame((x0, z1), "+x", "-z"), x1 - x0, z1 - z0
    if wall == 1:
        return StairFrame((x1, z0), "+z", "-x"), z1 - z0, x1 - x0
    return StairFrame((x0, z0), "+z", "+x"), z1 - z0, x1 - x0


def _lay_stairs(
    rng: np.random.Generator,
    layout: Layout,
    count: int,
    rise: float,
    cfg: HouseConfig,
) -> tuple[list[Staircase], list[int]]:
    """``count`` staircases in the plan's stair halls (staircase ``k`` in hall ``k mod 2``),
    each straight where its hall is long enough and L-shaped otherwise; also each one's hall.
    """
    halls = [r.room_id for r in layout.rooms if r.room_type == STAIR_ROOM_TYPE]
    stairs, rooms = [], []
    for k in range(count):
        room = layout.rooms[halls[k % len(halls)]]
        door = next(d for d in layout.doors if room.room_id in (d.room_a, d.room_b))
        frame, length_u, _ = _stair_frame(room, door)
        need_u, _ = cfg.stairs.footprint_uv("straight", rise)
        shape = "straight" if need_u <= length_u else "L"
        if shape == "straight":
            u0 = cfg.stairs.margin_m + float(rng.uniform(0.0, length_u - need_u))
        else:
            need_u, _ = cfg.stairs.footprint_uv("L", rise)
            u0 = length_u - (need_u - cfg.stairs.margin_m)
        stairs.append(make_staircase(shape, k, k * rise, rise, frame, round(u0, 4), cfg.stairs))
        rooms.append(room.room_id)
    return stairs, rooms


def _storey_layout(layout: Layout, floor: int, offset: int, cfg: HouseConfig) -> Layout:
    """The plan as storey ``floor``: retyped rooms, ids from ``offset``, plain doors above."""
    types = _storey_types([r.room_type for r in layout.rooms], floor)
    rooms = tuple(
        Room(r.room_id + offset, t, r.min_xz, r.max_xz, floor)
        for r, t in zip(layout.rooms, types, strict=True)
    )
    widest = cfg.door_width_m[1]
    doors = tuple(
        Door(
            d.room_a + offset,
            d.room_b + offset,
            d.center_xz,
            d.width_m if floor == 0 else min(d.width_m, widest),
            d.axis,
            floor,
        )
        for d in layout.doors
    )
    return Layout(layout.cells, rooms, doors)


def _local(layout: Layout, offset: int) -> Layout:
    """A storey layout with room ids from 0 again (what :func:`structure_mesh` indexes by)."""
    rooms = tuple(
        Room(r.room_id - offset, r.room_type, r.min_xz, r.max_xz, r.floor) for r in layout.rooms
    )
    doors = tuple(
        Door(d.room_a - offset, d.room_b - offset, d.center_xz, d.width_m, d.axis, d.floor)
        for d in layout.doors
    )
    return Layout(layout.cells, rooms, doors)


def generate_storeys(seed: int, config: HouseConfig, scene_id: str | None = None) -> Scene:
    """A furnished home of :attr:`HouseConfig.floors` storeys (see :attr:`HouseConfig.floors`).

    One home plan (:func:`fsenav.sim.homes.plan_home`, with a stair hall per staircase, two at
    most) gives every storey its footprint, walls and doorways; :data:`GROUND_BEDROOMS` and
    :data:`UPPER_RETYPE` type the rooms of each storey. Storey ``k``'s floor lies at
    ``k * (wall height + slab)``; a staircase (straight or L-shaped, :mod:`fsenav.sim.stairs`)
    climbs from storey ``k`` to ``k + 1`` in stair hall ``k mod 2`` against the wall facing the
    hall's door (each hall is drawn long enough for a straight stair or for an L-shaped one,
    with probability :attr:`~fsenav.sim.stairs.StairsConfig.straight_prob`), its stairwell
    open in the floor above and guarded there. Deterministic in
    ``seed``; a different random stream from the one-storey houses.
    """
    assert config.homes is not None  # checked by HouseConfig
    rng = np.random.default_rng([seed, config.floors])
    wall_h = _round(float(rng.uniform(*config.wall_height_m)))
    door_h = _round(float(rng.uniform(*config.door_height_m)))
    st = config.stairs
    rise = _round(wall_h + st.slab_m)
    shapes = [
        "straight" if rng.random() < st.straight_prob else "L" for _ in range(config.floors - 1)
    ]
    halls = shapes[:2]
    widths = tuple(
        (st.footprint_uv(s, rise)[0] + 0.1, st.footprint_uv(s, rise)[0] + 0.6) for s in halls
    )
    plan = _home_layout(rng, config, config.homes, widths)
    stairs, stair_rooms = _lay_stairs(rng, plan, config.floors - 1, rise, config)
    meshes: list[SceneMesh] = []
    rooms: list[Room] = []
    doors: list[Door] = []
    objects: list[ObjectInstance] = []
    next_id = 1
    clutter_boxes: list[tuple[Vec3, Vec3]] = []
    n_rooms = len(plan.rooms)
    for k in range(config.floors):
        offset = k * n_rooms
        storey = _storey_layout(plan, k, offset, config)
        below = tuple(s.bounds for s in stairs if s.lower_floor == k - 1)
        above = tuple(s.bounds for s in stairs if s.lower_floor == k)
        local = _local(storey, offset)
        structure = structure_mesh(local, rng, config, wall_h, door_h, below, above)
        keep: dict[int, list[Rect]] = {}
        for s, r in zip(stairs, stair_rooms, strict=True):
            if s.lower_floor in (k, k - 1):
                keep.setdefault(r, []).append(_grown(s.bounds, 0.6))
        everything = furnish_house(
            local.rooms, local.doors, rng, config.placement, keep, _clutter_rule(config)
        )
        placed, extra = split_clutter(everything)
        ids = list(range(next_id, next_id + len(placed)))
        next_id += len(placed)
        y = k * rise
        clutter_boxes += [_lifted(p.model.bbox, y) for p in extra]
        for iid, p in zip(ids, placed, strict=True):
            lo, hi = p.model.bbox
            objects.append(
                ObjectInstance(
                    instance_id=iid,
                    category=canonical_category(p.category),
                    room_id=p.room_id + offset,
                    bbox_min=(lo[0], lo[1] + y, lo[2]),
                    bbox_max=(hi[0], hi[1] + y, hi[2]),
                    front_xz=p.model.front_xz,
                )
            )
        decor = wall_decor(local, everything, rng, wall_h)
        storey_mesh = SceneMesh.concatenate([structure, decor, objects_mesh(placed, ids, extra)])
        meshes.append(storey_mesh.translated(y))
        rooms += storey.rooms
        doors += storey.doors
    tread, guard = sample_look(rng, "wood"), sample_look(rng, "frame")
    slab = sample_look(rng, "wall_plaster")
    for s, r in zip(stairs, stair_rooms, strict=True):
        hall = plan.rooms[r]
        inner = (hall.min_xz[0], hall.min_xz[1], hall.max_xz[0], hall.max_xz[1])
        meshes.append(stair_mesh(s, inner, tread, guard, st))
        meshes.append(stairwell_guards(s, inner, guard, st))
        meshes.append(hole_edges(s.bounds, s.lower.base_y_m + wall_h, s.upper.top_y_m, slab))
    return Scene(
        scene_id=scene_id if scene_id is not None else f"house_{seed:06d}",
        mesh=instance_contiguous(SceneMesh.concatenate(meshes)),
        rooms=tuple(rooms),
        doors=tuple(doors),
        objects=tuple(objects),
        lighting=sample_lighting(rng),
        wall_height_m=wall_h,
        seed=seed,
        floor_heights_m=tuple(_round(k * rise) for k in range(config.floors)),
        stairs=tuple(stairs),
        clutter_boxes=tuple(clutter_boxes),
    )
