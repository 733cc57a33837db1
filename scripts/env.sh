# Source me: the skintrace environment (ROS from apt or the venv, workspace overlay).
# Usage: source scripts/env.sh   (bash)
_st_top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# Fast DDS: loopback UDP only, no shared-memory transport. SHM segments left in
# /dev/shm by a killed or hung process broke later participants here ("Failed
# init_port ... open_and_lock_file failed" on stdout, best-effort samples lost for
# seconds); lockstep throughput over loopback UDP is no lower than with SHM
# (BENCHMARKS.md, bench/bench_graph.py).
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
if [ -f "$_st_top/install/setup.bash" ]; then
  # shellcheck disable=SC1091
  source "$_st_top/install/setup.bash" 2>/dev/null
fi
export SKINTRACE_TOP="$_st_top"
unset _st_top
