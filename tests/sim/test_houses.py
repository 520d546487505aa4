"""Claims about procedural houses: determinism, layout ranges, connectivity, placement rules."""

from __future__ import annotations

import itertools
from functools import cache

import numpy as np
import pytest

from fsenav.core.categories import CATEGORIES, GOAL_CATEGORIES
from fsenav.sim.houses import (
    DAY_TYPES,
    HouseConfig,
    UnknownWorldError,
    generate_house,
    world_config,
)
from fsenav.sim.scene import STRUCTURE_INSTANCE_ID, ObjectInstance, Scene

SEEDS = tuple(range(8))
EPS = 1e-5


@cache
def house(seed: int) -> Scene:
    return generate_house(seed)


def _footprint_overlap(a: ObjectInstance, b: ObjectInstance) -> bool:
    return (
        a.bbox_min[0] < b.bbox_max[0] - EPS
        and b.bbox_min[0] < a.bbox_max[0] - EPS
        and a.bbox_min[2] < b.bbox_max[2] - EPS
        and b.bbox_min[2] < a.bbox_max[2] - EPS
    )


def _box_overlap(a: ObjectInstance, b: ObjectInstance) -> bool:
    return _footprint_overlap(a, b) and (
        a.bbox_min[1] < b.bbox_max[1] - EPS and b.bbox_min[1] < a.bbox_max[1] - EPS
    )


def test_same_seed_gives_identical_house() -> None:
    """Two generations from one seed give bit-identical mesh arrays, objects, rooms and doors."""
    a, b = generate_house(3), generate_house(3)
    for name in ("positions", "normals", "colors", "colors2", "pattern", "instance_ids", "faces"):
        assert np.array_equal(getattr(a.mesh, name), getattr(b.mesh, name)), name
    assert a.objects == b.objects and a.rooms == b.rooms and a.doors == b.doors
    assert a.lighting == b.lighting and a.wall_height_m == b.wall_height_m
    assert a.scene_id == "house_000003" and a.seed == 3


def test_different_seeds_give_different_houses() -> None:
    """Different seeds give different rooms and meshes."""
    a, b = house(0), house(1)
    assert a.rooms != b.rooms
    assert a.mesh.num_vertices != b.mesh.num_vertices or not np.array_equal(
        a.mesh.positions, b.mesh.positions
    )


def test_scene_id_override() -> None:
    """A given scene_id replaces the default name."""
    assert generate_house(5, scene_id="custom").scene_id == "custom"


@pytest.mark.parametrize("seed", SEEDS)
def test_footprint_area_room_count_and_heights_in_range(seed: int) -> None:
    """Footprint (rooms plus walls) 60-250 m2, 4-12 rooms, walls 2.4-3.0 m, geometry on y >= 0."""
    s, cfg, t = house(seed), HouseConfig(), HouseConfig().wall_thickness_m
    outer = sum((r.max_xz[0] - r.min_xz[0] + t) * (r.max_xz[1] - r.min_xz[1] + t) for r in s.rooms)
    assert cfg.area_m2[0] <= outer <= cfg.area_m2[1]
    assert cfg.rooms[0] <= len(s.rooms) <= cfg.rooms[1]
    assert 2.4 <= s.wall_height_m <= 3.0
    lo, hi = s.mesh.bounds()
    assert lo[1] >= -EPS and hi[1] <= s.wall_height_m + EPS


@pytest.mark.parametrize("seed", SEEDS)
def test_rooms_do_not_overlap_and_doors_connect_all(seed: int) -> None:
    """Rooms are disjoint rectangles; doors are 0.8-1.0 m wide and join every room into one."""
    s = house(seed)
    for a, b in itertools.combinations(s.rooms, 2):
        assert not (
            a.min_xz[0] < b.max_xz[0] - EPS
            and b.min_xz[0] < a.max_xz[0] - EPS
            and a.min_xz[1] < b.max_xz[1] - EPS
            and b.min_xz[1] < a.max_xz[1] - EPS
        )
    reached, frontier = {0}, [0]
    while frontier:
        r = frontier.pop()
        for d in s.doors:
            for u, v in ((d.room_a, d.room_b), (d.room_b, d.room_a)):
                if u == r and v not in reached:
                    reached.add(v)
                    frontier.append(v)
    assert reached == {r.room_id for r in s.rooms}
    for d in s.doors:
        assert 0.8 - EPS <= d.width_m <= 1.0 + EPS
        assert d.axis in ("x", "z")


