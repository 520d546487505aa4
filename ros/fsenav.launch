<!-- fsenav on a robot: node fsenav on a RealSense (realsense2_camera, aligned depth) and the
     base's odometry. Usage (the README's "On a robot"):
       export ROS_PACKAGE_PATH=$PWD/ros:$ROS_PACKAGE_PATH FSENAV=$PWD/.venv/bin/fsenav
       roslaunch fsenav_ros fsenav.launch target:=chair odom:=/odometry/filtered -->
<launch>
  <arg name="target" default="chair" doc="target category, e.g. chair, bed, toilet"/>
  <arg name="method" default="fse" doc="fsenav ros run --method"/>
  <arg name="seg" default="learned" doc="fsenav ros run --seg"/>
  <arg name="size" default="640x480" doc="frame size of the agent's camera"/>
  <arg name="odom" default="/odom" doc="nav_msgs/Odometry topic (Jackal: /odometry/filtered)"/>
  <arg name="camera" default="/camera" doc="namespace of the RealSense driver"/>

  <node name="fsenav" pkg="fsenav_ros" type="fsenav_node" output="screen" required="true"
        args="--method $(arg method) --seg $(arg seg) --size $(arg size)">
    <param name="target" value="$(arg target)"/>
    <remap from="/odom" to="$(arg odom)"/>
    <remap from="/camera/color/image_raw" to="$(arg camera)/color/image_raw"/>
    <remap from="/camera/color/camera_info" to="$(arg camera)/color/camera_info"/>
    <remap from="/camera/aligned_depth_to_color/image_raw"
           to="$(arg camera)/aligned_depth_to_color/image_raw"/>
  </node>
</launch>
