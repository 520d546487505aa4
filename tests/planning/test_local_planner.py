"""The Fast Marching local planner: actions, stopping, failures, collisions, re-centring."""

import math

import numpy as np
import pytest

from fsenav.core.geometry import Pose2D
from fsenav.core.grid import GridSpec
from fsenav.planning import (
    Action,
    AgentOutsideMapError,
    EmptyGoalError,
    GoalUnreachableError,
    LocalPlanner,
    PlannerCell,
    PlannerConfig,
    PlannerInputError,
    PlannerNotResetError,
    PlanStep,
)

CELL_M = 0.05
TURN_RAD = math.radians(30.0)
STEP_M = 0.25


def _pose_at(grid: GridSpec, i: int, j: int, yaw_deg: float = 0.0) -> Pose2D:
    x, y = grid.ij_to_xy(i, j)
    return Pose2D(x, y, math.radians(yaw_deg))


def _goal(n: int, cells: list[tuple[int, int]]) -> np.ndarray:
    goal = np.zeros((n, n), dtype=bool)
    for ij in cells:
        goal[ij] = True
    return goal


def _planner(grid: GridSpec, config: PlannerConfig | None = None) -> LocalPlanner:
    planner = LocalPlanner(config)
    planner.reset(grid)
    return planner


def _segment_cells(pose: Pose2D, grid: GridSpec) -> list[tuple[int, int]]:
    """Cells under a 0.25 m forward step from ``pose``, sampled every 1 cm."""
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    return [grid.xy_to_ij(pose.x_m + t * c, pose.y_m + t * s) for t in np.linspace(0.0, STEP_M, 26)]


def _simulate(
    obstacle: np.ndarray,
    goal: np.ndarray,
    grid: GridSpec,
    start: Pose2D,
    budget: int,
    world: np.ndarray | None = None,
) -> tuple[list[PlanStep], set[tuple[int, int]], int]:
    """A point agent with Habitat kinematics: exact 30 deg turns and 0.25 m steps; a step that
    would touch an obstacle cell of ``world`` (default: the planner's ``obstacle`` map) does
    not move. Returns the plans, every cell the agent's centre passed over, and the number of
    blocked steps."""
    world = obstacle if world is None else world
    planner = _planner(grid)
    pose, plans, visited, blocked = start, [], {grid.xy_to_ij(start.x_m, start.y_m)}, 0
    for _ in range(budget):
        step = planner.plan(obstacle, goal, grid, pose, stop_at_goal=True)
        plans.append(step)
        if step.action == Action.STOP:
            break
        new = pose
        if step.action == Action.TURN_LEFT:
            new = Pose2D(pose.x_m, pose.y_m, pose.yaw_rad + TURN_RAD)
        elif step.action == Action.TURN_RIGHT:
            new = Pose2D(pose.x_m, pose.y_m, pose.yaw_rad - TURN_RAD)
        else:
            cells = _segment_cells(pose, grid)
            if all(grid.contains_ij(*ij) and not world[ij] for ij in cells):
                visited.update(cells)
                c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
                new = Pose2D(pose.x_m + STEP_M * c, pose.y_m + STEP_M * s, pose.yaw_rad)
            else:
                blocked += 1
        planner.observe_step(pose, new, step.action)
        pose = new
    return plans, visited, blocked


def _maze() -> np.ndarray:
    """5 m x 5 m, walled, two 2-cell-thick inner walls forcing an S-shaped route."""
    obstacle = np.zeros((100, 100), dtype=bool)
    obstacle[0, :] = obstacle[-1, :] = obstacle[:, 0] = obstacle[:, -1] = True
    obstacle[0:76, 33:35] = True
    obstacle[25:100, 66:68] = True
    obstacle[84:86, 84:86] = True  # the goal object
    return obstacle


