"""The paper's claims judged by the rules written in docs/REPRODUCTION.md, from runs.jsonl rows.

Every comparison is paired (the same world ids, task.py) and made on the ratio of geometric
means of iterations with a bootstrap interval over worlds (stats.py); completion rates get
Wilson intervals. `judge(rows)` returns the verdicts; `results_markdown(rows)` the results
section of docs/REPRODUCTION.md; `plots(rows, out)` the figures.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from . import stats
from .grid import FIXED_TEAMS, LARGE_SIZES, SWEEP_SIZES, TEAM_SIZES

LABEL = {"het_3_1_2": "3/1/2", "het_2_2_2": "2/2/2", "homogeneous": "homogeneous", "qlearn": "Q-learning",
         "qlearn_tuned": "Q-learning tuned"}
FIG5_TEAMS = (*FIXED_TEAMS, "qlearn")
CONVERGED_RATIO = 0.9        # last 10 training trials vs the 10 before: 95 % lower bound above this = flat
SPECIALISED_SHARE = 0.6      # §7: one robot >= 60 % FORAGER, the other >= 60 % SOLDIER + MECHANIC


def _maps(rows) -> list[str]:
    return sorted({r["map"] for r in rows if r["map"].startswith("map")}, key=lambda m: (len(m), m))


def select(rows: Sequence[dict], experiment: str, m: str, team: str, *, tag: str | None = None,
           mode: str | None = "learning", size: int = 6, reward_fn: str | None = None,
           enemy: tuple[float | None, float | None] = (None, None)) -> dict[int, dict]:
    """Evaluation rows of one cell by world id (learning teams: the given mode)."""
    out = {}
    for r in rows:
        if (r["experiment"] == experiment and r["map"] == m and r["team"] == team and r["team_size"] == size
                and (tag is None or r.get("tag") == tag)
                and (r.get("mode") is None or r.get("mode") == mode)
                and (reward_fn is None or r.get("reward_fn") == reward_fn)
                and (r.get("enemy_speed"), r.get("enemy_seen_range")) == enemy):
            out[r["world"]] = r
    return out


def _teams_cell(rows, m, team, mode="learning"):
    if team == "qlearn_tuned_ours":
        return select(rows, "tuned", m, "qlearn_tuned", tag="ours", mode=mode)
    if team == "qlearn_tuned_paper":
        return select(rows, "tuned", m, "qlearn_tuned", tag="paper", mode=mode)
    return select(rows, "teams", m, team, mode=mode)


def paired(a: dict[int, dict], b: dict[int, dict]) -> tuple[list[float], list[float]]:
    ws = sorted(set(a) & set(b))
    return [a[w]["iterations"] for w in ws], [b[w]["iterations"] for w in ws]


def cleared_pairs(cells: dict, maps) -> tuple[list[float], list[float]]:
    """The 0/1 cleared flags of 2/2/2 and 3/1/2 on the worlds both ran, over the maps (C1)."""
    a, b = [], []
    for m in maps:
        x, y = cells[m, "het_2_2_2"], cells[m, "het_3_1_2"]
        for w in sorted(set(x) & set(y)):
            a.append(float(x[w]["cleared"]))
            b.append(float(y[w]["cleared"]))
    return a, b


def maps_ratio(cells: Sequence[tuple[dict, dict]]) -> tuple[float, float, float] | None:
    """r(A, B) over several maps (stats.stratified_ratio) from each map's (A cell, B cell);
    maps with fewer than 2 paired worlds are left out; None when none is left."""
    pairs = [p for p in (paired(a, b) for a, b in cells) if len(p[0]) >= 2]
    return stats.stratified_ratio(pairs) if pairs else None


def ratio(a, b, level=0.95):
    x, y = paired(a, b)
    if len(x) < 2:
        return None
    return stats.paired_ratio(x, y, level=level)


def _fmt_ratio(r) -> str:
    return "—" if r is None else f"{r[0]:.2f} [{r[1]:.2f}, {r[2]:.2f}]"


def _cell_text(cell: dict[int, dict]) -> str:
    if not cell:
        return "—"
    it = [r["iterations"] for r in cell.values()]
    g, lo, hi = stats.geometric_mean_ci(it)
    k, n = sum(r["cleared"] for r in cell.values()), len(cell)
    wl, wh = stats.wilson(k, n)
    cap = sum(r["end"] == "cap" for r in cell.values())
    dead = sum(r["end"] == "all_dead" for r in cell.values())
    extra = "".join(f", {c} {name}" for c, name in ((cap, "capped"), (dead, "all dead")) if c)
    return f"{g:,.0f} [{lo:,.0f}, {hi:,.0f}]; {k}/{n} ({100 * wl:.0f}–{100 * wh:.0f} %){extra}"


# ---------------------------------------------------------------- the claims
def _verdict(supported: bool, contradicted: bool) -> str:
    return "supported" if supported else ("contradicted" if contradicted else "not decided")


def judge(rows: Sequence[dict]) -> list[dict]:
    """One dict per claim: name, verdict, evidence (markdown)."""
    maps = _maps([r for r in rows if r["experiment"] == "teams"])
    out = []
    cell = {(m, t): _teams_cell(rows, m, t) for m in maps for t in FIG5_TEAMS}

    # C1: 2/2/2 completes more scenarios than 3/1/2 (all maps pooled, paired by world)
    a, b = cleared_pairs(cell, maps)
    if len(a) >= 2:
        d, lo, hi = stats.paired_difference(a, b)
        ka, kb, n = int(sum(a)), int(sum(b)), len(a)
        out.append({"claim": "C1", "text": "2/2/2 completes more scenarios than 3/1/2",
                    "verdict": _verdict(lo > 0, hi < 0),
                    "key": f"2/2/2 − 3/1/2 cleared {100 * d:+.1f} points [{100 * lo:+.1f}, {100 * hi:+.1f}]",
                    "evidence": f"cleared {ka}/{n} vs {kb}/{n}; difference {100 * d:+.1f} points "
                                f"[{100 * lo:+.1f}, {100 * hi:+.1f}] (paired bootstrap 95 %)"})

    # C2: heterogeneous slower than the others on every map except map 4
    slower, faster, total = 0, 0, 0
    for m in maps:
        if m == "map4":
            continue
        for h in ("het_3_1_2", "het_2_2_2"):
            for o in ("homogeneous", "qlearn"):
                r = ratio(cell[m, h], cell[m, o])
                if r is None:
                    continue
                total += 1
                slower += r[1] > 1.0
                faster += r[2] < 1.0
    r4 = ratio(cell.get(("map4", "het_3_1_2"), {}), cell.get(("map4", "homogeneous"), {}), level=0.90) \
        if maps else None
    if total:
        m4 = "map 4 not run" if r4 is None else f"map 4: 3/1/2 / homogeneous = {_fmt_ratio(r4)} (90 %)"
        out.append({"claim": "C2", "text": "heterogeneous teams need more iterations than the others on every map "
                                            "except map 4, where 3/1/2 is quick",
                    "verdict": _verdict(slower == total and r4 is not None and r4[2] < 1.25,
                                        faster > 0 or (r4 is not None and r4[1] > 1.25)),
                    "key": f"{slower}/{total} slower; " + ("map 4 not run" if r4 is None else
                                                          f"map 4 3/1/2 / homogeneous {_fmt_ratio(r4)} (90 %)"),
                    "evidence": f"{slower} of {total} (map ≠ 4, heterogeneous team, other team) ratios with the "
                                f"95 % interval above 1, {faster} below 1; {m4}"})

    # C3: the homogeneous team is best on average over the maps
    parts, sup, con = [], True, False
    for o in ("het_3_1_2", "het_2_2_2", "qlearn"):
        r = maps_ratio([(cell[m, o], cell[m, "homogeneous"]) for m in maps])
        if r is None:
            continue
        sup &= r[1] > 1.0
        con |= r[2] < 1.0
        parts.append(f"{LABEL[o]} / homogeneous {_fmt_ratio(r)}")
    if parts:
        out.append({"claim": "C3", "text": "the homogeneous hand-coded team is best on average over all maps",
                    "verdict": _verdict(sup, con), "key": parts[-1], "evidence": "; ".join(parts) + " (all maps, each map weighs "
                                                                                   "the same, 95 %)"})

    # C4: untuned Q-learning fewer iterations than the heterogeneous teams; < 10x homogeneous except map 1
    fa, na, fa_con, tb, nb, tb_con = 0, 0, 0, 0, 0, 0
    worst = []
    for m in maps:
        for h in ("het_3_1_2", "het_2_2_2"):
            r = ratio(cell[m, "qlearn"], cell[m, h])
            if r:
                na += 1
                fa += r[2] < 1.0
                fa_con += r[1] > 1.0
        r = ratio(cell[m, "qlearn"], cell[m, "homogeneous"])
        if r:
            worst.append(f"{m} {r[0]:.2f}")
            if m != "map1":
                nb += 1
                tb += r[2] < 10.0
                tb_con += r[1] > 10.0
    if na:
        out.append({"claim": "C4", "text": "untuned Q-learning needs fewer iterations than the heterogeneous teams, "
                                            "and less than 10x the homogeneous team except on map 1",
                    "verdict": _verdict(fa == na and nb > 0 and tb == nb, fa_con > 0 or tb_con > 0),
                    "key": f"Q faster than heterogeneous {fa}/{na} ({fa_con} slower); Q < 10× homogeneous {tb}/{nb}",
                    "evidence": f"Q / heterogeneous: {fa} of {na} with the 95 % interval below 1 ({fa_con} above); "
                                f"Q / homogeneous below 10x on {tb} of {nb} maps other than map 1 "
                                f"(ratios {', '.join(worst)})"})

    # C5: tuned Q-learning matches or beats the homogeneous team, per map
    for tag in ("ours", "paper"):
        verdicts = []
        for m in maps:
            tuned = _teams_cell(rows, m, f"qlearn_tuned_{tag}")
            r95, r90 = ratio(tuned, cell[m, "homogeneous"]), ratio(tuned, cell[m, "homogeneous"], level=0.90)
            if r95 is None:
                continue
            v = ("beats" if r95[2] < 1.0 else "matches" if (r90[1] >= 0.8 and r90[2] <= 1.25)
                 else "worse" if r95[1] > 1.0 else "undecided")
            verdicts.append((m, v, r95))
        if verdicts:
            good = all(v in ("beats", "matches") for _, v, _ in verdicts)
            bad = any(v == "worse" for _, v, _ in verdicts)
            name = "our tuning" if tag == "ours" else "Table 2's cells"
            out.append({"claim": "C5" + ("" if tag == "ours" else "p"),
                        "text": f"with per-map tuned parameters ({name}) Q-learning matches or beats the homogeneous team",
                        "verdict": _verdict(good, bad),
                        "key": f"{sum(v in ('beats', 'matches') for _, v, _ in verdicts)}/{len(verdicts)} maps match "
                               f"or beat, {sum(v == 'worse' for _, v, _ in verdicts)} worse",
                        "evidence": "; ".join(f"{m} {v} ({_fmt_ratio(r)})" for m, v, r in verdicts)})

    # C6: Figure 7 — team size matters more than the reward function (sizes 2..12)
    sweep = [r for r in rows if r["experiment"] == "sweep"]
    smaps = _maps(sweep)
    rfs = sorted({r["reward_fn"] for r in sweep if r["team_size"] in (2, 12)})
    falls, spreads = [], []
    for rf in rfs:
        r = maps_ratio(list(zip(sweep_cells(sweep, smaps, 12, rf), sweep_cells(sweep, smaps, 2, rf))))
        if r is not None:
            falls.append((rf, r))
    for k in sorted({r["team_size"] for r in sweep if r["team_size"] <= 12}):
        gms = [sweep_geo(sweep, smaps, k, rf) for rf in rfs]
        gms = [g for g in gms if g]
        if len(gms) >= 2:
            spreads.append((k, max(gms) / min(gms)))
    if falls and spreads:
        biggest_spread = max(s for _, s in spreads)
        weakest_fall = max(r[0] for _, r in falls)
        sup = all(r[2] < 0.5 for _, r in falls) and biggest_spread < 1.0 / weakest_fall
        con = any(r[1] > 0.5 for _, r in falls)
        out.append({"claim": "C6", "text": "iterations fall steeply from 2 to 12 robots; the reward function moves "
                                            "results only locally",
                    "verdict": _verdict(sup, con),
                    "evidence": "12 / 2 robots: " + ", ".join(f"{rf} {_fmt_ratio(r)}" for rf, r in falls)
                                + "; spread of the reward functions (max/min) by size: "
                                + ", ".join(f"{k}: {s:.2f}" for k, s in spreads)})

    # C7: §7 — a 2-robot training specialises
    spec = specialisation(rows)
    if spec:
        t, b = spec["trained"], spec["random_tables"]
        out.append({"claim": "C7", "text": "a 2-robot training on lab specialises (one robot forages, the other "
                                            "guards / repairs)",
                    "verdict": _verdict(t["wilson"][0] > b["wilson"][1], t["wilson"][1] < b["wilson"][0]),
                    "key": f"trained {t['k']}/{t['n']} vs random tables {b['k']}/{b['n']} specialise",
                    "evidence": f"{t['k']}/{t['n']} trainings specialise ({100 * t['wilson'][0]:.0f}–"
                                f"{100 * t['wilson'][1]:.0f} %), random tables {b['k']}/{b['n']} "
                                f"({100 * b['wilson'][0]:.0f}–{100 * b['wilson'][1]:.0f} %)"})
    return out


def sweep_cells(sweep, maps, k, rf) -> list[dict[int, dict]]:
    """Each map's sweep cell of team size k and reward function rf (learning-on rows by world)."""
    return [select(sweep, "sweep", m, "qlearn", size=k, reward_fn=rf) for m in maps]


