"""The floor-aware agent in the hand-built two-storey house (storeys, maps, stairs, goals).

:func:`fsenav.sim.toy_scenes.two_floor_house`: two 8 x 4 m storeys 2.7 m apart, a straight
stair along the wall z = 0 (lower flight x in [1, 2.5], landing x in [2.5, 3.5] at 1.26 m,
upper flight x in [3.5, 5.25]), walled along z = 1, so it is seen only from in front of its
foot (x < 1). The only tv is upstairs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator

import numpy as np
import pytest
from numpy.typing import NDArray

from fsenav.agent import AgentConfig, NavAgent
from fsenav.core.actions import Action
from fsenav.core.categories import OBSTACLE_CHANNEL
from fsenav.core.geometry import heading_to_quaternion
from fsenav.core.observations import CameraConfig, ObservationFieldError, PoseCheckConfig
from fsenav.mapping.floors import FloorConfig, stairs_cells
from fsenav.perception.segmenter import GroundTruthSegmenter
from fsenav.policy.base import LongTermGoal
from fsenav.policy.classical import NearestFrontierSelector
from fsenav.sim.env import EnvConfig, ObjectNavEnv
from fsenav.sim.episode_generation import EpisodeGenConfig, generate_storey_episodes
from fsenav.sim.episodes import ObjectNavEpisode
from fsenav.sim.scene import Scene
from fsenav.sim.toy_scenes import TOY_STAIRS_OPEN, two_floor_house

CAMERA = CameraConfig(width_px=160, height_px=120)
EAST_RAD = -math.pi / 2
"""Heading facing +x."""
SCENE = two_floor_house(objects=(("tv", (6.8, 2.7, 3.0), (7.6, 3.5, 3.3)),))


def _episodes() -> list[ObjectNavEpisode]:
    config = EpisodeGenConfig(cross_floor_share=1.0, categories=("tv",))
    episodes, _ = generate_storey_episodes(SCENE, 4, np.random.default_rng(3), config)
    return episodes


def _env(episodes: list[ObjectNavEpisode], elevation: bool = True) -> ObjectNavEnv:
    config = EnvConfig(semantic_sensor=True, camera=CAMERA, elevation_sensor=elevation)
    return ObjectNavEnv(episodes, lambda _: SCENE, config)


def _agent(**floors: float) -> NavAgent:
    config = AgentConfig(
        downsample=1,
        camera=CAMERA,
        # the scripted walk below turns where the agent said "forward" and back
        pose_check=PoseCheckConfig(rotation_tolerance_deg=45.0),
    )
    return NavAgent(NearestFrontierSelector(), GroundTruthSegmenter(), config)


def _play(env: ObjectNavEnv, agent: NavAgent, index: int) -> tuple[dict, dict]:
    """Play episode ``index`` to its end with ``agent`` and close ``env``; the reset's info and
    the last step's."""
    obs, start = env.reset(options={"episode_index": index})
    agent.reset(seed=0)
    while True:
        obs, _, terminated, truncated, info = env.step(agent.act(obs))
        if terminated or truncated:
            break
    env.close()
    return start, info


@pytest.fixture(scope="module")
def climb_env() -> Iterator[ObjectNavEnv]:
    """An episode starting at the stair's foot (0.6, 0, 0.5), facing up the stair (+x)."""
    start = dataclasses.replace(
        _episodes()[0],
        start_position=(0.6, 0.0, 0.5),
        start_rotation=tuple(heading_to_quaternion(EAST_RAD)),
    )
    env = _env([start])
    yield env
    env.close()


UP_AND_DOWN = [Action.MOVE_FORWARD] * 19 + [Action.TURN_LEFT] * 6 + [Action.MOVE_FORWARD] * 19
"""Up the whole stair (19 treads and landing steps, to (5.35, 2.7, 0.5)), turn round, down."""


def _walk(env: ObjectNavEnv, agent: NavAgent, on_observation=None) -> None:  # type: ignore[no-untyped-def]
    obs, _ = env.reset()
    agent.reset(seed=0)
    for k, action in enumerate(UP_AND_DOWN):
        if on_observation is not None:
            on_observation(k, obs)
        agent.observe(obs)
        agent.decide()
        agent.state.last_action = int(action)  # the walk's action, not the agent's
        obs, *_ = env.step(int(action))
    agent.observe(obs)