def test_reaches_goal_through_maze_without_entering_obstacles() -> None:
    """From (10, 15) the agent crosses both inner walls through their gaps, calls STOP within
    1 m of the object at (84-85, 84-85) in at most 150 steps, never passes over an obstacle
    cell and never bumps into one."""
    obstacle = _maze()
    grid = GridSpec(100, CELL_M)
    goal = _goal(100, [(84, 84), (84, 85), (85, 84), (85, 85)])
    plans, visited, blocked = _simulate(obstacle, goal, grid, _pose_at(grid, 10, 15), 150)
    assert plans[-1].action == Action.STOP and plans[-1].reached_goal
    assert not any(obstacle[ij] for ij in visited)
    assert blocked == 0
    end_i, end_j = plans[-1].agent_ij
    assert math.hypot(end_i - 84.5, end_j - 84.5) * CELL_M <= 1.0
    assert any(j > 67 for _, j in visited) and any(i > 75 for i, _ in visited)


def test_hidden_obstacle_is_bypassed_after_collisions() -> None:
    """A 0.6 m block the planner's map does not show sits on the straight route: the agent
    bumps into it, blocks the cells in front, goes round and still stops at the goal, and its
    centre never passes over the block."""
    grid = GridSpec(80, CELL_M)
    known = np.zeros((80, 80), dtype=bool)
    world = known.copy()
    world[34:46, 40:44] = True
    goal = _goal(80, [(40, 70)])
    plans, visited, blocked = _simulate(known, goal, grid, _pose_at(grid, 40, 10), 120, world)
    assert blocked >= 1
    assert plans[-1].action == Action.STOP
    assert not any(world[ij] for ij in visited)


def test_goal_on_the_left_turns_left() -> None:
    """Facing +x (yaw 0): a goal on the left (+y, larger rows) gives TURN_LEFT, on the right
    TURN_RIGHT, straight ahead MOVE_FORWARD, behind-left TURN_LEFT."""
    grid = GridSpec(61, CELL_M)
    obstacle = np.zeros((61, 61), dtype=bool)
    pose = _pose_at(grid, 30, 30)
    cases = {(55, 30): Action.TURN_LEFT, (5, 30): Action.TURN_RIGHT}
    cases |= {(30, 55): Action.MOVE_FORWARD, (35, 2): Action.TURN_LEFT}
    for goal_ij, expected in cases.items():
        step = _planner(grid).plan(obstacle, _goal(61, [goal_ij]), grid, pose, stop_at_goal=True)
        assert step.action == expected, goal_ij


def test_short_term_goal_is_a_quarter_metre_down_the_path() -> None:
    """In the open, with the goal cell 30 cells ahead (its dilated edge 20 cells = 1.0 m
    ahead), the short-term goal is the cell 5 cells (0.25 m) ahead."""
    grid = GridSpec(61, CELL_M)
    step = _planner(grid).plan(
        np.zeros((61, 61), dtype=bool), _goal(61, [(30, 50)]), grid, _pose_at(grid, 30, 20), True
    )
    assert step.short_term_goal_ij == (30, 25)
    assert step.distance_to_goal_m == pytest.approx(20 * CELL_M, abs=0.01)


def test_stop_only_for_object_goal_within_range() -> None:
    """14 cells from a goal cell (dilated by 10 -> 4 cells = 0.2 m <= 0.25 m) the goal is
    reached: STOP for an object goal, no STOP for a frontier; 20 cells away, neither."""
    grid = GridSpec(61, CELL_M)
    obstacle = np.zeros((61, 61), dtype=bool)
    goal = _goal(61, [(30, 44)])
    near, far = _pose_at(grid, 30, 30), _pose_at(grid, 30, 24)
    object_near = _planner(grid).plan(obstacle, goal, grid, near, stop_at_goal=True)
    frontier_near = _planner(grid).plan(obstacle, goal, grid, near, stop_at_goal=False)
    object_far = _planner(grid).plan(obstacle, goal, grid, far, stop_at_goal=True)
    assert object_near.action == Action.STOP and object_near.reached_goal
    assert object_near.distance_to_goal_m == pytest.approx(0.2, abs=0.005)
    assert frontier_near.action == Action.MOVE_FORWARD and frontier_near.reached_goal
    assert object_far.action == Action.MOVE_FORWARD and not object_far.reached_goal