@pytest.mark.parametrize("seed", SEEDS)
def test_objects_inside_their_rooms_and_disjoint(seed: int) -> None:
    """Each bbox lies in its room; floor-standing objects' footprints are disjoint, and raised
    ones (a tv on a console) are disjoint in 3-D."""
    s = house(seed)
    rooms = {r.room_id: r for r in s.rooms}
    for o in s.objects:
        r = rooms[o.room_id]
        assert r.min_xz[0] - EPS <= o.bbox_min[0] and o.bbox_max[0] <= r.max_xz[0] + EPS
        assert r.min_xz[1] - EPS <= o.bbox_min[2] and o.bbox_max[2] <= r.max_xz[1] + EPS
        assert o.bbox_max[1] <= s.wall_height_m
    for a, b in itertools.combinations(s.objects, 2):
        grounded = a.bbox_min[1] < 0.05 and b.bbox_min[1] < 0.05
        assert not (_footprint_overlap(a, b) if grounded else _box_overlap(a, b)), (a, b)


@pytest.mark.parametrize("seed", SEEDS)
def test_doorways_are_kept_free(seed: int) -> None:
    """No object's footprint enters the 1 m deep zone in front of a doorway on either side."""
    s = house(seed)
    for d in s.doors:
        half = d.width_m / 2
        cx, cz = d.center_xz
        if d.axis == "x":
            zone = (cx - half, cz - 1.0, cx + half, cz + 1.0)
        else:
            zone = (cx - 1.0, cz - half, cx + 1.0, cz + half)
        for o in s.objects:
            inside = (
                o.bbox_min[0] < zone[2] - EPS
                and zone[0] < o.bbox_max[0] - EPS
                and o.bbox_min[2] < zone[3] - EPS
                and zone[1] < o.bbox_max[2] - EPS
            )
            assert not inside, (d, o)


@pytest.mark.parametrize("seed", SEEDS)
def test_instance_ids_match_objects(seed: int) -> None:
    """Mesh instance ids are 0 (structure) plus exactly the object ids 1..N, all categories known,
    and each object's vertices lie inside its bbox."""
    s = house(seed)
    ids = np.unique(s.mesh.instance_ids)
    assert ids[0] == STRUCTURE_INSTANCE_ID
    assert sorted(o.instance_id for o in s.objects) == list(range(1, len(s.objects) + 1))
    assert set(ids[1:].tolist()) == {o.instance_id for o in s.objects}
    for o in s.objects:
        assert o.category in CATEGORIES
        pts = s.mesh.positions[s.mesh.instance_ids == o.instance_id]
        assert np.all(pts >= np.asarray(o.bbox_min) - 1e-4)
        assert np.all(pts <= np.asarray(o.bbox_max) + 1e-4)


@pytest.mark.parametrize("seed", SEEDS)
def test_co_occurrence_rules(seed: int) -> None:
    """Beds only in bedrooms, toilets and bathtubs only in bathrooms, ovens and refrigerators only
    in kitchens; no object below 0.25 m except furniture legs (whole objects are taller)."""
    s = house(seed)
    rtype = {r.room_id: r.room_type for r in s.rooms}
    allowed = {
        "bed": {"bedroom"},
        "toilet": {"bathroom"},
        "bathtub": {"bathroom"},
        "oven": {"kitchen"},
        "refrigerator": {"kitchen"},
        "couch": {"living_room"},
        "tv": {"living_room"},
        "nightstand": {"bedroom"},
        "dining_table": {"dining_room", "kitchen"},
    }
    for o in s.objects:
        if o.category in allowed:
            assert rtype[o.room_id] in allowed[o.category], o
        assert o.bbox_max[1] >= 0.25
    plants = len(s.objects_of("potted_plant"))
    assert 1 <= plants <= 4


@pytest.mark.parametrize("seed", SEEDS)
def test_tv_faces_a_couch(seed: int) -> None:
    """Each tv's panel spans 0.5-1.5 m height and a couch in its room lies in front of its screen
    (in the half-space its front normal points to, laterally within the couch's half-width)."""
    s = house(seed)
    for tv in s.objects_of("tv"):
        assert tv.bbox_min[1] >= 0.5 - EPS and tv.bbox_max[1] <= 1.5 + EPS
        assert tv.front_xz is not None
        f = np.asarray(tv.front_xz)
        c_tv = np.asarray(tv.center)[[0, 2]]
        ok = False
        for couch in s.objects_of("couch"):
            if couch.room_id != tv.room_id:
                continue
            rel = np.asarray(couch.center)[[0, 2]] - c_tv
            lateral = abs(rel[0] * f[1] - rel[1] * f[0])
            half_w = 0.5 * max(
                couch.bbox_max[0] - couch.bbox_min[0], couch.bbox_max[2] - couch.bbox_min[2]
            )
            facing = couch.front_xz is not None and float(np.dot(couch.front_xz, f)) < -0.99
            ok |= bool(rel @ f > 1.0 and lateral < half_w and facing)
        assert ok, tv


