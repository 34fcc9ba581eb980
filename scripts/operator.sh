#!/usr/bin/env bash
# The operator console: the paper's human at a terminal. Drives the enemy on
# /enemy/cmd_vel (world_sim with --enemy teleop, or a real AmigoBot's driver), places and
# removes the dead-robot pole, resets the world, shows a live status line.
#
#   scripts/operator.sh [--speed 0.2] [--pole X Y] [--robots robot1,robot2] [-- ROS_ARGS...]
#
# Keys: u i o / j k l / m , . drive (k or space stops), q z w x e c speeds, p pole,
# R reset, h help, Ctrl-C quits (the enemy is stopped first).
# Discovery: LOCALHOST unless you export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET before.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PARAMS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --speed) PARAMS+=(-p "speed:=$2"); shift 2 ;;
    --pole) PARAMS+=(-p "pole_x:=$2" -p "pole_y:=$3"); shift 3 ;;
    --robots) PARAMS+=(-p "robots:=[${2//,/, }]"); shift 2 ;;
    --) shift; break ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "operator.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
# shellcheck source=/dev/null
source "$ROOT/scripts/env.sh"
if command -v ros2 >/dev/null 2>&1; then RUN=(ros2 run); else RUN=("$ROOT/scripts/rs-run"); fi
exec "${RUN[@]}" roleswitch_sim operator --ros-args "${PARAMS[@]}" "$@"
