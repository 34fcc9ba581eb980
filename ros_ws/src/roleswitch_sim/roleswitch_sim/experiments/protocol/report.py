"""From runs.jsonl rows to what a reader sees: summary.csv (intervals per cell), the Figure 7
curve and its fit, the markdown of the results section and the marked sections other
reports publish (plots.py draws the figures)."""
from __future__ import annotations

import csv
import json
import math
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from roleswitch_robot.core.roles import ROLES
from roleswitch_robot.files import atomic_path

from . import stats
from .cell_comparisons import (
    FIG5_TEAMS,
    cleared_pairs,
    fmt_ratio,
    maps_of,
    maps_ratio,
    ratio,
    select,
    sweep_cells,
    sweep_geo,
    teams_cell,
)
from .claims import (
    CONVERGED_RATIO,
    LABEL,
    convergence,
    flatness,
    judge,
    specialisation,
)
from .grid import LARGE_SIZES, PAPER_TUNED, SWEEP_SIZES, TEAM_SIZES
from .run_row import CELL
from .stats import geometric_mean_ci, wilson
from .task import Task
from .tune_selection import (
    finalists_verdict,
    tune_scores,
)

GROUP = CELL + ("mode", "training_trials")      # one line of summary.csv
SUMMARY_FIELDS = GROUP + ("runs", "cleared", "cleared_low", "cleared_high", "geo_mean", "geo_low", "geo_high",
                          "median", "min", "max", "capped", "all_dead", "mean_kills", "mean_stuck", "mean_repairs",
                          "mean_intercepts")


def replace_section(doc: str | Path, name: str, text: str) -> None:
    """Replace what stands between `<!-- name:begin -->` and `<!-- name:end -->` in the
    markdown file `doc` with `text` (atomically); SystemExit names a missing marker."""
    doc = Path(doc)
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    s = doc.read_text()
    if begin not in s or end not in s:
        raise SystemExit(f"{name}: {doc} has no {begin} ... {end} section")
    i, j = s.index(begin) + len(begin), s.index(end)
    with atomic_path(doc) as tmp:
        tmp.write_text(s[:i] + "\n" + text + "\n" + s[j:])


def publish(folder: str | Path, summary: dict, text: str, doc: str | Path | None, section: str) -> None:
    """A report's outputs: folder/summary.json (atomically), `text` printed, and `text` put
    into the marked `section` of the markdown file `doc` when one is given."""
    with atomic_path(Path(folder) / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=1) + "\n")
    print(text)
    if doc:
        replace_section(doc, section, text)


def summarise(rows: Sequence[dict]) -> list[dict]:
    """One line per cell: completion with its Wilson interval, the geometric mean of
    iterations with a bootstrap interval, capped and all-dead runs apart."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(k) for k in GROUP), []).append(r)
    out = []
    for key, rs in groups.items():
        it = np.array([r["iterations"] for r in rs], dtype=np.float64)
        k = sum(r["cleared"] for r in rs)
        lo, hi = wilson(k, len(rs))
        g = geometric_mean_ci(it)
        out.append(dict(zip(GROUP, key)) | {
            "runs": len(rs), "cleared": k, "cleared_low": round(lo, 4), "cleared_high": round(hi, 4),
            "geo_mean": round(g[0], 1), "geo_low": round(g[1], 1), "geo_high": round(g[2], 1),
            "median": float(np.median(it)), "min": float(it.min()), "max": float(it.max()),
            "capped": sum(r.get("end") == "cap" for r in rs), "all_dead": sum(r.get("end") == "all_dead" for r in rs),
            "mean_kills": float(np.mean([r.get("kills", 0) for r in rs])),
            "mean_stuck": float(np.mean([r.get("stuck", 0) for r in rs])),
            "mean_repairs": float(np.mean([r["repairs"] for r in rs])),
            "mean_intercepts": float(np.mean([r["intercepts"] for r in rs])),
        })
    out.sort(key=lambda s: tuple(str(s[k]) for k in GROUP))
    return out


def write_summary(summary: Sequence[dict], path: str | Path) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=SUMMARY_FIELDS)
        w.writeheader()
        for s in summary:
            w.writerow({k: ("" if s.get(k) is None else s.get(k)) for k in SUMMARY_FIELDS})
    return path


# ---------------------------------------------------------------- Figure 7 curve
def paper_curve(x: np.ndarray | float) -> np.ndarray:
    """The paper's fit C*K^(Z*x^M), C = 99.6, K = 10091, M = -0.16, Z = 1.1."""
    return 99.6 * 10091.0 ** (1.1 * np.asarray(x, dtype=float) ** -0.16)


