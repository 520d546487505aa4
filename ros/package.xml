<?xml version="1.0"?>
<!-- Makes this folder a ROS package, so that roslaunch finds fsenav.launch and its node:
     export ROS_PACKAGE_PATH=/path/to/fsenav/ros:$ROS_PACKAGE_PATH -->
<package format="2">
  <name>fsenav_ros</name>
  <version>0.1.0</version>
  <description>Frontier Semantic Exploration (fsenav) as ROS 1 node fsenav.</description>
  <maintainer email="fsenav@example.org">fsenav</maintainer>
  <license>MIT</license>
  <exec_depend>rospy</exec_depend>
  <exec_depend>message_filters</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
</package>
