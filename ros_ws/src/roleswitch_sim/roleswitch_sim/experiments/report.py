"""From runs.jsonl rows to summary.csv, the best tuning per map, the Figure 7 fit and the
plots in the manner of Figures 5, 6 and 7 (log-scale iterations, min-max error bars)."""
from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from roleswitch_robot.files import atomic_path

GROUP = ("experiment", "map", "team", "team_size", "reward_fn", "learning_rate", "exploration_rate",
         "exploration_decay", "tag")
SUMMARY_FIELDS = GROUP + ("runs", "cleared", "median", "mean", "min", "max", "mean_deaths", "mean_repairs",
                          "mean_intercepts")
TEAM_LABELS = {"het_3_1_2": "heterogeneous 3/1/2", "het_2_2_2": "heterogeneous 2/2/2",
               "homogeneous": "homogeneous hand-coded", "qlearn": "Q-learning (untuned)",
               "qlearn_tuned": "Q-learning (tuned)"}


def summarise(rows: Sequence[dict]) -> list[dict]:
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(k) for k in GROUP), []).append(r)
    out = []
    for key, rs in groups.items():
        it = np.array([r["iterations"] for r in rs], dtype=np.float64)
        out.append(dict(zip(GROUP, key)) | {
            "runs": len(rs), "cleared": sum(r["cleared"] for r in rs), "median": float(np.median(it)),
            "mean": float(it.mean()), "min": float(it.min()), "max": float(it.max()),
            "mean_deaths": float(np.mean([r["deaths"] for r in rs])),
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


def best_tuning(summary: Sequence[dict]) -> dict[str, tuple[float, float, float]]:
    """Per map, the tune cell with the lowest mean iterations (ties: more cleared, then grid order)."""
    best: dict[str, tuple] = {}
    for s in summary:
        if s["experiment"] != "tune":
            continue
        score = (s["mean"], -s["cleared"], s["learning_rate"], s["exploration_rate"], s["exploration_decay"])
        if s["map"] not in best or score < best[s["map"]][0]:
            best[s["map"]] = (score, (s["learning_rate"], s["exploration_rate"], s["exploration_decay"]))
    return {m: v[1] for m, v in sorted(best.items())}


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


# ---------------------------------------------------------------- plots
def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path: Path) -> Path:
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    _plt().close(fig)
    return path


def bar_plot(summary: Sequence[dict], experiment: str, series: Sequence[tuple[str, str, str | None]],
             title: str, path: str | Path) -> Path | None:
    """Grouped bars per map: mean iterations, min-max error bars, log y. series = (label, team, tag)."""
    cells = [s for s in summary if s["experiment"] == experiment]
    if not cells:
        return None
    plt = _plt()
    maps = sorted({s["map"] for s in cells}, key=lambda m: (len(m), m))
    fig, ax = plt.subplots(figsize=(max(6, 1.4 * len(maps) + 2), 4.2))
    width = 0.8 / len(series)
    for j, (label, team, tag) in enumerate(series):
        xs, ys, lo, hi = [], [], [], []
        for i, m in enumerate(maps):
            c = [s for s in cells if s["map"] == m and s["team"] == team and (tag is None or s["tag"] == tag)]
            if c:
                xs.append(i + (j - (len(series) - 1) / 2) * width)
                ys.append(c[0]["mean"])
                lo.append(c[0]["mean"] - c[0]["min"])
                hi.append(c[0]["max"] - c[0]["mean"])
        if xs:
            ax.bar(xs, ys, width, yerr=[lo, hi], capsize=2, label=label)
    ax.set_yscale("log")
    ax.set_xticks(range(len(maps)), maps)
    ax.set_ylabel("iterations to clear (mean, min-max)")
    ax.axhline(1_000_000, color="grey", lw=0.8, ls=":")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return _save(fig, Path(path))


def sweep_plot(summary: Sequence[dict], fit: dict | None, path: str | Path) -> Path | None:
    cells = [s for s in summary if s["experiment"] == "sweep"]
    if not cells:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for rf in sorted({s["reward_fn"] for s in cells}):
        sizes = sorted({s["team_size"] for s in cells if s["reward_fn"] == rf})
        means = [np.mean([s["mean"] for s in cells if s["reward_fn"] == rf and s["team_size"] == k]) for k in sizes]
        lo = [min(s["min"] for s in cells if s["reward_fn"] == rf and s["team_size"] == k) for k in sizes]
        hi = [max(s["max"] for s in cells if s["reward_fn"] == rf and s["team_size"] == k) for k in sizes]
        ax.errorbar(sizes, means, yerr=[np.subtract(means, lo), np.subtract(hi, means)], marker="o", capsize=2,
                    label=rf, alpha=0.85)
    xs = np.linspace(2, 12, 100)
    ax.plot(xs, paper_curve(xs), "k--", lw=1, label="paper fit")
    if fit:
        ax.plot(xs, fit_value(fit, xs), "k-", lw=1.5, label="our fit")
    ax.set_yscale("log")
    ax.set_xlabel("team size")
    ax.set_ylabel("iterations (mean over maps, min-max)")
    ax.set_title("Figure 7: reward function x team size")
    ax.legend(fontsize=8)
    return _save(fig, Path(path))


def sweep_points(summary: Sequence[dict]) -> tuple[list[float], list[float]]:
    """(team size, mean iterations averaged over maps) per reward function and size."""
    cells = [s for s in summary if s["experiment"] == "sweep"]
    xs, ys = [], []
    for rf in sorted({s["reward_fn"] for s in cells}):
        for k in sorted({s["team_size"] for s in cells if s["reward_fn"] == rf}):
            xs.append(float(k))
            ys.append(float(np.mean([s["mean"] for s in cells if s["reward_fn"] == rf and s["team_size"] == k])))
    return xs, ys


# ---------------------------------------------------------------- markdown for docs/REPRODUCTION.md
def _cell(s: dict | None) -> str:
    return "—" if s is None else f"{s['mean']:,.0f} ({s['cleared']}/{s['runs']})"


def _find(summary, experiment, m, team, tag=None):
    return next((s for s in summary if s["experiment"] == experiment and s["map"] == m and s["team"] == team
                 and (tag is None or s["tag"] == tag)), None)


def markdown_tables(summary: Sequence[dict]) -> str:
    """The tables of docs/REPRODUCTION.md: mean iterations (cleared/runs) per map and team."""
    out = []
    maps = sorted({s["map"] for s in summary if s["experiment"] in ("teams", "tuned")}, key=lambda m: (len(m), m))
    teams = ("het_3_1_2", "het_2_2_2", "homogeneous", "qlearn")
    if any(s["experiment"] == "teams" for s in summary):
        out.append("Figure 5 — mean iterations to clear (cleared/runs), teams of 6:\n")
        out.append("| map | " + " | ".join(TEAM_LABELS[t] for t in teams) + " |")
        out.append("|---|" + "---|" * len(teams))
        for m in maps:
            out.append(f"| {m} | " + " | ".join(_cell(_find(summary, "teams", m, t)) for t in teams) + " |")
        cleared = {t: sum(s["cleared"] for s in summary if s["experiment"] == "teams" and s["team"] == t)
                   for t in teams}
        runs = {t: sum(s["runs"] for s in summary if s["experiment"] == "teams" and s["team"] == t) for t in teams}
        out.append("| cleared, all maps | " + " | ".join(f"{cleared[t]}/{runs[t]}" for t in teams) + " |")
        gm = {t: math.exp(np.mean([math.log(_find(summary, "teams", m, t)["mean"]) for m in maps
                                   if _find(summary, "teams", m, t)])) for t in teams}
        out.append("| geometric mean of the map means | " + " | ".join(f"{gm[t]:,.0f}" for t in teams) + " |")
        ratio = [(_find(summary, "teams", m, "qlearn")["mean"] / _find(summary, "teams", m, "homogeneous")["mean"])
                 for m in maps if _find(summary, "teams", m, "qlearn") and _find(summary, "teams", m, "homogeneous")]
        out.append(f"\nQ-learning / homogeneous, per map: {', '.join(f'{r:.2f}' for r in ratio)}\n")
    if any(s["experiment"] == "tuned" for s in summary):
        out.append("Figure 6 — mean iterations (cleared/runs) with per-map tuned parameters:\n")
        out.append("| map | homogeneous hand-coded | Q-learning, paper's Table 2 | Q-learning, our tuning |")
        out.append("|---|---|---|---|")
        for m in maps:
            out.append(f"| {m} | {_cell(_find(summary, 'tuned', m, 'homogeneous'))} | "
                       f"{_cell(_find(summary, 'tuned', m, 'qlearn_tuned', 'paper'))} | "
                       f"{_cell(_find(summary, 'tuned', m, 'qlearn_tuned', 'ours'))} |")
        out.append("")
    best = best_tuning(summary)
    if best:
        from .grid import PAPER_TUNED
        out.append("Table 2 — best (learning rate, exploration rate, exploration decay) per map:\n")
        out.append("| map | ours | paper | paper's cell in our search: mean iterations (rank of "
                   f"{len({(s['learning_rate'], s['exploration_rate'], s['exploration_decay']) for s in summary if s['experiment'] == 'tune'})}) |")
        out.append("|---|---|---|---|")
        for m, v in best.items():
            cells = sorted((s for s in summary if s["experiment"] == "tune" and s["map"] == m), key=lambda s: s["mean"])
            p = PAPER_TUNED.get(m)
            rank = next((k + 1 for k, s in enumerate(cells)
                         if (s["learning_rate"], s["exploration_rate"], s["exploration_decay"]) == p), None)
            pm = next((s["mean"] for s in cells if (s["learning_rate"], s["exploration_rate"],
                                                    s["exploration_decay"]) == p), None)
            out.append(f"| {m} | {v} | {p} | {'—' if pm is None else f'{pm:,.0f} ({rank})'} |")
        out.append("")
    xs, ys = sweep_points(summary)
    if xs:
        cells = [s for s in summary if s["experiment"] == "sweep"]
        sizes = sorted({s["team_size"] for s in cells})
        rfs = sorted({s["reward_fn"] for s in cells})
        out.append("Figure 7 — mean iterations over the maps, per reward function and team size:\n")
        out.append("| reward | " + " | ".join(str(k) for k in sizes) + " |")
        out.append("|---|" + "---|" * len(sizes))
        for rf in rfs:
            row = []
            for k in sizes:
                c = [s["mean"] for s in cells if s["reward_fn"] == rf and s["team_size"] == k]
                row.append(f"{np.mean(c):,.0f}" if c else "—")
            out.append(f"| {rf} | " + " | ".join(row) + " |")
        out.append("| paper's curve | " + " | ".join(f"{paper_curve(k):,.0f}" for k in sizes) + " |")
        if len(set(xs)) >= 3:
            f = fit_curve(xs, ys)
            out.append(f"\nFit of C·K^(Z·x^M) to the {f['points']} points: C = {f['C']:.4g}, K = {f['K']:.4g} "
                       f"(Z = 1.1 fixed), M = {f['M']:.3f}, R² (log) = {f['r2_log']:.3f}; "
                       "the paper: C = 99.6, K = 10091, Z = 1.1, M = −0.16.")
        means = {(rf, k): float(np.mean(c)) for rf in rfs for k in sizes
                 if (c := [s["mean"] for s in cells if s["reward_fn"] == rf and s["team_size"] == k])}
        spread = [(k, max(v) / min(v)) for k in sizes if (v := [means[rf, k] for rf in rfs if (rf, k) in means])]
        falls = [means[rf, sizes[0]] / means[rf, sizes[-1]] for rf in rfs if (rf, sizes[0]) in means
                 and (rf, sizes[-1]) in means]
        out.append("Spread of the reward functions at each team size (max/min of their means): "
                   + ", ".join(f"{k}: {r:.2f}" for k, r in spread)
                   + (f"; from {sizes[0]} to {sizes[-1]} robots the mean falls {min(falls):.1f}-{max(falls):.1f}x."
                      if falls else "."))
    return "\n".join(out) + "\n"