def sweep_geo(sweep, maps, k, rf) -> float | None:
    """Geometric mean over maps of the per-map geometric means (every map weighs the same)."""
    gs = [math.log(stats.geometric_mean([r["iterations"] for r in c.values()]))
          for c in sweep_cells(sweep, maps, k, rf) if c]
    return math.exp(float(np.mean(gs))) if gs else None


def is_specialised(role_shares: list[list[float]]) -> bool:
    """One robot >= 60 % of its time alive as FORAGER, the other >= 60 % as SOLDIER or MECHANIC."""
    if len(role_shares) != 2:
        return False
    f = [s[0] for s in role_shares]
    g = [s[1] + s[2] for s in role_shares]
    return (f[0] >= SPECIALISED_SHARE and g[1] >= SPECIALISED_SHARE) or (
        f[1] >= SPECIALISED_SHARE and g[0] >= SPECIALISED_SHARE)


def specialisation(rows: Sequence[dict]) -> dict | None:
    out = {}
    for tag in ("trained", "random_tables"):
        rs = [r for r in rows if r["experiment"] == "policy" and r["map"] == "lab" and r.get("tag") == tag
              and r.get("mode") == "greedy"]
        if not rs:
            return None
        k = sum(is_specialised(r["role_shares"]) for r in rs)
        out[tag] = {"k": k, "n": len(rs), "wilson": stats.wilson(k, len(rs)), "rows": rs}
    return out


