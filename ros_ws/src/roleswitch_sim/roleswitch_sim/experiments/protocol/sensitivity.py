"""How the verdicts move with our choices.

For every open choice of experiments.choices and each of its written alternatives, and
for our own values beside them, a reduced protocol on the same paired worlds: maps 1, 3
and 4, 10 evaluation worlds, the Figure 5 teams (C1-C4), Table 2's cells tuned (C5p) and
the lab's 2-robot trainings against random tables (C7), each judged by the protocol's own
pre-written rules (claims.judge). One table: claim x choice, the verdict and its key
number with its interval.

    rs_run roleswitch_sim sensitivity run [--out docs/results/sensitivity] [--choices NAME,...]
        [--workers 2] [--seed 2003]
    rs_run roleswitch_sim sensitivity report [--out ...] [--write-doc docs/REPRODUCTION.md]

`run` is resumable (one runs.jsonl per alternative: OUT/<name>=<value>/) and prints one
line per alternative as it is done; `report` needs no engine.
"""
from __future__ import annotations

import argparse
import contextlib
import sys
import time
from pathlib import Path

from . import choices, claims, grid
from .pool import LocalPool
from .report import publish
from .runner import RunStore, execute, task_hash

MAPS = ("map1", "map3", "map4")
WORLDS = 10
CLAIMS = ("C1", "C2", "C3", "C4", "C5p", "C7")
SECTION = "sensitivity"


def plan(seed: int, choice: tuple | None = None) -> grid.Plan:
    return grid.Plan(MAPS, WORLDS, 30, seed, policy_trainings=50, choice=choice)


def tasks(p: grid.Plan) -> list:
    """The reduced protocol: Figure 5's teams, Table 2's cells, the lab's trainings."""
    tuned = [t for t in grid.tuned_tasks(p, {}) if t.tag == "paper"]
    return grid.teams_tasks(p) + tuned + grid.policy_tasks(p, ("lab",))


def alternatives(names: list[str] | None = None) -> list[tuple[str, object] | None]:
    """None (ours) first, then (choice, value) for every written alternative."""
    out: list[tuple[str, object] | None] = [None]
    for c in choices.CHOICES.values():
        if names is None or c.name in names:
            out += [(c.name, v) for v, _ in c.alternatives]
    return out


def folder(out: Path, alt) -> Path:
    return out / ("ours" if alt is None else f"{alt[0]}={alt[1]}")


def run(out: Path, names: list[str] | None, workers: int, seed: int) -> int:
    alts = alternatives(names)
    t0 = time.perf_counter()
    with LocalPool(workers) if workers > 1 else contextlib.nullcontext() as pool:
        for k, alt in enumerate(alts, 1):
            store = RunStore(folder(out, alt))
            ts = tasks(plan(seed, alt))
            ran = execute(ts, store, workers=workers, pool=pool)
            dropped = store.keep_only({task_hash(t) for t in ts})      # rows of an engine that moved since
            store.canonicalise()
            verdicts = {v["claim"]: v["verdict"] for v in claims.judge(store.rows)}
            print(f"[{k}/{len(alts)}] {choices.label(alt)}: "
                  f"{ran} of {len(ts)} tasks run now; "
                  + ", ".join(f"{c} {verdicts.get(c, '-')}" for c in CLAIMS)
                  + (f"; {dropped} stale rows dropped" if dropped else "")
                  + f" ({(time.perf_counter() - t0) / 60:.1f} min so far)", flush=True)
    return 0


