"""Carry committed rows over to the behaviour version of the engine, where the behaviour
did not change: the rows of a map are relabelled only if the probe (experiments.version)
of the tree they were run with equals today's on that map, and each experiment row's task
is rebuilt and checked against the hash it was stored under before it gets its new one.

    python -m roleswitch_sim.experiments.provenance.migrate --old-tree DIR [--dry-run] FILE [FILE ...]

DIR is a checkout of the commit the rows were run with (`git worktree add DIR <commit>`).
Rows of maps whose probe differs, and tasks that cannot be rebuilt, are left as they are
(reports then leave them out as stale) and counted.
"""
from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

from roleswitch_robot.files import atomic_path

from ..protocol.runner import task_hash
from ..protocol.task import SENSORS, Task
from .version import engine_version, probe_tree

_CAPS = (1_000_000, 300_000, 100_000, 50_000, 20_000, 10_000)   # max_iterations a row does not record
_FROM_ROW = ("experiment", "map", "team", "team_size", "seed", "training_trials", "reward_fn", "learning_rate",
             "exploration_rate", "exploration_decay", "learning_rate_decay", "enemy_speed", "enemy_seen_range")


def rebuild(group: list[dict], old_hash: str, old_version: str) -> Task | None:
    """The task a group of rows (one stored task hash) was run as, or None."""
    r = group[0]
    worlds = sorted({g["world"] for g in group})
    for cap in _CAPS:
        for sensor in SENSORS:
            t = Task(**{k: r[k] for k in _FROM_ROW}, trials=len(worlds), max_iterations=cap, tag=r["tag"] or "",
                     first_world=worlds[0], sensor=sensor)
            if hashlib.sha256((t.key() + "|" + old_version).encode()).hexdigest()[:16] == old_hash:
                return t
    return None


def migrate(rows: list[dict], same: dict[str, bool]) -> tuple[list[dict], dict]:
    """Rows relabelled where `same[map]`; counts of what moved and what stayed."""
    counts = {"relabelled": 0, "other_behaviour": 0, "not_rebuilt": 0, "current": 0}
    groups: dict[str, list[dict]] = {}
    for r in rows:
        if "task" in r:
            groups.setdefault(r["task"], []).append(r)
    new_task: dict[str, str | None] = {}
    for h, group in groups.items():
        m = group[0]["map"]
        if group[0]["engine_version"] == engine_version(m) or not same.get(m, False):
            continue
        t = rebuild(group, h, group[0]["engine_version"])
        new_task[h] = task_hash(t) if t is not None else None
    out = []
    for r in rows:
        m = r.get("map", "lab")       # transfer rows are the lab's
        if r["engine_version"] == engine_version(m):
            counts["current"] += 1
        elif not same.get(m, False):
            counts["other_behaviour"] += 1
        elif "task" in r and new_task.get(r["task"]) is None:
            counts["not_rebuilt"] += 1
        else:
            r = dict(r, engine_version=engine_version(m))
            if "task" in r:
                r["task"] = new_task[r["task"]]
            counts["relabelled"] += 1
        out.append(r)
    return out, counts


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="roleswitch_sim.experiments.provenance.migrate", description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="+", type=Path)
    ap.add_argument("--old-tree", required=True, help="a checkout of the commit the rows were run with")
    ap.add_argument("--dry-run", action="store_true")
    a = ap.parse_args(argv)
    tables = {}
    for f in a.files:
        try:
            tables[f] = [json.loads(line) for line in f.read_text().splitlines() if line.strip()]
        except (OSError, ValueError) as e:
            ap.error(f"{f}: {e}")
    maps = sorted({r.get("map", "lab") for rows in tables.values() for r in rows})
    old = probe_tree(a.old_tree, maps)
    same = {m: old.get(m) == engine_version(m) for m in maps}
    for m in maps:
        print(f"{m}: probe of {a.old_tree} {old.get(m)}, today {engine_version(m)}: "
              f"{'same behaviour' if same[m] else 'DIFFERENT: its rows stay stale'}", flush=True)
    for f, rows in tables.items():
        out, counts = migrate(rows, same)
        print(f"{f}: " + ", ".join(f"{k} {v}" for k, v in counts.items()), flush=True)
        if not a.dry_run and counts["relabelled"]:
            with atomic_path(f) as tmp:
                tmp.write_text("".join(json.dumps(r) + "\n" for r in out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
