"""The paper's claims judged by the rules written in docs/REPRODUCTION.md, from runs.jsonl rows.

Every comparison is paired (the same world ids, task.py) and made on the ratio of geometric
means of iterations with a bootstrap interval over worlds (stats.py); completion rates get
Wilson intervals. `judge(rows)` returns the verdicts; `results_markdown(rows)` the results
section of docs/REPRODUCTION.md (report.py); plots.py draws the figures.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from . import stats
from .cell_comparisons import (
    FIG5_TEAMS,
    cleared_pairs,
    fmt_ratio,
    is_specialised,
    maps_of,
    maps_ratio,
    ratio,
    select,
    sweep_cells,
    sweep_geo,
    teams_cell,
)

LABEL = {"het_3_1_2": "3/1/2", "het_2_2_2": "2/2/2", "homogeneous": "homogeneous", "qlearn": "Q-learning",
         "qlearn_tuned": "Q-learning tuned"}


CONVERGED_RATIO = 0.9        # last 10 training trials vs the 10 before: 95 % lower bound above this = flat




def _verdict(supported: bool, contradicted: bool) -> str:
    return "supported" if supported else ("contradicted" if contradicted else "not decided")


@dataclasses.dataclass(frozen=True)
class Evidence:
    """What every claim reads: the rows, the maps of the teams experiment, and each (map,
    Figure 5 team) cell's runs by world."""
    rows: Sequence[dict]
    maps: list[str]
    cell: dict[tuple[str, str], dict]


def judge(rows: Sequence[dict]) -> list[dict]:
    """One dict per claim (CLAIMS, in order) that the rows can judge: claim, text, verdict,
    key, evidence (markdown)."""
    maps = maps_of([r for r in rows if r["experiment"] == "teams"])
    ev = Evidence(rows, maps, {(m, t): teams_cell(rows, m, t) for m in maps for t in FIG5_TEAMS})
    return [v for claim in CLAIMS for v in claim(ev)]


def c1_balanced_completes_more(ev: Evidence) -> list[dict]:
    """C1: 2/2/2 completes more scenarios than 3/1/2 (all maps pooled, paired by world)."""
    maps, cell = ev.maps, ev.cell
    out: list[dict] = []
    a, b = cleared_pairs(cell, maps)
    if len(a) >= 2:
        d, lo, hi = stats.paired_difference(a, b)
        ka, kb, n = int(sum(a)), int(sum(b)), len(a)
        out.append({"claim": "C1", "text": "2/2/2 completes more scenarios than 3/1/2",
                    "verdict": _verdict(lo > 0, hi < 0),
                    "key": f"2/2/2 − 3/1/2 cleared {100 * d:+.1f} points [{100 * lo:+.1f}, {100 * hi:+.1f}]",
                    "evidence": f"cleared {ka}/{n} vs {kb}/{n}; difference {100 * d:+.1f} points "
                                f"[{100 * lo:+.1f}, {100 * hi:+.1f}] (paired bootstrap 95 %)"})
    return out


def c2_heterogeneous_slower(ev: Evidence) -> list[dict]:
    """C2: heterogeneous slower than the others on every map except map 4."""
    maps, cell = ev.maps, ev.cell
    out: list[dict] = []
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
        m4 = "map 4 not run" if r4 is None else f"map 4: 3/1/2 / homogeneous = {fmt_ratio(r4)} (90 %)"
        out.append({"claim": "C2", "text": "heterogeneous teams need more iterations than the others on every map "
                                            "except map 4, where 3/1/2 is quick",
                    "verdict": _verdict(slower == total and r4 is not None and r4[2] < 1.25,
                                        faster > 0 or (r4 is not None and r4[1] > 1.25)),
                    "key": f"{slower}/{total} slower; " + ("map 4 not run" if r4 is None else
                                                          f"map 4 3/1/2 / homogeneous {fmt_ratio(r4)} (90 %)"),
                    "evidence": f"{slower} of {total} (map ≠ 4, heterogeneous team, other team) ratios with the "
                                f"95 % interval above 1, {faster} below 1; {m4}"})
    return out


