#!/usr/bin/env bash
# Installs the system libraries fsenav's headless renderer needs (EGL + Mesa's software GL),
# and ROS 1 for `fsenav ros` (the master, rospy and its message packages) where the
# distribution ships it (Debian 12 does), only when they are missing. As root it uses apt-get;
# otherwise sudo without a password prompt if it can, else it says exactly what to install.
# ROS is optional: where it is not available, a note says so and the ROS tests skip.
set -euo pipefail
pkgs=(libegl1 libegl-mesa0 libgl1-mesa-dri libgles2)
ros_pkgs=(ros-core python3-rospy python3-message-filters python3-std-msgs python3-sensor-msgs
  python3-nav-msgs python3-geometry-msgs)
installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }
missing=()
ros_missing=()
if command -v dpkg-query >/dev/null 2>&1; then
  for p in "${pkgs[@]}"; do installed "$p" || missing+=("$p"); done
  if ! "${PYTHON:-python3}" -c 'import venv, ensurepip' >/dev/null 2>&1; then missing+=(python3-venv); fi
  for p in "${ros_pkgs[@]}"; do installed "$p" || ros_missing+=("$p"); done
else
  exit 0  # not a Debian-like system: the user provides EGL/GL (and ROS) as their system does
fi
[ ${#missing[@]} -eq 0 ] && [ ${#ros_missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -eq 0 ]; then
  sudo=()
elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
  sudo=(sudo)
else
  if [ ${#missing[@]} -eq 0 ]; then  # only ROS is missing: the rest works without it
    echo "note: for fsenav ros run: sudo apt-get install ${ros_missing[*]}" >&2
    exit 0
  fi
  echo "error: missing system packages: ${missing[*]}; run: sudo apt-get install ${missing[*]}" >&2
  exit 1
fi
"${sudo[@]}" apt-get update -qq
for p in "${ros_missing[@]}"; do
  if apt-cache show "$p" >/dev/null 2>&1; then
    missing+=("$p")
  else
    echo "note: $p is not available from apt here; fsenav ros will not run" >&2
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0
"${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
