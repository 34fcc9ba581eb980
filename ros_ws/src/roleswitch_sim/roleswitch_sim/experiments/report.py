"""From runs.jsonl rows to summary.csv (intervals per cell), the Figure 7 curve and its fit,
and the plotting helpers of claims.py."""
from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from roleswitch_robot.files import atomic_path

GROUP = ("experiment", "map", "team", "team_size", "reward_fn", "learning_rate", "exploration_rate",
         "exploration_decay", "learning_rate_decay", "enemy_speed", "enemy_seen_range", "tag", "mode",
         "training_trials")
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
    import json
    with atomic_path(Path(folder) / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=1) + "\n")
    print(text)
    if doc:
        replace_section(doc, section, text)


def summarise(rows: Sequence[dict]) -> list[dict]:
    """One line per cell: completion with its Wilson interval, the geometric mean of
    iterations with a bootstrap interval, capped and all-dead runs apart."""
    from .stats import geometric_mean_ci, wilson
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