def test_storey_change_is_seen_leaving_the_landing_and_coming_back(
    climb_env: ObjectNavEnv,
) -> None:
    """Climbing, the elevation is 1.26 m on the landing (observations 8-11) and 1.44 m on the
    first tread above it (observation 12): more than half the 2.7 m storey guess (1.35 m)
    above the only known floor, a new storey 1. Coming down, the landing (observations
    19 + 6 + 8 = 33 to 36) is nearer the ground floor (1.26 m) than storey 1's (1.44 m), but
    by 0.18 m only, less than the 0.25 m hysteresis: still storey 1; the first tread below it
    (observation 37, 1.08 m) is 0.54 m nearer: storey 0 again. Storey 1's floor is its guess,
    2.7 m (the walk never steps level on it)."""
    agent = _agent()
    _walk(climb_env, agent)
    assert agent.state.storey_changes == [(12, 1), (37, 0)]
    assert agent.state.storey == 0 and sorted(agent.state.storeys) == [0, 1]
    assert agent.state.storey_floors_m == {0: 0.0, 1: pytest.approx(2.7, abs=1e-6)}


def test_ground_map_is_restored_unchanged_on_return(climb_env: ObjectNavEnv) -> None:
    """The ground-storey map as it was after the last ground observation (11) is the one the
    agent takes up again at observation 37, cell for cell, and the same mapper object: the
    storey above was mapped on its own map (whose cells the ground map never got)."""
    agent = _agent()
    kept: dict[str, np.ndarray] = {}

    def look(k: int, _obs: object) -> None:
        if k == 12:  # after observation 11, before the first one upstairs
            kept["ground"] = agent.mapper.global_map.copy()
            kept["mapper"] = agent.mapper  # type: ignore[assignment]
        if k == 37:  # before the first observation back on the ground storey
            kept["at_return"] = agent.state.storeys[0].mapper.global_map.copy()
            kept["upper"] = agent.mapper.global_map.copy()

    _walk(climb_env, agent, look)
    assert np.array_equal(kept["at_return"], kept["ground"])
    assert agent.mapper is kept["mapper"]
    upper_explored = kept["upper"][1] > 0
    assert upper_explored.sum() > 0 and (upper_explored & ~(kept["ground"][1] > 0)).any()


def test_stairs_are_not_obstacles(climb_env: ObjectNavEnv) -> None:
    """From the stair's foot, facing up it, the treads 0.36-0.72 m high fall in the obstacle
    band (0.25-1.38 m) of the raw map; the agent's obstacle mask (what frontiers and the
    planner see) has none of the stair's cells, and the flight's centre line where the
    camera sees its treads (z = 0.5, x in [1.45, 2.05], map x = world x - 0.6) is free, each
    of its cells the band marks is stairs (x = 1.8 and 1.9 are not seen: the treads near
    camera height are seen at a grazing angle); the first tread and a half (x < 1.4) are too
    close under the camera to be seen."""
    agent = _agent()
    obs, _ = climb_env.reset()
    agent.reset(seed=0)
    agent.observe(obs)
    stairs = agent._stairs_local()
    assert stairs is not None
    raw = agent.mapper.local_map[OBSTACLE_CHANNEL] > 0
    _, obstacle = agent._local_masks()
    assert int((raw & (stairs == 1)).sum()) > 100
    assert not (obstacle & (stairs != 0)).any()
    grid = agent.mapper.local_grid
    line = [grid.xy_to_ij(x - 0.6, 0.0) for x in np.arange(1.45, 2.05, 0.05)]
    assert [bool(raw[i, j]) for i, j in line] == [True] * 7 + [False, True, False, True, True]
    assert not any(obstacle[i, j] for i, j in line)
    assert all(stairs[i, j] == 1 for i, j in line if raw[i, j])


def test_elevation_jump_of_more_than_a_storey_is_refused(climb_env: ObjectNavEnv) -> None:
    """An elevation 3 m above the last one (storeys are at least 2.4 m apart) is refused
    naming the field;
    nothing changes, and the next plausible observation is taken."""
    agent = _agent()
    obs, _ = climb_env.reset()
    agent.reset(seed=0)
    agent.act(obs)
    obs, *_ = climb_env.step(int(Action.TURN_LEFT))
    bad = dict(obs, elevation=np.array([3.0], np.float32))
    version = agent.state.map_version
    with pytest.raises(
        ObservationFieldError, match=r"'elevation' changed by 3 m .* at most 2\.4 m"
    ):
        agent.observe(bad)
    assert agent.state.map_version == version and agent.state.storey == 0
    assert agent.state.elevation_m == 0.0
    agent.observe(obs)
    assert agent.state.map_version == version + 1