def fit_curve(x: Sequence[float], y: Sequence[float]) -> dict:
    """Least squares of log f = log C + Z log K * x^M. Z and K enter only as their product
    A = Z ln K, so we fit (C, A, M) and report K for the paper's Z = 1.1: for each M on a
    fine grid the rest is linear in log space; M is then the best grid value."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    ly = np.log(y)
    best = None
    for m in np.linspace(-3.0, -0.005, 1200):
        X = np.stack([np.ones_like(x), x ** m], axis=1)
        coef, *_ = np.linalg.lstsq(X, ly, rcond=None)
        err = float(((X @ coef - ly) ** 2).sum())
        if best is None or err < best[0]:
            best = (err, m, coef)
    err, m, (lc, a) = best
    ss_tot = float(((ly - ly.mean()) ** 2).sum())
    return {"C": float(math.exp(lc)), "A": float(a), "M": float(m), "Z": 1.1, "K": float(math.exp(a / 1.1)),
            "r2_log": 1.0 - err / ss_tot if ss_tot > 0 else 1.0, "points": len(x)}


def fit_value(fit: dict, x: np.ndarray | float) -> np.ndarray:
    return fit["C"] * np.exp(fit["A"] * np.asarray(x, dtype=float) ** fit["M"])


def endings_markdown(rows: Sequence[dict]) -> list[str]:
    """How the Figure 5 runs ended, and what the capped ones were doing."""
    teams = [r for r in rows if r["experiment"] == "teams" and r.get("mode") in (None, "learning")]
    if not teams:
        return []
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

    team = Task(experiment=row["experiment"], map=row["map"], team=row["team"], team_size=row["team_size"],
                seed=row["seed"], trials=1).make_team()
    return [ROLES[r] for r in team.roles]


def curves_markdown(rows: Sequence[dict]) -> list[str]:
    """The rule at 20, 30, ... trials along the long curves (experiment `curves`), the first
    number of trials at which each map is flat, and what the longer training buys."""
    maps = maps_of([r for r in rows if r["experiment"] == "curves"])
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
        h = teams_cell(rows, m, "homogeneous")
        lines.append(f"| {m} | " + " | ".join(cols) + f" | {first or f'> {n}'} | "
                     f"{fmt_ratio(ratio(teams_cell(rows, m, 'qlearn'), h))} | {fmt_ratio(ratio(cell, h))} |")
    return lines + [""]


def results_markdown(rows: Sequence[dict], tune_best: dict | None = None) -> str:
    lines: list[str] = []
    maps = maps_of([r for r in rows if r["experiment"] == "teams"])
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
            lines.append(f"| {m} | " + " | ".join(cell_text(teams_cell(rows, m, t)) for t in FIG5_TEAMS) + " |")
        lines += ["", "Paired ratios against the homogeneous team, same worlds (95 % bootstrap), = the forest plot:",
                  "", "| map | 3/1/2 | 2/2/2 | Q-learning (learning on) | Q-learning (greedy, frozen) | "
                      "tuned, ours | tuned, Table 2 |", "|---|---|---|---|---|---|---|"]
        for m in maps:
            h = teams_cell(rows, m, "homogeneous")
            cols = [ratio(teams_cell(rows, m, t), h) for t in ("het_3_1_2", "het_2_2_2", "qlearn")]
            cols.append(ratio(teams_cell(rows, m, "qlearn", mode="greedy"), h))
            cols += [ratio(teams_cell(rows, m, f"qlearn_tuned_{t}"), h) for t in ("ours", "paper")]
            lines.append(f"| {m} | " + " | ".join(fmt_ratio(c) for c in cols) + " |")
        lines.append("")
        kills = []
        for t in FIG5_TEAMS:
            rs = [r for m in maps for r in teams_cell(rows, m, t).values()]
            if rs:
                kills.append(f"{LABEL[t]} {np.mean([r['kills'] for r in rs]):.1f} kills / "
                             f"{np.mean([r['stuck'] for r in rs]):.1f} hazards per run")
        lines += ["Deaths by cause, all maps: " + "; ".join(kills) + ".", ""]
    if any(r["experiment"] == "tuned" for r in rows):
        lines += ["### Figure 6 — tuned Q-learning", "",
                  "| map | homogeneous | tuned, ours (learning on) | tuned, ours (greedy) | tuned, Table 2 "
                  "(learning on) |", "|---|---|---|---|---|"]
        for m in maps:
            lines.append(f"| {m} | {cell_text(teams_cell(rows, m, 'homogeneous'))} | "
                         f"{cell_text(teams_cell(rows, m, 'qlearn_tuned_ours'))} | "
                         f"{cell_text(teams_cell(rows, m, 'qlearn_tuned_ours', mode='greedy'))} | "
                         f"{cell_text(teams_cell(rows, m, 'qlearn_tuned_paper'))} |")
        lines.append("")
    lines += tuning_markdown(rows, tune_best)
    conv = convergence(rows)
    if conv:
        lines += ["### Training to convergence", "",
                  "Untuned Q-learning, teams of 6: the last 10 training trials against the 10 before, per world "
                  f"(geometric, paired; flat = 95 % lower bound above {CONVERGED_RATIO}):", "",
                  "| map | trials | worlds | last 10 / previous 10 | flat |", "|---|---|---|---|---|"]
        for m, c in conv.items():
            lines.append(f"| {m} | {c['trials']} | {c['worlds']} | {fmt_ratio(c['ratio'])} | "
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


def _wall_by(rows, key) -> dict:
    """Summed wall_s and evaluated worlds per key(row): each task runs on one core, and a
    learning task's greedy rows carry its whole time, so greedy (and plain) rows count."""
    per: dict = {}
    for r in rows:
        if r.get("mode") in (None, "greedy") and r.get("wall_s") is not None:
            c = per.setdefault(key(r), [0.0, 0])
            c[0], c[1] = c[0] + r["wall_s"], c[1] + 1
    return per


