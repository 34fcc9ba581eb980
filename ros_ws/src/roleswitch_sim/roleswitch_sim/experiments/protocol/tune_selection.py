"""The selection stage: which tuning cells go on and which one wins (stages 1-3 of Table 2);
cli.tune and the report read it, the claims never decide it."""
from __future__ import annotations

from . import stats


def tune_scores(tune_rows, m: str, stage: str) -> list[tuple[tuple, tuple, list]]:
    """[(cell, geometric mean ci, iterations)] of one map and stage, best first."""
    cells: dict[tuple, list] = {}
    for r in tune_rows:
        if r["map"] == m and r.get("tag") == stage and r.get("mode") == "learning":
            c = (r["learning_rate"], r["exploration_rate"], r["exploration_decay"], r["learning_rate_decay"])
            cells.setdefault(c, []).append(r["iterations"])
    scored = [(c, stats.geometric_mean_ci(it), it) for c, it in cells.items()]
    return sorted(scored, key=lambda x: (x[1][0], x[0]))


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
