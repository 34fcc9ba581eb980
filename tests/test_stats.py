"""The statistics helpers against answers known in advance: hand-computed cases and the
coverage of their intervals on synthetic data whose truth is known."""
from __future__ import annotations

import math

import numpy as np
import pytest

from roleswitch_sim.experiments.protocol.stats import geometric_mean, paired_ratio, wilson


def test_wilson_matches_hand_computed_intervals():
    # 8 of 10 at 95 %: the textbook interval (0.4902, 0.9433)
    lo, hi = wilson(8, 10)
    assert (round(lo, 4), round(hi, 4)) == (0.4902, 0.9433)
    assert wilson(0, 10)[0] == 0.0 and 0.0 < wilson(0, 10)[1] < 0.31
    assert wilson(10, 10)[1] == 1.0
    assert wilson(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError, match="successes <= n"):
        wilson(11, 10)


@pytest.mark.parametrize("p", [0.05, 0.3, 0.6, 0.95])
def test_wilson_intervals_cover_the_true_rate_about_95_percent_of_the_time(p):
    rng = np.random.default_rng(int(p * 100))
    n, reps = 30, 2000
    k = rng.binomial(n, p, reps)
    covered = sum(lo <= p <= hi for lo, hi in (wilson(int(x), n) for x in k))
    assert 0.92 <= covered / reps <= 0.99, covered / reps


def test_geometric_mean_and_its_refusals():
    assert geometric_mean([1.0, 100.0]) == pytest.approx(10.0)
    with pytest.raises(ValueError):
        geometric_mean([1.0, 0.0])


def test_paired_ratio_is_exact_for_a_constant_factor_and_recovers_a_known_ratio():
    b = np.array([1000.0, 5000.0, 20000.0, 300.0])
    r, lo, hi = paired_ratio(2.0 * b, b)
    assert r == pytest.approx(2.0) and lo == pytest.approx(2.0) and hi == pytest.approx(2.0)
    with pytest.raises(ValueError, match="equal-length"):
        paired_ratio([1.0, 2.0], [1.0])


def test_paired_bootstrap_intervals_cover_the_true_ratio_about_95_percent_of_the_time():
    """Worlds differ wildly (log-normal difficulty shared by both teams); team A takes a
    true 1.5x as long, with its own noise: the interval must cover 1.5 in ~95 % of data sets,
    and be much narrower than an unpaired comparison would allow."""
    rng = np.random.default_rng(3)
    true, n, reps, covered, widths = 1.5, 30, 400, 0, []
    for rep in range(reps):
        world = rng.lognormal(9.0, 1.5, n)                  # shared difficulty of each world
        a = world * true * rng.lognormal(0.0, 0.4, n)
        b = world * rng.lognormal(0.0, 0.4, n)
        r, lo, hi = paired_ratio(a, b, resamples=2000, seed=rep)
        covered += lo <= true <= hi
        widths.append(math.log(hi / lo))
    assert 0.91 <= covered / reps <= 0.98, covered / reps
    assert np.median(widths) < 0.5        # log-width ~ 2 * 1.96 * 0.4 * sqrt(2) / sqrt(30) = 0.40


def test_stratified_ratio_weighs_maps_equally_and_covers_a_known_ratio():
    from roleswitch_sim.experiments.protocol.stats import stratified_ratio
    b1, b2 = np.array([10.0, 20.0, 40.0]), np.array([1000.0, 3000.0, 500.0, 200.0])
    r, lo, hi = stratified_ratio([(2.0 * b1, b1), (8.0 * b2, b2)])
    assert r == pytest.approx(4.0) and lo == pytest.approx(4.0) and hi == pytest.approx(4.0)   # sqrt(2 * 8)
    rng = np.random.default_rng(5)
    true, covered, reps = 0.7, 0, 300
    for rep in range(reps):
        pairs = []
        for m in range(3):
            world = rng.lognormal(8.0 + m, 1.2, 20)
            pairs.append((world * true * rng.lognormal(0, 0.5, 20), world * rng.lognormal(0, 0.5, 20)))
        r, lo, hi = stratified_ratio(pairs, resamples=2000, seed=rep)
        covered += lo <= true <= hi
    assert 0.90 <= covered / reps <= 0.99, covered / reps
    with pytest.raises(ValueError, match="no maps"):
        stratified_ratio([])


