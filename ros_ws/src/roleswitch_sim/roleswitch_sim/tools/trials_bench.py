"""trials_bench: training trials per hour on the lab, the node graph beside the engine.

    rs_run roleswitch_sim tools trials_bench [--trials 10] [--seed 1] [--perception geometric,camera]
        [--batch 64] [--out DIR]

The graph: `scripts/sim.sh --map lab --robots 2 --mode lockstep --composed --learning true
--trials T` (fresh tables, trial t in episode t + 1), once per perception; its rate is
taken between its first and last trial lines in world_sim's log (start-up apart), and
its wall from start to exit beside it. The engine: the graph's twin (experiments.engine_twin:
the same robots, the camera's field of view) training worlds 0..B-1 (world 0 is the
graph's) for T trials each, one world after the other on one thread, then all B at once
on every core (world.run.run_trials: each world on to its next trial as soon as its last
ends, as the protocol trains). With geometric
perception the graph's trials are the engine's (tests/test_twin.py), so the two rates
are of the same work. Prints one line per condition: trials/h, iterations/s.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(os.environ.get("ROLESWITCH_ROOT") or Path(__file__).resolve().parents[5])
MAX_ITERATIONS = 15_000        # per trial, as experiments.graph_learning
_TRIAL_LINE = re.compile(r"\[(\d+\.\d+)\] \[world_sim\]: trial (\d+)/(\d+)")


def engine_rate(trials: int, seed: int, worlds: int, batched: bool) -> dict:
    """The engine's twin training worlds 0..worlds-1 of `seed` for `trials` trials each:
    all at once on every core (batched), or one after the other on one thread."""
    import numba

    from ..experiments.graph.engine_twin import twin_worlds
    from ..world.run import run_trials
    make = lambda ids: twin_worlds("lab", 2, seed, "qlearn", learning=True,  # noqa: E731
                                   max_iterations=MAX_ITERATIONS, world_ids=ids)
    make([0]).step(1)                       # compiled / loaded before the clock starts
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS if batched else 1)
    iterations, t0 = 0, time.perf_counter()
    for ids in ([list(range(worlds))] if batched else [[b] for b in range(worlds)]):
        w = make(ids)
        lengths: list[int] = []
        run_trials(w, trials, lengths)
        iterations += sum(lengths)
    wall = time.perf_counter() - t0
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return {"trials": trials * worlds, "wall_s": wall, "iterations": iterations}


def graph_rate(trials: int, seed: int, perception: str, out: Path) -> dict:
    """sim.sh --trials on the lab; the rate between the first and last trial lines."""
    cmd = ["bash", str(ROOT / "scripts" / "sim.sh"), "--map", "lab", "--robots", "2", "--seed", str(seed),
           "--mode", "lockstep", "--composed", "--learning", "true", "--trials", str(trials),
           "--perception", perception, "--max-iterations", str(MAX_ITERATIONS), "--lockstep-timeout", "20",
           "--exit-on-finish", "--out", str(out)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"sim.sh failed ({proc.returncode}):\n{proc.stdout[-3000:]}")
    stamps = [(int(m.group(2)), float(m.group(1)))
              for m in _TRIAL_LINE.finditer((out / "logs" / "world_sim.log").read_text())]
    rows = json.loads((out / "curve.json").read_text())
    iterations = [int(r["iterations"]) for r in rows]
    if len(stamps) < 2:
        raise RuntimeError(f"{out}/logs/world_sim.log: fewer than two trial lines")
    (k0, s0), (k1, s1) = stamps[0], stamps[-1]
    return {"trials": k1 - k0, "wall_s": s1 - s0, "iterations": sum(iterations[k0:k1]), "total_wall_s": wall,
            "all_trials": len(rows)}


def line(name: str, r: dict) -> str:
    per_hour = 3600.0 * r["trials"] / r["wall_s"]
    extra = f"  (start to exit: {r['total_wall_s']:.0f} s for {r['all_trials']} trials)" if "total_wall_s" in r else ""
    return (f"{name:<34} {per_hour:12,.0f} trials/h  {r['iterations'] / r['wall_s']:10,.0f} iterations/s"
            f"  ({r['trials']} trials in {r['wall_s']:.1f} s){extra}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="trials_bench", description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--perception", default="geometric,camera")
    ap.add_argument("--batch", type=int, default=64, help="worlds the engine trains at once on every core")
    ap.add_argument("--out", default=None, help="keep the graph runs here (default: a temporary folder)")
    a = ap.parse_args(argv)
    perceptions = [p for p in a.perception.split(",") if p]
    if a.trials < 2 or a.batch < 1 or any(p not in ("geometric", "camera") for p in perceptions):
        ap.error("--trials >= 2, --batch >= 1 and --perception of geometric,camera expected")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.pop("ROS_LOCALHOST_ONLY", None)
    print(f"# lab, 2 robots learning from fresh tables, {a.trials} trials of seed {a.seed} (<= {MAX_ITERATIONS} "
          f"iterations each); {os.cpu_count()} cores", flush=True)
    print(line(f"engine, {a.batch} worlds one by one, 1 thread", engine_rate(a.trials, a.seed, a.batch, False)),
          flush=True)
    print(line(f"engine, {a.batch} worlds at once, every core", engine_rate(a.trials, a.seed, a.batch, True)),
          flush=True)
    with tempfile.TemporaryDirectory(prefix="trials_bench_") as tmp:
        base = Path(a.out) if a.out else Path(tmp)
        for p in perceptions:
            r = graph_rate(a.trials, a.seed, p, base / p)
            print(line(f"graph, composed lockstep, {p}", r), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
