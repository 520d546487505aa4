"""The ``fsenav`` ROS node: RealSense RGB-D frames and odometry in, Habitat actions out.

Inputs (remap any of them the usual ROS way, e.g. ``/odom:=/odometry/filtered``):

* ``/camera/color/image_raw`` (rgb8 or bgr8) and ``/camera/aligned_depth_to_color/image_raw``
  (16UC1 millimetres or 32FC1 metres), paired with ``/odom`` (nav_msgs/Odometry) by time
  stamp (approximate synchronisation);
* ``/camera/color/camera_info``: the intrinsics; a camera of another size or field of view
  than the agent's is resampled to the agent's (:func:`fsenav.ros.convert.resample_to_camera`);
* ``/fsenav/target`` (std_msgs/String): a new target category starts a new episode (a fresh
  map, the current pose as its start);
* ``/camera/semantic/image_raw`` (32SC1 1-based category ids) only with ``--seg gt`` (the
  simulator's ground truth).

Outputs: ``/fsenav/action`` (std_msgs/Int32, Habitat's ids), ``/fsenav/long_term_goal``
(PointStamped in the odometry frame), ``/fsenav/map`` (OccupancyGrid, odometry frame),
``/fsenav/semantic_map`` (Image rgb8) and ``/fsenav/status`` (String, JSON).

A frame that cannot become an observation (encoding, size, intrinsics, pose, an
out-of-order stamp) is skipped with a one-line logged error, counted in the status; the node
never stops on bad input. A frame with the stamp of the last one acted on (a repeated
request) is answered with the same action again.
"""

from __future__ import annotations

import json
import threading
import time
from collections import Counter
from typing import Any

import message_filters
import numpy as np
import rospy
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from numpy.typing import NDArray
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Int32, String

from fsenav.agent import AgentConfig, NavAgent
from fsenav.core.actions import Action
from fsenav.core.categories import EXPLORED_CHANNEL, GOAL_CATEGORIES, OBSTACLE_CHANNEL
from fsenav.core.errors import FsenavError
from fsenav.core.observations import ObservationFieldError
from fsenav.eval.methods import make_agent, needs_semantic_sensor
from fsenav.ros.config import NodeConfig
from fsenav.ros.convert import (
    FrameError,
    PinholeCamera,
    PlanarPose,
    decode_depth_m,
    decode_rgb,
    gps_compass_from_odometry,
    quaternion_from_yaw,
    resample_to_camera,
    yaw_from_quaternion,
)
from fsenav.viz.agent_view import semantic_map_image

RGB_TOPIC = "/camera/color/image_raw"
DEPTH_TOPIC = "/camera/aligned_depth_to_color/image_raw"
CAMERA_INFO_TOPIC = "/camera/color/camera_info"
SEMANTIC_TOPIC = "/camera/semantic/image_raw"
ODOM_TOPIC = "/odom"
TARGET_TOPIC = "/fsenav/target"
ACTION_TOPIC = "/fsenav/action"
GOAL_TOPIC = "/fsenav/long_term_goal"
MAP_TOPIC = "/fsenav/map"
SEMANTIC_MAP_TOPIC = "/fsenav/semantic_map"
STATUS_TOPIC = "/fsenav/status"


