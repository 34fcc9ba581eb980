"""bench: throughput of the complete step (world + robot core) in robot-steps/s.

    ros2 run roleswitch_sim bench [--maps 1,2,6] [--batches 1,16,64,256] [--team homogeneous]
                                  [--iterations 2000] [--repeats 3] [--threads N] [--world-only]

A robot-step is one robot for one iteration (sensing, triggers, role selection, FSA,
motor schemas, kinematics, world rules). Each cell is the median of --repeats runs of
--iterations iterations from a fresh start; compilation is done (and cached) first.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time

import numba

from roleswitch_robot.core.teams import parse_team

from ..world.maps import load_map
from ..world.state import Worlds


def measure(map_name: str, team: str, batch: int, iterations: int, repeats: int, seed: int = 1,
            world_only: bool = False) -> float:
    spec = load_map(map_name)
    rates = []
    for r in range(repeats):
        w = Worlds(spec, parse_team(team, 6), batch, seed=seed + r)
        if world_only:               # robots drive on with the commands they had after 500 iterations
            w.step(500)
            w.freeze_commands()
        before = float(w.iteration.sum())
        t0 = time.perf_counter()
        w.step(iterations)
        dt = time.perf_counter() - t0
        rates.append((float(w.iteration.sum()) - before) * w.N / dt)
    return statistics.median(rates)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bench", description=__doc__.split("\n")[0])
    ap.add_argument("--maps", default="1,2,6")
    ap.add_argument("--batches", default="1,16,64,256")
    ap.add_argument("--team", default="homogeneous")
    ap.add_argument("--iterations", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default: all cores)")
    ap.add_argument("--world-only", action="store_true",
                    help="the world alone: sensing and world rules, robots keep their last commands")
    a = ap.parse_args(argv)
    if a.threads:
        numba.set_num_threads(a.threads)
    maps = [m if not m.isdigit() else f"map{m}" for m in a.maps.split(",")]
    batches = [int(x) for x in a.batches.split(",")]
    Worlds(load_map(maps[0]), parse_team(a.team, 6), 1, seed=0).step(10)   # compile / load the cache
    print(f"# robot-steps/s, {'world alone' if a.world_only else 'complete step'}, team {a.team} of 6, "
          f"{a.iterations} iterations, median of {a.repeats}, {numba.get_num_threads()} threads")
    print(f"{'map':<6}" + "".join(f"{'B=' + str(b):>14}" for b in batches))
    for m in maps:
        row = [measure(m, a.team, b, a.iterations, a.repeats, world_only=a.world_only) for b in batches]
        print(f"{m:<6}" + "".join(f"{x:>14,.0f}" for x in row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
