#!/usr/bin/env bash
# Bring up the simulator and N robots, every node with `ros2 run` (or scripts/rs-run) in
# its robot's namespace. Ctrl-C stops exactly the processes this script started.
#
#   scripts/sim.sh [--map lab] [--robots 2] [--policy DIR|FILE_PREFIX|none] [--learning true|false]
#                  [--mode lockstep|realtime] [--rate 10] [--seed 1] [--enemy scripted|teleop]
#                  [--out DIR] [--record FILE.mcap] [--time-limit S] [--max-iterations N]
#                  [--exit-on-finish] [--composed] [--perception camera|geometric|camera_sensor]
#                  [--controller qlearn|handcoded|fixed] [--trace FILE.npz] [--lockstep-timeout S]
#                  [--camera-model NAME] [--trials T] [--save DIR] [--resume] [--executor single|events]
#                  [--detector-floor PX]
#
# --composed runs each robot's four nodes in one process (roleswitch_robot robot_stack):
# the same nodes and topics, 1 + N processes instead of 1 + 4N (6 robots on 2 cores).
# --policy DIR loads DIR/<map>_robot<N>.yaml for robot N when it exists (else a fresh table).
# --perception geometric: world_sim publishes each robot's blobs from the engine's own
#   geometric sensor (no images, no blob_detector); in lockstep the run is then the
#   engine's run of the same world, bit for bit (`divergence compare` checks a --trace).
# --perception camera_sensor: the same from the engine's camera sensor (what the camera path
#   reads, world/camera_sensor.py) for --camera-model (ideal by default).
# --controller: who picks the roles (qlearn: each robot's Q-learner; handcoded: the
#   paper's homogeneous switcher; fixed: FORAGER).
# --camera-model NAME: render through a real camera's degradations (e.g. real_camera;
#   roleswitch_sim.vision.camera_model.WORST).
# --detector-floor PX: each blob_detector refuses poles narrower than PX in the image, from
#   their read range (its parameter min_width_px; 0 by default: none; the written
#   alternative of docs/PERFORMANCE.md §3 is 4 for the real camera).
# --trials T: learn on the graph (lockstep): T trials, trial t in episode t + 1 of the
#   world (the engine's training), every robot keeping its table; one line per trial in
#   world_sim's log, OUT/curve.{csv,json,png}. --save DIR: each robot's table is saved to
#   DIR/<map>_robot<N>.yaml after every trial and at the end (atomic), and every process
#   checkpoints at every trial boundary in DIR/checkpoints/trial_K/ (tables, trial
#   counters, random streams, the curve so far). --resume: go on from the last complete
#   checkpoint there (after a crash or Ctrl-C; a torn file is named and skipped).
# --executor: the rclpy executor every process spins (ROLESWITCH_EXECUTOR): events (the
#   default), its EventsExecutor; single, its SingleThreadedExecutor, which takes about
#   twice the CPU in a composed robot process at 10 Hz (docs/PERFORMANCE.md §4).
# --lockstep-timeout: step without a robot's answer after this long (0.5 s; a loaded
#   machine may need more to keep a run reproducible: its summary counts the timeouts).
# The robots get the map's robot parameters (`roleswitch_sim robot_params`: the engine's
# robot for that map) over robot.yaml. Logs go to OUT/logs (default OUT: sim_out).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
MAP=lab; ROBOTS=2; POLICY=none; LEARNING=true; MODE=lockstep; RATE=10; SEED=1; ENEMY=scripted
OUT=sim_out; RECORD=""; TIME_LIMIT=0; MAX_ITERATIONS=1000000; EXIT_ON_FINISH=false; COMPOSED=false
PERCEPTION=camera; CONTROLLER=qlearn; TRACE=""; LOCKSTEP_TIMEOUT=0.5; CAMERA_MODEL=""; TRIALS=0; SAVE=""; RESUME=false
EXECUTOR="${ROLESWITCH_EXECUTOR:-events}"; DETECTOR_FLOOR=""
while [ $# -gt 0 ]; do
  case "$1" in
    --map) MAP="$2"; shift 2 ;;
    --robots) ROBOTS="$2"; shift 2 ;;
    --policy) POLICY="$2"; shift 2 ;;
    --learning) LEARNING="$2"; shift 2 ;;
    --mode) MODE="$2"; shift 2 ;;
    --rate) RATE="$2"; shift 2 ;;
    --seed) SEED="$2"; shift 2 ;;
    --enemy) ENEMY="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --record) RECORD="$2"; shift 2 ;;
    --time-limit) TIME_LIMIT="$2"; shift 2 ;;
    --max-iterations) MAX_ITERATIONS="$2"; shift 2 ;;
    --exit-on-finish) EXIT_ON_FINISH=true; shift ;;
    --composed) COMPOSED=true; shift ;;
    --perception) PERCEPTION="$2"; shift 2 ;;
    --controller) CONTROLLER="$2"; shift 2 ;;
    --trace) TRACE="$2"; shift 2 ;;
    --lockstep-timeout) LOCKSTEP_TIMEOUT="$2"; shift 2 ;;
    --camera-model) CAMERA_MODEL="$2"; shift 2 ;;
    --trials) TRIALS="$2"; shift 2 ;;
    --save) SAVE="$2"; shift 2 ;;
    --resume) RESUME=true; shift ;;
    --executor) EXECUTOR="$2"; shift 2 ;;
    --detector-floor) DETECTOR_FLOOR="$2"; shift 2 ;;
    -h|--help) sed -n '2,41p' "$0"; exit 0 ;;
    *) echo "sim.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$ROBOTS" in ''|*[!0-9]*) echo "sim.sh: --robots must be a number, got '$ROBOTS'" >&2; exit 2 ;; esac