def flatness(curves: Sequence[Sequence[int]], trials: int) -> tuple[float, float, float]:
    """The convergence rule on the first `trials` training trials of each world's curve: the
    last 10 over the 10 before, paired per world (geometric), with its 95 % interval."""
    a = [stats.geometric_mean(c[trials - 10:trials]) for c in curves]
    b = [stats.geometric_mean(c[trials - 20:trials - 10]) for c in curves]
    return stats.paired_ratio(a, b)


def convergence(rows: Sequence[dict], experiment: str = "teams", team: str = "qlearn",
                tag: str | None = None) -> dict[str, dict]:
    """Per map: the ratio of the last 10 training trials to the 10 before (paired per world,
    geometric), its 95 % interval, and whether it counts as flat (lower bound > CONVERGED_RATIO)."""
    out = {}
    for m in _maps(rows):
        cell = select(rows, experiment, m, team, tag=tag)
        curves = [r["training_curve"] for r in cell.values() if r.get("training_curve")]
        if not curves or len(curves[0]) < 20 or len(curves) < 2:
            continue
        r = flatness(curves, len(curves[0]))
        out[m] = {"ratio": r, "flat": r[1] > CONVERGED_RATIO, "trials": len(curves[0]), "worlds": len(curves)}
    return out


def endings_markdown(rows: Sequence[dict]) -> list[str]:
    """How the Figure 5 runs ended, and what the capped ones were doing."""
    teams = [r for r in rows if r["experiment"] == "teams" and r.get("mode") in (None, "learning")]
    if not teams:
        return []
    from collections import Counter
    lines = ["### How the Figure 5 runs ended", "", "| team | cleared | all dead | capped alive | enemy kills |",
             "|---|---|---|---|---|"]
    for t in FIG5_TEAMS:
        rs = [r for r in teams if r["team"] == t]
        c = Counter(r["end"] for r in rs)
        lines.append(f"| {LABEL[t]} | {c['cleared']} | {c['all_dead']} | {c['cap']} | {sum(r['kills'] for r in rs)} |")
    cap = [r for r in teams if r["end"] == "cap"]
    if cap:
        main = Counter(max(sh, key=sh.get) for r in cap for sh, role in zip(r["fsa_shares"], _roles_of(r))
                       if role == "FORAGER" and sh)
        n = sum(main.values())
        lines += ["", f"The {len(cap)} capped runs: each forager's most frequent FSA state — "
                  + ", ".join(f"{k} {v} of {n}" for k, v in main.most_common())
                  + f"; mean share of the mines delivered {100 * np.mean([r['mines_delivered'] / r['mines_total'] for r in cap]):.0f} %, "
                  f"mean iterations since the last delivery {np.mean([r['since_last_delivery'] for r in cap]):,.0f}, "
                  f"mean deaths {np.mean([r['deaths'] for r in cap]):.0f}."]
    return lines + [""]


def _roles_of(row: dict) -> list[str]:
    """Each robot's starting role in a run's team (fixed for heterogeneous teams)."""
    from roleswitch_robot.core.roles import ROLES

    from .task import Task
    team = Task(row["experiment"], row["map"], row["team"], row["team_size"], row["seed"], 1).make_team()
    return [ROLES[r] for r in team.roles]


