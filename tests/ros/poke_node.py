"""Feeds a running fsenav node bad input between good frames; prints its status as JSON.

Run as a process of its own (a ROS node) by test_ros_closed_loop.py: an unknown target, a
camera_info with zero focal length, an image of the wrong size, a NaN pose, an out-of-order
stamp and all-NaN depth, then a valid frame. Prints the node's status, the two actions and
the frame count before, as JSON.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import rospy
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import String

from fsenav.core.observations import CameraConfig
from fsenav.ros.config import SimNodeConfig
from fsenav.ros.sim import SimNode, camera_info_message

CAMERA = CameraConfig(normalize_depth=False).with_size(160, 120)


def _wait(what: Callable[[], bool], timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not what():
        if time.monotonic() > deadline:
            raise TimeoutError("the node did not get there")
        time.sleep(0.05)


def _frame(**changes: Any) -> dict[str, Any]:
    obs: dict[str, Any] = {
        "rgb": np.full((CAMERA.height_px, CAMERA.width_px, 3), 128, np.uint8),
        "depth": np.full((CAMERA.height_px, CAMERA.width_px, 1), 2.0, np.float32),
        "semantic": np.zeros((CAMERA.height_px, CAMERA.width_px, 1), np.int32),
        "gps": np.zeros(2, np.float32),
        "compass": np.zeros(1, np.float32),
    }
    return obs | changes


def main() -> None:
    rospy.init_node("fsenav_poke", anonymous=True)
    node = SimNode(SimNodeConfig(semantic=True, camera=CAMERA))
    _wait(lambda: node.rgb_pub.get_num_connections() > 0 and bool(node.status))
    _wait(lambda: node.action_sub.get_num_connections() > 0)
    frames_before = int(node.status["frames"])
    errors = lambda kind: node.status.get("errors", {}).get(kind, 0)  # noqa: E731

    node.target_pub.publish(String("no-such-thing"))
    _wait(lambda: errors("target") == 1)
    node.target_pub.publish(String("bed"))
    _wait(lambda: node.status.get("target") == "bed" and node.status.get("mode") == "navigating")
    node.info_pub.publish(camera_info_message(CAMERA))
    _wait(lambda: node.status.get("camera_info") is True)
    node.info_pub.publish(CameraInfo(width=160, height=120, K=[0.0] * 9))
    _wait(lambda: errors("camera_info") == 1)

    t0 = rospy.Time.now()
    stamps = [t0 + rospy.Duration(0, 1_000_000 * k) for k in range(1, 6)]
    node.publish_frame(_frame(rgb=np.zeros((60, 80, 3), np.uint8)), stamps[0])  # wrong size
    _wait(lambda: errors("frame") == 1)
    node.publish_frame(_frame(gps=np.array([np.nan, 0.0], np.float32)), stamps[1])  # NaN pose
    _wait(lambda: errors("frame") == 2)
    nan_depth = _frame(depth=np.full((CAMERA.height_px, CAMERA.width_px, 1), np.nan, np.float32))
    first = node.request_action(nan_depth, stamps[3])  # all NaN: no reading, a valid frame
    node.publish_frame(_frame(), stamps[2])  # older than the last one acted on
    _wait(lambda: errors("frame") == 3)
    second = node.request_action(_frame(), stamps[4])
    _wait(lambda: node.status.get("frames") == frames_before + 5)
    report = {"status": node.status, "actions": [first, second], "frames_before": frames_before}
    print(json.dumps(report))


if __name__ == "__main__":
    main()
