"""The decision rules of docs/REPRODUCTION.md (experiments/protocol/claims.py) on synthetic runs
whose answer is known: each rule must be able to say supported, contradicted and not
decided."""
from __future__ import annotations

import numpy as np

from roleswitch_sim.experiments.protocol import cell_comparisons, claims


def _row(experiment, m, team, world, iterations, cleared=True, mode=None, tag=None, size=6, **kw):
    return {"experiment": experiment, "map": m, "team": team, "team_size": size, "world": world,
            "iterations": int(iterations), "cleared": cleared, "end": "cleared" if cleared else "cap",
            "mode": mode, "tag": tag, "kills": 0, "stuck": 0, "enemy_speed": None, "enemy_seen_range": None,
            "reward_fn": kw.pop("reward_fn", None), **kw}


def teams_rows(factor: dict[str, float], cleared: dict[str, float], maps=("map1", "map2"), n=30, seed=0,
               map4_het: float | None = None):
    """Figure 5 rows: each world has a difficulty shared by every team; team t takes
    factor[t] x as long (+ noise) and clears with probability cleared[t]."""
    rng = np.random.default_rng(seed)
    rows = []
    for m in maps:
        base = rng.lognormal(10, 1.0, n)
        for t in ("het_3_1_2", "het_2_2_2", "homogeneous", "qlearn"):
            for w in range(n):
                ok = rng.random() < cleared[t]
                f = map4_het if (m == "map4" and t.startswith("het") and map4_het is not None) else factor[t]
                it = base[w] * f * rng.lognormal(0, 0.1) if ok else 1_000_000
                rows.append(_row("teams", m, t, w, it, ok, mode="learning" if t == "qlearn" else None))
    return rows


def verdicts(rows):
    return {v["claim"]: v["verdict"] for v in claims.judge(rows)}


def test_c1_c3_follow_the_data_both_ways():
    f = {"het_3_1_2": 5.0, "het_2_2_2": 5.0, "homogeneous": 1.0, "qlearn": 1.5}
    v = verdicts(teams_rows(f, {"het_3_1_2": 0.3, "het_2_2_2": 0.9, "homogeneous": 1.0, "qlearn": 1.0}))
    assert v["C1"] == "supported" and v["C3"] == "supported"
    v = verdicts(teams_rows(f, {"het_3_1_2": 0.9, "het_2_2_2": 0.3, "homogeneous": 1.0, "qlearn": 1.0}))
    assert v["C1"] == "contradicted"
    v = verdicts(teams_rows(f, {"het_3_1_2": 0.8, "het_2_2_2": 0.8, "homogeneous": 1.0, "qlearn": 1.0}, seed=3))
    assert v["C1"] == "not decided"
    f2 = dict(f, qlearn=0.5)                           # Q-learning beats the homogeneous team
    assert verdicts(teams_rows(f2, {t: 1.0 for t in f2}))["C3"] == "contradicted"


def test_c2_needs_every_map_slower_and_map_4_quick():
    ok = {t: 1.0 for t in ("het_3_1_2", "het_2_2_2", "homogeneous", "qlearn")}
    f = {"het_3_1_2": 5.0, "het_2_2_2": 5.0, "homogeneous": 1.0, "qlearn": 1.5}
    maps = ("map1", "map2", "map4")
    assert verdicts(teams_rows(f, ok, maps=maps, map4_het=1.0))["C2"] == "supported"
    assert verdicts(teams_rows(f, ok, maps=maps, map4_het=5.0))["C2"] == "contradicted"   # map 4 not quick
    assert verdicts(teams_rows(dict(f, het_2_2_2=0.5), ok, maps=maps, map4_het=1.0))["C2"] == "contradicted"


def test_c4_ten_times_rule():
    ok = {t: 1.0 for t in ("het_3_1_2", "het_2_2_2", "homogeneous", "qlearn")}
    good = {"het_3_1_2": 20.0, "het_2_2_2": 20.0, "homogeneous": 1.0, "qlearn": 3.0}
    assert verdicts(teams_rows(good, ok))["C4"] == "supported"
    bad = dict(good, qlearn=15.0)          # below the heterogeneous teams but 15x the homogeneous one
    assert verdicts(teams_rows(bad, ok))["C4"] == "contradicted"


def test_c5_matches_beats_and_worse():
    ok = {t: 1.0 for t in ("het_3_1_2", "het_2_2_2", "homogeneous", "qlearn")}
    f = {"het_3_1_2": 5.0, "het_2_2_2": 5.0, "homogeneous": 1.0, "qlearn": 1.5}
    for tuned_factor, want in ((1.0, "supported"), (0.6, "supported"), (2.0, "contradicted")):
        rows = teams_rows(f, ok)
        hom = {(r["map"], r["world"]): r["iterations"] for r in rows if r["team"] == "homogeneous"}
        rng = np.random.default_rng(1)
        for (m, w), it in hom.items():
            for tag in ("ours", "paper"):
                rows.append(_row("tuned", m, "qlearn_tuned", w, it * tuned_factor * rng.lognormal(0, 0.05),
                                 mode="learning", tag=tag))
        assert verdicts(rows)["C5"] == want, tuned_factor


def test_convergence_rule_tells_a_flat_curve_from_a_falling_one():
    rows = []
    rng = np.random.default_rng(2)
    for w in range(20):
        flat = [int(30000 * rng.lognormal(0, 0.2)) for _ in range(30)]
        falling = [int(30000 * 0.93 ** t * rng.lognormal(0, 0.05)) for t in range(30)]
        rows.append(_row("teams", "map1", "qlearn", w, 1000, mode="learning", training_curve=flat))
        rows.append(_row("teams", "map2", "qlearn", w, 1000, mode="learning", training_curve=falling))
    conv = claims.convergence(rows)
    assert conv["map1"]["flat"] and not conv["map2"]["flat"]


def test_specialisation_rule():
    assert cell_comparisons.is_specialised([[0.9, 0.05, 0.05], [0.1, 0.5, 0.4]])
    assert cell_comparisons.is_specialised([[0.2, 0.7, 0.1], [0.65, 0.0, 0.35]])
    assert not cell_comparisons.is_specialised([[0.9, 0.05, 0.05], [0.7, 0.2, 0.1]])     # both forage
    assert not cell_comparisons.is_specialised([[0.5, 0.5, 0.0], [0.5, 0.0, 0.5]])
    # a team: some robot forages, another guards or mends (one robot cannot be both)
    assert cell_comparisons.is_specialised([[0.5, 0.5, 0.0], [0.9, 0.1, 0.0], [0.1, 0.1, 0.8]])
    assert not cell_comparisons.is_specialised([[0.9, 0.1, 0.0], [0.8, 0.2, 0.0], [0.7, 0.3, 0.0]])
    assert not cell_comparisons.is_specialised([[0.9, 0.1, 0.0]])                          # one robot
    assert not cell_comparisons.is_specialised([[0.5, 0.45, 0.05]] * 4)
    rows = []
    for w in range(40):
        spec = [[0.9, 0.05, 0.05], [0.1, 0.5, 0.4]]
        rows.append(_row("policy", "lab", "qlearn", w, 5000, mode="greedy", tag="trained", size=2,
                         role_shares=spec if w % 10 else [[0.5, 0.5, 0.0]] * 2, visited=["1" * 27] * 2))
        rows.append(_row("policy", "lab", "qlearn", w, 5000, mode="greedy", tag="random_tables", size=2,
                         role_shares=spec if w % 8 == 0 else [[0.5, 0.5, 0.0]] * 2, visited=["0" * 27] * 2))
    assert verdicts(rows)["C7"] == "supported"