case "$PERCEPTION" in camera|geometric|camera_sensor) ;; *) echo "sim.sh: --perception must be camera, geometric or camera_sensor, got '$PERCEPTION'" >&2; exit 2 ;; esac
case "$CONTROLLER" in qlearn|handcoded|fixed) ;; *) echo "sim.sh: --controller must be qlearn, handcoded or fixed, got '$CONTROLLER'" >&2; exit 2 ;; esac
case "$EXECUTOR" in single|events) ;; *) echo "sim.sh: --executor must be single or events, got '$EXECUTOR'" >&2; exit 2 ;; esac
if [ -n "$DETECTOR_FLOOR" ]; then
  [[ "$DETECTOR_FLOOR" =~ ^[0-9]+(\.[0-9]*)?$ ]] \
    || { echo "sim.sh: --detector-floor must be a number >= 0 [px], got '$DETECTOR_FLOOR'" >&2; exit 2; }
  [[ "$DETECTOR_FLOOR" == *.* ]] || DETECTOR_FLOOR="$DETECTOR_FLOOR.0"   # a double parameter: 4 -> 4.0
fi
export ROLESWITCH_EXECUTOR="$EXECUTOR"
# shellcheck source=/dev/null
source "$ROOT/scripts/env.sh"
mkdir -p "$OUT/logs"
PARAMS="$ROOT/ros_ws/src/roleswitch_robot/roleswitch_robot/config/robot.yaml"
MAP_PARAMS="$OUT/robot_params.yaml"     # the map's robot, as the engine runs it
python -m roleswitch_sim.nodes.robot_params --map "$MAP" --out "$MAP_PARAMS" || exit 2
CKPT=""; FIRST_TRIAL=0
if [ "$TRIALS" != 0 ] && [ -n "$SAVE" ]; then CKPT="$SAVE/checkpoints"; fi
if [ "$RESUME" = true ]; then
  [ -n "$CKPT" ] || { echo "sim.sh: --resume needs --trials T and --save DIR (where the checkpoints are)" >&2; exit 2; }
  FIRST_TRIAL=$(python -m roleswitch_robot.checkpoint resume-point "$CKPT" --robots "$ROBOTS") || exit 2
  if [ "$FIRST_TRIAL" = 0 ]; then
    echo "sim.sh: no usable checkpoint in $CKPT: starting from trial 1" >&2
  elif [ "$FIRST_TRIAL" -ge "$TRIALS" ]; then
    echo "sim.sh: the checkpoints in $CKPT are at trial $((FIRST_TRIAL + 1)) of $TRIALS: nothing left to run" >&2; exit 2
  else
    echo "sim.sh: resuming from trial $((FIRST_TRIAL + 1)) of $TRIALS (checkpoint $CKPT/trial_$FIRST_TRIAL)"
  fi
