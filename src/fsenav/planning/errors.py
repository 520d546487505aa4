"""Typed failures of the distance fields and the local planner.

The planner never returns ``None`` for "no plan": it raises one of these, so the agent can tell
an unreachable goal (pick another long-term goal) from bad input (a bug to fix). They are not
:class:`fsenav.core.errors.FsenavError`: the agent handles them at run time, the CLI does not
print them as user mistakes.
"""

from __future__ import annotations


class PlanningError(Exception):
    """Base class of every failure raised by :mod:`fsenav.planning`."""


class PlannerInputError(PlanningError, ValueError):
    """An input array or grid has the wrong shape, dtype or cell size; the message names it."""


class EmptyGoalError(PlanningError):
    """The goal mask has no ``True`` cell, so there is nothing to plan towards."""


class GoalUnreachableError(PlanningError):
    """No traversable path joins the agent's cell to any goal cell.

    Attributes:
        agent_ij: the agent's cell ``(row, col)`` in the grid that was planned on.
    """

    def __init__(self, agent_ij: tuple[int, int], detail: str = "") -> None:
        self.agent_ij = agent_ij
        message = f"no traversable path from cell {agent_ij} to the goal"
        super().__init__(f"{message}: {detail}" if detail else message)


class AgentOutsideMapError(PlanningError):
    """The agent's pose falls outside the grid it is planned on."""


class PlannerNotResetError(PlanningError):
    """:meth:`LocalPlanner.plan` or ``observe_step`` was called before ``reset(global_grid)``."""