def curves_markdown(rows: Sequence[dict]) -> list[str]:
    """The rule at 20, 30, ... trials along the long curves (experiment `curves`), the first
    number of trials at which each map is flat, and what the longer training buys."""
    maps = _maps([r for r in rows if r["experiment"] == "curves"])
    if not maps:
        return []
    n = len(next(r["training_curve"] for r in rows if r["experiment"] == "curves" and r.get("training_curve")))
    ts = list(range(20, n + 1, 10))
    if not ts:
        return []
    lines = ["### Choosing the number of training trials", "",
             f"Untuned Q-learning trained {n} trials on the 30 evaluation worlds (`curves`); the rule above applied to "
             "the first T trials (last 10 / the 10 before, 95 %); T* = the first T at which the curve is flat. Its "
             f"first 30 trials are the Figure 5 team's own (same worlds, episodes and streams). Last columns: the "
             f"evaluated team after 30 and after {n} trials against the homogeneous team (paired, learning on).", "",
             "| map | " + " | ".join(f"T = {t}" for t in ts) + f" | T* | Q(30) / homogeneous | Q({n}) / homogeneous |",
             "|---|" + "---|" * (len(ts) + 3)]
    for m in maps:
        cell = select(rows, "curves", m, "qlearn")
        curves = [r["training_curve"] for r in cell.values() if r.get("training_curve")]
        if len(curves) < 2:
            continue
        cols, first = [], None
        for t in ts:
            r = flatness(curves, t)
            flat = r[1] > CONVERGED_RATIO
            first = first or (t if flat else None)
            cols.append(f"{r[0]:.2f} [{r[1]:.2f}, {r[2]:.2f}]{' ✓' if flat else ''}")
        h = _teams_cell(rows, m, "homogeneous")
        lines.append(f"| {m} | " + " | ".join(cols) + f" | {first or f'> {n}'} | "
                     f"{_fmt_ratio(ratio(_teams_cell(rows, m, 'qlearn'), h))} | {_fmt_ratio(ratio(cell, h))} |")
    return lines + [""]


# ---------------------------------------------------------------- markdown
def results_markdown(rows: Sequence[dict], tune_best: dict | None = None) -> str:
    lines: list[str] = []
    maps = _maps([r for r in rows if r["experiment"] == "teams"])
    verdicts = judge(rows)
    if verdicts:
        lines += ["### The claims, judged", "", "| claim | verdict | evidence |", "|---|---|---|"]
        lines += [f"| {v['claim']}: {v['text']} | **{v['verdict']}** | {v['evidence']} |" for v in verdicts]
        lines.append("")
    if maps:
        lines += ["### Figure 5 — teams of 6", "",
                  "Geometric mean of iterations [95 % bootstrap interval]; cleared/worlds (Wilson 95 %); runs that "
                  "hit the 1,000,000 cap alive and runs where every robot died counted apart. Q-learning: "
                  "evaluated with learning on, as QLEARN did.", "",
                  "| map | " + " | ".join(LABEL[t] for t in FIG5_TEAMS) + " |", "|---|" + "---|" * len(FIG5_TEAMS)]
        for m in maps:
            lines.append(f"| {m} | " + " | ".join(_cell_text(_teams_cell(rows, m, t)) for t in FIG5_TEAMS) + " |")
        lines += ["", "Paired ratios against the homogeneous team, same worlds (95 % bootstrap), = the forest plot:",
                  "", "| map | 3/1/2 | 2/2/2 | Q-learning (learning on) | Q-learning (greedy, frozen) | "
                      "tuned, ours | tuned, Table 2 |", "|---|---|---|---|---|---|---|"]
        for m in maps:
            h = _teams_cell(rows, m, "homogeneous")
            cols = [ratio(_teams_cell(rows, m, t), h) for t in ("het_3_1_2", "het_2_2_2", "qlearn")]
            cols.append(ratio(_teams_cell(rows, m, "qlearn", mode="greedy"), h))
            cols += [ratio(_teams_cell(rows, m, f"qlearn_tuned_{t}"), h) for t in ("ours", "paper")]
            lines.append(f"| {m} | " + " | ".join(_fmt_ratio(c) for c in cols) + " |")
        lines.append("")
        kills = []
        for t in FIG5_TEAMS:
            rs = [r for m in maps for r in _teams_cell(rows, m, t).values()]
            if rs:
                kills.append(f"{LABEL[t]} {np.mean([r['kills'] for r in rs]):.1f} kills / "
                             f"{np.mean([r['stuck'] for r in rs]):.1f} hazards per run")
        lines += ["Deaths by cause, all maps: " + "; ".join(kills) + ".", ""]
    if any(r["experiment"] == "tuned" for r in rows):
        lines += ["### Figure 6 — tuned Q-learning", "",
                  "| map | homogeneous | tuned, ours (learning on) | tuned, ours (greedy) | tuned, Table 2 "
                  "(learning on) |", "|---|---|---|---|---|"]
        for m in maps:
            lines.append(f"| {m} | {_cell_text(_teams_cell(rows, m, 'homogeneous'))} | "
                         f"{_cell_text(_teams_cell(rows, m, 'qlearn_tuned_ours'))} | "
                         f"{_cell_text(_teams_cell(rows, m, 'qlearn_tuned_ours', mode='greedy'))} | "
                         f"{_cell_text(_teams_cell(rows, m, 'qlearn_tuned_paper'))} |")
        lines.append("")
    lines += tuning_markdown(rows, tune_best)
    conv = convergence(rows)
    if conv:
        lines += ["### Training to convergence", "",
                  "Untuned Q-learning, teams of 6: the last 10 training trials against the 10 before, per world "
                  f"(geometric, paired; flat = 95 % lower bound above {CONVERGED_RATIO}):", "",
                  "| map | trials | worlds | last 10 / previous 10 | flat |", "|---|---|---|---|---|"]
        for m, c in conv.items():
            lines.append(f"| {m} | {c['trials']} | {c['worlds']} | {_fmt_ratio(c['ratio'])} | "
                         f"{'yes' if c['flat'] else 'no'} |")
        lines.append("")
    lines += endings_markdown(rows)
    lines += curves_markdown(rows)
    lines += sweep_markdown(rows)
    lines += enemy_markdown(rows)
    lines += policy_markdown(rows)
    lines += width_markdown(rows) + cost_markdown(rows)
    return "\n".join(lines) + "\n"