def test_equal_start_goal() -> None:
    """On the goal cell: distance 0 and reached; STOP for an object goal, and for a frontier a
    turn in place (there is nothing to walk to) rather than None or an exception."""
    grid = GridSpec(41, CELL_M)
    obstacle = np.zeros((41, 41), dtype=bool)
    goal, pose = _goal(41, [(20, 20)]), _pose_at(grid, 20, 20)
    stop = _planner(grid).plan(obstacle, goal, grid, pose, stop_at_goal=True)
    frontier = _planner(grid).plan(obstacle, goal, grid, pose, stop_at_goal=False)
    assert stop.distance_to_goal_m == 0.0 and stop.action == Action.STOP
    assert frontier.action == Action.TURN_LEFT and frontier.short_term_goal_ij == (20, 20)


def test_goal_behind_wall_routes_around() -> None:
    """A wall between the agent and a goal straight ahead: the short-term goal leaves the
    agent's row, and the distance is the way round (more than the straight 1.0 m)."""
    grid = GridSpec(61, CELL_M)
    obstacle = np.zeros((61, 61), dtype=bool)
    obstacle[10:45, 32] = True
    step = _planner(grid).plan(obstacle, _goal(61, [(30, 50)]), grid, _pose_at(grid, 30, 20), True)
    assert step.short_term_goal_ij[0] > 30
    assert step.action == Action.TURN_LEFT
    assert step.distance_to_goal_m > 1.2


def test_unreachable_goal_raises() -> None:
    """A goal walled in by a closed ring of obstacles raises GoalUnreachableError with the
    agent's cell."""
    grid = GridSpec(61, CELL_M)
    obstacle = np.zeros((61, 61), dtype=bool)
    obstacle[35:56, 35] = obstacle[35:56, 55] = obstacle[35, 35:56] = obstacle[55, 35:56] = True
    with pytest.raises(GoalUnreachableError) as info:
        _planner(grid).plan(obstacle, _goal(61, [(45, 45)]), grid, _pose_at(grid, 10, 10), True)
    assert info.value.agent_ij == (10, 10)


def test_empty_goal_and_bad_inputs_raise_typed_errors() -> None:
    """Empty goal, wrong dtype, wrong shape, a pose off the map, a foreign cell size and a
    missing reset each raise their own PlanningError subclass."""
    grid = GridSpec(21, CELL_M)
    obstacle, pose = np.zeros((21, 21), dtype=bool), _pose_at(grid, 10, 10)
    planner = _planner(grid)
    with pytest.raises(EmptyGoalError):
        planner.plan(obstacle, np.zeros((21, 21), dtype=bool), grid, pose, True)
    with pytest.raises(PlannerInputError, match="obstacle"):
        planner.plan(obstacle.astype(np.uint8), _goal(21, [(1, 1)]), grid, pose, True)
    with pytest.raises(PlannerInputError, match="goal"):
        planner.plan(obstacle, _goal(22, [(1, 1)]), grid, pose, True)
    with pytest.raises(AgentOutsideMapError):
        planner.plan(obstacle, _goal(21, [(1, 1)]), grid, Pose2D(-1.0, 0.5, 0.0), True)
    with pytest.raises(PlannerInputError, match="cell"):
        planner.plan(obstacle, _goal(21, [(1, 1)]), GridSpec(21, 0.1), pose, True)
    with pytest.raises(PlannerNotResetError):
        LocalPlanner().plan(obstacle, _goal(21, [(1, 1)]), grid, pose, True)


def test_collision_marks_cells_and_next_plan_routes_around() -> None:
    """Agent at cell (20, 20) facing +x bumps (a forward step that did not move): the cells
    0.10-0.30 m ahead and 0.15 m to each side, rows 17-23 x columns 22-26, become blocked in
    the global map, and the next plan turns away instead of stepping into them."""
    grid = GridSpec(41, CELL_M)
    obstacle, goal = np.zeros((41, 41), dtype=bool), _goal(41, [(20, 38)])
    pose = _pose_at(grid, 20, 20)
    planner = _planner(grid)
    assert planner.plan(obstacle, goal, grid, pose, True).action == Action.MOVE_FORWARD
    assert planner.observe_step(pose, pose, Action.MOVE_FORWARD)
    blocked = np.argwhere(planner.collision_map)
    assert {tuple(ij) for ij in blocked} == {(i, j) for i in range(17, 24) for j in range(22, 27)}
    step = planner.plan(obstacle, goal, grid, pose, True)
    assert step.action in (Action.TURN_LEFT, Action.TURN_RIGHT)
    assert not planner.collision_map[step.short_term_goal_ij]
    assert planner.cell_codes()[20, 24] == PlannerCell.COLLISION


