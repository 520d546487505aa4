"""Habitat's ObjectNav task conventions, each defined once (habitat-lab's defaults).

Every component's config takes its default from here, so the simulator, the agent, the
mapper and the planner cannot drift apart on what the agent and its camera are.
"""

from __future__ import annotations

from typing import Final

FRAME_WIDTH_PX: Final[int] = 640
"""RGB-D frame width."""
FRAME_HEIGHT_PX: Final[int] = 480
"""RGB-D frame height."""
HFOV_DEG: Final[float] = 79.0
"""Horizontal field of view of the camera."""
CAMERA_HEIGHT_M: Final[float] = 0.88
"""Camera height above the floor."""
AGENT_HEIGHT_M: Final[float] = 0.88
"""Height of the cylinder agent."""
AGENT_RADIUS_M: Final[float] = 0.18
"""Radius of the cylinder agent."""
MIN_DEPTH_M: Final[float] = 0.5
"""Depth sensor minimum (clipping)."""
MAX_DEPTH_M: Final[float] = 5.0
"""Depth sensor maximum (clipping)."""
FORWARD_STEP_M: Final[float] = 0.25
"""Length of ``move_forward``."""
TURN_ANGLE_DEG: Final[float] = 30.0
"""Angle of ``turn_left`` / ``turn_right``."""
MAX_EPISODE_STEPS: Final[int] = 500
"""Actions per episode at most."""
SUCCESS_DISTANCE_M: Final[float] = 0.1
"""Success radius around a goal view point (geodesic), metres."""
