"""What the poke scripts (``poke_node.py``, ``poke_bad_input.py``) share: their camera, a
flat valid frame to vary one field of, and a wait on the node's status."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from fsenav.core.observations import CameraConfig

SIMPLE = Path(__file__).resolve().parents[2] / "data" / "objectnav"
"""The simple world's val split the poke scripts play (not the default dataset)."""

CAMERA = CameraConfig(normalize_depth=False).with_size(160, 120)
"""The camera of the node the tests start (``--size 160x120``, depth in metres)."""


def wait_until(what: Callable[[], bool], timeout_s: float = 20.0) -> None:
    """Poll ``what`` every 50 ms; TimeoutError after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while not what():
        if time.monotonic() > deadline:
            raise TimeoutError("the node did not get there")
        time.sleep(0.05)


def flat_frame(**changes: Any) -> dict[str, Any]:
    """A valid observation of :data:`CAMERA` (grey, a wall 2 m ahead, at the start pose), with
    the fields in ``changes`` replaced."""
    h, w = CAMERA.height_px, CAMERA.width_px
    obs: dict[str, Any] = {
        "rgb": np.full((h, w, 3), 128, np.uint8),
        "depth": np.full((h, w, 1), 2.0, np.float32),
        "semantic": np.zeros((h, w, 1), np.int32),
        "gps": np.zeros(2, np.float32),
        "compass": np.zeros(1, np.float32),
    }
    return obs | changes
