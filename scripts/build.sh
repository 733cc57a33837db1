#!/usr/bin/env bash
# colcon build of every package under src/, skipped when nothing changed.
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$top"
# where ROS comes from, as scripts/env.sh decides it (env.sh itself is sourced only when
# a build is needed: sourcing the workspace overlay costs ~0.1 s of every ./skintrace)
if [ -f /opt/ros/jazzy/setup.bash ]; then ros_source=apt; else ros_source=pip; fi
stamp="$top/install/.skintrace-build"
want="$( (find src -type f \( -name '*.msg' -o -name '*.srv' -o -name 'CMakeLists.txt' -o -name 'package.xml' -o -name 'setup.py' -o -name 'setup.cfg' -o -name '*.launch.yaml' \) -print0 | sort -z | xargs -0 sha256sum; find src -name '__init__.py' | sort; sha256sum scripts/direct_scripts.py; find config \( -name '*.yaml' -o -name '*.xml' \) | sort; echo "$ros_source") | sha256sum | cut -d' ' -f1)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  touch "$stamp"   # up to date as of now (./skintrace compares modification times first)
  # sources changed since the last build (a pull, a merge): their .pyc too, when Python
  # does not write them itself (see the byte-compile step below)
  if [ -n "${PYTHONDONTWRITEBYTECODE:-}" ] && [ -x "$top/.venv/bin/python" ]; then
    "$top/.venv/bin/python" -m compileall -q -j 0 src/*/skintrace_* > /dev/null 2>&1 || true
  fi
  exit 0
fi
set +u; source scripts/env.sh; set -u
command -v colcon >/dev/null 2>&1 || { echo "skintrace build: colcon not found (run make bootstrap)" >&2; exit 1; }
echo "skintrace build: colcon build (ROS from $SKINTRACE_ROS_SOURCE)"
# Python packages are installed as symlinks, so edits to .py files need no rebuild.
mkdir -p "$top/log"
colcon --log-base "$top/log" build --base-paths src --build-base "$top/build" --install-base "$top/install" \
  --symlink-install --event-handlers console_cohesion- --cmake-args -DBUILD_TESTING=OFF -Wno-dev \
  > "$top/log/build.out" 2>&1 || { mkdir -p "$top/log"; tail -40 "$top/log/build.out" >&2; echo "skintrace build: colcon build failed (full log: log/build.out)" >&2; exit 1; }
# Node executables as direct-import launchers (no importlib.metadata scan before the
# node takes its stop signals over: scripts/direct_scripts.py)
python "$top/scripts/direct_scripts.py" "$top/install" "$top/build" || exit 1
# Byte-compile the symlinked Python sources (src/*/__pycache__, git-ignored) so that a
# process started with PYTHONDONTWRITEBYTECODE=1 does not compile every project module
# on every start (~0.1 s per process here); Python recompiles a file edited later in
# memory, so a stale .pyc costs time, never correctness.
python -m compileall -q -j 0 src/*/skintrace_* > /dev/null 2>&1 || true
echo "$want" > "$stamp"
echo "skintrace build: done"
