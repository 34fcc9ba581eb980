"""The marker jam of docs/MODEL.md, both ways: one world run under the paper's literal
"near a marker" rule (marker_patience 0) and under the fix, with the jammed world drawn.

    python -m roleswitch_sim.experiments.protocol.marker_jam [--map map4] [--team 3/1/2] [--world 1]
        [--seed 1] [--max-iterations 60000] [--png docs/results/stall_map4_world1.png]
"""
from __future__ import annotations

import argparse
import json

from roleswitch_robot.core.params import RobotParams
from roleswitch_robot.core.teams import parse_team

from ...world.maps import MapError, load_map
from ...world.picture import TrailRecorder, draw_world
from ...world.run import results
from ...world.state import Worlds

TRAIL = 3000     # iterations of trail drawn


def run(spec, team, world: int, seed: int, max_iterations: int, patience: float, record: bool):
    w = Worlds(spec, team, 1, seed=seed, world_ids=[world], max_iterations=max_iterations,
               params=RobotParams(marker_patience=patience))
    recorder, every = (TrailRecorder(w), 25) if record else (None, 0)
    while not w.done.all():
        w.step(every or 10_000)
        if recorder is not None:
            recorder.sample()
            recorder.points = recorder.points[-TRAIL // every:]
    return w, (recorder.trails() if recorder is not None else None)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="roleswitch_sim.experiments.protocol.marker_jam", description=__doc__.split("\n")[0])
    ap.add_argument("--map", default="map4")
    ap.add_argument("--team", default="3/1/2")
    ap.add_argument("--world", type=int, default=1)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-iterations", type=int, default=60_000)
    ap.add_argument("--png", default=None, help="draw the literal rule's run (with trails) to this PNG")
    a = ap.parse_args(argv)
    try:
        spec, team = load_map(a.map), parse_team(a.team, 6)
    except (MapError, ValueError) as e:
        ap.error(str(e))
    if a.world < 0 or a.max_iterations < 1:
        ap.error(f"--world must be >= 0 and --max-iterations >= 1, got {a.world}, {a.max_iterations}")
    for name, patience in (("literal rule (marker_patience 0)", 0.0),
                           (f"fix (marker_patience {RobotParams().marker_patience:g})", RobotParams().marker_patience)):
        w, trails = run(spec, team, a.world, a.seed, a.max_iterations, patience, record=bool(a.png) and patience == 0)
        r = results(w)[0]
        print(f"{name}: " + json.dumps({k: r[k] for k in ("end", "iterations", "mines_delivered",
                                                            "since_last_delivery", "fsa_share")}))
        if trails is not None:
            title = f"{a.map} {a.team} world {a.world}, literal rule: {w.end_reason(0)} at {int(w.iteration[0]):,}"
            print(f"picture: {draw_world(w, a.png, trails=trails, title=title)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
