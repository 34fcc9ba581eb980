#!/usr/bin/env bash
# One-command setup: project venv, pinned dependencies, CMake fix-up of the ROS wheels,
# colcon build of ros_ws. Idempotent: a second run with nothing changed does nothing.
#   scripts/setup.sh            # set up / bring up to date
#   scripts/setup.sh --force    # reinstall and rebuild even if the stamps say up to date
# With a system ROS 2 Jazzy sourced (ROS_DISTRO=jazzy, /opt/ros/jazzy), the venv sees the
# system packages and the ros-jazzy-* wheels are not installed.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$PWD
VENV="$ROOT/.venv"
FORCE=0
[ "${1:-}" = "--force" ] && FORCE=1

die() { echo "setup: $*" >&2; exit 1; }
say() { echo "setup: $*"; }

# --- prerequisites: one clear line each, before anything can fail obscurely ---------
PY=${PYTHON:-python3}
command -v "$PY" >/dev/null 2>&1 || die "no python3 found: install Python 3.11-3.12 (Debian: apt-get install python3 python3-venv python3-dev)"
"$PY" -c 'import sys; sys.exit(0 if (3,11) <= sys.version_info[:2] <= (3,12) else 1)' \
  || die "$("$PY" -V 2>&1) is not supported: the ROS 2 Jazzy wheels exist for Python 3.10-3.12 and the pinned numpy and matplotlib need 3.11 or newer"
"$PY" -c 'import venv, ensurepip' 2>/dev/null || die "python venv support is missing: apt-get install python3-venv"
command -v cmake >/dev/null 2>&1 || die "cmake not found: apt-get install cmake"
command -v cc >/dev/null 2>&1 || command -v gcc >/dev/null 2>&1 || die "no C compiler found: apt-get install build-essential"
command -v c++ >/dev/null 2>&1 || command -v g++ >/dev/null 2>&1 || die "no C++ compiler found: apt-get install g++"
"$PY" - <<'PYEOF' || die "Python headers are missing: apt-get install python3-dev"
import sysconfig, os, sys
sys.exit(0 if os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")) else 1)
PYEOF

# A sourced system Jazzy is a prefix on AMENT_PREFIX_PATH, other than ours, that has its
# own setup files (e.g. /opt/ros/jazzy).
SYSTEM_ROS=0
if [ "${ROS_DISTRO:-}" = "jazzy" ]; then
  IFS=: read -r -a _prefixes <<< "${AMENT_PREFIX_PATH:-}"
  for p in "${_prefixes[@]}"; do
    case "$p" in "$VENV"|"$ROOT"/ros_ws/install*|"") continue;; esac
    if [ -f "$p/local_setup.bash" ] || [ -f "$p/setup.bash" ]; then
      SYSTEM_ROS=1; say "building against the sourced system ROS 2 Jazzy ($p)"; break
    fi
  done
fi

# --- venv + pinned dependencies (skipped when the requirements did not change) -------
REQS=(requirements.txt)
[ $SYSTEM_ROS = 0 ] && REQS+=(requirements-ros.txt)
req_hash=$(cat "${REQS[@]}" | sha256sum | cut -d' ' -f1)-$SYSTEM_ROS
if [ ! -x "$VENV/bin/python" ]; then
  say "creating $VENV"
  if [ $SYSTEM_ROS = 1 ]; then "$PY" -m venv --system-site-packages "$VENV"; else "$PY" -m venv "$VENV"; fi
fi
if [ $FORCE = 1 ] || [ "$(cat "$VENV/.roleswitch-reqs" 2>/dev/null)" != "$req_hash" ]; then
  say "installing pinned dependencies (${REQS[*]}); this takes a few minutes the first time"
  "$VENV/bin/python" -m pip install --disable-pip-version-check -q "${REQS[@]/#/-r}" \
    || die "pip install failed (see above)"
  echo "$req_hash" > "$VENV/.roleswitch-reqs"
  rm -f "$VENV/.roleswitch-build"   # new dependencies: rebuild the workspace
else
  say "dependencies up to date"
fi

# --- CMake fix-up: the wheels' exports name the wheel builder's Python paths ----------
if [ $SYSTEM_ROS = 0 ]; then
  "$VENV/bin/python" "$ROOT/scripts/fix_cmake_exports.py" "$VENV"
fi

# --- colcon build (skipped when no source file changed since the last good build) -----
src_hash=$( { find ros_ws/src -type f -not -name '*.pyc' -not -path '*/__pycache__/*' -print0 \
              | sort -z | xargs -0 sha256sum; echo "$req_hash"; } | sha256sum | cut -d' ' -f1)
if [ $FORCE = 1 ] || [ "$(cat "$VENV/.roleswitch-build" 2>/dev/null)" != "$src_hash" ] \
   || [ ! -f ros_ws/install/local_setup.bash ]; then
  say "building ros_ws with colcon"
  (
    # shellcheck disable=SC1091
    . "$ROOT/scripts/env.sh" --no-workspace
    cd ros_ws
    # our TFMessage-only tf2_msgs stands in only where no real one is installed
    skip=()
    if "$VENV/bin/python" -c 'import tf2_msgs.msg' 2>/dev/null; then skip=(--packages-skip tf2_msgs); fi
    colcon build --symlink-install --event-handlers console_cohesion- summary- "${skip[@]}" \
      --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VENV/bin/python" \
      > "$ROOT/ros_ws/build.log" 2>&1 \
      || { tail -n 40 "$ROOT/ros_ws/build.log" >&2; echo "setup: colcon build failed; full log in ros_ws/build.log" >&2; exit 1; }
  )
  echo "$src_hash" > "$VENV/.roleswitch-build"
  say "built: $(ls ros_ws/install | grep -v -E '\.(sh|bash|zsh|ps1|py)$|COLCON_IGNORE|_local_setup' | tr '\n' ' ')"
else
  say "workspace up to date"
fi
say "done. Use it with:  source scripts/env.sh"
