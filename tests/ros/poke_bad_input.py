"""Feeds a running fsenav node (target bed, ``--seg gt``, 160x120) frames of bad encodings and
sizes, an empty depth image, a zero-focal camera_info and a clock jump back, each between
valid frames; prints the node's status after each step and the actions, as JSON.

Run as a process of its own (a ROS node) by test_ros_bad_input.py.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import rospy
from poke_frames import CAMERA, SIMPLE, flat_frame, wait_until
from sensor_msgs.msg import CameraInfo

from fsenav.ros.config import SimNodeConfig
from fsenav.ros.sim import SimNode, camera_info_message, image_message

H, W = CAMERA.height_px, CAMERA.width_px
OPTICAL = "camera_color_optical_frame"


def _publish_raw(node: SimNode, stamp: rospy.Time, rgb: Any = None, depth: Any = None) -> None:
    """A frame whose colour or depth message is given as is (the rest valid)."""
    good = flat_frame()
    node.rgb_pub.publish(rgb or image_message(good["rgb"], "rgb8", stamp, OPTICAL))
    metres = good["depth"][..., 0]
    node.depth_pub.publish(depth or image_message(metres, "32FC1", stamp, OPTICAL))
    assert node.semantic_pub is not None
    node.semantic_pub.publish(image_message(good["semantic"][..., 0], "32SC1", stamp, OPTICAL))
    node.publish_odometry(good, stamp)


def main() -> None:
    rospy.init_node("fsenav_poke_bad", anonymous=True)
    node = SimNode(SimNodeConfig(semantic=True, camera=CAMERA, dataset_dir=SIMPLE))
    wait_until(
        lambda: node.rgb_pub.get_num_connections() > 0 and node.status.get("target") == "bed"
    )
    wait_until(lambda: node.action_sub.get_num_connections() > 0)
    node.info_pub.publish(camera_info_message(CAMERA))
    wait_until(lambda: node.status.get("camera_info") is True)
    errors = lambda kind: node.status.get("errors", {}).get(kind, 0)  # noqa: E731
    seen: dict[str, Any] = {}
    t0 = rospy.Time.now()
    ms = lambda k: t0 + rospy.Duration(0, 1_000_000 * k)  # noqa: E731
    actions = [node.request_action(flat_frame(), ms(1))]

    mono = image_message(np.full((H, W), 128, np.uint8), "mono8", ms(2), OPTICAL)
    _publish_raw(node, ms(2), rgb=mono)
    wait_until(lambda: errors("frame") == 1)
    seen["encoding_rgb"] = node.status["last_error"]
    eight = image_message(np.full((H, W), 2, np.uint8), "8UC1", ms(3), OPTICAL)
    _publish_raw(node, ms(3), depth=eight)
    wait_until(lambda: errors("frame") == 2)
    seen["encoding_depth"] = node.status["last_error"]
    small = image_message(np.full((60, 80), 2.0, np.float32), "32FC1", ms(4), OPTICAL)
    _publish_raw(node, ms(4), depth=small)
    wait_until(lambda: errors("frame") == 3)
    seen["size_depth"] = node.status["last_error"]

    actions.append(node.request_action(flat_frame(depth=np.zeros((H, W, 1), np.float32)), ms(5)))
    wait_until(lambda: node.status.get("warnings", {}).get("depth_empty") == 1)
    wait_until(lambda: node.status.get("step") == 2)  # acted on

    node.info_pub.publish(CameraInfo(width=W, height=H, K=[0.0] * 9))
    wait_until(lambda: errors("camera_info") == 1)
    seen["camera_info"] = node.status["last_error"]
    actions.append(node.request_action(flat_frame(), ms(6)))  # the last valid camera holds
    wait_until(lambda: node.status.get("step") == 3)

    back = t0 - rospy.Duration(10)
    node.publish_frame(flat_frame(), back)
    wait_until(lambda: errors("frame") == 4)
    seen["time_jump"] = node.status["last_error"]
    wait_until(lambda: node.status.get("step") == 0)  # a fresh episode
    actions.append(node.request_action(flat_frame(), back + rospy.Duration(0, 100_000_000)))
    wait_until(lambda: node.status.get("step") == 1)
    report = {"status": node.status, "actions": actions, "seen": seen}
    print(json.dumps(report))


if __name__ == "__main__":
    main()