def test_paired_difference_of_completion_covers_a_known_difference():
    from roleswitch_sim.experiments.protocol.stats import paired_difference
    assert paired_difference([1, 1, 1, 1], [0, 0, 0, 0]) == (1.0, 1.0, 1.0)
    rng = np.random.default_rng(9)
    covered, reps = 0, 300
    for rep in range(reps):          # rates 0.7 vs 0.5 on 60 worlds, correlated through a shared draw
        u = rng.random(60)
        a, b = (u < 0.7).astype(float), (u < 0.5).astype(float)
        flip = rng.random(60) < 0.2
        a[flip] = (rng.random(flip.sum()) < 0.7)
        d, lo, hi = paired_difference(a, b, resamples=2000, seed=rep)
        covered += lo <= 0.2 <= hi
    assert 0.90 <= covered / reps <= 0.99, covered / reps


def test_stratified_geometric_mean_weighs_each_map_the_same():
    from roleswitch_sim.experiments.protocol.stats import stratified_geometric_mean_ci
    v, lo, hi = stratified_geometric_mean_ci([[1.0, 100.0], [1000.0] * 5])   # maps at 10 and 1000 -> 100
    assert v == pytest.approx(100.0) and lo <= v <= hi
    assert stratified_geometric_mean_ci([[5.0, 5.0]])[1:] == pytest.approx((5.0, 5.0))


def test_rank_stability_finds_a_clear_winner_and_refuses_to_crown_a_lucky_one():
    from roleswitch_sim.experiments.protocol.stats import rank_stability
    rng = np.random.default_rng(4)
    world = rng.normal(0.0, 1.0, 30)                       # what every cell shares about a world
    base = np.exp(10.0 + world)
    best = base * np.exp(-0.4 + rng.normal(0, 0.1, 30))    # clearly 33 % faster on every world
    cells = {"a": base * np.exp(rng.normal(0, 0.1, 30)), "best": best, "c": base * np.exp(rng.normal(0, 0.1, 30))}
    p = rank_stability(cells, resamples=4000)
    assert p["best"] > 0.99 and abs(sum(p.values()) - 1.0) < 1e-12
    # the same cells without a real difference: no cell is the best with confidence
    tie = {n: base * np.exp(rng.normal(0, 0.3, 30)) for n in ("a", "b", "c", "d")}
    q = rank_stability(tie, resamples=4000)
    assert max(q.values()) < 0.9 and min(q.values()) > 0.0
    # pairing: the world effect (sd 1, much larger than the 0.4 gap) does not hide the winner,
    # which an unpaired bootstrap (each cell's worlds drawn apart) would
    assert rank_stability({"base": base, "best": best}, resamples=2000)["best"] > 0.99
    with pytest.raises(ValueError, match=">= 2 cells"):
        rank_stability({"a": base})


def test_profile_shares_counts_each_sample_once_per_frame(tmp_path):
    """tools.profile_shares on a hand-written py-spy raw profile: a frame twice on one stack
    (recursion) counts once, an empty stack is a sample without a Python frame, and a line
    without a count is refused naming the file and line."""
    from roleswitch_sim.tools.profile_shares import NO_FRAME, matched, shares
    f = tmp_path / "p.txt"
    f.write_text("main (a.py:1);spin (s.py:9) 6\nmain (a.py:1);detect (d.py:3);detect (d.py:3) 3\n 1\n")
    total, inclusive, own = shares(f)
    assert total == 10 and inclusive["main (a.py:1)"] == 9 and inclusive["detect (d.py:3)"] == 3
    assert own["spin (s.py:9)"] == 6 and own[NO_FRAME] == 1 and own["main (a.py:1)"] == 0
    assert matched(f, "detect") == 3 and matched(f, "a.py") == 9
    f.write_text("main (a.py:1);spin (s.py:9)\n")
    with pytest.raises(SystemExit, match=r"p.txt:1: not a py-spy raw line"):
        shares(f)
