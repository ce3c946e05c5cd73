#!/usr/bin/env bash
# Run a command inside the Paddy workspace environment: the venv, ROS 2 (from
# /opt/ros/jazzy where installed, else the venv's PyPI wheels) and the colcon overlay.
#   scripts/env.sh pytest tests
set -eo pipefail
# Python writes its bytecode caches here even where the environment says not to
# (PYTHONDONTWRITEBYTECODE): each module of the venv, colcon's rosidl generators and the nodes
# then compiles once, not in every process (a fresh clone's colcon build: 62 s -> 44 s).
unset PYTHONDONTWRITEBYTECODE
ROOT=$(cd "$(dirname "$0")/.." && pwd)
if [ -z "${ROS_DISTRO:-}" ] && [ -f /opt/ros/jazzy/setup.bash ]; then
  # shellcheck disable=SC1091
  . /opt/ros/jazzy/setup.bash
fi
export VIRTUAL_ENV=$ROOT/.venv
export PATH=$VIRTUAL_ENV/bin:$PATH
if [ -z "${ROS_DISTRO:-}" ]; then
  export AMENT_PREFIX_PATH=$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}
fi
# shellcheck disable=SC1091
COLCON_CURRENT_PREFIX=$ROOT/install . "$ROOT/install/local_setup.sh"
# matplotlib without a screen
export MPLBACKEND=${MPLBACKEND:-Agg}
exec "$@"
