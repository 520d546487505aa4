"""fsenav on ROS 1: the agent as a node (:mod:`fsenav.ros.node`) and the embedded simulator
as a node playing an episode on the same topics (:mod:`fsenav.ros.sim`).

This package is the only place ``rospy`` and the ROS message packages are imported, so the
rest of fsenav runs without ROS. :mod:`fsenav.ros.convert` holds the message-free
conversions (odometry -> Habitat's ``gps``/``compass``, image decoding, resampling to the
agent's camera), tested without a ROS master.
"""