def cost_markdown(rows) -> list[str]:
    """What each experiment cost the machine that ran it: core-minutes, the sum of its
    tasks' wall times, from the rows' own `wall_s`."""
    per = {e: v[0] for e, v in _wall_by(rows, lambda r: r["experiment"]).items()}
    if not per:
        return []
    lines = ["### What the protocol cost", "",
             "Core-minutes of the machine that ran these rows (the sum of its tasks' wall times, from `wall_s`); "
             "on 2 cores the wall clock is about half. docs/PERFORMANCE.md relates machines by their bench.", "",
             "| experiment | core-minutes |", "|---|---|"]
    lines += [f"| {e} | {m / 60:,.0f} |" for e, m in sorted(per.items(), key=lambda x: -x[1])]
    lines.append(f"| all | {sum(per.values()) / 60:,.0f} |")
    n, wall = repeated_tuning_worlds(rows)
    return lines + ["", f"Tuning worlds that a later stage ran again instead of taking its first worlds from the "
                        f"stage before (runner.reuse_prefix): {n}, {wall / 60:,.0f} core-minutes.", ""]


def cost_by_map_markdown(rows) -> list[str]:
    """Core-minutes by experiment (tuning by stage) and map, from the rows' `wall_s` (as
    cost_markdown), with each line's share of the whole and its evaluated worlds."""
    per = _wall_by(rows, lambda r: (r["experiment"] + (f" {r['tag']}" if r["experiment"] == "tune" and r.get("tag")
                                                      else ""), r["map"]))
    maps = sorted({m for _, m in per})
    names = sorted({e for e, _ in per}, key=lambda e: -sum(v[0] for (n, _), v in per.items() if n == e))
    total = sum(v[0] for v in per.values()) or 1.0
    lines = ["| experiment | " + " | ".join(maps) + " | all | share |", "|---|" + "---|" * (len(maps) + 2)]
    for e in names:
        cells = [per.get((e, m), [0.0, 0]) for m in maps]
        row_total = sum(c[0] for c in cells)
        lines.append(f"| {e} | " + " | ".join(f"{c[0] / 60:,.0f} ({c[1]})" if c[1] else "—" for c in cells)
                     + f" | {row_total / 60:,.0f} | {100 * row_total / total:.0f} % |")
    col = [sum(per.get((e, m), [0.0, 0])[0] for e in names) for m in maps]
    lines.append("| all | " + " | ".join(f"{c / 60:,.0f}" for c in col) + f" | {total / 60:,.0f} | 100 % |")
    n, wall = repeated_tuning_worlds(rows)
    return lines + ["", "Core-minutes (evaluated worlds in brackets). Repeated tuning runs that differ from the "
                        f"earlier stage's run of the same cell, seed and world (but for wall_s): "
                        f"{differing_tuning_repeats(rows)}; tuning worlds run again by a later stage: "
                        f"{n}, {wall / 60:,.0f} core-minutes."]


