"""Habitat's discrete ObjectNav actions, shared by the simulator, the planner and the agent."""

from __future__ import annotations

from enum import IntEnum


class Action(IntEnum):
    """Habitat's ObjectNav action ids; ``TURN_LEFT`` increases the heading (counter-clockwise)."""

    STOP = 0
    MOVE_FORWARD = 1
    TURN_LEFT = 2
    TURN_RIGHT = 3


NUM_ACTIONS = len(Action)
"""Size of the discrete action space (look_up/look_down are not used by ObjectNav agents)."""