def test_moving_step_is_no_collision_and_turns_are_ignored() -> None:
    """A forward step of 0.25 m, or any turn, is not a collision and blocks nothing."""
    grid = GridSpec(41, CELL_M)
    planner = _planner(grid)
    a, b = _pose_at(grid, 20, 10), _pose_at(grid, 20, 15)
    assert not planner.observe_step(a, b, Action.MOVE_FORWARD)
    assert not planner.observe_step(a, a, Action.TURN_LEFT)
    assert not planner.collision_map.any()


def test_repeated_collisions_grow_the_block_and_trigger_recovery() -> None:
    """Each further consecutive collision blocks a larger rectangle; the third queues three
    TURN_LEFTs (90 deg) before normal planning resumes."""
    grid = GridSpec(41, CELL_M)
    obstacle, goal = np.zeros((41, 41), dtype=bool), _goal(41, [(20, 38)])
    pose = _pose_at(grid, 20, 10)
    planner = _planner(grid)
    sizes = []
    for _ in range(3):
        planner.observe_step(pose, pose, Action.MOVE_FORWARD)
        sizes.append(int(planner.collision_map.sum()))
    assert sizes[0] < sizes[1] < sizes[2]
    actions = [planner.plan(obstacle, goal, grid, pose, True).action for _ in range(3)]
    assert actions == [Action.TURN_LEFT] * 3


def test_collision_map_survives_recentring() -> None:
    """The collision map lives in global cells: after re-centring the 60-cell window from
    origin (0, 0) to (1.0, 0.5) m, the blocked cells appear 20 columns and 10 rows earlier."""
    global_grid = GridSpec(200, CELL_M)
    first, second = GridSpec(60, CELL_M), GridSpec(60, CELL_M, 1.0, 0.5)
    planner = _planner(global_grid)
    pose = _pose_at(global_grid, 30, 30)
    planner.observe_step(pose, pose, Action.MOVE_FORWARD)
    obstacle = np.zeros((60, 60), dtype=bool)
    planner.plan(obstacle, _goal(60, [(30, 55)]), first, pose, True)
    cells_first = {tuple(ij) for ij in np.argwhere(planner.cell_codes() == PlannerCell.COLLISION)}
    planner.plan(obstacle, _goal(60, [(20, 35)]), second, pose, True)
    cells_second = {tuple(ij) for ij in np.argwhere(planner.cell_codes() == PlannerCell.COLLISION)}
    assert cells_first == {(i, j) for i in range(27, 34) for j in range(32, 37)}
    assert cells_second == {(i - 10, j - 20) for i, j in cells_first}


def test_agent_inside_inflation_escapes() -> None:
    """An agent 2 cells from a wall (inside the 3-cell inflation band) is not trapped: the plan
    succeeds and heads away from the wall."""
    grid = GridSpec(41, CELL_M)
    obstacle = np.zeros((41, 41), dtype=bool)
    obstacle[:, 22] = True
    step = _planner(grid).plan(obstacle, _goal(41, [(20, 5)]), grid, _pose_at(grid, 20, 20), True)
    assert step.short_term_goal_ij[1] < 20


def test_planning_is_deterministic_and_leaves_inputs_alone() -> None:
    """Two fresh planners give the same steps on the maze, and no input array is modified."""
    obstacle = _maze()
    grid = GridSpec(100, CELL_M)
    goal = _goal(100, [(84, 84)])
    before = obstacle.copy(), goal.copy()
    first = _simulate(obstacle, goal, grid, _pose_at(grid, 10, 15), 40)[0]
    second = _simulate(obstacle, goal, grid, _pose_at(grid, 10, 15), 40)[0]
    assert first == second
    assert np.array_equal(obstacle, before[0]) and np.array_equal(goal, before[1])


