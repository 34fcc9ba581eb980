# Source me (bash):  source scripts/env.sh
# Puts the project venv, the ROS 2 Jazzy install (wheels in the venv, or a sourced system
# Jazzy) and ros_ws/install on the path, and keeps DDS discovery on this machine unless
# you chose otherwise (set ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET before sourcing for a
# real robot network). `--no-workspace` skips ros_ws/install (used while building it).
_rs_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_rs_venv="$_rs_root/.venv"
if [ ! -x "$_rs_venv/bin/python" ]; then
  echo "env.sh: no venv at $_rs_venv; run scripts/setup.sh first" >&2
  return 1 2>/dev/null || exit 1
fi
export ROLESWITCH_ROOT="$_rs_root"
export VIRTUAL_ENV="$_rs_venv"
case ":$PATH:" in *":$_rs_venv/bin:"*) ;; *) export PATH="$_rs_venv/bin:$PATH";; esac

if [ "${ROS_DISTRO:-}" != "jazzy" ] || [ -z "${AMENT_PREFIX_PATH:-}" ]; then
  # ROS from PyPI wheels: the venv is the install prefix.
  export ROS_DISTRO=jazzy
  export ROS_VERSION=2
  export ROS_PYTHON_VERSION=3
  case ":${AMENT_PREFIX_PATH:-}:" in *":$_rs_venv:"*) ;;
    *) export AMENT_PREFIX_PATH="$_rs_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}";; esac
  case ":${CMAKE_PREFIX_PATH:-}:" in *":$_rs_venv:"*) ;;
    *) export CMAKE_PREFIX_PATH="$_rs_venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}";; esac
fi

# Discovery stays on loopback unless the user asked otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
unset ROS_LOCALHOST_ONLY
# numba's on-disk kernel cache lives in the work tree (git-ignored), not in site-packages.
export NUMBA_CACHE_DIR="${NUMBA_CACHE_DIR:-$_rs_root/.cache/numba}"

if [ "${1:-}" != "--no-workspace" ] && [ -f "$_rs_root/ros_ws/install/local_setup.bash" ]; then
  # colcon's scripts read unset variables; relax nounset while sourcing them.
  case $- in *u*) _rs_u=1; set +u;; *) _rs_u=0;; esac
  # shellcheck disable=SC1091
  COLCON_CURRENT_PREFIX="$_rs_root/ros_ws/install" . "$_rs_root/ros_ws/install/local_setup.bash"
  [ $_rs_u = 1 ] && set -u
  unset _rs_u
fi

# `ros2 run` when a real ros2 CLI exists, else the project's launcher (same contract).
rs_run() {
  if command -v ros2 >/dev/null 2>&1; then ros2 run "$@"; else "$ROLESWITCH_ROOT/scripts/rs-run" "$@"; fi
}
unset _rs_root _rs_venv
