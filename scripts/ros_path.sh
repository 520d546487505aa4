#!/usr/bin/env bash
# Makes Debian's ROS 1 Python packages (rospy, message_filters, the message packages; installed
# by scripts/system_deps.sh into the system's dist-packages) importable from the project's
# virtual environment, whose Python is not the system's: a .pth file in the venv's
# site-packages appends that folder to sys.path. Appended, so every package the venv holds
# (numpy, torch, ...) still wins over a system copy. Without ROS the file is removed and the
# ROS tests skip.
# Usage: scripts/ros_path.sh VENV_PYTHON
set -euo pipefail
py="$1"
dist=/usr/lib/python3/dist-packages
site=$("$py" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
pth="$site/fsenav-ros.pth"
if [ -f "$dist/rospy/__init__.py" ]; then
  echo "$dist" > "$pth"
  "$py" -c 'import rospy, message_filters, sensor_msgs.msg, nav_msgs.msg, geometry_msgs.msg' || {
    echo "error: ROS 1 is installed in $dist but does not import from $py" >&2
    rm -f "$pth"
    exit 1
  }
else
  rm -f "$pth"
fi