def width_markdown(rows) -> list[str]:
    """What the number of worlds per cell buys: the median width of the cells' intervals."""
    from .report import summarise
    lines = ["### What the worlds per cell buy", "",
             "Median over the cells of each experiment: the 95 % interval of the geometric mean as high / low, and "
             "the width of the Wilson 95 % interval of the completion rate (learning teams: learning-on rows).", "",
             "| experiment | cells | worlds per cell | geometric mean, high / low | completion, Wilson width |",
             "|---|---|---|---|---|"]
    cells = [c for c in summarise([r for r in rows if r.get("mode") in (None, "learning")])]
    for name, pick in (("teams (Fig. 5)", lambda c: c["experiment"] == "teams"),
                       ("tuned (Fig. 6)", lambda c: c["experiment"] == "tuned"),
                       ("tune, stage 1", lambda c: c["experiment"] == "tune" and c["tag"] == "stage1"),
                       ("tune, stage 2", lambda c: c["experiment"] == "tune" and c["tag"] == "stage2"),
                       ("tune, stage 3", lambda c: c["experiment"] == "tune" and c["tag"] == "stage3"),
                       ("sweep (Fig. 7)", lambda c: c["experiment"] == "sweep"),
                       ("enemy study", lambda c: c["experiment"] == "enemy")):
        cs = [c for c in cells if pick(c)]
        if not cs:
            continue
        ratio_w = np.median([c["geo_high"] / c["geo_low"] for c in cs])
        wil = np.median([c["cleared_high"] - c["cleared_low"] for c in cs])
        n = sorted({c["runs"] for c in cs})
        lines.append(f"| {name} | {len(cs)} | {', '.join(map(str, n))} | {ratio_w:.2f} | {100 * wil:.0f} points |")
    return lines + [""] if len(lines) > 5 else []


def cost_markdown(rows) -> list[str]:
    """What each experiment cost the machine that ran it: core-minutes, the sum of its
    tasks' wall times (each task runs on one core; a learning task's greedy rows carry its
    whole time), from the rows' own `wall_s`."""
    per: dict[str, float] = {}
    for r in rows:
        if r.get("mode") in (None, "greedy") and r.get("wall_s") is not None:
            per[r["experiment"]] = per.get(r["experiment"], 0.0) + r["wall_s"]
    if not per:
        return []
    lines = ["### What the protocol cost", "",
             "Core-minutes of the machine that ran these rows (the sum of its tasks' wall times, from `wall_s`); "
             "on 2 cores the wall clock is about half. docs/PERFORMANCE.md relates machines by their bench.", "",
             "| experiment | core-minutes |", "|---|---|"]
    lines += [f"| {e} | {m / 60:,.0f} |" for e, m in sorted(per.items(), key=lambda x: -x[1])]
    lines.append(f"| all | {sum(per.values()) / 60:,.0f} |")
    return lines + [""]


def tuning_markdown(rows, tune_best) -> list[str]:
    tune = [r for r in rows if r["experiment"] == "tune"]
    if not tune:
        return []
    from .grid import PAPER_TUNED
    lines = ["### Table 2 — staged tuning", "",
             "Cells are (learning rate, exploration rate, exploration decay, learning-rate decay); score = geometric "
             "mean of iterations on the tuning worlds (not the evaluation worlds).", "",
             "| map | stage 1: cells × worlds | paper's cell: stage-1 rank | stage 2: cells × worlds | ours | "
             "ours, stage 2 [95 %] | paper's, stage 2 [95 %] |", "|---|---|---|---|---|---|---|"]
    for m in _maps(tune):
        s1 = tune_scores(tune, m, "stage1")
        s2 = tune_scores(tune, m, "stage2")
        p = PAPER_TUNED.get(m)
        rank = next((k + 1 for k, (c, _, _) in enumerate(s1) if c == p), None)
        best = tuple(tune_best[m]) if tune_best and m in tune_best else (s2[0][0] if s2 else None)
        ours = next((g for c, g, _ in s2 if c == best), None)
        pap = next((g for c, g, _ in s2 if c == p), None)
        n1 = len(next(iter(s1))[2]) if s1 else 0
        n2 = len(next(iter(s2))[2]) if s2 else 0
        lines.append(f"| {m} | {len(s1)} × {n1} | {rank} of {len(s1)} | {len(s2)} × {n2} | {best} | "
                     f"{_geo_text(ours)} | {_geo_text(pap)} |")
    finals = [(m, v) for m in _maps(tune) if (v := finalists_verdict(tune, m))]
    if finals:
        lines += ["", "Stage 3, the finalists (stage 2's best two) on more tuning worlds; the rule, written before "
                  "its run: the lower geometric mean wins; it *separates* when the paired 95 % interval of "
                  "runner-up / winner lies above 1.", "",
                  "| map | worlds | winner [95 %] | runner-up [95 %] | runner-up / winner [95 %] | "
                  "P(winner best) | separates |", "|---|---|---|---|---|---|---|"]
        for m, v in finals:
            lo, hi = v["ratio"][1], v["ratio"][2]
            lines.append(f"| {m} | {v['worlds']} | {v['winner']} {_geo_text(v['winner_geo'])} | {v['runner_up']} "
                         f"{_geo_text(v['runner_up_geo'])} | {v['ratio'][0]:.2f} [{lo:.2f}, {hi:.2f}] | "
                         f"{v['p_best']:.2f} | {'yes' if v['separates'] else 'no'} |")
    return lines + [""]