@pytest.mark.parametrize(("index", "steps", "change_step"), [(0, 210, 172), (2, 171, 139)])
def test_frontier_agent_finds_the_tv_upstairs(index: int, steps: int, change_step: int) -> None:
    """Frontier method, ground-truth segmentation, from the ground floor: the agent surveys
    the ground storey until it sees the stair's foot (episode 0 starts beside the walled
    flight, episode 2 in front of its foot), climbs on a stairway goal, changes storey once
    and stops at the tv on storey 1. In episode 0 the stairs are seen at step 151, past
    ``new_storey_after_steps`` (100): they are chosen before the frontier the survey left
    (without that rule only at step 159, when it is reached). Arrived on storey 1 on the
    flight, the agent walks on along it (``arrival_ahead_m``) to the floor instead of
    choosing among the new map's frontiers (episode 2: 34 steps fewer, 171 instead of 205;
    episode 0: 210 instead of 220)."""
    agent = _agent()
    start, info = _play(_env(_episodes()), agent, index)
    assert start["floor"] == 0
    assert info["success"] and info["floor"] == 1
    assert info["steps"] == steps
    assert agent.state.storey_changes == [(change_step, 1)]


def test_without_elevation_the_agent_keeps_one_map() -> None:
    """Without the elevation observation (Habitat's ObjectNav) the agent never follows
    storeys: no storey maps, the start's mapper throughout."""
    env = _env(_episodes()[2:3], elevation=False)
    agent = _agent()
    mapper = agent.mapper
    obs, _ = env.reset()
    for _ in range(60):
        obs, *_ = env.step(agent.act(obs))
    env.close()
    assert agent.state.storeys == {} and agent.state.storey_changes == []
    assert agent.mapper is mapper


def test_seen_stairs_to_a_new_storey_are_chosen_after_new_storey_after_steps() -> None:
    """Episode 0 with ``new_storey_after_steps`` 1,000,000 (stairs only once the storey has
    no frontier left): the agent goes on to the frontier beside the stair's foot and climbs
    on a stairway goal at step 159 only, changing storey at 170 and stopping after 200 steps
    (the default rule's climb, from 151, arrives with another view: 210)."""
    env = _env(_episodes())
    agent = NavAgent(
        NearestFrontierSelector(),
        GroundTruthSegmenter(),
        dataclasses.replace(_agent().config, floors=FloorConfig(new_storey_after_steps=10**6)),
    )
    obs, info = env.reset(options={"episode_index": 0})
    agent.reset(seed=0)
    first_stairs = None
    while True:
        obs, _, terminated, truncated, info = env.step(agent.act(obs))
        goal = agent.state.goal
        if first_stairs is None and goal is not None and goal.kind == "stairs":
            first_stairs = agent.state.step
        if terminated or truncated:
            break
    env.close()
    assert info["success"] and info["steps"] == 200
    assert first_stairs == 159 and agent.state.storey_changes == [(170, 1)]


def test_arrived_on_the_flight_the_agent_walks_on_to_the_floor(climb_env: ObjectNavEnv) -> None:
    """Just after the storey change (observation 12, the first tread above the landing, 1.26 m
    below storey 1's guessed floor, entered from below) the next goal is the one cell 1 m
    straight ahead along the flight (+x: the map's x, the start faced +x); on the ground
    storey's landing (observation 10) it is the onward goal, the top of the stairs seen (four
    cells)."""
    agent = _agent()
    goals: dict[int, tuple[LongTermGoal | None, tuple[int, int]]] = {}

    def look(k: int, _obs: object) -> None:
        if k in (11, 13):  # after observations 10 and 12
            pose = agent.mapper.agent_pose
            ahead = agent.mapper.global_grid.xy_to_ij(pose.x_m + 1.0, pose.y_m)
            goals[k - 1] = (agent._select(), ahead)

    _walk(climb_env, agent, look)
    (arrived, ahead), (landing, _) = goals[12], goals[10]
    assert arrived is not None and arrived.kind == "stairs"
    assert arrived.cells_global_ij.tolist() == [list(ahead)]
    assert landing is not None and landing.kind == "stairs"
    assert len(landing.cells_global_ij) == 4


