#!/usr/bin/env bash
# Node-graph performance (docs/PERFORMANCE.md): lockstep iterations/s with 2 and 6 robots,
# image -> behaviour answer latency p50/p99, and 6 robots in real time at 10 Hz (missed
# deadlines = answers that arrived after the next step), with a process per node and
# --composed (a process per robot); and the CPU each process used in the middle of the run.
#
#   scripts/graph_bench.sh [--seconds 30] [--out graph_bench_out] [--executor single|events]
#                          [--realtime-sizes 6,12,18,24]
#
# --realtime-sizes: instead, map 1's composed team of each size in real time at 10 Hz (the
# summary's missed answers and world_sim's own step time, and the CPU split).
# --executor: the rclpy executor of every process (sim.sh --executor; default events).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SECONDS_RUN=30; OUT=graph_bench_out; EXECUTOR=events; SIZES=""
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) SECONDS_RUN="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --executor) EXECUTOR="$2"; shift 2 ;;
    --realtime-sizes) SIZES="$2"; shift 2 ;;
    *) echo "graph_bench.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
case "$SIZES" in *[!0-9,]*) echo "graph_bench.sh: --realtime-sizes must be numbers separated by commas, got '$SIZES'" >&2; exit 2 ;; esac
# shellcheck source=/dev/null
source "$ROOT/scripts/env.sh"
python -m roleswitch_sim.tools.warmup
ticks() {  # ticks PID...: CPU clock ticks (user + system) of each live PID, "pid:ticks" words
  local pid
  for pid in "$@"; do
    if [ -r "/proc/$pid/stat" ]; then echo -n "$pid:$(awk '{print $14 + $15}' "/proc/$pid/stat" 2>/dev/null) "; fi
  done
}
run() {  # run NAME ARGS...
  local name="$1"; shift
  mkdir -p "$OUT/$name"
  bash "$ROOT/scripts/sim.sh" --out "$OUT/$name" --time-limit "$SECONDS_RUN" --exit-on-finish --executor "$EXECUTOR" "$@" \
    >"$OUT/$name/sim.out" &
  local sim=$! pids="" t0 t1 a b c
  for _ in $(seq 200); do
    pids=$(sed -n 's/.*(PIDs \(.*\)); logs.*/\1/p' "$OUT/$name/sim.out")
    [ -n "$pids" ] && break
    sleep 0.1
  done
  # CPU of the graph's processes (world_sim first) from 15 s in (past the nodes' start-up)
  # to the last second at which all of them still ran
  sleep 15
  # shellcheck disable=SC2086
  a=$(ticks $pids); t0=$(date +%s.%N); b=$a; t1=$t0
  while kill -0 "$sim" 2>/dev/null; do
    sleep 1
    # shellcheck disable=SC2086
    c=$(ticks $pids)
    [ "$(wc -w <<<"$c")" = "$(wc -w <<<"$a")" ] || break     # one has ended: the run is over
    b=$c; t1=$(date +%s.%N)
  done
  wait "$sim"
  python - "$name" "$OUT/$name/summary.json" "$a" "$b" "$t0" "$t1" "$(getconf CLK_TCK)" "${pids%% *}" <<'PY'
import json, sys
name, path, a, b, t0, t1, hz, world = sys.argv[1:]
s = json.loads(open(path).read())
missed = s["missed_deadlines"]
share = "" if missed is None else f" of {s['robots'] * s['iterations']} ({100 * missed / max(1, s['robots'] * s['iterations']):.1f} %)"
print(f"{name:<26} {s['robots']} robots  {s['iterations_per_s']:8.1f} it/s  latency p50 "
      f"{s['latency_ms_p50']} ms  p99 {s['latency_ms_p99']} ms  missed deadlines {missed}{share}")
if s.get("world_step_ms_p50") is not None:
    print(f"{'':<26} {s['iterations']} iterations in {s['wall_s']} s; world_sim's own step p50 "
          f"{s['world_step_ms_p50']} ms, p99 {s['world_step_ms_p99']} ms")
before = dict(w.split(":") for w in a.split() if not w.endswith(":"))    # "pid:" = it ended meanwhile
after = dict(w.split(":") for w in b.split() if not w.endswith(":"))
span = max(1e-9, float(t1) - float(t0))
pct = {p: 100 * (float(after[p]) - float(before[p])) / float(hz) / span for p in after if p in before}
rest = [v for p, v in pct.items() if p != world]
print(f"{'':<26} CPU: world_sim {pct.get(world, float('nan')):.0f} %, {len(rest)} robot processes "
      f"{sum(rest):.0f} % ({sum(rest) / max(1, len(rest)):.1f} % each), all {sum(pct.values()):.0f} % of 200 %")
PY
}
if [ -n "$SIZES" ]; then
  echo "# map1, composed robots in real time at 10 Hz, $SECONDS_RUN s each, executor $EXECUTOR"
  for n in ${SIZES//,/ }; do run "realtime_${n}_composed_$EXECUTOR" --map map1 --robots "$n" --mode realtime --rate 10 --composed; done
  exit 0
fi
echo "# map1 (6 robots) / lab (2 robots), $SECONDS_RUN s each, executor $EXECUTOR"
run lockstep_2 --map lab --robots 2 --mode lockstep
run lockstep_6 --map map1 --robots 6 --mode lockstep
run realtime_6_at_10hz --map map1 --robots 6 --mode realtime --rate 10
run lockstep_2_composed --map lab --robots 2 --mode lockstep --composed
run lockstep_6_composed --map map1 --robots 6 --mode lockstep --composed
run realtime_6_composed --map map1 --robots 6 --mode realtime --rate 10 --composed
