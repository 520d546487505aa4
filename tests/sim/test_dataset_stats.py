"""Split statistics: exact figures on hand-made episodes and on a tiny generated split."""

from __future__ import annotations

from pathlib import Path

import pytest

from fsenav.sim.dataset_stats import (
    EmptySplitError,
    episodes_stats,
    goal_outside_start_room,
    room_at,
    split_stats,
)
from fsenav.sim.episode_generation import generate_split
from fsenav.sim.episodes import (
    EpisodeInfo,
    ObjectGoal,
    ObjectNavEpisode,
    UnknownSplitError,
    write_episode_file,
)
from fsenav.sim.houses import UnknownWorldError
from fsenav.sim.toy_scenes import walled_room


def _goal(object_id: int, room_id: int) -> ObjectGoal:
    return ObjectGoal(
        (0.0, 0.5, 0.0), object_id, f"bed_{object_id}", "bed", (), room_id=str(room_id)
    )


def _episode(
    k: int, start_x: float, geo: float, euclid: float, goal_rooms: list[int]
) -> ObjectNavEpisode:
    return ObjectNavEpisode(
        episode_id=f"toy_{k}",
        scene_id="toy.glb",
        start_position=(start_x, 0.0, 2.0),
        start_rotation=(0.0, 0.0, 0.0, 1.0),
        info=EpisodeInfo(geo, euclid, 1),
        object_category="bed",
        goals=tuple(_goal(i + 1, r) for i, r in enumerate(goal_rooms)),
    )


def test_start_rooms_and_goals_outside_them_in_a_walled_room() -> None:
    """In the 6 x 4 m room split at x = 3.0-3.1 m: x = 1 is room 0, x = 5 room 1, and a start
    inside the wall's thickness (x = 3.04) belongs to the nearer room 0; a goal in room 1
    only is outside a room-0 start, a goal in both rooms is not."""
    rooms = walled_room().rooms
    assert [room_at(rooms, x, 2.0) for x in (1.0, 5.0, 3.04, 3.08)] == [0, 1, 0, 1]
    assert goal_outside_start_room(_episode(0, 1.0, 4.0, 3.0, [1]), rooms)
    assert not goal_outside_start_room(_episode(1, 1.0, 4.0, 3.0, [1, 0]), rooms)
    assert not goal_outside_start_room(_episode(2, 5.0, 4.0, 3.0, [1]), rooms)


def test_episode_figures_by_hand() -> None:
    """Geodesic 2, 4, 9 m over Euclidean 1, 3.2, 6 m: mean 5 m, median 4 m, ratios 2, 1.25,
    1.5 (mean 1.5833); goal instances 1, 2, 3; histogram one each in 2-4, 4-6, 8-10 m;
    two episodes of three with the goal outside the start room."""
    eps = [
        _episode(0, 1.0, 2.0, 1.0, [1]),
        _episode(1, 1.0, 4.0, 3.2, [0, 1]),
        _episode(2, 1.0, 9.0, 6.0, [1, 1, 1]),
    ]
    stats = episodes_stats(eps, [True, False, True])
    assert stats["episodes"] == 3 and stats["episodes_per_category"] == {"bed": 3}
    geo = stats["geodesic_distance_m"]
    assert (geo["mean"], geo["p50"], geo["min"], geo["max"]) == (5.0, 4.0, 2.0, 9.0)
    assert stats["geodesic_over_euclidean"]["mean"] == 1.5833
    assert stats["goal_instances_per_episode"]["mean"] == 2.0
    assert stats["geodesic_histogram"]["counts"] == [0, 1, 1, 0, 1, 0, 0, 0]
    assert stats["goal_outside_start_room_share"] == 0.6667


def test_stats_of_a_tiny_homes_split(tmp_path: Path) -> None:
    """One tune house of the homes world (seed 3,000,000: 12 rooms, 163.63 m2 of rooms) with
    4 episodes: the house figures are that house's (its 11 doorways: an en-suite off a
    bedroom, five rooms off the hallway, the foyer between living room and hallway), every
    figure of the episodes is there."""
    generate_split("tune", 1, 4, 0, tmp_path, world="homes")
    stats = split_stats(tmp_path, "tune")
    assert stats["world"] == "homes" and stats["houses"] == 1 and stats["episodes"] == 4
    assert stats["floor_area_m2"]["mean"] == 163.63
    assert stats["rooms_per_house"]["mean"] == 12.0
    assert stats["room_types_per_house"]["bedroom"] == 3.0
    assert stats["objects_per_house"]["bed"] == 3.0 and stats["objects_per_house"]["toilet"] == 3.0
    assert stats["door_pairs_per_house"] == {
        "bathroom-bedroom": 1.0, "bathroom-hallway": 2.0, "bedroom-hallway": 3.0,
        "dining_room-kitchen": 1.0, "dining_room-living_room": 1.0, "hallway-hallway": 1.0,
        "hallway-living_room": 1.0, "hallway-office": 1.0,
    }  # fmt: skip
    assert 80.0 < stats["navigable_area_m2"]["mean"] < stats["floor_area_m2"]["mean"]
    assert sum(stats["geodesic_histogram"]["counts"]) == 4
    assert stats["geodesic_over_euclidean"]["min"] >= 1.05


def test_empty_split_unknown_split_and_unknown_world(tmp_path: Path) -> None:
    """A split folder without episodes, a split that is not there and an unknown world are
    errors that name what there is."""
    generate_split("tune", 1, 1, 0, tmp_path, world="homes")
    write_episode_file(tmp_path / "empty" / "empty.json.gz", [], {})
    with pytest.raises(EmptySplitError, match=r"holds no episodes; other splits in .*: tune"):
        split_stats(tmp_path, "empty")
    with pytest.raises(UnknownSplitError, match="found: empty, tune"):
        split_stats(tmp_path, "val")
    with pytest.raises(UnknownWorldError, match="known: homes, simple, large, zoned, default"):
        split_stats(tmp_path, "tune", world="moon")