OPEN_SCENE = two_floor_house(
    objects=(("tv", (6.8, 2.7, 3.0), (7.6, 3.5, 3.3)),), stairs=TOY_STAIRS_OPEN
)
"""The toy with open balustrades beside the flights and round the stairwell upstairs."""


def _after(
    scene: Scene,
    position: tuple[float, float, float],
    heading_rad: float,
    action: Action,
    steps: int,
) -> NavAgent:
    """The agent after ``steps`` times ``action`` from ``position`` and ``heading_rad``
    (0 faces -z), having observed every frame on the way."""
    return _after_actions(scene, position, heading_rad, [action] * steps)


def _after_actions(
    scene: Scene,
    position: tuple[float, float, float],
    heading_rad: float,
    actions: list[Action],
) -> NavAgent:
    """The agent after ``actions`` from ``position`` and ``heading_rad`` (0 faces -z),
    having observed every frame on the way."""
    config = EnvConfig(semantic_sensor=True, camera=CAMERA, elevation_sensor=True)
    start = dataclasses.replace(
        _episodes()[0],
        start_position=position,
        start_rotation=tuple(heading_to_quaternion(heading_rad)),
    )
    env = ObjectNavEnv([start], lambda _: scene, config)
    agent = _agent()
    obs, _ = env.reset()
    agent.reset(seed=0)
    for action in actions:
        agent.observe(obs)
        agent.decide()
        agent.state.last_action = int(action)
        obs, *_ = env.step(int(action))
    agent.observe(obs)
    env.close()
    return agent


def _look_round(scene: Scene, position: tuple[float, float, float]) -> NavAgent:
    """The agent after a full turn (12 x 30 deg) at ``position``, first facing -z."""
    return _after(scene, position, 0.0, Action.TURN_LEFT, 12)


def _stair_cells_world(agent: NavAgent, start_xz: tuple[float, float]) -> NDArray[np.float64]:
    """(k, 2) world ``(x, z)`` of the agent's stair cells; the start faced -z, so the map's
    x is ``start z - z`` and its y ``start x - x``."""
    stairs = agent._stairs_local()
    assert stairs is not None
    i0, j0 = agent.mapper.local_offset_ij
    grid = agent.mapper.global_grid
    xy = np.array([grid.ij_to_xy(i + i0, j + j0) for i, j in np.argwhere(stairs != 0)])
    if len(xy) == 0:
        return np.zeros((0, 2))
    return np.stack([start_xz[0] - xy[:, 1], start_xz[1] - xy[:, 0]], axis=1)


@pytest.mark.parametrize("balustrade", [False, True])
def test_stairs_are_seen_from_beside_a_balustrade(balustrade: bool) -> None:
    """Beside the lower flight (2.5, 0, 2.6), 1.6 m off its open side, a full turn: behind
    the solid panel nothing of the stairs is known (no stairway goal); between the balusters
    the depth reaches the treads, and at least ``min_cells`` cells of stairs going up, all on
    the lower flight (x in [1, 2.5], z in [0, 1], to a cell), become the stairway goal: the
    highest treads seen."""
    scene = OPEN_SCENE if balustrade else SCENE
    agent = _look_round(scene, (2.5, 0.0, 2.6))
    stairs = agent._stairs_local()
    assert stairs is not None and not (stairs == -1).any()
    goal = agent._stairway_goal()
    if not balustrade:
        assert not stairs.any() and goal is None
        return
    xz = _stair_cells_world(agent, (2.5, 2.6))
    assert len(xz) >= FloorConfig().min_cells
    assert xz[:, 0].min() >= 1.0 - 0.05 and xz[:, 0].max() <= 2.5 + 0.05
    assert xz[:, 1].min() >= -0.05 and xz[:, 1].max() <= 1.0 + 0.05
    assert goal is not None and goal.kind == "stairs" and len(goal.cells_global_ij) == 4
    maps = agent.state.storeys[0]
    heights = [float(maps.surface_m[i, j]) for i, j in goal.cells_global_ij]
    assert min(heights) >= maps.surface_m[maps.stairs == 1].max() - 0.1 > 0.5


