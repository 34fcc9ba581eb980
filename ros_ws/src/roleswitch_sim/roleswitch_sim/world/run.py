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


def run_trials(worlds: Worlds, trials: int, lengths: list[int] | None = None,
               cleared: list[list[bool]] | None = None) -> list[list[int]]:
    """Train: trial t of every world in episode t + 1, its Q-tables kept between trials;
    results[b][t] (`lengths`, if given, gets each trial's iterations; `cleared`, if given,
    cleared[b][t]: every mine delivered). Each world goes on
    to its next trial as soon as its last one ends, not when the batch's slowest does: a
    world's run depends only on its own arrays and streams, so this is the trial-by-trial
    loop's result, without its idle threads."""
    results: list[list[int]] = [[] for _ in range(worlds.B)]
    if cleared is not None:
        cleared[:] = [[] for _ in range(worlds.B)]
    if trials <= 0:
        return results
    worlds.reset(trial=0, episode=1)
    trial = [0] * worlds.B
    while True:
        worlds.step(CHUNK)
        for b in np.flatnonzero(worlds.done):
            if trial[b] < trials:
                results[b].append(int(worlds.result[b]))
                if lengths is not None:
                    lengths.append(int(worlds.iteration[b]))
                if cleared is not None:
                    cleared[b].append(bool(worlds.counters(int(b))["cleared"]))
                trial[b] += 1
                if trial[b] < trials:
                    worlds.reset(trial=trial[b], episode=trial[b] + 1, worlds=[int(b)])
        if min(trial) >= trials:
            return results


def results(worlds: Worlds) -> list[dict]:
    """One dict per world: the metric, why it ended, and what happened (each robot's share
    of its time alive in each FSA state)."""
    from roleswitch_robot.core.fsa import FSA_NAMES
    out = []
    for b in range(worlds.B):
        c = worlds.counters(b)
        role_t = worlds.role_time(b).sum(axis=0)
        fsa = worlds.fsa_time(b)
        out.append({
            "world": int(worlds.world_ids[b]),
            "iterations": c["result"],
            "steps": c["iterations"],
            "end": worlds.end_reason(b),
            **{k: c[k] for k in ("cleared", "mines_delivered", "deaths", "kills", "stuck", "repairs", "intercepts",
                                 "markers_placed")},
            "since_last_delivery": c["iterations"] - c["last_delivery"],
            "role_share": [round(float(x), 4) for x in role_t / max(1.0, role_t.sum())],
            "fsa_share": [{FSA_NAMES[k]: round(float(v / row.sum()), 3) for k, v in enumerate(row) if v > 0}
                          for row in fsa],
        })
    return out


def metric(worlds: Worlds) -> np.ndarray:
    return worlds.result


def main(argv: list[str] | None = None) -> int:
    """python -m roleswitch_sim.world.run --map map1 --team homogeneous --worlds 4 --seed 1 [--png out.png]
    (one JSON line per world: the metric, why it ended, iterations since the last delivery,
    role and FSA-state shares; --png draws the first world with its last --trail iterations)"""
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
    ap.add_argument("--first-world", type=int, default=0, help="world ids first..first+worlds-1 (default 0)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--png", default=None, help="draw world 0 at the end to this PNG, with the robots' trails")
    ap.add_argument("--trail", type=int, default=5000, help="iterations of trail the PNG shows (default 5000)")
    ap.add_argument("--max-iterations", type=int, default=1_000_000, help="cap per run (default 1,000,000)")
    a = ap.parse_args(argv)
    if a.worlds < 1:
        ap.error(f"--worlds must be >= 1, got {a.worlds}")
    if a.size < 1:
        ap.error(f"--size must be >= 1, got {a.size}")
    if a.max_iterations < 1 or a.trail < 0:
        ap.error(f"--max-iterations must be >= 1 and --trail >= 0, got {a.max_iterations}, {a.trail}")
    try:
        spec = load_map(a.map)
    except MapError as e:
        ap.error(f"--map: {e}")
    try:
        team = parse_team(a.team, a.size)
    except ValueError as e:
        ap.error(f"--team: {e}")
    if a.first_world < 0:
        ap.error(f"--first-world must be >= 0, got {a.first_world}")
    w = Worlds(spec, team, a.worlds, seed=a.seed, max_iterations=a.max_iterations,
               world_ids=range(a.first_world, a.first_world + a.worlds))
    t0 = time.perf_counter()
    trails = None
    try:
        from tqdm import tqdm
        bar = tqdm(unit="it", unit_scale=True, desc=f"{a.map} {a.team}")
        progress = bar.update
    except ImportError:
        bar, progress = None, None
    if a.png:     # step in short chunks to sample world 0's trail (the last --trail iterations)
        from .picture import TrailRecorder
        recorder, every = TrailRecorder(w), 25
        while not w.done.all():
            before = w.iteration.sum()
            w.step(every)
            if not w.done[0] or len(recorder.points) == 0:
                recorder.sample()
                recorder.points = recorder.points[-max(1, a.trail // every):]
            if progress is not None:
                progress(int(w.iteration.sum() - before))
        trails = recorder.trails()
    else:
        run_to_end(w, progress)
    if bar is not None:
        bar.close()
    for r in results(w):
        print(json.dumps(r))
    print(f"median iterations {int(np.median(metric(w)))}, wall {time.perf_counter() - t0:.1f} s")
    if a.png:
        from .picture import draw_world
        title = f"{a.map} {a.team} world {w.world_ids[0]}: {w.end_reason(0)} at {int(w.iteration[0]):,}"
        print(f"picture: {draw_world(w, a.png, trails=trails, title=title)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