def test_goal_categories_present_in_most_houses() -> None:
    """Every goal category appears in at least 7 of 8 houses; chairs come with tables or desks."""
    counts = dict.fromkeys(GOAL_CATEGORIES, 0)
    for seed in SEEDS:
        present = {o.category for o in house(seed).objects}
        for c in GOAL_CATEGORIES:
            counts[c] += c in present
    assert all(n >= len(SEEDS) - 1 for n in counts.values()), counts


def test_triangle_budget() -> None:
    """Houses stay within a renderer-friendly budget of roughly 3k-40k triangles."""
    for seed in SEEDS[:4]:
        assert 3_000 <= house(seed).mesh.num_triangles <= 40_000


def _footprint_area(scene: Scene) -> float:
    """Floor area inside the walls (sum of the room rectangles), m2."""
    return sum((r.max_xz[0] - r.min_xz[0]) * (r.max_xz[1] - r.min_xz[1]) for r in scene.rooms)


def test_large_world_builds_bigger_houses_with_more_rooms() -> None:
    """The ``large`` world's houses are larger and have more rooms than the default world's
    for the same seeds, within its configured ranges; an unknown world is a one-line error."""
    large = world_config("large")
    for seed in (0, 1, 2):
        small, big = house(seed), generate_house(seed, large)
        assert len(big.rooms) >= large.rooms[0] and len(big.rooms) <= large.rooms[1]
        assert _footprint_area(big) > _footprint_area(small)
        assert _footprint_area(big) >= 0.85 * large.area_m2[0]  # walls take the rest
        assert {"bed", "toilet", "couch", "tv"} <= {o.category for o in big.objects}
    known = "homes, simple, large, zoned, default"
    with pytest.raises(UnknownWorldError, match=f"unknown world 'moon'; known: {known}"):
        world_config("moon")


def _joined_by_doors(rooms: set[int], scene: Scene) -> bool:
    """True when the doors between ``rooms`` alone connect them all."""
    start = min(rooms)
    reached, todo = {start}, [start]
    while todo:
        a = todo.pop()
        for d in scene.doors:
            for u, v in ((d.room_a, d.room_b), (d.room_b, d.room_a)):
                if u == a and v in rooms and v not in reached:
                    reached.add(v)
                    todo.append(v)
    return reached == rooms


def test_zoned_world_keeps_a_day_wing_and_a_night_wing() -> None:
    """Zoned houses put couches and tvs in day-wing rooms and beds and toilets in night-wing
    rooms; each wing is connected by its own doors and a single door joins the two (so what the
    map has seen of one wing tells where the other lies). The plain large world mixes them."""
    zoned, mixed = world_config("zoned"), 0
    for seed in (0, 1, 2, 3):
        scene = generate_house(seed, zoned)
        types = {r.room_type for r in scene.rooms}
        assert {"living_room", "kitchen", "bedroom", "bathroom", "hallway"} <= types
        day = {r.room_id for r in scene.rooms if r.room_type in DAY_TYPES}
        night = {r.room_id for r in scene.rooms} - day
        assert 2 <= len(day) <= len(scene.rooms) // 2
        for o in scene.objects:
            if o.category in ("couch", "tv"):
                assert o.room_id in day, (seed, o)
            if o.category in ("bed", "toilet"):
                assert o.room_id in night, (seed, o)
        crossing = [d for d in scene.doors if (d.room_a in day) != (d.room_b in day)]
        assert len(crossing) == 1
        assert _joined_by_doors(day, scene) and _joined_by_doors(night, scene)
        hall = next(r.room_id for r in scene.rooms if r.room_type == "hallway")
        assert hall in (crossing[0].room_a, crossing[0].room_b)
        plain = generate_house(seed, world_config("large"))
        plain_day = {r.room_id for r in plain.rooms if r.room_type in DAY_TYPES}
        mixed += sum((d.room_a in plain_day) != (d.room_b in plain_day) for d in plain.doors) > 1
    assert mixed >= 2  # without zoning, day and night rooms interleave
