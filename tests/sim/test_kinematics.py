"""Discrete actions move the cylinder agent like Habitat's: exact turns, no passing walls."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsenav.core.geometry import wrap_angle
from fsenav.sim.kinematics import (
    Action,
    ActuationNoiseConfig,
    AgentState,
    KinematicsConfig,
    step_agent,
)
from fsenav.sim.navigability import NavGrid
from fsenav.sim.toy_scenes import open_room, walled_room

GRID = NavGrid.from_scene(open_room(6.0, 4.0))
WALLED = NavGrid.from_scene(walled_room(6.0, 4.0, wall_x_m=3.0, gap_z_m=(0.0, 1.0)))
FACING_PLUS_X = -math.pi / 2  # heading 0 faces -z; turning right by 90 deg faces +x


def test_forward_moves_a_quarter_metre_along_heading() -> None:
    """MOVE_FORWARD in open space moves exactly 0.25 m along the heading, no collision."""
    state = AgentState(np.array([3.0, 0.0, 2.0]), 0.0)
    out = step_agent(state, Action.MOVE_FORWARD, GRID)
    assert not out.collided
    assert out.moved_m == pytest.approx(0.25)
    assert out.state.position == pytest.approx([3.0, 0.0, 1.75])
    assert out.state.heading_rad == 0.0


@pytest.mark.parametrize(("action", "sign"), [(Action.TURN_LEFT, 1.0), (Action.TURN_RIGHT, -1.0)])
def test_turns_are_exactly_30_degrees(action: Action, sign: float) -> None:
    """Each turn changes the heading by exactly 30 deg (left = counter-clockwise) in place;
    twelve turns come back to the start heading."""
    state = AgentState(np.array([3.0, 0.0, 2.0]), 0.3)
    for _ in range(12):
        out = step_agent(state, action, GRID)
        delta = wrap_angle(out.state.heading_rad - state.heading_rad)
        assert delta == pytest.approx(sign * math.radians(30.0), abs=1e-12)
        assert np.array_equal(out.state.position, state.position)
        assert out.moved_m == 0.0 and not out.collided
        state = out.state
    assert wrap_angle(state.heading_rad - 0.3) == pytest.approx(0.0, abs=1e-9)


def test_stop_changes_nothing() -> None:
    """STOP leaves the pose unchanged."""
    state = AgentState(np.array([3.0, 0.0, 2.0]), 1.0)
    out = step_agent(state, Action.STOP, GRID)
    assert np.array_equal(out.state.position, state.position)
    assert out.state.heading_rad == state.heading_rad
    assert not out.collided and out.moved_m == 0.0


def test_driving_into_a_wall_stops_at_radius_distance() -> None:
    """Driving at the wall x = 6 stops the centre 0.18 m (+-2 cm) from it and reports the
    collision; hundreds more steps never get closer or through."""
    state = AgentState(np.array([5.0, 0.0, 2.0]), FACING_PLUS_X)
    collided = []
    for _ in range(200):
        out = step_agent(state, Action.MOVE_FORWARD, GRID)
        collided.append(out.collided)
        state = out.state
    assert 6.0 - state.position[0] == pytest.approx(0.18, abs=0.02)
    assert state.position[2] == pytest.approx(2.0)  # no sliding
    assert collided[0] is False and all(collided[4:])


def test_no_sliding_along_a_wall_hit_at_an_angle() -> None:
    """A move blocked at 30 deg to the wall stops at contact and does not slide along it."""
    state = AgentState(np.array([5.7, 0.0, 2.0]), FACING_PLUS_X + math.radians(30))
    out = step_agent(state, Action.MOVE_FORWARD, GRID)
    assert out.collided
    assert out.moved_m < 0.25
    dx, dz = out.state.position[0] - 5.7, out.state.position[2] - 2.0
    assert math.atan2(-dz, dx) == pytest.approx(math.radians(30), abs=1e-6)


def test_many_steps_cannot_cross_the_inner_wall() -> None:
    """Random turns and forward moves from the left half never put the agent past the inner
    wall except through the doorway, and every pose stays navigable."""
    rng = np.random.default_rng(3)
    state = AgentState(np.array([1.5, 0.0, 3.0]), 0.0)
    for _ in range(2000):
        action = Action(int(rng.choice([1, 1, 1, 2, 3])))
        prev = state
        state = step_agent(state, action, WALLED).state
        assert WALLED.is_navigable(state.position[0], state.position[2])
        crossed = (prev.position[0] - 3.05) * (state.position[0] - 3.05) < 0
        if crossed:
            assert state.position[2] < 1.0 and prev.position[2] < 1.0


def test_actuation_noise_is_seeded_and_off_by_default() -> None:
    """Without noise motion is exact; with noise the same seed gives the same motion and
    another seed a different one, near the nominal step."""
    start = AgentState(np.array([3.0, 0.0, 2.0]), 0.0)
    noise = ActuationNoiseConfig()
    cfg = KinematicsConfig()

    def run(seed: int) -> np.ndarray:
        rng = np.random.default_rng(seed)
        s = start
        for action in (Action.MOVE_FORWARD, Action.TURN_LEFT, Action.MOVE_FORWARD):
            s = step_agent(s, action, GRID, cfg, rng, noise).state
        return np.array([*s.position, s.heading_rad])

    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    exact = step_agent(start, Action.MOVE_FORWARD, GRID, cfg, np.random.default_rng(1)).state
    assert exact.position == pytest.approx([3.0, 0.0, 1.75])
    noisy = step_agent(start, Action.MOVE_FORWARD, GRID, cfg, np.random.default_rng(1), noise)
    assert noisy.moved_m == pytest.approx(0.25, abs=0.15) and noisy.moved_m != 0.25
