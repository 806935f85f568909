#!/usr/bin/env bash
# Run a command with the suite on the path: the .venv, then the colcon install space.
set -eo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
source .venv/bin/activate
if [ "${ROS_DISTRO:-}" != "jazzy" ]; then
  export AMENT_PREFIX_PATH=$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}
fi
# shellcheck disable=SC1091
source install/setup.bash
exec "$@"