def _tuning_runs_in_stage_order(rows, modes: tuple) -> list[tuple[tuple, dict]]:
    """(run key, row) of the tuning rows in `modes`, stage 1 first: the run key is the
    cell, training trials, seed, world and mode, what decides the run."""
    def run_key(r):
        return tuple(r.get(k) for k in CELL if k != "tag") + (r["training_trials"], r["seed"], r["world"], r["mode"])
    tune = sorted((r for r in rows if r["experiment"] == "tune" and r.get("mode") in modes),
                  key=lambda r: r.get("tag") or "")
    return [(run_key(r), r) for r in tune]


def repeated_tuning_worlds(rows) -> tuple[int, float]:
    """Greedy tuning rows with a wall time whose cell, seed and world an earlier stage's rows
    already hold (the same run twice): how many, and their summed wall_s."""
    seen, n, wall = set(), 0, 0.0
    for k, r in _tuning_runs_in_stage_order(rows, ("greedy",)):
        if k in seen and r.get("wall_s"):
            n, wall = n + 1, wall + r["wall_s"]
        seen.add(k)
    return n, wall


def differing_tuning_repeats(rows) -> int:
    """Tuning rows (learning and greedy) whose run an earlier stage's rows hold with another
    outcome: any field but the labels (tag, trial, task) and wall_s differs."""
    labels = ("tag", "trial", "task", "wall_s")
    first: dict[tuple, dict] = {}
    differ = 0
    for k, r in _tuning_runs_in_stage_order(rows, ("learning", "greedy")):
        outcome = {f: v for f, v in r.items() if f not in labels}
        if k in first:
            differ += outcome != first[k]
        else:
            first[k] = outcome
    return differ


def tuning_markdown(rows, tune_best) -> list[str]:
    tune = [r for r in rows if r["experiment"] == "tune"]
    if not tune:
        return []
    lines = ["### Table 2 — staged tuning", "",
             "Cells are (learning rate, exploration rate, exploration decay, learning-rate decay); score = geometric "
             "mean of iterations on the tuning worlds (not the evaluation worlds).", "",
             "| map | stage 1: cells × worlds | paper's cell: stage-1 rank | stage 2: cells × worlds | ours | "
             "ours, stage 2 [95 %] | paper's, stage 2 [95 %] |", "|---|---|---|---|---|---|---|"]
    for m in maps_of(tune):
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
                     f"{geo_text(ours)} | {geo_text(pap)} |")
    finals = [(m, v) for m in maps_of(tune) if (v := finalists_verdict(tune, m))]
    if finals:
        lines += ["", "Stage 3, the finalists (stage 2's best two) on more tuning worlds; the rule, written before "
                  "its run: the lower geometric mean wins; it *separates* when the paired 95 % interval of "
                  "runner-up / winner lies above 1.", "",
                  "| map | worlds | winner [95 %] | runner-up [95 %] | runner-up / winner [95 %] | "
                  "P(winner best) | separates |", "|---|---|---|---|---|---|---|"]
        for m, v in finals:
            lo, hi = v["ratio"][1], v["ratio"][2]
            lines.append(f"| {m} | {v['worlds']} | {v['winner']} {geo_text(v['winner_geo'])} | {v['runner_up']} "
                         f"{geo_text(v['runner_up_geo'])} | {v['ratio'][0]:.2f} [{lo:.2f}, {hi:.2f}] | "
                         f"{v['p_best']:.2f} | {'yes' if v['separates'] else 'no'} |")
    return lines + [""]


def geo_text(g) -> str:
    return "—" if g is None else f"{g[0]:,.0f} [{g[1]:,.0f}, {g[2]:,.0f}]"


def cell_text(cell: dict[int, dict]) -> str:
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


def sweep_markdown(rows) -> list[str]:
    sweep = [r for r in rows if r["experiment"] == "sweep"]
    if not sweep:
        return []
    maps = maps_of(sweep)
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
            steps.append(f"{k0}→{k1}: {fmt_ratio(r)} (robot-iterations ×{per_robot:.2f})")
    if steps:
        lines += ["", "Adding robots, R4, paired worlds (iterations ratio [95 %]; robot-iterations = iterations × "
                      "robots, above 1 = each robot does less): " + "; ".join(steps) + "."]
    return lines + [""]


def enemy_markdown(rows) -> list[str]:
    en = [r for r in rows if r["experiment"] == "enemy"]
    if not en:
        return []
    maps = maps_of(en)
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
                    text += f", ×{fmt_ratio(r)}"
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