class FsenavNode:
    """The agent behind ROS topics; one episode per target (see the module docstring)."""

    def __init__(self, config: NodeConfig) -> None:
        self.config = config
        agent = make_agent(
            config.method, config.seg, AgentConfig(camera=config.camera), config.checkpoint
        )
        if not isinstance(agent, NavAgent):
            raise FsenavError(f"the node publishes the agent's map: {config.method!r} has none")
        self.agent = agent
        self._lock = threading.Lock()
        self._camera: PinholeCamera | None = None
        self._start: PlanarPose | None = None
        self._target_id: int | None = None
        self._mode = "waiting for a target"
        self._last_stamp: rospy.Time | None = None
        self._last_action: int | None = None
        self._last_error: str | None = None
        self._errors: Counter[str] = Counter()
        self._frames = 0
        self._last_frame_wall = time.monotonic()
        self._odom_frame = "odom"

        self.action_pub = rospy.Publisher(ACTION_TOPIC, Int32, queue_size=10)
        self.goal_pub = rospy.Publisher(GOAL_TOPIC, PointStamped, queue_size=1)
        self.map_pub = rospy.Publisher(MAP_TOPIC, OccupancyGrid, queue_size=1, latch=True)
        self.semantic_map_pub = rospy.Publisher(SEMANTIC_MAP_TOPIC, Image, queue_size=1)
        self.status_pub = rospy.Publisher(STATUS_TOPIC, String, queue_size=10, latch=True)

        target = config.target if config.target is not None else rospy.get_param("~target", None)
        if target is not None:
            self._set_target(str(target))
        rospy.Subscriber(CAMERA_INFO_TOPIC, CameraInfo, self._on_camera_info, queue_size=1)
        rospy.Subscriber(TARGET_TOPIC, String, self._on_target, queue_size=1)
        subs = [
            message_filters.Subscriber(RGB_TOPIC, Image),
            message_filters.Subscriber(DEPTH_TOPIC, Image),
            message_filters.Subscriber(ODOM_TOPIC, Odometry),
        ]
        if needs_semantic_sensor(config.seg):
            subs.append(message_filters.Subscriber(SEMANTIC_TOPIC, Image))
        self._sync = message_filters.ApproximateTimeSynchronizer(
            subs, config.queue_size, config.sync_slop_s
        )
        self._sync.registerCallback(self._on_frame)
        self._timer = rospy.Timer(rospy.Duration(1.0), self._on_timer)
        self._publish_status()

    # ------------------------------------------------------------------ callbacks

    def _on_camera_info(self, msg: CameraInfo) -> None:
        try:
            camera = PinholeCamera.from_k(msg.width, msg.height, tuple(msg.K))
        except FrameError as err:
            with self._lock:
                self._error("camera_info", err)
            return
        with self._lock:
            self._camera = camera

    def _on_target(self, msg: String) -> None:
        with self._lock:
            self._set_target(msg.data)
            self._publish_status()

    def _set_target(self, name: str) -> None:
        if name not in GOAL_CATEGORIES:
            known = ", ".join(GOAL_CATEGORIES)
            self._error("target", FsenavError(f"unknown target {name!r}; known: {known}"))
            return
        current = GOAL_CATEGORIES[self._target_id] if self._target_id is not None else None
        if name == current and self._mode == "navigating":
            return  # the same target again: the episode goes on
        self._target_id = GOAL_CATEGORIES.index(name)
        self.agent.reset(seed=self.config.seed)
        self._start = None
        self._last_stamp = None
        self._last_action = None
        self._mode = "navigating"
        rospy.loginfo("fsenav: target %s", name)

    def _on_frame(self, rgb: Image, depth: Image, odom: Odometry, *semantic: Image) -> None:
        with self._lock:
            self._frames += 1
            self._last_frame_wall = time.monotonic()
            try:
                self._step(rgb, depth, odom, semantic[0] if semantic else None)
            except (FrameError, ObservationFieldError) as err:
                self._error("frame", err)
            except Exception as err:  # the robot's node must outlive a failed step
                self._error("agent", err)
            self._publish_status()

    def _on_timer(self, event: Any) -> None:
        with self._lock:
            idle_s = time.monotonic() - self._last_frame_wall
            if idle_s > self.config.stale_after_s:
                rospy.logwarn_throttle(
                    self.config.stale_after_s, "fsenav: no frame for %.0f s", idle_s
                )
            self._publish_status()

    # ------------------------------------------------------------------ the step

    def _step(self, rgb: Image, depth: Image, odom: Odometry, semantic: Image | None) -> None:
        stamp = rgb.header.stamp
        if self._target_id is None or self._mode != "navigating":
            return
        if self._last_stamp is not None and stamp <= self._last_stamp:
            if stamp == self._last_stamp and self._last_action is not None:
                self.action_pub.publish(Int32(self._last_action))  # a repeated request
                return
            raise FrameError(f"frame stamped {stamp.to_sec():.3f}, before the last one")
        obs = self._observation(rgb, depth, odom, semantic)
        action = int(self.agent.act(obs))
        self._last_stamp, self._last_action = stamp, action
        self._odom_frame = odom.header.frame_id or self._odom_frame
        self.action_pub.publish(Int32(action))
        if action == Action.STOP:
            self._mode = "stopped"
        self._publish_maps(stamp)

    def _observation(
        self, rgb: Image, depth: Image, odom: Odometry, semantic: Image | None
    ) -> dict[str, NDArray[Any]]:
        if self._camera is None:
            raise FrameError("no camera_info yet")
        cam = self.config.camera
        colour = decode_rgb(bytes(rgb.data), rgb.height, rgb.width, rgb.step, rgb.encoding)
        metres = decode_depth_m(
            bytes(depth.data), depth.height, depth.width, depth.step, depth.encoding,
            bool(depth.is_bigendian),
        )  # fmt: skip
        metres = np.minimum(resample_to_camera(metres, self._camera, cam), cam.max_depth_m)
        p, q = odom.pose.pose.position, odom.pose.pose.orientation
        pose = PlanarPose(float(p.x), float(p.y), yaw_from_quaternion(q.x, q.y, q.z, q.w))
        start = self._start if self._start is not None else pose
        gps, compass = gps_compass_from_odometry(start, pose)
        obs = {
            "rgb": resample_to_camera(colour, self._camera, cam),
            "depth": metres.astype(np.float32)[..., None],
            "objectgoal": np.array([self._target_id], dtype=np.int64),
            "gps": gps,
            "compass": compass,
        }
        if semantic is not None:
            if (
                semantic.encoding != "32SC1"
                or len(semantic.data) != 4 * semantic.width * semantic.height
            ):
                raise FrameError(f"semantic image encoding {semantic.encoding!r}; expected 32SC1")
            ids = np.frombuffer(bytes(semantic.data), np.int32).reshape(
                semantic.height, semantic.width
            )
            obs["semantic"] = resample_to_camera(ids, self._camera, cam)[..., None]
        self._start = start
        return obs

    # ------------------------------------------------------------------ outputs

    def _error(self, kind: str, err: Exception) -> None:
        self._errors[kind] += 1
        self._last_error = f"{kind}: {err}"
        rospy.logerr("fsenav: %s", self._last_error)

    def _goal_odom_xy(self) -> tuple[float, float] | None:
        goal = self.agent.snapshot.goal
        if goal is None or self._start is None:
            return None
        grid = self.agent.mapper.global_grid
        ij = goal.cells_global_ij.mean(axis=0)
        return self._start.compose(*grid.ij_to_xy(float(ij[0]), float(ij[1])))

    def _publish_maps(self, stamp: rospy.Time) -> None:
        start = self._start
        assert start is not None
        goal = self._goal_odom_xy()
        if goal is not None:
            point = PointStamped()
            point.header.stamp, point.header.frame_id = stamp, self._odom_frame
            point.point.x, point.point.y = goal
            self.goal_pub.publish(point)
        local = self.agent.mapper.local_map
        grid = self.agent.mapper.local_grid
        rows, cols = int(local.shape[1]), int(local.shape[2])
        cells = np.full((rows, cols), -1, dtype=np.int8)
        cells[local[EXPLORED_CHANNEL] > 0] = 0
        cells[local[OBSTACLE_CHANNEL] > 0] = 100
        occ = OccupancyGrid()
        occ.header.stamp, occ.header.frame_id = stamp, self._odom_frame
        occ.info.map_load_time = stamp
        occ.info.resolution = grid.cell_m
        occ.info.width, occ.info.height = cols, rows
        origin = occ.info.origin
        origin.position.x, origin.position.y = start.compose(grid.origin_x_m, grid.origin_y_m)
        qx, qy, qz, qw = quaternion_from_yaw(start.yaw_rad)
        origin.orientation.x, origin.orientation.y = qx, qy
        origin.orientation.z, origin.orientation.w = qz, qw
        occ.data = cells.ravel().tolist()
        self.map_pub.publish(occ)
        assert self._target_id is not None
        picture = semantic_map_image(local, self._target_id + 1)
        img = Image()
        img.header.stamp, img.header.frame_id = stamp, self._odom_frame
        img.height, img.width = picture.shape[:2]
        img.encoding, img.step = "rgb8", 3 * picture.shape[1]
        img.data = np.ascontiguousarray(picture).tobytes()
        self.semantic_map_pub.publish(img)

    def status(self) -> dict[str, Any]:
        """What the node is doing: step, mode, target, goal (odometry frame), errors."""
        target = GOAL_CATEGORIES[self._target_id] if self._target_id is not None else None
        idle_s = time.monotonic() - self._last_frame_wall
        return {
            "step": self.agent.snapshot.step if self._start is not None else 0,
            "mode": self._mode,
            "target": target,
            "camera_info": self._camera is not None,
            "goal": self._goal_odom_xy(),
            "last_action": self._last_action,
            "frames": self._frames,
            "errors": dict(self._errors),
            "last_error": self._last_error,
            "seconds_since_frame": round(idle_s, 1),
            "stale": idle_s > self.config.stale_after_s,
        }

    def _publish_status(self) -> None:
        self.status_pub.publish(String(json.dumps(self.status())))


def run_node(config: NodeConfig, remappings: tuple[str, ...] = ()) -> None:
    """Start node ``fsenav`` (``remappings``: ROS ``NAME:=VALUE`` arguments) and serve until
    ROS shuts down."""
    rospy.init_node("fsenav", argv=["fsenav", *remappings])
    FsenavNode(config)
    rospy.spin()
