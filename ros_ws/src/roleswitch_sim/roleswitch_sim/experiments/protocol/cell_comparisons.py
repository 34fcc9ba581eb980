"""Cells of the protocol's rows: one (experiment, map, team) cell's runs by world, paired
comparisons of two cells on the same worlds, and ratios with their intervals. The claims,
the selections and the report all read rows through these."""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from . import stats
from .grid import FIXED_TEAMS

FIG5_TEAMS = (*FIXED_TEAMS, "qlearn")


def maps_of(rows) -> list[str]:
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


def teams_cell(rows, m, team, mode="learning"):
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


def fmt_ratio(r) -> str:
    return "—" if r is None else f"{r[0]:.2f} [{r[1]:.2f}, {r[2]:.2f}]"


def sweep_cells(sweep, maps, k, rf) -> list[dict[int, dict]]:
    """Each map's sweep cell of team size k and reward function rf (learning-on rows by world)."""
    return [select(sweep, "sweep", m, "qlearn", size=k, reward_fn=rf) for m in maps]


def sweep_geo(sweep, maps, k, rf) -> float | None:
    """Geometric mean over maps of the per-map geometric means (every map weighs the same)."""
    gs = [math.log(stats.geometric_mean([r["iterations"] for r in c.values()]))
          for c in sweep_cells(sweep, maps, k, rf) if c]
    return math.exp(float(np.mean(gs))) if gs else None

SPECIALISED_SHARE = 0.6      # §7: one robot >= 60 % FORAGER, the other >= 60 % SOLDIER + MECHANIC


def is_specialised(role_shares: list[list[float]]) -> bool:
    """One robot >= 60 % of its time alive as FORAGER, another >= 60 % as SOLDIER or MECHANIC
    (in a pair: the one and the other, §7's reading)."""
    if len(role_shares) < 2:
        return False
    f = [s[0] >= SPECIALISED_SHARE for s in role_shares]
    g = [s[1] + s[2] >= SPECIALISED_SHARE for s in role_shares]
    return any(f[i] and g[j] for i in range(len(f)) for j in range(len(g)) if i != j)
