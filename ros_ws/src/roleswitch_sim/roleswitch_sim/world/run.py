"""Run batches of worlds to the end and read out the paper's metric and counters."""
from __future__ import annotations

import numpy as np

from .state import Worlds

CHUNK = 2000  # iterations per kernel call: small enough for a responsive progress bar


def run_to_end(worlds: Worlds, progress=None) -> None:
    """Step until every world is done (cleared, all dead, or the cap)."""
    while not worlds.done.all():
        before = worlds.iteration.sum()
        worlds.step(CHUNK)
        if progress is not None:
            progress(int(worlds.iteration.sum() - before))


def results(worlds: Worlds) -> list[dict]:
    """One dict per world: the metric and what happened."""
    out = []
    for b in range(worlds.B):
        c = worlds.counters(b)
        role_t = worlds.role_time(b).sum(axis=0)
        out.append({
            "world": int(worlds.world_ids[b]),
            "iterations": c["result"],
            "steps": c["iterations"],
            **{k: c[k] for k in ("cleared", "mines_delivered", "deaths", "kills", "stuck", "repairs", "intercepts",
                                 "markers_placed")},
            "role_share": [float(x) for x in role_t / max(1.0, role_t.sum())],
        })
    return out


def metric(worlds: Worlds) -> np.ndarray:
    return worlds.result


def main(argv: list[str] | None = None) -> int:
    """python -m roleswitch_sim.world.run --map map1 --team homogeneous --worlds 4 --seed 1 [--png out.png]"""
    import argparse
    import json
    import time

    from roleswitch_robot.core.teams import parse_team

    from .maps import MapError, load_map

    ap = argparse.ArgumentParser(prog="roleswitch_sim.world.run", description="run B worlds of one map to the end")
    ap.add_argument("--map", default="map1", help="a shipped map (map1..map7, lab) or a YAML path")
    ap.add_argument("--team", default="homogeneous", help="3/1/2, 2/2/2, homogeneous, qlearn")
    ap.add_argument("--size", type=int, default=6, help="team size (homogeneous / qlearn)")
    ap.add_argument("--worlds", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--png", default=None, help="draw world 0 at the end to this PNG")
    a = ap.parse_args(argv)
    if a.worlds < 1:
        ap.error(f"--worlds must be >= 1, got {a.worlds}")
    if a.size < 1:
        ap.error(f"--size must be >= 1, got {a.size}")
    try:
        spec = load_map(a.map)
    except MapError as e:
        ap.error(f"--map: {e}")
    try:
        team = parse_team(a.team, a.size)
    except ValueError as e:
        ap.error(f"--team: {e}")
    w = Worlds(spec, team, a.worlds, seed=a.seed)
    t0 = time.perf_counter()
    try:
        from tqdm import tqdm
        bar = tqdm(unit="it", unit_scale=True, desc=f"{a.map} {a.team}")
        run_to_end(w, bar.update)
        bar.close()
    except ImportError:
        run_to_end(w)
    for r in results(w):
        print(json.dumps(r))
    print(f"median iterations {int(np.median(metric(w)))}, wall {time.perf_counter() - t0:.1f} s")
    if a.png:
        from .picture import draw_world
        print(f"picture: {draw_world(w, a.png)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
