"""Fast Marching distance fields, the local planner and its typed failures (paper III.D)."""

from fsenav.planning.distance_field import (
    UNREACHABLE_M,
    CropBox,
    DistanceFieldCache,
    MapDistanceField,
    fmm_distance,
    fmm_distance_cropped,
)
from fsenav.planning.errors import (
    AgentOutsideMapError,
    EmptyGoalError,
    GoalUnreachableError,
    PlannerInputError,
    PlannerNotResetError,
    PlanningError,
)
from fsenav.planning.local_planner import (
    Action,
    LocalPlanner,
    PlannerCell,
    PlannerConfig,
    PlanStep,
)

__all__ = [
    "UNREACHABLE_M",
    "Action",
    "AgentOutsideMapError",
    "CropBox",
    "DistanceFieldCache",
    "EmptyGoalError",
    "GoalUnreachableError",
    "LocalPlanner",
    "MapDistanceField",
    "PlanStep",
    "PlannerCell",
    "PlannerConfig",
    "PlannerInputError",
    "PlannerNotResetError",
    "PlanningError",
    "fmm_distance",
    "fmm_distance_cropped",
]