def finalists_verdict(tune_rows, m: str) -> dict | None:
    """Stage 3 of map m as data: the winner and runner-up (cells), their geometric means,
    the paired ratio runner-up / winner on the same worlds with its interval, the bootstrap
    probability that the winner is the better (stats.rank_stability) and whether the
    interval lies above 1. None without a stage 3 of two cells."""
    s3 = tune_scores(tune_rows, m, "stage3")
    if len(s3) < 2:
        return None
    by_world: dict[tuple, dict[int, int]] = {}
    for r in tune_rows:
        if r["map"] == m and r.get("tag") == "stage3" and r.get("mode") == "learning":
            c = (r["learning_rate"], r["exploration_rate"], r["exploration_decay"], r["learning_rate_decay"])
            by_world.setdefault(c, {})[r["world"]] = r["iterations"]
    (win, win_geo, _), (run, run_geo, _) = s3[0], s3[1]
    worlds = sorted(set(by_world[win]) & set(by_world[run]))
    a, b = [by_world[run][w] for w in worlds], [by_world[win][w] for w in worlds]
    ratio = stats.paired_ratio(a, b)
    p_best = stats.rank_stability({"winner": b, "runner_up": a})["winner"]
    return {"worlds": len(worlds), "winner": win, "runner_up": run, "winner_geo": win_geo, "runner_up_geo": run_geo,
            "ratio": ratio, "p_best": p_best, "separates": ratio[1] > 1.0}


def _geo_text(g) -> str:
    return "—" if g is None else f"{g[0]:,.0f} [{g[1]:,.0f}, {g[2]:,.0f}]"


def tune_scores(tune_rows, m: str, stage: str) -> list[tuple[tuple, tuple, list]]:
    """[(cell, geometric mean ci, iterations)] of one map and stage, best first."""
    cells: dict[tuple, list] = {}
    for r in tune_rows:
        if r["map"] == m and r.get("tag") == stage and r.get("mode") == "learning":
            c = (r["learning_rate"], r["exploration_rate"], r["exploration_decay"], r["learning_rate_decay"])
            cells.setdefault(c, []).append(r["iterations"])
    scored = [(c, stats.geometric_mean_ci(it), it) for c, it in cells.items()]
    return sorted(scored, key=lambda x: (x[1][0], x[0]))


def sweep_markdown(rows) -> list[str]:
    sweep = [r for r in rows if r["experiment"] == "sweep"]
    if not sweep:
        return []
    from .report import fit_curve, paper_curve
    maps = _maps(sweep)
    sizes = sorted({r["team_size"] for r in sweep})
    rfs = sorted({r["reward_fn"] for r in sweep})
    n_worlds = len(select(sweep, "sweep", maps[0], "qlearn", size=sizes[0], reward_fn=rfs[0]))
    lines = ["### Figure 7 and team sizes to 48", "",
             "Geometric mean over the maps of each map's geometric mean of iterations (every map weighs the same); "
             f"{len(maps)} maps × {n_worlds} worlds per cell.",
             "", "| reward | " + " | ".join(str(k) for k in sizes) + " |", "|---|" + "---|" * len(sizes)]
    for rf in rfs:
        lines.append(f"| {rf} | " + " | ".join(f"{g:,.0f}" if (g := sweep_geo(sweep, maps, k, rf)) else "—"
                                               for k in sizes) + " |")
    lines.append("| paper's curve | " + " | ".join(f"{paper_curve(k):,.0f}" if k <= 12 else "—" for k in sizes) + " |")
    xs = [k for k in sizes if k in SWEEP_SIZES or k in LARGE_SIZES]
    pts = [(k, g) for k in xs if (g := sweep_geo(sweep, maps, k, "R4"))]
    for name, sel in (("2–12 robots", [p for p in pts if p[0] <= 12]), ("2–48 robots", pts)):
        if len({k for k, _ in sel}) >= 3:
            f = fit_curve([k for k, _ in sel], [g for _, g in sel])
            lines.append(f"\nFit of C·K^(Z·x^M) to R4, {name}: C = {f['C']:.4g}, K = {f['K']:.4g} (Z = 1.1), "
                         f"M = {f['M']:.3f}, R² (log) = {f['r2_log']:.3f}; the paper: C = 99.6, K = 10091, M = −0.16.")
    two = [r for r in sweep if r["team_size"] == 2 and r.get("mode") == "learning"]
    if two:
        lines.append(f"\n2-robot runs: {sum(r['end'] == 'all_dead' for r in two)} of {len(two)} end with both "
                     "robots dead (scored 1,000,000).")
    steps = []
    for k0, k1 in zip(TEAM_SIZES, TEAM_SIZES[1:]):
        r = maps_ratio(list(zip(sweep_cells(sweep, maps, k1, "R4"), sweep_cells(sweep, maps, k0, "R4"))))
        if r is not None:
            per_robot = r[0] * k1 / k0
            steps.append(f"{k0}→{k1}: {_fmt_ratio(r)} (robot-iterations ×{per_robot:.2f})")
    if steps:
        lines += ["", "Adding robots, R4, paired worlds (iterations ratio [95 %]; robot-iterations = iterations × "
                      "robots, above 1 = each robot does less): " + "; ".join(steps) + "."]
    return lines + [""]


def enemy_markdown(rows) -> list[str]:
    en = [r for r in rows if r["experiment"] == "enemy"]
    if not en:
        return []
    maps = _maps(en)
    settings = sorted({(r["enemy_speed"], r["enemy_seen_range"]) for r in en})
    lines = ["### The enemy study", "",
             f"Maps {', '.join(maps)}; per setting: cleared/worlds, enemy kills per run, and the ratio to the "
             "homogeneous team (geometric, paired, all maps weigh the same, 95 %).", "",
             "| enemy speed, seen range | " + " | ".join(LABEL[t] for t in FIG5_TEAMS) + " | 2/2/2 − 3/1/2 cleared |",
             "|---|" + "---|" * (len(FIG5_TEAMS) + 1)]
    for s in settings:
        cols = []
        cells = {(m, t): select(en, "enemy", m, t, enemy=s) for m in maps for t in FIG5_TEAMS}
        for t in FIG5_TEAMS:
            rs = [r for m in maps for r in cells[m, t].values()]
            if not rs:
                cols.append("—")
                continue
            k = sum(r["cleared"] for r in rs)
            text = f"{k}/{len(rs)}, {np.mean([r['kills'] for r in rs]):.1f} kills"
            if t != "homogeneous":
                r = maps_ratio([(cells[m, t], cells[m, "homogeneous"]) for m in maps])
                if r is not None:
                    text += f", ×{_fmt_ratio(r)}"
            cols.append(text)
        a, b = cleared_pairs(cells, maps)
        d = stats.paired_difference(a, b) if len(a) >= 2 else None
        cols.append("—" if d is None else f"{100 * d[0]:+.0f} [{100 * d[1]:+.0f}, {100 * d[2]:+.0f}]")
        lines.append(f"| {s[0]} m/s, {s[1]:g} m | " + " | ".join(cols) + " |")
    return lines + [""]


