"""state_hashes: a digest of the engine's state after long runs, to show that a change to
the kernel kept every answer bit for bit (run it before and after, compare the lines).

    python -m roleswitch_sim.tools.state_hashes [--maps map6,map1,map2,map5,lab]
        [--teams homogeneous,qlearn,3/1/2] [--worlds 8] [--iterations 20000] [--seed 11]

One line per map and team: the first 16 hex digits of a SHA-256 over every state array
(robot rows up to R_GOAL_Y: the cached cos/sin fields after it may be added or moved;
world rows up to N_W_HASHED: the teleop enemy's heading, added later, is never touched
by the engine; streams up to 2N + 1: the learners' own streams came after). A team whose
robots never explore (fixed roles, the hand-coded team) prints the same line before and
after the learners got their own streams; a learning team does not.
"""
from __future__ import annotations

import argparse
import sys

from roleswitch_robot.core.teams import parse_team

from ..world.maps import load_map
from ..world.state import Worlds


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="state_hashes", description=__doc__.split("\n")[0])
    ap.add_argument("--maps", default="map6,map1,map2,map5,lab")
    ap.add_argument("--teams", default="homogeneous,qlearn,3/1/2")
    ap.add_argument("--worlds", type=int, default=8)
    ap.add_argument("--iterations", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=11)
    a = ap.parse_args(argv)
    for map_name in a.maps.split(","):
        for team in a.teams.split(","):
            w = Worlds(load_map(map_name), parse_team(team, 6), a.worlds, seed=a.seed)
            w.step(a.iterations)
            print(f"{map_name:<6} {team:<12} {w.digest()}  (iterations {w.iteration.min()}-"
                  f"{w.iteration.max()})", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
