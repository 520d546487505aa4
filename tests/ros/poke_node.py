"""Feeds a running fsenav node bad input between good frames; prints its status as JSON.

Run as a process of its own (a ROS node) by test_ros_closed_loop.py: an unknown target, a
camera_info with zero focal length, an image of the wrong size, a NaN pose, an out-of-order
stamp and all-NaN depth, then a valid frame. Prints the node's status, the two actions and
the frame count before, as JSON.
"""

from __future__ import annotations

import json

import numpy as np
import rospy
from poke_frames import CAMERA, SIMPLE, flat_frame, wait_until
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import String

from fsenav.ros.config import SimNodeConfig
from fsenav.ros.sim import SimNode, camera_info_message


def main() -> None:
    rospy.init_node("fsenav_poke", anonymous=True)
    node = SimNode(SimNodeConfig(semantic=True, camera=CAMERA, dataset_dir=SIMPLE))
    wait_until(lambda: node.rgb_pub.get_num_connections() > 0 and bool(node.status))
    wait_until(lambda: node.action_sub.get_num_connections() > 0)
    frames_before = int(node.status["frames"])
    errors = lambda kind: node.status.get("errors", {}).get(kind, 0)  # noqa: E731

    node.target_pub.publish(String("no-such-thing"))
    wait_until(lambda: errors("target") == 1)
    node.target_pub.publish(String("bed"))
    wait_until(
        lambda: node.status.get("target") == "bed" and node.status.get("mode") == "navigating"
    )
    node.info_pub.publish(camera_info_message(CAMERA))
    wait_until(lambda: node.status.get("camera_info") is True)
    node.info_pub.publish(CameraInfo(width=160, height=120, K=[0.0] * 9))
    wait_until(lambda: errors("camera_info") == 1)

    t0 = rospy.Time.now()
    stamps = [t0 + rospy.Duration(0, 1_000_000 * k) for k in range(1, 6)]
    node.publish_frame(flat_frame(rgb=np.zeros((60, 80, 3), np.uint8)), stamps[0])  # wrong size
    wait_until(lambda: errors("frame") == 1)
    node.publish_frame(flat_frame(gps=np.array([np.nan, 0.0], np.float32)), stamps[1])  # NaN pose
    wait_until(lambda: errors("frame") == 2)
    nan_depth = flat_frame(
        depth=np.full((CAMERA.height_px, CAMERA.width_px, 1), np.nan, np.float32)
    )
    first = node.request_action(nan_depth, stamps[3])  # all NaN: no reading, a valid frame
    node.publish_frame(flat_frame(), stamps[2])  # older than the last one acted on
    wait_until(lambda: errors("frame") == 3)
    second = node.request_action(flat_frame(), stamps[4])
    wait_until(lambda: node.status.get("frames") == frames_before + 5)
    report = {"status": node.status, "actions": [first, second], "frames_before": frames_before}
    print(json.dumps(report))


if __name__ == "__main__":
    main()
