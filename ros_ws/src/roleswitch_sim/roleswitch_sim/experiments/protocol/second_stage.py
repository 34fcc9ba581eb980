"""A second stage for the verdicts that hinge on one comparison.

C2 and C4 are "not decided" because one map-4 comparison's interval straddles its rule's
threshold. `power` says, from the spread the protocol observed (the paired per-world log
ratios), how many worlds would decide it: n = ((z_level + z_power) * sd / |log(ratio /
threshold)|)^2, 80 % power. `run` plays the comparison's teams on that many fresh
evaluation worlds of the map (ids from 30 on: never seen by the protocol), and `report`
judges each claim again with that map's cells taken from the second stage alone — the
rule unchanged — beside the first stage's verdict (docs/REPRODUCTION.md, the rule written
before the run).

    rs_run roleswitch_sim second_stage power  [--results docs/results]
    rs_run roleswitch_sim second_stage run    [--results docs/results] [--out docs/results/second_stage]
    rs_run roleswitch_sim second_stage report [--results ...] [--out ...] [--write-doc docs/REPRODUCTION.md]
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from . import cell_comparisons, claims, grid
from .report import publish
from .runner import RunStore, execute, task_hash

FIRST_WORLD = 30           # the protocol's evaluation worlds are 0..29
POWER = 0.80
MAX_WORLDS = 1000          # a cap on the cost; the estimate is reported either way
SECTION = "second_stage"
Z = {0.90: 1.6449, 0.95: 1.9600}
Z_POWER = 0.8416


# claim, map, team a, team b, interval level, threshold: the comparisons C2 and C4 hinge on
HINGES = (("C2", "map4", "het_3_1_2", "homogeneous", 0.90, 1.25),
          ("C4", "map4", "qlearn", "het_3_1_2", 0.95, 1.0),
          ("C4", "map4", "qlearn", "het_2_2_2", 0.95, 1.0))


def power(rows: list[dict]) -> list[dict]:
    """Each hinge with its first-stage ratio, whether its interval decides, the spread and
    the worlds that would decide it."""
    out = []
    for claim, m, a, b, level, threshold in HINGES:
        x, y = cell_comparisons.paired(cell_comparisons.teams_cell(rows, m, a), cell_comparisons.teams_cell(rows, m, b))
        if len(x) < 2:
            continue
        d = np.log(np.asarray(x, float)) - np.log(np.asarray(y, float))
        r = cell_comparisons.ratio(cell_comparisons.teams_cell(rows, m, a), cell_comparisons.teams_cell(rows, m, b), level=level)
        delta = float(d.mean()) - math.log(threshold)
        sd = float(d.std(ddof=1))
        need = math.inf if delta == 0 else ((Z[level] + Z_POWER) * sd / abs(delta)) ** 2
        out.append({"claim": claim, "map": m, "a": a, "b": b, "level": level, "threshold": threshold,
                    "ratio": r, "decided": r[1] > threshold or r[2] < threshold, "worlds": len(x),
                    "sd_log": round(sd, 4), "worlds_needed": None if math.isinf(need) else int(math.ceil(need))})
    return out


def plan_worlds(hinges: list[dict]) -> int:
    """One number of second-stage worlds for every undecided hinge: the largest need,
    rounded up to 10, at most MAX_WORLDS."""
    needs = [h["worlds_needed"] for h in hinges if not h["decided"] and h["worlds_needed"]]
    return min(MAX_WORLDS, int(math.ceil(max(needs) / 10.0) * 10)) if needs else 0


def tasks(hinges: list[dict], n: int, seed: int) -> list:
    p = grid.Plan(("map4",), n, 30, seed)
    teams = sorted({t for h in hinges if not h["decided"] for t in (h["a"], h["b"])})
    out = []
    for t in teams:
        task = (grid._q(p, "teams", "map4", t, 6, grid.UNTUNED, first_world=FIRST_WORLD) if t == "qlearn"
                else grid._fixed(p, "teams", "map4", t, first_world=FIRST_WORLD))
        out.append(task)
    return out


def report(rows: list[dict], stage2: list[dict]) -> tuple[str, dict]:
    hinges = power(rows)
    n = plan_worlds(hinges)
    lines = [f"Second stage: map 4, worlds {FIRST_WORLD}–{FIRST_WORLD + n - 1} ({n} fresh worlds, from the power "
             f"estimate below: {100 * POWER:.0f} % power at the first stage's ratio and spread).", "",
             "| claim | comparison | stage 1 (30 worlds) | worlds to decide | stage 2 | decides |",
             "|---|---|---|---|---|---|"]
    for h in hinges:
        r2 = cell_comparisons.ratio(cell_comparisons.teams_cell(stage2, h["map"], h["a"]), cell_comparisons.teams_cell(stage2, h["map"], h["b"]),
                          level=h["level"])
        dec = r2 is not None and (r2[1] > h["threshold"] or r2[2] < h["threshold"])
        h["stage2"] = r2
        lines.append(f"| {h['claim']} | {h['map']} {claims.LABEL.get(h['a'], h['a'])} / "
                     f"{claims.LABEL.get(h['b'], h['b'])} vs {h['threshold']:g} ({100 * h['level']:.0f} %) | "
                     f"{cell_comparisons.fmt_ratio(h['ratio'])} | {h['worlds_needed']} | "
                     + ("not replayed | stage 1 decides |" if h["decided"] else
                        f"{cell_comparisons.fmt_ratio(r2)} | {'yes' if dec else 'no'} |"))
    first = {v["claim"]: v for v in claims.judge(rows)}
    open_claims = {h["claim"] for h in hinges if not h["decided"]}     # the second stage plays only these
    swapped = [r for r in rows if not (r["experiment"] == "teams" and r["map"] == "map4")] + stage2
    second = {v["claim"]: v for v in claims.judge(swapped) if v["claim"] in open_claims} if stage2 else {}
    lines += ["", "| claim | stage 1 | with map 4 from stage 2 |", "|---|---|---|"]
    for c in sorted({h["claim"] for h in hinges}):
        s1, s2 = first.get(c), second.get(c)
        again = ("decided by stage 1 (its map-4 comparisons not replayed)" if c not in open_claims
                 else (s2["verdict"] + " — " + s2["evidence"]) if s2 else "not run")
        lines.append(f"| {c} | {s1['verdict'] if s1 else '—'} | {again} |")
    return "\n".join(lines) + "\n", {"worlds": n, "hinges": hinges,
                                     "verdicts": {c: {"stage1": first[c]["verdict"],
                                                      "stage2": second.get(c, {}).get("verdict")}
                                                  for c in sorted({h["claim"] for h in hinges}) if c in first}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="second_stage", description=__doc__.split("\n")[0])
    ap.add_argument("command", choices=("power", "run", "report"))
    ap.add_argument("--results", default="docs/results", help="the protocol's output dir (its runs.jsonl)")
    ap.add_argument("--out", default="docs/results/second_stage")
    ap.add_argument("--seed", type=int, default=2003)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write-doc", default=None)
    a = ap.parse_args(argv)
    src = Path(a.results) / "runs.jsonl"
    if not src.exists():
        print(f"second_stage: no {src}; run the protocol first", file=sys.stderr)
        return 2
    rows = RunStore(a.results).rows
    hinges = power(rows)
    n = plan_worlds(hinges)
    if a.command == "power":
        for h in hinges:
            print(f"{h['claim']} {h['map']} {h['a']} / {h['b']} vs {h['threshold']:g}: {cell_comparisons.fmt_ratio(h['ratio'])} "
                  f"({'decided' if h['decided'] else 'undecided'}), sd of log ratio {h['sd_log']}, "
                  f"worlds to decide {h['worlds_needed']}")
        print(f"second stage: {n} worlds")
        return 0
    store = RunStore(a.out)
    ts = tasks(hinges, n, a.seed)
    planned = {task_hash(t) for t in ts}
    if a.command == "run":
        ran = execute(ts, store, workers=a.workers)
        dropped = store.keep_only(planned)     # another engine's or another first stage's worlds
        if dropped:
            print(f"second stage: dropped {dropped} rows of tasks this first stage does not plan", flush=True)
        store.canonicalise()
        print(f"second stage: {ran} of {len(ts)} tasks run now, {n} worlds each, in {store.path}")
        return 0
    text, data = report(rows, store.rows_in(planned))
    publish(a.out, data, text, a.write_doc, SECTION)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
