"""The searching stall (docs/MODEL.md), replayed: one Figure 5 run that reaches the cap alive,
and where its foragers spend their time (near a wall, pinned in a corner, in which part of
the arena), with the world drawn at the end.

    python -m roleswitch_sim.experiments.protocol.searching_stall [--map map2] [--team 2/2/2] [--world 1]
        [--seed 2003] [--visited-map literal|arena] [--png stall.png]

--visited-map literal (the default here) replays the stall: AVOID_PAST blind to the
arena's walls, as every result before the fix was run (the written alternative
visited_map=literal of experiments.choices); arena replays it with the fix, the maps'
default (docs/MODEL.md "the searching stall").

The run is the protocol's own (experiments.task: the same worlds, episode and streams as
Figure 5's row of that map, team and world).
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from roleswitch_robot.core.roles import FORAGER

from ...world.maps import VISITED_MAPS
from ...world.picture import draw_world
from ...world.run import results
from .task import EVALUATION_EPISODE, Task, task_worlds

SAMPLE = 1000      # iterations between position samples
CORNER = 2.0       # [m] a corner is the 2 x 2 m square at each of the arena's four corners


def replay(map_name: str, team: str, world: int, seed: int, visited_map: str = "literal"):
    """The Figure 5 run of (map, team, world) stepped in SAMPLE chunks; (worlds, samples),
    samples[k, i] = robot i's (x, y) after (k + 1) * SAMPLE iterations. The worlds are
    the protocol's (task.task_worlds); visited_map "literal": under that written
    alternative (experiments.choices), the stall; "arena": the maps' own robots, the fix."""
    task = Task(experiment="teams", map=map_name, team=f"het_{team.replace('/', '_')}", team_size=6, seed=seed,
                trials=1, first_world=world, choice=("visited_map", visited_map))   # "arena" is ours; a bad value is named
    w = task_worlds(task)
    w.reset(trial=0, episode=EVALUATION_EPISODE)
    samples = []
    while not w.done[0]:
        w.step(SAMPLE)
        samples.append(w.robot_poses(0)[:, :2])
    return w, np.array(samples)


def where(samples: np.ndarray, width: float, height: float) -> dict:
    x, y = samples[..., 0], samples[..., 1]
    wall = np.minimum.reduce([x, width - x, y, height - y])
    corner = (np.minimum(x, width - x) < CORNER) & (np.minimum(y, height - y) < CORNER)
    half = len(samples) // 2
    return {"near_a_wall_2m": np.mean(wall < 2.0, axis=0).round(3).tolist(),
            "in_a_corner": np.mean(corner, axis=0).round(3).tolist(),
            "in_a_corner_second_half": np.mean(corner[half:], axis=0).round(3).tolist(),
            "upper_right_quarter": np.mean((x > width / 2) & (y > height / 2), axis=0).round(3).tolist()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="roleswitch_sim.experiments.protocol.searching_stall", description=__doc__.split("\n")[0])
    ap.add_argument("--map", default="map2")
    ap.add_argument("--team", default="2/2/2", choices=("3/1/2", "2/2/2"))
    ap.add_argument("--world", type=int, default=1)
    ap.add_argument("--seed", type=int, default=2003, help="the protocol's --seed")
    ap.add_argument("--visited-map", default="literal", choices=VISITED_MAPS,
                    help="literal: the stall (AVOID_PAST blind to the walls); arena: the fix, the maps' default")
    ap.add_argument("--png", default=None)
    a = ap.parse_args(argv)
    if a.world < 0:
        ap.error(f"--world must be >= 0, got {a.world}")
    w, samples = replay(a.map, a.team, a.world, a.seed, a.visited_map)
    r = results(w)[0]
    foragers = [i for i in range(w.N) if int(w.team.arrays()[1][i]) == FORAGER]
    at = where(samples[:, foragers], w.spec.width, w.spec.height)
    print(json.dumps({k: r[k] for k in ("end", "iterations", "mines_delivered", "since_last_delivery")}))
    print("foragers " + ", ".join(f"robot{i + 1}" for i in foragers) + ": " + json.dumps(at))
    if a.png:
        title = f"{a.map} {a.team} world {a.world}: {r['end']} at {r['iterations']:,}"
        print(f"picture: {draw_world(w, a.png, title=title)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
