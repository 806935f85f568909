#!/usr/bin/env bash
# Idempotent set-up: a .venv with the pinned dependencies, then `colcon build` of src/.
# With a ROS 2 Jazzy install already sourced (ROS_DISTRO=jazzy), that install provides ROS and
# colcon; only the core's pip dependencies go into a .venv that sees the system packages.
# A second run reuses what is up to date: the venv is rebuilt only when a requirements file
# changed, colcon only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
VENV=$ROOT/.venv
PY=${PYTHON:-python3}

if [ "${ROS_DISTRO:-}" = "jazzy" ]; then
  MODE=system
  REQS=(requirements-core.txt)
else
  MODE=wheels
  REQS=(requirements.txt requirements-core.txt)
fi
want=$(cat "${REQS[@]}" | sha256sum | cut -c1-16)-$MODE
stamp=$VENV/.installed
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "setup: creating $VENV ($MODE) ..."
  rm -rf "$VENV"
  if [ "$MODE" = system ]; then
    "$PY" -m venv --system-site-packages "$VENV"
  else
    "$PY" -m venv "$VENV"
  fi
  "$VENV/bin/python" -m pip install --quiet --upgrade pip
  args=()
  for r in "${REQS[@]}"; do args+=(-r "$r"); done
  "$VENV/bin/python" -m pip install --quiet "${args[@]}"
  if [ "$MODE" = wheels ]; then
    "$VENV/bin/python" tools/fix_ros_wheels_cmake.py "$VENV"
  fi
  echo "$want" > "$stamp"
fi

# shellcheck disable=SC1091
source "$VENV/bin/activate"
if [ "$MODE" = wheels ]; then
  export AMENT_PREFIX_PATH=$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}
  export CMAKE_PREFIX_PATH=$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}
fi
mkdir -p log
# colcon's build is incremental; keep its console quiet unless something fails.
if ! colcon build --base-paths src --event-handlers console_cohesion- summary- \
      --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VENV/bin/python" \
      > log/colcon-build.txt 2>&1; then
  cat log/colcon-build.txt
  echo "setup: colcon build failed (full log above, also in log/colcon-build.txt)" >&2
  exit 1
fi
echo "setup: ready ($MODE). Shell: source .venv/bin/activate && source install/setup.bash"
