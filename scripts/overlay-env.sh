#!/usr/bin/env bash
# Usage: scripts/overlay-env.sh TOP   (run by scripts/env.sh, in an empty environment)
#
# Prints, as bash lines for scripts/env.sh, what two slow steps add to the
# environment, so that env.sh can apply it without running them on every call:
#
# - the colcon workspace overlay, TOP/install/setup.bash (it starts a Python
#   process to order the packages, ~0.1 s): one `_st_prepend NAME VALUE` line per
#   entry it prepends to a colon-separated variable (AMENT_PREFIX_PATH, PYTHONPATH,
#   LD_LIBRARY_PATH, ...), last entry first;
# - the ROS 2 PyPI wheels' start-up hook (ros_wheels_bootstrapper.pth in the venv):
#   every venv Python computes the wheels' library folders and re-executes itself
#   with them on LD_LIBRARY_PATH and _ROS_WHEELS_BOOTSTRAP_COMPLETE=1 (a second
#   interpreter start, ~0.05-0.1 s); the same folders and the same guard, set once
#   here, make it start once.
#
# Exit code non-zero (and nothing usable printed) when the overlay does something
# this cannot express as prepends; env.sh then sources install/setup.bash itself.
set -euo pipefail
top="$1"
declare -A before
while IFS= read -r -d '' kv; do before[${kv%%=*}]="${kv#*=}"; done < <(env -0)

set +u
# shellcheck disable=SC1091
source "$top/install/setup.bash" >/dev/null 2>&1
set -u

emit() {   # emit NAME 'a:b:c' -> prepend lines, c first, so that a ends up first
  local name="$1" parts i
  IFS=: read -r -a parts <<< "$2"
  for ((i = ${#parts[@]} - 1; i >= 0; i--)); do
    [ -n "${parts[i]}" ] && printf '_st_prepend %s %q\n' "$name" "${parts[i]}"
  done
  return 0
}

while IFS= read -r -d '' kv; do
  name="${kv%%=*}"
  new="${kv#*=}"
  case "$name" in _|SHLVL|PWD|OLDPWD) continue ;; esac
  old="${before[$name]-}"
  [ "$new" = "$old" ] && continue
  if [ -n "$old" ]; then
    case "$new" in
      *":$old") new="${new%":$old"}" ;;
      *) echo "overlay-env: $name is not extended by prepending" >&2; exit 1 ;;
    esac
  fi
  emit "$name" "$new"
done < <(env -0)

py="$top/.venv/bin/python"
if [ -x "$py" ] && ros_ld="$(_ROS_WHEELS_BOOTSTRAP_COMPLETE=1 LD_LIBRARY_PATH='' "$py" -c \
    'import ros_wheels_bootstrapper as b; print(b.get_ros_paths())' 2>/dev/null)"; then
  # its folders in a fixed order (it keeps them in a set)
  emit LD_LIBRARY_PATH "$(tr ':' '\n' <<< "$ros_ld" | sort | tr '\n' ':')"
  echo 'export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1'
fi