def policy_markdown(rows) -> list[str]:
    spec = specialisation(rows)
    if not spec:
        return []
    t = spec["trained"]
    vis = [sum(v.count("1") for v in r["visited"]) / 2 for r in t["rows"]]
    lines = ["### §7 — 2-robot trainings on lab", "",
             f"{t['n']} independent trainings (greedy evaluation runs, learning frozen) and {spec['random_tables']['n']}"
             " untrained teams (random tables). Specialised = one robot ≥ 60 % of its time as FORAGER, the other "
             "≥ 60 % as SOLDIER or MECHANIC.", "",
             f"- trained: {t['k']}/{t['n']} specialise (Wilson 95 % {100 * t['wilson'][0]:.0f}–"
             f"{100 * t['wilson'][1]:.0f} %); random tables: {spec['random_tables']['k']}/{spec['random_tables']['n']} "
             f"({100 * spec['random_tables']['wilson'][0]:.0f}–{100 * spec['random_tables']['wilson'][1]:.0f} %).",
             f"- visited states per robot (of 27 feasible): median {np.median(vis):.1f}, range {min(vis):.0f}–"
             f"{max(vis):.0f}.",
             f"- greedy runs: {sum(r['cleared'] for r in t['rows'])}/{t['n']} clear; iterations 10th–90th percentile "
             f"{np.percentile([r['iterations'] for r in t['rows']], 10):,.0f}–"
             f"{np.percentile([r['iterations'] for r in t['rows']], 90):,.0f}.", ""]
    shares = np.array([[s for robot in r["role_shares"] for s in robot] for r in t["rows"]])
    lines.append("- mean time shares, robot 1 / robot 2 (FORAGER, SOLDIER, MECHANIC): "
                 + " / ".join(", ".join(f"{100 * v:.0f} %" for v in shares.mean(axis=0)[3 * i:3 * i + 3])
                              for i in range(2)) + ".")
    return lines + [""]


