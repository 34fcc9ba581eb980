#!/usr/bin/env bash
# One physical Pioneer2-DXE's nodes, without the simulator: blob_detector, trigger_node,
# role_selector and behaviour in the robot's namespace, fed by the robot's own drivers.
#
#   scripts/robot.sh [--ns /robot1] [--index 1] [--policy FILE] [--learning false]
#                    [--driver p2os|rosaria] [--camera TOPIC] [--params FILE]
#                    [--save FILE] [--checkpoint-every N]
#
# Learning on the robot (--learning true --save FILE): the table, trial and random stream
#   are saved to FILE every N decisions (--checkpoint-every, default 25), at every trial end
#   (operator.sh key T tells every robot's learner) and at shutdown. Rerun the same command
#   after a crash: an existing FILE is the checkpoint it resumes from (it says so).
#
# --driver p2os (default): p2os2 already uses our names (cmd_vel, pose, sonar/cloud).
# --driver rosaria: cmd_vel, pose and sonar/cloud are remapped to RosAria/cmd_vel,
#   RosAria/pose and RosAria/sonar_pointcloud2.
# --camera TOPIC: the image topic of your camera driver (default camera/image_raw; its
#   camera_info is expected beside it). The electromagnet listens on `electromagnet`
#   (std_msgs/Bool): wire a relay node to it. See docs/HOWTO.md "Run on a real robot".
# Discovery: LOCALHOST unless you export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET before.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
NS=/robot1; INDEX=1; POLICY=""; LEARNING=false; DRIVER=p2os; CAMERA=camera/image_raw; SAVE=""; EVERY=25
PARAMS="$ROOT/ros_ws/src/roleswitch_robot/roleswitch_robot/config/robot.yaml"
while [ $# -gt 0 ]; do
  case "$1" in
    --ns) NS="$2"; shift 2 ;;
    --index) INDEX="$2"; shift 2 ;;
    --policy) POLICY="$2"; shift 2 ;;
    --learning) LEARNING="$2"; shift 2 ;;
    --driver) DRIVER="$2"; shift 2 ;;
    --camera) CAMERA="$2"; shift 2 ;;
    --params) PARAMS="$2"; shift 2 ;;
    --save) SAVE="$2"; shift 2 ;;
    --checkpoint-every) EVERY="$2"; shift 2 ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) echo "robot.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if [ -n "$POLICY" ] && [ ! -f "$POLICY" ]; then echo "robot.sh: no policy file '$POLICY'" >&2; exit 2; fi
# shellcheck source=/dev/null
source "$ROOT/scripts/env.sh"
if command -v ros2 >/dev/null 2>&1; then RUN=(ros2 run); else RUN=("$ROOT/scripts/rs-run"); fi
case "$DRIVER" in
  p2os) REMAP=() ;;
  rosaria) REMAP=(-r cmd_vel:=RosAria/cmd_vel -r pose:=RosAria/pose -r sonar/cloud:=RosAria/sonar_pointcloud2) ;;
  *) echo "robot.sh: --driver must be p2os or rosaria, got '$DRIVER'" >&2; exit 2 ;;
esac
CAM_INFO="${CAMERA%/*}/camera_info"
COMMON=(--ros-args -r "__ns:=$NS" --params-file "$PARAMS" -p "robot_index:=$INDEX")
PIDS=()
stop_all() {
  trap - INT TERM EXIT
  for pid in "${PIDS[@]}"; do kill -INT -- "-$pid" 2>/dev/null || true; done
  sleep 1
  for pid in "${PIDS[@]}"; do kill -KILL -- "-$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap stop_all INT TERM EXIT
case "$EVERY" in ''|*[!0-9]*) echo "robot.sh: --checkpoint-every must be a number >= 0, got '$EVERY'" >&2; exit 2 ;; esac
RS=("${COMMON[@]}" -p "learning:=$LEARNING")
if [ -n "$SAVE" ]; then
  RS+=(-p "save_path:=$SAVE" -p "checkpoint_every:=$EVERY")
  if [ -f "$SAVE" ] && [ "$LEARNING" = true ]; then
    echo "robot.sh: $SAVE exists: resuming from it (its table, trial, decisions and random stream)"
    POLICY="$SAVE"
  fi
fi
[ -n "$POLICY" ] && RS+=(-p "policy:=$POLICY")
setsid "${RUN[@]}" roleswitch_robot blob_detector "${COMMON[@]}" -r "camera/image_raw:=$CAMERA" \
  -r "camera/camera_info:=$CAM_INFO" & PIDS+=("$!")
setsid "${RUN[@]}" roleswitch_robot trigger_node "${COMMON[@]}" & PIDS+=("$!")
setsid "${RUN[@]}" roleswitch_robot role_selector "${RS[@]}" & PIDS+=("$!")
setsid "${RUN[@]}" roleswitch_robot behaviour "${COMMON[@]}" -p self_report_events:=true "${REMAP[@]}" & PIDS+=("$!")
echo "robot.sh: $NS up (PIDs ${PIDS[*]}), driver $DRIVER; Ctrl-C stops it"
wait