def c3_homogeneous_best(ev: Evidence) -> list[dict]:
    """C3: the homogeneous team is best on average over the maps."""
    maps, cell = ev.maps, ev.cell
    out: list[dict] = []
    parts, sup, con = [], True, False
    for o in ("het_3_1_2", "het_2_2_2", "qlearn"):
        r = maps_ratio([(cell[m, o], cell[m, "homogeneous"]) for m in maps])
        if r is None:
            continue
        sup &= r[1] > 1.0
        con |= r[2] < 1.0
        parts.append(f"{LABEL[o]} / homogeneous {fmt_ratio(r)}")
    if parts:
        out.append({"claim": "C3", "text": "the homogeneous hand-coded team is best on average over all maps",
                    "verdict": _verdict(sup, con), "key": parts[-1], "evidence": "; ".join(parts) + " (all maps, each map weighs "
                                                                                   "the same, 95 %)"})
    return out


def c4_untuned_qlearning(ev: Evidence) -> list[dict]:
    """C4: untuned Q-learning fewer iterations than the heterogeneous teams; < 10x homogeneous except map 1."""
    maps, cell = ev.maps, ev.cell
    out: list[dict] = []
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
    return out


def c5_tuned_qlearning(ev: Evidence) -> list[dict]:
    """C5: tuned Q-learning matches or beats the homogeneous team, per map."""
    rows, maps, cell = ev.rows, ev.maps, ev.cell
    out: list[dict] = []
    for tag in ("ours", "paper"):
        verdicts = []
        for m in maps:
            tuned = teams_cell(rows, m, f"qlearn_tuned_{tag}")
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
                        "evidence": "; ".join(f"{m} {v} ({fmt_ratio(r)})" for m, v, r in verdicts)})
    return out


def c6_team_size_over_reward(ev: Evidence) -> list[dict]:
    """C6: Figure 7 — team size matters more than the reward function (sizes 2..12)."""
    rows = ev.rows
    out: list[dict] = []
    sweep = [r for r in rows if r["experiment"] == "sweep"]
    smaps = maps_of(sweep)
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
                    "evidence": "12 / 2 robots: " + ", ".join(f"{rf} {fmt_ratio(r)}" for rf, r in falls)
                                + "; spread of the reward functions (max/min) by size: "
                                + ", ".join(f"{k}: {s:.2f}" for k, s in spreads)})
    return out


def c7_pair_specialises(ev: Evidence) -> list[dict]:
    """C7: §7 — a 2-robot training specialises."""
    rows = ev.rows
    out: list[dict] = []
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


# The claims in the order the report lists them; each judges what its rows allow (none: []).
CLAIMS = (c1_balanced_completes_more, c2_heterogeneous_slower, c3_homogeneous_best, c4_untuned_qlearning,
          c5_tuned_qlearning, c6_team_size_over_reward, c7_pair_specialises)


def specialisation(rows: Sequence[dict]) -> dict | None:
    out = {}
    for tag in ("trained", "random_tables"):
        rs = [r for r in rows if r["experiment"] == "policy" and r["map"] == "lab" and r.get("tag") == tag
              and r.get("mode") == "greedy" and r["team_size"] == 2]       # C7 is of §7's pair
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
    for m in maps_of(rows):
        cell = select(rows, experiment, m, team, tag=tag)
        curves = [r["training_curve"] for r in cell.values() if r.get("training_curve")]
        if not curves or len(curves[0]) < 20 or len(curves) < 2:
            continue
        r = flatness(curves, len(curves[0]))
        out[m] = {"ratio": r, "flat": r[1] > CONVERGED_RATIO, "trials": len(curves[0]), "worlds": len(curves)}
    return out