def test_stairs_down_are_seen_through_the_stairwell_balustrade() -> None:
    """Upstairs (2.0, 2.7, 2.2), 1.2 m from the stairwell's open long side, a full turn:
    through the balusters the depth sees the treads below the floor, and the agent knows
    stairs going down over the stairwell (x in [1, 5.25], z in [0, 1]), none going up."""
    agent = _look_round(OPEN_SCENE, (2.0, 2.7, 2.2))
    stairs = agent._stairs_local()
    assert stairs is not None and not (stairs == 1).any()
    assert int((stairs == -1).sum()) >= FloorConfig().min_cells
    xz = _stair_cells_world(agent, (2.0, 2.2))
    assert xz[:, 0].min() >= 1.0 - 0.05 and xz[:, 0].max() <= 5.25 + 0.05
    assert xz[:, 1].min() >= -0.05 and xz[:, 1].max() <= 1.0 + 0.05
    goal = agent._stairway_goal(direction=-1)
    assert goal is not None and goal.kind == "stairs"


@pytest.mark.parametrize(("index", "steps", "change_step"), [(0, 182, 138), (1, 118, 85)])
def test_frontier_agent_climbs_sooner_beside_balustrades(
    index: int, steps: int, change_step: int
) -> None:
    """Episodes 0 and 1 of the toy with balustrades: the stairs are known from beside the
    flight, and the agent reaches the tv upstairs in 182 and 118 steps (behind solid panels
    210 and 238, :func:`test_frontier_agent_finds_the_tv_upstairs`), changing storey once."""
    config = EpisodeGenConfig(cross_floor_share=1.0, categories=("tv",))
    episodes, _ = generate_storey_episodes(OPEN_SCENE, 4, np.random.default_rng(3), config)
    env = ObjectNavEnv(
        episodes,
        lambda _: OPEN_SCENE,
        EnvConfig(semantic_sensor=True, camera=CAMERA, elevation_sensor=True),
    )
    agent = _agent()
    _, info = _play(env, agent, index)
    assert info["success"] and info["floor"] == 1
    assert info["steps"] == steps
    assert agent.state.storey_changes == [(change_step, 1)]


def test_stepped_furniture_is_not_stairs() -> None:
    """A stepped piece of furniture on the ground floor (four cabinets, 0.3 m deep, 0.18 to
    0.72 m high, x in [5.5, 6.7], z from 2.4): its surface climbs from the floor a riser at a
    time, and :func:`fsenav.mapping.floors.stairs_cells` on the surfaces and faces alone,
    without the flat-patch rule, takes 500 of its cells for stairs going up (its 0.3 m
    steps, deeper than a tread, already hold flat patches). After three observations
    walking towards it from (6.1, 0, 0.6) the semantic map gives its cells the cabinet
    category, and the agent knows no stairs at all (no stairway goal)."""
    steps = tuple(
        ("cabinet", (5.5, 0.0, 2.4 + 0.3 * k), (6.7, 0.18 * (k + 1), 2.7 + 0.3 * k))
        for k in range(4)
    )
    scene = two_floor_house(objects=(("tv", (6.8, 2.7, 3.0), (7.6, 3.5, 3.3)), *steps))
    agent = _after(scene, (6.1, 0.0, 0.6), math.pi, Action.MOVE_FORWARD, 3)  # facing +z
    maps = agent.state.storeys[0]
    no_flat = FloorConfig(flat_patch_cells=10**4)
    surface_only = stairs_cells(maps.surface_m, maps.tall, no_flat)
    assert int((surface_only == 1).sum()) == 500
    assert not stairs_cells(maps.surface_m, maps.tall, FloorConfig()).any()
    stairs = agent._stairs_local()
    assert stairs is not None and not stairs.any()
    assert agent._stairway_goal() is None