fi
if command -v ros2 >/dev/null 2>&1; then RUN=(ros2 run); else RUN=("$ROOT/scripts/rs-run"); fi
PIDS=(); NAMES=()

start() {   # start NAME CMD...: one node, in its own process group, PID and name recorded
  local log="$OUT/logs/$1.log"
  NAMES+=("$1"); shift
  setsid "$@" >"$log" 2>&1 &
  PIDS+=("$!")
}

stop_all() {
  trap - INT TERM EXIT
  for pid in "${PIDS[@]}"; do kill -INT -- "-$pid" 2>/dev/null || true; done
  for _ in $(seq 50); do
    alive=0; for pid in "${PIDS[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ "$alive" = 0 ] && break; sleep 0.1
  done
  for pid in "${PIDS[@]}"; do kill -KILL -- "-$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap stop_all EXIT
trap 'stop_all; echo "sim.sh: stopped (interrupted)"; exit 130' INT TERM   # Ctrl-C: stop exactly what was started

SIM_ARGS=(-p "map:=$MAP" -p "robots:=$ROBOTS" -p "mode:=$MODE" -p "rate_hz:=$RATE" -p "seed:=$SEED"
          -p "enemy:=$ENEMY" -p "time_limit:=$TIME_LIMIT" -p "max_iterations:=$MAX_ITERATIONS" -p "exit_on_finish:=$EXIT_ON_FINISH" -p "out_dir:=$OUT"
          -p "perception:=$PERCEPTION" -p "lockstep_timeout:=$LOCKSTEP_TIMEOUT" -p "trials:=$TRIALS")
# (rcl refuses an empty `-p name:=`: the optional ones only when given)
[ -n "$TRACE" ] && SIM_ARGS+=(-p "trace_path:=$TRACE")
[ -n "$CAMERA_MODEL" ] && SIM_ARGS+=(-p "camera_model:=$CAMERA_MODEL")
[ -n "$CKPT" ] && SIM_ARGS+=(-p "checkpoint_dir:=$CKPT" -p "first_trial:=$FIRST_TRIAL")
start world_sim "${RUN[@]}" roleswitch_sim world_sim --ros-args "${SIM_ARGS[@]}"
SIM_PID="${PIDS[0]}"
if [ -n "$RECORD" ]; then
  start recorder "${RUN[@]}" roleswitch_sim recorder --ros-args -p "output:=$RECORD"
fi
for i in $(seq 1 "$ROBOTS"); do
  NS="/robot$i"
  COMMON=(--ros-args -r "__ns:=$NS" --params-file "$PARAMS" --params-file "$MAP_PARAMS" -p "seed:=$SEED"
          -p "robot_index:=$i")
  [ "$MODE" = lockstep ] && COMMON+=(-p "lockstep:=true")   # decide on one iteration's inputs: reproducible
  [ -n "$DETECTOR_FLOOR" ] && COMMON+=(-p "min_width_px:=$DETECTOR_FLOOR")   # declared by blob_detector alone
  RS=("${COMMON[@]}" -p "learning:=$LEARNING" -p "controller:=$CONTROLLER")
  MAP_NAME=${MAP##*/}; MAP_NAME=${MAP_NAME%.yaml}
  if [ -n "$SAVE" ]; then RS+=(-p "save_path:=$SAVE/${MAP_NAME}_robot$i.yaml"); fi
  if [ -n "$CKPT" ]; then
    COMMON+=(-p "checkpoint_dir:=$CKPT"); RS+=(-p "checkpoint_dir:=$CKPT")
  fi
  if [ "$FIRST_TRIAL" != 0 ]; then      # the checkpoint is the policy; behaviour's stream goes on
    RS+=(-p "policy:=$CKPT/trial_$FIRST_TRIAL/robot$i.yaml")
    COMMON+=(-p "resume_from:=$CKPT/trial_$FIRST_TRIAL/robot$i.behaviour.json")
    RS+=(-p "resume_from:=$CKPT/trial_$FIRST_TRIAL/robot$i.behaviour.json")
  elif [ "$POLICY" != none ]; then
    if [ -d "$POLICY" ]; then f="$POLICY/${MAP}_robot$i.yaml"; else f="${POLICY}_robot$i.yaml"; fi
    if [ -f "$f" ]; then RS+=(-p "policy:=$f"); else echo "sim.sh: no policy $f for robot$i: fresh table" >&2; fi
  fi
  if [ "$COMPOSED" = true ]; then
    if [ "$PERCEPTION" != camera ]; then
      start "robot${i}" "${RUN[@]}" roleswitch_robot robot_stack --no-detector "${RS[@]}"
    else
      start "robot${i}" "${RUN[@]}" roleswitch_robot robot_stack "${RS[@]}"
    fi
    continue
  fi
  if [ "$PERCEPTION" = camera ]; then start "robot${i}_blob_detector" "${RUN[@]}" roleswitch_robot blob_detector "${COMMON[@]}"; fi
  start "robot${i}_trigger_node" "${RUN[@]}" roleswitch_robot trigger_node "${COMMON[@]}"
  start "robot${i}_role_selector" "${RUN[@]}" roleswitch_robot role_selector "${RS[@]}"
  start "robot${i}_behaviour" "${RUN[@]}" roleswitch_robot behaviour "${COMMON[@]}"
done
echo "sim.sh: map $MAP, $ROBOTS robots, $MODE, $PERCEPTION perception; ${#PIDS[@]} processes (PIDs ${PIDS[*]}); logs in $OUT/logs"
# run until world_sim ends (--exit-on-finish / --time-limit) or Ctrl-C; say at once when
# any other process ends on its own (a crashed node), and exit non-zero for either
FAILED=0
declare -A ENDED=()
check_nodes() {
  local k pid rc
  for k in "${!PIDS[@]}"; do
    pid=${PIDS[$k]}
    [ "$pid" = "$SIM_PID" ] && continue
    if [ -z "${ENDED[$pid]:-}" ] && ! kill -0 "$pid" 2>/dev/null; then
      rc=0; wait "$pid" 2>/dev/null || rc=$?
      ENDED[$pid]=1; FAILED=1
      echo "sim.sh: ${NAMES[$k]} (PID $pid) ended by itself with exit code $rc; log: $OUT/logs/${NAMES[$k]}.log" >&2
      if [ -n "$CKPT" ]; then     # training: the rest would not be the robots' own learning
        stop_all
        echo "sim.sh: training stopped; rerun the same command with --resume to go on from the last checkpoint in $CKPT" >&2
        exit 1
      fi
    fi
  done
}
while kill -0 "$SIM_PID" 2>/dev/null; do check_nodes; sleep 0.5; done
check_nodes
SIM_RC=0; wait "$SIM_PID" 2>/dev/null || SIM_RC=$?
stop_all
if [ "$SIM_RC" != 0 ]; then
  echo "sim.sh: world_sim (PID $SIM_PID) exited with code $SIM_RC; log: $OUT/logs/world_sim.log" >&2
  exit 1
fi
[ "$FAILED" = 0 ] || { echo "sim.sh: stopped; a node had ended early (above)" >&2; exit 1; }
echo "sim.sh: stopped"
