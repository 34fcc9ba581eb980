#!/usr/bin/env bash
# Node-graph performance (docs/PERFORMANCE.md): lockstep iterations/s with 2 and 6 robots,
# image -> behaviour answer latency p50/p99, and 6 robots in real time at 10 Hz (missed
# deadlines = answers that arrived after the next step), with a process per node and
# --composed (a process per robot).
#
#   scripts/graph_bench.sh [--seconds 30] [--out graph_bench_out]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SECONDS_RUN=30; OUT=graph_bench_out
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) SECONDS_RUN="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    *) echo "graph_bench.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
# shellcheck source=/dev/null
source "$ROOT/scripts/env.sh"
python -m roleswitch_sim.warmup
run() {  # run NAME ARGS...
  local name="$1"; shift
  bash "$ROOT/scripts/sim.sh" --out "$OUT/$name" --time-limit "$SECONDS_RUN" --exit-on-finish "$@" >/dev/null
  python - "$name" "$OUT/$name/summary.json" <<'PY'
import json, sys
s = json.loads(open(sys.argv[2]).read())
missed = s["missed_deadlines"]
share = "" if missed is None else f" of {s['robots'] * s['iterations']} ({100 * missed / max(1, s['robots'] * s['iterations']):.1f} %)"
print(f"{sys.argv[1]:<26} {s['robots']} robots  {s['iterations_per_s']:8.1f} it/s  latency p50 "
      f"{s['latency_ms_p50']} ms  p99 {s['latency_ms_p99']} ms  missed deadlines {missed}{share}")
PY
}
echo "# map1 (6 robots) / lab (2 robots), $SECONDS_RUN s each"
run lockstep_2 --map lab --robots 2 --mode lockstep
run lockstep_6 --map map1 --robots 6 --mode lockstep
run realtime_6_at_10hz --map map1 --robots 6 --mode realtime --rate 10
run lockstep_2_composed --map lab --robots 2 --mode lockstep --composed
run lockstep_6_composed --map map1 --robots 6 --mode lockstep --composed
run realtime_6_composed --map map1 --robots 6 --mode realtime --rate 10 --composed