def table(out: Path) -> tuple[str, dict]:
    """The markdown section and its data, from what `out` holds."""
    ours = _judged(out, None)
    lines = ["Each cell: the verdict by the protocol's rule and its key number [95 %], on the reduced "
             f"protocol (maps {', '.join(m[3:] for m in MAPS)}, {WORLDS} worlds; C7: 50 lab trainings). "
             "**Bold**: the verdict differs from ours on the same reduced protocol.", "",
             "| choice | value | " + " | ".join(CLAIMS) + " |", "|---|---|" + "---|" * len(CLAIMS)]
    data = {"ours": ours}
    rows = [("ours", "", ours)]
    for c in choices.CHOICES.values():
        for v, _ in c.alternatives:
            j = _judged(out, (c.name, v))
            if j:
                rows.append((c.name, v, j))
                data[f"{c.name}={v}"] = j
    flips: dict[str, list[str]] = {k: [] for k in CLAIMS}
    for name, v, j in rows:
        cells = []
        for k in CLAIMS:
            if k not in j:
                cells.append("—")
                continue
            moved = name != "ours" and k in ours and j[k]["verdict"] != ours[k]["verdict"]
            if moved:
                flips[k].append(f"{name}={v}")
            verdict = f"**{j[k]['verdict']}**" if moved else j[k]["verdict"]
            cells.append(f"{verdict}: {j[k]['key']}")
        value = f"{v} (ours: {choices.CHOICES[name].ours[0]})" if name != "ours" else "all ours"
        if name != "ours" and _same_behaviour(name, v):
            value += ", no effect: the engine behaves as with ours (same behaviour version on every map)"
        lines.append(f"| {name} | {value} | " + " | ".join(cells) + " |")
    lines += ["", "Robust (the same verdict under every alternative run): "
              + (", ".join(k for k in CLAIMS if not flips[k] and k in ours) or "none") + ".",
              "Moved: " + ("; ".join(f"{k} by {', '.join(v)}" for k, v in flips.items() if v) or "nothing") + ".", ""]
    return "\n".join(lines), {"alternatives": data, "flips": flips}


def _same_behaviour(name: str, value) -> bool:
    """Whether the alternative leaves the engine's behaviour version of every map it runs
    unchanged (then its rows are ours, and the choice is moot within this protocol)."""
    from ..provenance.version import engine_version
    ours = {m: engine_version(m) for m in (*MAPS, "lab")}
    return all(engine_version(m, choices.check(name, value)) == ours[m] for m in ours)


def expected_rows(seed: int = 2003) -> int:
    """How many rows a finished alternative holds (learning tasks: two per world)."""
    return sum(t.trials * (2 if t.learning else 1) for t in tasks(plan(seed)))


def _judged(out: Path, alt, seed: int = 2003) -> dict:
    """The claims judged on an alternative's rows (those of the tasks it plans, under its
    choice: rows of an engine that has moved since are left out); {} until it has all of
    them (a run under way is not judged on part of its worlds)."""
    path = folder(out, alt)
    if not (path / "runs.jsonl").exists():
        return {}
    planned = {task_hash(t) for t in tasks(plan(seed, alt))}
    rows = RunStore(path).rows_in(planned)
    if len(rows) < expected_rows(seed):
        return {}
    return {v["claim"]: {"verdict": v["verdict"], "key": v.get("key", ""), "evidence": v["evidence"]}
            for v in claims.judge(rows) if v["claim"] in CLAIMS}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="sensitivity", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="the reduced protocol under each alternative (resumable)")
    r.add_argument("--out", default="docs/results/sensitivity")
    r.add_argument("--choices", default=None, help=f"comma-separated, of: {', '.join(choices.CHOICES)}")
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--seed", type=int, default=2003)
    p = sub.add_parser("report", help="the claim x choice table; --write-doc puts it into a markdown file")
    p.add_argument("--out", default="docs/results/sensitivity")
    p.add_argument("--write-doc", default=None)
    a = ap.parse_args(argv)
    out = Path(a.out)
    if a.command == "run":
        names = a.choices.split(",") if a.choices else None
        unknown = set(names or ()) - set(choices.CHOICES)
        if unknown:
            ap.error(f"--choices: unknown {', '.join(sorted(unknown))}; expected some of {', '.join(choices.CHOICES)}")
        if a.workers < 1:
            ap.error(f"--workers must be >= 1, got {a.workers}")
        return run(out, names, a.workers, a.seed)
    if not (folder(out, None) / "runs.jsonl").exists():
        print(f"sensitivity report: no {folder(out, None) / 'runs.jsonl'}; run `sensitivity run` first", file=sys.stderr)
        return 2
    text, data = table(out)
    publish(out, data, text, a.write_doc, SECTION)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