def test_unknown_cells_free_unless_configured() -> None:
    """With ``unknown_is_free`` off, never-explored cells are not traversable: a goal beyond
    an unexplored band becomes unreachable; by default the band is free."""
    grid = GridSpec(41, CELL_M)
    obstacle, goal = np.zeros((41, 41), dtype=bool), _goal(41, [(20, 38)])
    explored = np.ones((41, 41), dtype=bool)
    explored[:, 28:31] = False
    pose = _pose_at(grid, 20, 10)
    assert _planner(grid).plan(obstacle, goal, grid, pose, True, explored).action == (
        Action.MOVE_FORWARD
    )
    strict = _planner(grid, PlannerConfig(unknown_is_free=False))
    with pytest.raises(GoalUnreachableError):
        strict.plan(obstacle, goal, grid, pose, True, explored)


def test_rebuild_every_steps_reuses_the_map_until_a_collision() -> None:
    """rebuild_every_steps 3: a wall that appears after the first plan is ignored by the next
    two plans (the agent still steps forward into it), the third rebuilds and turns away; a
    collision makes the very next plan rebuild; the default (1) sees the wall at once."""
    grid = GridSpec(41, CELL_M)
    goal = _goal(41, [(20, 38)])
    empty, wall = np.zeros((41, 41), dtype=bool), np.zeros((41, 41), dtype=bool)
    wall[10:31, 24] = True  # 0.2 m ahead of the agent, across its way
    pose = _pose_at(grid, 20, 20)
    lazy = _planner(grid, PlannerConfig(rebuild_every_steps=3))
    assert lazy.plan(empty, goal, grid, pose, True).action == Action.MOVE_FORWARD
    assert lazy.plan(wall, goal, grid, pose, True).action == Action.MOVE_FORWARD
    assert lazy.plan(wall, goal, grid, pose, True).action == Action.MOVE_FORWARD
    assert lazy.plan(wall, goal, grid, pose, True).action != Action.MOVE_FORWARD
    lazy = _planner(grid, PlannerConfig(rebuild_every_steps=3))
    lazy.plan(empty, goal, grid, pose, True)
    assert lazy.observe_step(pose, pose, Action.MOVE_FORWARD)
    assert lazy.plan(wall, goal, grid, pose, True).action != Action.MOVE_FORWARD
    eager = _planner(grid)
    eager.plan(empty, goal, grid, pose, True)
    assert eager.plan(wall, goal, grid, pose, True).action != Action.MOVE_FORWARD


def test_rebuild_near_m_rebuilds_at_once_for_a_wall_near_the_agent_only() -> None:
    """rebuild_every_steps 3 with rebuild_near_m 0.5 m (10 cells): the wall 4 cells ahead is
    seen by the very next plan (the agent turns), while a wall 15 cells away (beyond the
    check) is ignored until the third plan, as without the check: 2 plans reuse the map."""
    grid = GridSpec(41, CELL_M)
    goal = _goal(41, [(20, 38)])
    empty = np.zeros((41, 41), dtype=bool)
    near, far = empty.copy(), empty.copy()
    near[10:31, 24] = True  # 0.2 m ahead of the agent
    far[10:31, 35] = True  # 0.75 m ahead, beyond 0.5 m
    pose = _pose_at(grid, 20, 20)
    config = PlannerConfig(rebuild_every_steps=3, rebuild_near_m=0.5)
    lazy = _planner(grid, config)
    assert lazy.plan(empty, goal, grid, pose, True).action == Action.MOVE_FORWARD
    assert lazy.plan(near, goal, grid, pose, True).action != Action.MOVE_FORWARD
    lazy = _planner(grid, config)
    lazy.plan(empty, goal, grid, pose, True)
    marches = lazy.cache.marches
    lazy.plan(far, goal, grid, pose, True)
    lazy.plan(far, goal, grid, pose, True)
    assert lazy.cache.marches == marches  # the same map and field twice
    lazy.plan(far, goal, grid, pose, True)
    assert lazy.cache.marches > marches  # the third plan rebuilt with the far wall
    with pytest.raises(ValueError, match="rebuild_near_m"):
        PlannerConfig(rebuild_near_m=-1.0)
