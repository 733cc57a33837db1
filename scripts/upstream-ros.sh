#!/usr/bin/env bash
# Install the upstream ROS 2 command-line and launch tools (ros2 launch, launch_testing,
# ros2 param/topic/node, ...) from a folder of their sources into build/upstream-ros, for
# testing against the real tools on a pip-installed ROS:
#
#   scripts/upstream-ros.sh SOURCES      (what `make test UPSTREAM_ROS=SOURCES` runs)
#
# SOURCES holds the tools' sources and an `install.sh VENV PREFIX` that pip-installs them
# into VENV. VENV here is build/upstream-ros/venv, an overlay venv that sees the project's
# .venv (a .pth file) and receives the tools itself: .venv and the sources stay untouched.
# Prints the overlay's bin folder on the last line. Idempotent (install.sh keeps a stamp).
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
src="$(cd "${1:?usage: upstream-ros.sh SOURCES}" && pwd)"
[ -x "$src/install.sh" ] || { echo "upstream-ros: $src has no install.sh" >&2; exit 2; }
prefix="$top/build/upstream-ros"
venv="$prefix/venv"
base="$top/.venv"
base_site="$("$base/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
if [ ! -x "$venv/bin/python" ]; then
  mkdir -p "$prefix"
  "$base/bin/python" -m venv --without-pip "$venv"
fi
site="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
base_prefix="$(cd "$base" && pwd -P)"
# one line: the project's venv as a site dir, its .pth files included; its ROS wheel
# bootstrapper (LD_LIBRARY_PATH, then a re-exec) computes its paths from sys.prefix, so that
# is the project's venv while its .pth files run
printf "import sys, site; _p = sys.prefix; sys.prefix = '%s'; site.addsitedir('%s'); sys.prefix = _p\n" \
  "$base_prefix" "$base_site" > "$site/skintrace-base-venv.pth"
set +u
# shellcheck disable=SC1091
source "$top/scripts/env.sh"
set -u
"$src/install.sh" "$venv" "$prefix" >&2
echo "$venv/bin"
