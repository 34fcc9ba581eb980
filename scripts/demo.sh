#!/usr/bin/env bash
# The main job (`make demo`): the §7 scenario in `lab` — world + 2 robots running the
# shipped 2-robot policy (learning off), scripted enemy — until the mines are delivered,
# both robots are dead or --max-iterations pass (the engine's cap for the lab pair); prints
# a summary and writes a top-down PNG and an MCAP recording. In lockstep a seed is one run
# on any machine: a slow machine takes longer, it does not end sooner. --guard is only a
# wall-clock guard against a stuck graph, and says so when it ends a run.
#
#   scripts/demo.sh [--out demo_out] [--seed 1] [--max-iterations 15000] [--guard 1800]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT=demo_out; MAX_IT=15000; GUARD=1800; SEED=1   # seed 1: not chosen for clearing (docs/REPRODUCTION.md: the clear rate over 100 seeds)
while [ $# -gt 0 ]; do
  case "$1" in
    --out) OUT="$2"; shift 2 ;;
    --max-iterations) MAX_IT="$2"; shift 2 ;;
    --guard|--time-limit) GUARD="$2"; shift 2 ;;
    --seed) SEED="$2"; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "demo.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
# A folder of an earlier demo (it holds the marker file) is replaced; any other non-empty
# folder is a user's and is never deleted.
MARK=.roleswitch-demo-output
if [ -e "$OUT" ] && [ ! -d "$OUT" ]; then
  echo "demo.sh: --out $OUT exists and is not a folder: not touching it" >&2; exit 2
fi
if [ -d "$OUT" ] && [ -n "$(ls -A "$OUT")" ] && [ ! -f "$OUT/$MARK" ]; then
  echo "demo.sh: --out $OUT is a non-empty folder that no demo wrote: not deleting it (choose another --out)" >&2
  exit 2
fi
bash "$ROOT/scripts/setup.sh"
# shellcheck source=/dev/null
source "$ROOT/scripts/env.sh"
python -m roleswitch_sim.tools.warmup
rm -rf "$OUT"; mkdir -p "$OUT"; : > "$OUT/$MARK"
bash "$ROOT/scripts/sim.sh" --map lab --robots 2 --policy "$ROOT/policies" --learning false --mode lockstep \
  --seed "$SEED" --out "$OUT" --record "$OUT/demo.mcap" --max-iterations "$MAX_IT" --time-limit "$GUARD" --exit-on-finish
python - "$OUT" <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
s = json.loads((out / "summary.json").read_text())
ended = {"cleared": "cleared", "all_dead": "both robots dead", "cap": "iteration limit reached",
         "stopped": "STOPPED BY THE WALL-CLOCK GUARD (the graph was stuck or far too slow: the run is not complete)"}
print(f"\ndemo: {s['map']}, {s['robots']} robots, seed {s['seed']}, {s['iterations']} iterations in {s['wall_s']:.0f} s: "
      f"{s['mines_delivered']}/{s['mines_total']} mines delivered ({ended.get(s['end'], s['end'])}), "
      f"{s['intercepts']} intercepts, {s['repairs']} repairs, {s['deaths']} deaths; "
      f"state_digest {s['state_digest']}, lockstep timeouts {s['lockstep_timeouts']}")
for robot, shares in s["role_shares"].items():
    print(f"  {robot}: " + ", ".join(f"{role} {100 * v:.0f}%" for role, v in shares.items()))
mcap = out / "demo.mcap"
print(f"outputs: {out / 'run.png'} (top-down picture), {mcap} ({mcap.stat().st_size // 1024} kB MCAP), "
      f"{out / 'summary.json'}, logs in {out / 'logs'}")
PY
