#!/usr/bin/env bash
# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
#
# Run by tools/bootstrap.sh (after the venv step) when no ROS 2 Jazzy is sourced: builds
# the upstream Jazzy packages that have no wheel (tf2_ros_py, nav2_msgs, bondpy,
# launch_ros, ros2launch, ros2cli and its verbs, ...) from the read-only sources in
# ../shared/ros-jazzy-src, against the wheels of requirements-ros-build.txt, into
# install-ros/ (build files in build/ros-src/). Done once: skipped while the sources, the
# pinned wheels, this script and the venv are unchanged. On a Jazzy machine rosdep
# installs these packages instead.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SRC="$(dirname "$ROOT")/shared/ros-jazzy-src"
VENV="$ROOT/.venv"
BUILD_BASE=build/ros-src
INSTALL_BASE=install-ros
STAMP="$VENV/.ros-sources-stamp"  # in the venv: a new venv (new CMake files) builds again

if [ ! -d "$SRC" ]; then
  echo "[bootstrap] $SRC is missing: the ROS 2 packages that have no wheel are built from it" >&2
  exit 1
fi

inputs_stamp() {
  {
    (cd "$SRC" && find . -type f -print0 | LC_ALL=C sort -z | xargs -0 sha256sum)
    sha256sum requirements-ros-build.txt tools/build_ros_sources.sh tools/rosidl_c_only.cmake
  } | sha256sum | cut -d' ' -f1
}
up_to_date() {
  [ -f "$INSTALL_BASE/local_setup.bash" ] && [ "$(cat "$STAMP" 2>/dev/null)" = "$stamp_value" ]
}
stamp_value="$(inputs_stamp)"
if up_to_date; then
  exit 0
fi

# One build at a time (two tools/test runs may start together): the second one waits.
mkdir -p build
exec 9>build/.ros-sources.lock
if command -v flock >/dev/null && ! flock -n 9; then
  echo "[bootstrap] waiting for another build of the ROS 2 sources" >&2
  flock 9
  if up_to_date; then
    exit 0
  fi
fi

echo "[bootstrap] building the ROS 2 packages that have no wheel (one-time, a few minutes)" >&2
start=$SECONDS
export PATH="$VENV/bin:$PATH"  # the venv's cmake, ninja and colcon
"$VENV/bin/python" -m pip install --quiet -r requirements-ros-build.txt

# The message wheels' exported CMake files name the include directories of the machine
# they were built on (manylinux's /opt/python/cp311-cp311/...): point them at this
# interpreter's and this numpy's, or CMake refuses every generated Python target.
"$VENV/bin/python" - <<'PYTHON'
import glob
import re
import sys
import sysconfig

import numpy

paths = [
    (re.compile(r'/opt/python/[^/;"]+/lib/python3\.\d+/site-packages/numpy/_core/include'),
     numpy.get_include()),
    (re.compile(r'/opt/python/[^/;"]+/include/python3\.\d+'), sysconfig.get_paths()['include']),
]
for name in glob.glob(f'{sys.prefix}/share/*/cmake/*.cmake'):
    with open(name) as f:
        text = f.read()
    new = text
    for pattern, path in paths:
        new = pattern.sub(path, new)
    if new != text:
        with open(name, 'w') as f:
            f.write(new)
PYTHON

rm -rf "$BUILD_BASE" "$INSTALL_BASE" "$STAMP"
mkdir -p "$BUILD_BASE"
export CMAKE_PREFIX_PATH="$VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
# colcon gives each package's build -jN -lN, and the load limit serialises a build on a
# busy machine; with -j in MAKEFLAGS it leaves the job count to ninja (cores + 2).
export MAKEFLAGS="-j$(nproc)"
# CMAKE_BUILD_TYPE=None: no optimisation flags, as every package but nav2_msgs (which
# picks Release when none is given) gets by default: generated code compiles 1.5-2x
# faster at -O0. tools/rosidl_c_only.cmake: no C++ message code (see there).
colcon --log-base "$BUILD_BASE/log" build --base-paths "$SRC" \
  --build-base "$BUILD_BASE" --install-base "$INSTALL_BASE" \
  --parallel-workers "$(nproc)" --event-handlers console_direct- console_cohesion- \
  --cmake-args -G Ninja -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=None \
  -DPython3_EXECUTABLE="$VENV/bin/python" -DCMAKE_PROJECT_INCLUDE="$ROOT/tools/rosidl_c_only.cmake" \
  >"$BUILD_BASE/colcon.log" 2>&1 || { tail -n 60 "$BUILD_BASE/colcon.log" >&2; exit 1; }
echo "$stamp_value" > "$STAMP"
echo "[bootstrap] built them in $((SECONDS - start)) s (log: $BUILD_BASE/colcon.log)" >&2
