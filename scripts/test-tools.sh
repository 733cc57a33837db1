#!/usr/bin/env bash
# Test-only system tools the suite uses beside the Python stack: mbpoll (Debian package
# mbpoll), an independent Modbus TCP master the field tests read the simulated device
# with. Installed with apt-get when missing and this runs as root; otherwise one line
# names the package (the tests that need it then skip, or fail under
# SKINTRACE_REQUIRE_ROS=1, as in CI).
set -uo pipefail
command -v mbpoll >/dev/null 2>&1 && exit 0
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  mkdir -p "$top/build"
  echo "skintrace test tools: installing mbpoll (apt-get; log: build/apt-mbpoll.log)"
  if { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends mbpoll; } \
      > "$top/build/apt-mbpoll.log" 2>&1 && command -v mbpoll >/dev/null 2>&1; then
    exit 0
  fi
  echo "skintrace test tools: apt-get could not install mbpoll (build/apt-mbpoll.log)" >&2
fi
echo "skintrace test tools: mbpoll not installed: install the Debian package mbpoll (apt-get install mbpoll)" >&2
exit 0
