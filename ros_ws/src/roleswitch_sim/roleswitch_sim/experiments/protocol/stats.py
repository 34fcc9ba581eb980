"""Statistics for the paper's claims: completion rates with Wilson intervals, and paired
ratios of geometric means with bootstrap intervals (numpy only).

A claim compares teams on the *same* worlds (a world's mines, hazards and enemy depend on
the seed, the map and the world's index, not on the team), so the comparison is paired:
the ratio of geometric means of iterations, team A over team B, is exp(mean(log a_i -
log b_i)) over worlds i, and its interval comes from resampling worlds, not runs.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

Z95 = 1.959963984540054      # the standard normal's 97.5 % point


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (0.95 by default); (0, 1) for n = 0."""
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f"wilson: need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    lo = 0.0 if successes == 0 else max(0.0, centre - half)      # exact at the ends (no rounding dust)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


def geometric_mean(x: Sequence[float]) -> float:
    a = np.asarray(x, float)
    if a.size == 0 or np.any(a <= 0):
        raise ValueError("geometric_mean: need positive values")
    return float(np.exp(np.log(a).mean()))


def paired_ratio(a: Sequence[float], b: Sequence[float], level: float = 0.95, resamples: int = 10000,
                 seed: int = 0) -> tuple[float, float, float]:
    """(ratio, low, high): geometric mean of a over that of b on the same worlds (a[i] and
    b[i] from world i), with a percentile bootstrap interval over worlds."""
    la, lb = np.log(np.asarray(a, float)), np.log(np.asarray(b, float))
    if la.shape != lb.shape or la.size < 2:
        raise ValueError(f"paired_ratio: need two equal-length samples of >= 2 worlds, got {la.size} and {lb.size}")
    point, lo, hi = _bootstrap([la - lb], level, resamples, seed)
    return float(np.exp(point)), float(np.exp(lo)), float(np.exp(hi))


def _bootstrap(groups: Sequence[np.ndarray], level: float, resamples: int, seed: int) -> tuple[float, float, float]:
    """(mean, low, high) of the mean over groups of each group's mean, every group weighing
    the same; a percentile bootstrap that resamples within each group."""
    rng = np.random.default_rng(seed)
    boot = np.zeros(resamples)
    for g in groups:
        boot += g[rng.integers(0, g.size, (resamples, g.size))].mean(axis=1)
    boot /= len(groups)
    tail = (1.0 - level) / 2.0
    lo, hi = np.quantile(boot, [tail, 1.0 - tail])
    return float(np.mean([g.mean() for g in groups])), float(lo), float(hi)


def stratified_ratio(pairs: Sequence[tuple[Sequence[float], Sequence[float]]], level: float = 0.95,
                     resamples: int = 10000, seed: int = 0) -> tuple[float, float, float]:
    """(ratio, low, high) over several maps at once: each element of `pairs` is one map's
    (a, b) on the same worlds; the ratio is exp of the mean over maps of each map's mean
    log(a_i / b_i) (every map weighs the same), the bootstrap resamples worlds within each map."""
    if not pairs:
        raise ValueError("stratified_ratio: no maps")
    diffs = []
    for a, b in pairs:
        la, lb = np.log(np.asarray(a, float)), np.log(np.asarray(b, float))
        if la.shape != lb.shape or la.size < 2:
            raise ValueError(f"stratified_ratio: each map needs two equal-length samples of >= 2 worlds, "
                             f"got {la.size} and {lb.size}")
        diffs.append(la - lb)
    point, lo, hi = _bootstrap(diffs, level, resamples, seed)
    return float(np.exp(point)), float(np.exp(lo)), float(np.exp(hi))


def paired_difference(a: Sequence[float], b: Sequence[float], level: float = 0.95, resamples: int = 10000,
                      seed: int = 0) -> tuple[float, float, float]:
    """(mean(a - b), low, high) on the same worlds, percentile bootstrap over worlds (e.g. a
    difference of completion rates with a, b the 0/1 cleared flags)."""
    d = np.asarray(a, float) - np.asarray(b, float)
    if d.size < 2:
        raise ValueError(f"paired_difference: need >= 2 paired worlds, got {d.size}")
    return _bootstrap([d], level, resamples, seed)


def geometric_mean_ci(x: Sequence[float], level: float = 0.95, resamples: int = 10000,
                      seed: int = 0) -> tuple[float, float, float]:
    """(geometric mean, low, high) with a percentile bootstrap interval."""
    lx = np.log(np.asarray(x, float))
    if lx.size < 2:
        v = float(np.exp(lx.mean())) if lx.size else float("nan")
        return v, v, v
    point, lo, hi = _bootstrap([lx], level, resamples, seed)
    return float(np.exp(point)), float(np.exp(lo)), float(np.exp(hi))


def stratified_geometric_mean_ci(groups: Sequence[Sequence[float]], level: float = 0.95, resamples: int = 10000,
                                 seed: int = 0) -> tuple[float, float, float]:
    """(value, low, high): exp of the mean over groups (maps) of each group's mean log, every
    group weighing the same; the bootstrap resamples within each group."""
    logs = [np.log(np.asarray(g, float)) for g in groups if len(g)]
    if not logs:
        raise ValueError("stratified_geometric_mean_ci: no groups")
    point, lo, hi = _bootstrap(logs, level, resamples, seed)
    return float(np.exp(point)), float(np.exp(lo)), float(np.exp(hi))


def rank_stability(cells: dict[str, Sequence[float]], resamples: int = 10000, seed: int = 0) -> dict[str, float]:
    """For cells (e.g. tuning cells) run on the same worlds — cells[name][i] the iterations
    of world i — the bootstrap probability that each is the best (lowest geometric mean):
    worlds are resampled jointly, so what all cells share about a world does not blur the
    ranking. A winner whose probability is far below 1 was chosen by its worlds' luck."""
    names = list(cells)
    if len(names) < 2:
        raise ValueError(f"rank_stability: need >= 2 cells, got {len(names)}")
    logs = np.log(np.array([np.asarray(cells[n], float) for n in names]))
    if logs.ndim != 2 or logs.shape[1] < 2:
        raise ValueError("rank_stability: every cell needs the same >= 2 worlds")
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, logs.shape[1], (resamples, logs.shape[1]))
    means = logs[:, idx].mean(axis=2)                 # (cells, resamples)
    wins = np.bincount(np.argmin(means, axis=0), minlength=len(names))
    return {n: float(w / resamples) for n, w in zip(names, wins)}
