"""The protocol's figures (forest plot, learning curves, Figures 5-7, the enemy study),
written atomically."""
from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from roleswitch_robot.files import atomic_path

from . import stats
from .cell_comparisons import (
    FIG5_TEAMS,
    maps_of,
    ratio,
    select,
    sweep_cells,
    teams_cell,
)
from .claims import (
    LABEL,
)
from .report import fit_curve, fit_value, paper_curve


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


FIG5_SERIES = [(LABEL[t], t, "learning") for t in FIG5_TEAMS]
FIG6_SERIES = [("homogeneous", "homogeneous", "learning"), ("tuned, ours", "qlearn_tuned_ours", "learning"),
               ("tuned, ours (greedy)", "qlearn_tuned_ours", "greedy"), ("tuned, Table 2", "qlearn_tuned_paper", "learning")]
FOREST_SERIES = [("3/1/2", "het_3_1_2", "learning"), ("2/2/2", "het_2_2_2", "learning"),
                 ("Q-learning", "qlearn", "learning"), ("Q-learning greedy", "qlearn", "greedy"),
                 ("tuned, ours", "qlearn_tuned_ours", "learning"), ("tuned, Table 2", "qlearn_tuned_paper", "learning")]


def plots(rows: Sequence[dict], out: Path) -> list[Path]:
    """Every figure the rows can give (FIGURES, in order), written into `out`; the files written."""
    made = []
    for name, figure in FIGURES:
        fig = figure(rows)
        if fig is not None:
            made.append(_save(fig, out / name))
    return made


def _teams_maps(rows: Sequence[dict]) -> list[str]:
    return maps_of([r for r in rows if r["experiment"] == "teams"])


def forest(rows: Sequence[dict]):
    """Paired ratio to the homogeneous team, per map and team (95 % bootstrap)."""
    maps = _teams_maps(rows)
    if not maps:
        return None
    fig, ax = _plt().subplots(figsize=(7.5, 0.9 + 0.75 * len(maps)))
    series = FOREST_SERIES
    for j, (label, team, mode) in enumerate(series):
        ys, xs, lo, hi = [], [], [], []
        for i, m in enumerate(maps):
            r = ratio(teams_cell(rows, m, team, mode=mode), teams_cell(rows, m, "homogeneous"))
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
    return fig


def _bars(rows: Sequence[dict], teams: list, title: str):
    """Geometric mean iterations per map and team, with 95 % bootstrap intervals; None when empty."""
    plt = _plt()
    maps = _teams_maps(rows)
    if not maps:
        return None
    fig, ax = plt.subplots(figsize=(max(6, 1.4 * len(maps) + 2), 4.2))
    width = 0.8 / len(teams)
    drawn = False
    for j, (label, team, mode) in enumerate(teams):
        xs, ys, lo, hi = [], [], [], []
        for i, m in enumerate(maps):
            c = teams_cell(rows, m, team, mode=mode)
            if c:
                g = stats.geometric_mean_ci([r["iterations"] for r in c.values()])
                xs.append(i + (j - (len(teams) - 1) / 2) * width)
                ys.append(g[0])
                lo.append(g[0] - g[1])
                hi.append(g[2] - g[0])
        if xs:
            drawn = True
            ax.bar(xs, ys, width, yerr=[lo, hi], capsize=2, label=label)
    if not drawn:
        plt.close(fig)
        return None
    ax.set_yscale("log")
    ax.set_xticks(range(len(maps)), maps)
    ax.set_ylabel("iterations (geometric mean, 95 % bootstrap)")
    ax.axhline(1_000_000, color="grey", lw=0.8, ls=":")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return fig


def figure5(rows: Sequence[dict]):
    """Figure 5: the teams of 6 per map."""
    return _bars(rows, FIG5_SERIES, "Figure 5: teams of 6")


def figure6(rows: Sequence[dict]):
    """Figure 6: tuned Q-learning against the homogeneous team."""
    if not any(r["experiment"] == "tuned" for r in rows):
        return None
    return _bars(rows, FIG6_SERIES, "Figure 6: tuned Q-learning")


def curves(rows: Sequence[dict]):
    """Learning curves per map: geometric mean over worlds, 95 % band."""
    plt = _plt()
    maps = _teams_maps(rows)
    if not maps:
        return None
    cols = min(4, len(maps))
    nrows = math.ceil(len(maps) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(3.2 * cols, 2.6 * nrows), squeeze=False)
    any_curve = False
    for i, m in enumerate(maps):
        ax = axes[i // cols][i % cols]
        long = any(r["experiment"] == "curves" and r["map"] == m for r in rows)
        for exp, team, tag, label in (("curves" if long else "teams", "qlearn", None, "untuned"),
                                      ("tuned", "qlearn_tuned", "ours", "tuned, ours")):
            runs = [r["training_curve"] for r in select(rows, exp, m, team, tag=tag).values()
                    if r.get("training_curve")]
            if not runs:
                continue
            any_curve = True
            lc = np.log(np.array(runs, float))
            mean, se = lc.mean(axis=0), lc.std(axis=0, ddof=1) / math.sqrt(len(lc)) if len(lc) > 1 else 0 * lc[0]
            t = np.arange(1, lc.shape[1] + 1)
            ax.plot(t, np.exp(mean), label=label)
            ax.fill_between(t, np.exp(mean - 1.96 * se), np.exp(mean + 1.96 * se), alpha=0.25)
        h = teams_cell(rows, m, "homogeneous")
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
    if not any_curve:
        plt.close(fig)
        return None
    fig.suptitle("Learning curves: geometric mean over worlds, 95 % band", fontsize=10)
    fig.tight_layout()
    return fig


def figure7(rows: Sequence[dict]):
    """Figure 7: reward function x team size, and team size to 48 with the fitted curve."""
    sweep = [r for r in rows if r["experiment"] == "sweep"]
    if not sweep:
        return None
    smaps = maps_of(sweep)
    fig, axes = _plt().subplots(1, 2, figsize=(11, 4.2))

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
        f = fit_curve(ks, gm)
        xx = np.linspace(min(ks), max(ks), 200)
        axes[1].plot(xx, fit_value(f, xx), "r--", lw=1, label="fit C·K^(Z·x^M)")
    axes[1].set_title("Team size to 48 (R4)")
    for ax in axes:
        ax.set_yscale("log")
        ax.set_xlabel("team size")
        ax.set_ylabel("iterations (geometric mean)")
        ax.legend(fontsize=7)
    return fig


def enemy(rows: Sequence[dict]):
    """The enemy study: clear rate and iterations against the enemy's speed, per team and seen range."""
    en = [r for r in rows if r["experiment"] == "enemy"]
    if not en:
        return None
    emaps = maps_of(en)
    fig, axes = _plt().subplots(1, 2, figsize=(11, 4))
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
    return fig


# The report's figures, in the order they are made: (file name, function of the rows).
FIGURES = (("forest.png", forest), ("fig5_teams.png", figure5), ("fig6_tuned.png", figure6),
           ("curves.png", curves), ("fig7_sweep.png", figure7), ("enemy.png", enemy))