L_SCENE = two_floor_house(
    shape="L", objects=(("tv", (6.8, 0.0, 3.0), (7.6, 0.8, 3.3)),), stairs=TOY_STAIRS_OPEN
)
"""The toy with an L stair: lower flight along +x (x in [1, 3.5]), landing x in [3.5, 4.5]
at 1.98 m, upper flight along +z (z in [1, 1.75]) to the upper floor; open balustrades."""
DOWN_THE_UPPER_FLIGHT = [Action.MOVE_FORWARD] * 6
"""From (4, 2.7, 2.3) facing -z: down the upper flight onto the landing (4, 1.98, 0.55),
0.72 m below the start, facing the wall z = 0, the lower flight turning off to the left."""


def test_on_a_landing_with_no_flight_seen_onward_the_agent_looks_round() -> None:
    """On the landing (0.72 m below its storey's floor, still its storey) the flight the
    agent came down by is behind it and no nearer the next storey, and the lower flight is
    out of view: no onward goal, so it begins a look round there (this decision and 11
    turns more, the spot recorded) and begins none again within ``look_spot_m``."""
    agent = _after_actions(L_SCENE, (4.0, 2.7, 2.3), 0.0, DOWN_THE_UPPER_FLIGHT)
    assert agent.state.storey == 0 and agent._rise_m() == pytest.approx(-0.72, abs=0.01)
    assert agent._select() is None
    assert agent.state.look_turns == 11 and len(agent.state.look_spots) == 1
    assert agent.state.look_spots[0][0] == 0
    agent.state.look_turns = 0
    assert not agent._begin_look()


def test_after_the_look_round_the_onward_goal_is_on_the_lower_flight() -> None:
    """Having turned round on the landing, the agent has seen the lower flight (before the
    look round it had no onward goal): the next goal is stairs down, its cells more than a
    riser below the landing, the farthest seen."""
    actions = DOWN_THE_UPPER_FLIGHT + [Action.TURN_LEFT] * 12
    agent = _after_actions(L_SCENE, (4.0, 2.7, 2.3), 0.0, actions)
    goal = agent._select()
    assert goal is not None and goal.kind == "stairs"
    maps = agent.state.storeys[0]
    heights = maps.surface_m[goal.cells_global_ij[:, 0], goal.cells_global_ij[:, 1]]
    assert (heights < -0.72 - 0.18).all()


def test_a_stairwell_seen_from_afar_is_a_cue_and_its_goal_is_beside_it() -> None:
    """Upstairs (3.0, 2.7, 3.5), 2.5 m from the stairwell's open long side, a full turn: no
    tread is seen (the camera looks at most 31.7 deg down: no stairs known), but between the
    balusters the depth reaches the stairwell's far side below the floor line: at least 20
    cue cells, all over the stairwell (z in [0, 1]). The stairwell goal is a free explored
    cell within ``cue_view_m`` of a cue, nearer the stairwell than the agent (z < 3.5) and
    beside it (x over the opening, x in [1, 5.25]); a goal counts against ``cue_goals``."""
    agent = _look_round(OPEN_SCENE, (3.0, 2.7, 3.5))
    stairs = agent._stairs_local()
    assert stairs is not None and not stairs.any()
    maps = agent.state.storeys[0]
    assert maps.below is not None and int(maps.below.sum()) >= 20
    grid = agent.mapper.global_grid
    cue = np.array([grid.ij_to_xy(i, j) for i, j in np.argwhere(maps.below)])
    cue_xz = np.stack([3.0 - cue[:, 1], 3.5 - cue[:, 0]], axis=1)
    assert cue_xz[:, 1].min() >= -0.05 and cue_xz[:, 1].max() <= 1.05
    goal = agent._stairwell_goal()
    assert goal is not None and goal.kind == "stairwell" and maps.stairwell_goals == 1
    y_m, x_m = grid.ij_to_xy(*goal.cells_global_ij[0])[::-1]
    goal_xz = np.array([3.0 - y_m, 3.5 - x_m])
    assert 1.0 <= goal_xz[0] <= 5.25 and 1.0 <= goal_xz[1] < 3.5
    assert np.hypot(*(cue_xz - goal_xz).T).min() <= FloorConfig().cue_view_m + 0.05


def test_without_a_cue_there_is_no_stairwell_goal() -> None:
    """On the ground floor (the toy's room beside the flight, 2.6 m from it) nothing is seen
    below the floor: no cue, no stairwell goal."""
    agent = _look_round(OPEN_SCENE, (4.0, 0.0, 3.0))
    assert agent.state.storeys[0].below is None
    assert agent._stairwell_goal() is None