# ---------------------------------------------------------------- plots
def plots(rows: Sequence[dict], out: Path) -> list[Path]:
    from .report import _plt, _save, fit_value, paper_curve
    plt = _plt()
    made = []
    maps = _maps([r for r in rows if r["experiment"] == "teams"])
    if maps:
        # forest plot: ratio to homogeneous per map and team
        series = [("3/1/2", "het_3_1_2", "learning"), ("2/2/2", "het_2_2_2", "learning"),
                  ("Q-learning", "qlearn", "learning"), ("Q-learning greedy", "qlearn", "greedy"),
                  ("tuned, ours", "qlearn_tuned_ours", "learning"), ("tuned, Table 2", "qlearn_tuned_paper", "learning")]
        fig, ax = plt.subplots(figsize=(7.5, 0.9 + 0.75 * len(maps)))
        for j, (label, team, mode) in enumerate(series):
            ys, xs, lo, hi = [], [], [], []
            for i, m in enumerate(maps):
                r = ratio(_teams_cell(rows, m, team, mode=mode), _teams_cell(rows, m, "homogeneous"))
                if r:
                    ys.append(i + (j - (len(series) - 1) / 2) * 0.12)
                    xs.append(r[0])
                    lo.append(r[0] - r[1])
                    hi.append(r[2] - r[0])
            if xs:
                ax.errorbar(xs, ys, xerr=[lo, hi], fmt="o", ms=3, capsize=2, label=label)
        ax.axvline(1.0, color="k", lw=0.8)
        ax.axvspan(0.8, 1.25, color="grey", alpha=0.15, lw=0)
        ax.set_xscale("log")
        ax.set_yticks(range(len(maps)), maps)
        ax.invert_yaxis()
        ax.set_xlabel("iterations / homogeneous team's, same worlds (geometric, 95 % bootstrap)")
        ax.set_title("Paired ratios to the homogeneous team (grey: [0.8, 1.25])")
        ax.legend(fontsize=7, loc="best")
        made.append(_save(fig, out / "forest.png"))
        # Figure 5 / 6 with intervals
        for name, teams, title in (("fig5_teams.png", [(LABEL[t], t, "learning") for t in FIG5_TEAMS],
                                    "Figure 5: teams of 6"),
                                   ("fig6_tuned.png", [("homogeneous", "homogeneous", "learning"),
                                                       ("tuned, ours", "qlearn_tuned_ours", "learning"),
                                                       ("tuned, ours (greedy)", "qlearn_tuned_ours", "greedy"),
                                                       ("tuned, Table 2", "qlearn_tuned_paper", "learning")],
                                    "Figure 6: tuned Q-learning")):
            if name == "fig6_tuned.png" and not any(r["experiment"] == "tuned" for r in rows):
                continue
            fig, ax = plt.subplots(figsize=(max(6, 1.4 * len(maps) + 2), 4.2))
            width = 0.8 / len(teams)
            drawn = False
            for j, (label, team, mode) in enumerate(teams):
                xs, ys, lo, hi = [], [], [], []
                for i, m in enumerate(maps):
                    c = _teams_cell(rows, m, team, mode=mode)
                    if c:
                        g = stats.geometric_mean_ci([r["iterations"] for r in c.values()])
                        xs.append(i + (j - (len(teams) - 1) / 2) * width)
                        ys.append(g[0])
                        lo.append(g[0] - g[1])
                        hi.append(g[2] - g[0])
                if xs:
                    drawn = True
                    ax.bar(xs, ys, width, yerr=[lo, hi], capsize=2, label=label)
            if drawn:
                ax.set_yscale("log")
                ax.set_xticks(range(len(maps)), maps)
                ax.set_ylabel("iterations (geometric mean, 95 % bootstrap)")
                ax.axhline(1_000_000, color="grey", lw=0.8, ls=":")
                ax.set_title(title)
                ax.legend(fontsize=8)
                made.append(_save(fig, out / name))
            else:
                plt.close(fig)
        # learning curves
        cols = min(4, len(maps))
        nrows = math.ceil(len(maps) / cols)
        fig, axes = plt.subplots(nrows, cols, figsize=(3.2 * cols, 2.6 * nrows), squeeze=False)
        any_curve = False
        for i, m in enumerate(maps):
            ax = axes[i // cols][i % cols]
            long = any(r["experiment"] == "curves" and r["map"] == m for r in rows)
            for exp, team, tag, label in (("curves" if long else "teams", "qlearn", None, "untuned"),
                                          ("tuned", "qlearn_tuned", "ours", "tuned, ours")):
                curves = [r["training_curve"] for r in select(rows, exp, m, team, tag=tag).values()
                          if r.get("training_curve")]
                if not curves:
                    continue
                any_curve = True
                lc = np.log(np.array(curves, float))
                mean, se = lc.mean(axis=0), lc.std(axis=0, ddof=1) / math.sqrt(len(lc)) if len(lc) > 1 else 0 * lc[0]
                t = np.arange(1, lc.shape[1] + 1)
                ax.plot(t, np.exp(mean), label=label)
                ax.fill_between(t, np.exp(mean - 1.96 * se), np.exp(mean + 1.96 * se), alpha=0.25)
            h = _teams_cell(rows, m, "homogeneous")
            if h:
                ax.axhline(stats.geometric_mean([r["iterations"] for r in h.values()]), color="k", ls=":", lw=1,
                           label="homogeneous (evaluation)")
            ax.set_yscale("log")
            ax.set_title(m, fontsize=9)
            ax.set_xlabel("training trial", fontsize=8)
            if i == 0:
                ax.legend(fontsize=6)
        for j in range(len(maps), nrows * cols):
            axes[j // cols][j % cols].axis("off")
        if any_curve:
            fig.suptitle("Learning curves: geometric mean over worlds, 95 % band", fontsize=10)
            fig.tight_layout()
            made.append(_save(fig, out / "curves.png"))
        else:
            plt.close(fig)
    sweep = [r for r in rows if r["experiment"] == "sweep"]
    if sweep:
        smaps = _maps(sweep)
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        def band(k, rf):
            groups = [[r["iterations"] for r in c.values()] for c in sweep_cells(sweep, smaps, k, rf) if c]
            return stats.stratified_geometric_mean_ci(groups, resamples=2000)
        for j, rf in enumerate(sorted({r["reward_fn"] for r in sweep})):
            ks = sorted({r["team_size"] for r in sweep if r["reward_fn"] == rf and r["team_size"] <= 12})
            g = np.array([band(k, rf) for k in ks])
            axes[0].errorbar(np.array(ks) + 0.12 * (j - 2), g[:, 0], yerr=[g[:, 0] - g[:, 1], g[:, 2] - g[:, 0]],
                             marker="o", ms=3, capsize=2, label=rf, alpha=0.85)
        xs = np.linspace(2, 12, 100)
        axes[0].plot(xs, paper_curve(xs), "k--", lw=1, label="paper's fit")
        axes[0].set_title("Figure 7: reward function × team size (95 %)")
        ks = sorted({r["team_size"] for r in sweep if r["reward_fn"] == "R4"})
        per_map = np.array([[stats.geometric_mean([r["iterations"] for r in c.values()])
                             for c in sweep_cells(sweep, smaps, k, "R4")] for k in ks])
        for j, m in enumerate(smaps):
            axes[1].plot(ks, per_map[:, j], lw=0.8, alpha=0.6, label=m)
        g4 = np.array([band(k, "R4") for k in ks])
        gm = list(g4[:, 0])
        axes[1].errorbar(ks, gm, yerr=[g4[:, 0] - g4[:, 1], g4[:, 2] - g4[:, 0]], fmt="k-o", lw=2, capsize=3,
                         label="all maps (95 %)")
        if len(ks) >= 3:
            from .report import fit_curve
            f = fit_curve(ks, gm)
            xx = np.linspace(min(ks), max(ks), 200)
            axes[1].plot(xx, fit_value(f, xx), "r--", lw=1, label="fit C·K^(Z·x^M)")
        axes[1].set_title("Team size to 48 (R4)")
        for ax in axes:
            ax.set_yscale("log")
            ax.set_xlabel("team size")
            ax.set_ylabel("iterations (geometric mean)")
            ax.legend(fontsize=7)
        made.append(_save(fig, out / "fig7_sweep.png"))
    en = [r for r in rows if r["experiment"] == "enemy"]
    if en:
        emaps = _maps(en)
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        for k, t in enumerate(FIG5_TEAMS):
            for seen, ls in ((10.0, "--"), (30.0, "-")):
                sp = sorted({r["enemy_speed"] for r in en if r["enemy_seen_range"] == seen})
                if not sp:
                    continue
                rate, geo = [], []
                for s in sp:
                    rs = [r for m in emaps for r in select(en, "enemy", m, t, enemy=(s, seen)).values()]
                    rate.append(100 * np.mean([r["cleared"] for r in rs]) if rs else np.nan)
                    geo.append(stats.geometric_mean([r["iterations"] for r in rs]) if rs else np.nan)
                axes[0].plot(sp, rate, ls, color=f"C{k}", marker="o", label=f"{LABEL[t]}, seen {seen:g} m")
                axes[1].plot(sp, geo, ls, color=f"C{k}", marker="o", label=f"{LABEL[t]}, seen {seen:g} m")
        axes[0].set_ylabel("cleared [%]")
        axes[1].set_ylabel("iterations (geometric mean)")
        axes[1].set_yscale("log")
        for ax in axes:
            ax.set_xlabel("enemy speed [m/s] (robots cruise at 0.5)")
            ax.legend(fontsize=6)
        fig.suptitle(f"Enemy study, maps {', '.join(emaps)}", fontsize=10)
        made.append(_save(fig, out / "enemy.png"))
    return made
