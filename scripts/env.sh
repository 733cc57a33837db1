# Source me: the skintrace environment (ROS from apt or the venv, workspace overlay).
# Usage: source scripts/env.sh   (bash)
_st_top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# Fast DDS: asks for UDPv4 only. Under ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST the
# Jazzy rmw_fastrtps adds its own shared-memory transport after loading the profile,
# so the participants do open /dev/shm/fastrtps_* files; the files a killed process
# left are removed when a run starts (skintrace_bringup/shm.py; docs/setup.md, Transports).
export FASTDDS_BUILTIN_TRANSPORTS="${FASTDDS_BUILTIN_TRANSPORTS:-UDPv4}"
# Fast DDS profile (config/fastdds.xml): a 50 ms heartbeat, so that a node's wait for
# its last samples to be acknowledged before exit ends in a round trip, not in 0-3 s.
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_st_top/config/fastdds.xml}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
if [ -f /opt/ros/jazzy/setup.bash ]; then
  export SKINTRACE_ROS_SOURCE=apt
  # shellcheck disable=SC1091
  source /opt/ros/jazzy/setup.bash
  export PATH="$_st_top/.venv/bin:$PATH"
else
  export SKINTRACE_ROS_SOURCE=pip
  export PATH="$_st_top/.venv/bin:$PATH"
  export AMENT_PREFIX_PATH="$_st_top/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
  export CMAKE_PREFIX_PATH="$_st_top/.venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
fi
# The workspace overlay. With the PyPI wheels, what install/setup.bash (and the wheels'
# interpreter re-exec, see scripts/overlay-env.sh) add is cached in
# install/.skintrace-env.bash, keyed by the build and bootstrap stamps; sourcing that
# needs no process (sourcing install/setup.bash starts a Python, ~0.1-0.2 s of every
# ./skintrace call). Without the stamps, with ROS from apt, or with
# SKINTRACE_NO_ENV_CACHE=1: install/setup.bash.
_st_prepend() {   # _st_prepend NAME VALUE: VALUE first in the colon list NAME unless it is
  local _st_cur="${!1-}"   # in it already (colcon's prepend-non-duplicate)
  case ":$_st_cur:" in
    *":$2:"*) ;;
    *) export "$1=$2${_st_cur:+:$_st_cur}" ;;
  esac
}
_st_overlay_cached() {
  local cache="$_st_top/install/.skintrace-env.bash" build_stamp venv_stamp key first
  [ "$SKINTRACE_ROS_SOURCE" = pip ] && [ -z "${SKINTRACE_NO_ENV_CACHE:-}" ] \
    && [ -f "$_st_top/install/.skintrace-build" ] \
    && [ -f "$_st_top/.venv/.skintrace-bootstrap" ] || return 1
  read -r build_stamp < "$_st_top/install/.skintrace-build" || return 1
  read -r venv_stamp < "$_st_top/.venv/.skintrace-bootstrap" || return 1
  key="# overlay-env 1 $build_stamp $venv_stamp"
  if ! { [ -f "$cache" ] && read -r first < "$cache" && [ "$first" = "$key" ]; }; then
    { echo "$key" && env -i HOME="${HOME:-/}" PATH="$PATH" bash "$_st_top/scripts/overlay-env.sh" \
        "$_st_top"; } > "$cache.${BASHPID:-$$}" 2>/dev/null && mv -f "$cache.${BASHPID:-$$}" "$cache" \
      || { rm -f "$cache.${BASHPID:-$$}"; return 1; }
  fi
  # shellcheck disable=SC1090
  source "$cache"
}
# SKINTRACE_NO_OVERLAY=1: no workspace overlay (make test installs the upstream tools
# while colcon builds the workspace: a half-written install/ must not be sourced)
if [ -z "${SKINTRACE_NO_OVERLAY:-}" ] && [ -f "$_st_top/install/setup.bash" ] && ! _st_overlay_cached; then
  # shellcheck disable=SC1091
  source "$_st_top/install/setup.bash" 2>/dev/null
fi
unset -f _st_prepend _st_overlay_cached
export SKINTRACE_TOP="$_st_top"
unset _st_top
