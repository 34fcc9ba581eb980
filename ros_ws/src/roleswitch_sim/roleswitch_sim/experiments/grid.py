"""The paper's experiments as lists of tasks (docs/PAPER.md §6-§7), full-sized or --quick.

    teams   Figure 5: het_3_1_2, het_2_2_2, homogeneous, qlearn (untuned) on each map
    tune    Table 2: learning rate x exploration rate x exploration decay, per map
    tuned   Figure 6: qlearn_tuned with ours (from tune) and the paper's Table 2, vs homogeneous
    sweep   Figure 7: reward functions R1-R5 x team sizes 2..12, per map
    policy  §7: a 2-robot team trained on lab and on a map, policies written per robot
"""
from __future__ import annotations

import dataclasses
import itertools

from .task import Task

PAPER_MAPS = ("map1", "map2", "map3", "map4", "map5", "map6", "map7")

# Table 2: map -> (learning rate, exploration rate, exploration decay)
PAPER_TUNED = {
    "map1": (0.3, 0.1, 0.98), "map2": (0.1, 0.3, 0.99), "map3": (0.3, 0.2, 0.1), "map4": (0.1, 0.3, 0.98),
    "map5": (0.1, 0.2, 0.9995), "map6": (0.1, 0.5, 0.9995), "map7": (0.1, 0.3, 0.99),
}
# The tune grid: a small factorial around QLEARN's values plus every triple of Table 2, so
# the paper's choice for each map is always a candidate (14 cells; the full product of
# Table 2's values, 32 cells, is `tune_grid(full_product=True)`, --full-tune: 2.5x the time).
TUNE_LEARNING_RATES = (0.1, 0.3)
TUNE_EXPLORATION_RATES = (0.1, 0.3)
TUNE_EXPLORATION_DECAYS = (0.9, 0.99)
QUICK_TUNE = ((0.1, 0.3), (0.1, 0.3), (0.1, 0.99))
SWEEP_REWARDS = ("R1", "R2", "R3", "R4", "R5")
SWEEP_SIZES = (2, 4, 6, 8, 10, 12)
QUICK_SWEEP_SIZES = (2, 6)
# The untuned Q-learning team: MissionLab QLEARN's demo values (docs/PAPER.md §4).
UNTUNED = (0.1, 0.1, 1.0)


@dataclasses.dataclass(frozen=True)
class Plan:
    """Sizes shared by every experiment of one invocation."""
    maps: tuple[str, ...]
    trials: int
    training_trials: int
    seed: int
    max_iterations: int = 1_000_000
    quick: bool = False
    full_tune: bool = False          # tune over the full product of Table 2's values (32 cells)


def _q(plan: Plan, experiment: str, m: str, team: str, size: int, rates: tuple[float, float, float],
       reward_fn: str = "R4", tag: str = "", trials: int | None = None) -> Task:
    lr, er, ed = rates
    return Task(experiment, m, team, size, plan.seed, trials or plan.trials, plan.training_trials, reward_fn,
                lr, er, ed, plan.max_iterations, tag)


def _fixed(plan: Plan, experiment: str, m: str, team: str, size: int = 6) -> Task:
    return Task(experiment, m, team, size, plan.seed, plan.trials, 0, max_iterations=plan.max_iterations)


def teams_tasks(plan: Plan) -> list[Task]:
    out = []
    for m in plan.maps:
        out += [_fixed(plan, "teams", m, t) for t in ("het_3_1_2", "het_2_2_2", "homogeneous")]
        out.append(_q(plan, "teams", m, "qlearn", 6, UNTUNED))
    return out


def tune_grid(quick: bool, full_product: bool = False) -> list[tuple[float, float, float]]:
    if quick:
        return list(itertools.product(*QUICK_TUNE))
    if full_product:
        values = [sorted({v[k] for v in PAPER_TUNED.values()}) for k in range(3)]
        return list(itertools.product(*values))
    cells = list(itertools.product(TUNE_LEARNING_RATES, TUNE_EXPLORATION_RATES, TUNE_EXPLORATION_DECAYS))
    return cells + [v for v in dict.fromkeys(PAPER_TUNED.values()) if v not in cells]


def tune_tasks(plan: Plan) -> list[Task]:
    # tuning uses fewer evaluated worlds per cell than the final comparison: it is a search
    n = max(2, plan.trials // 2)
    return [_q(plan, "tune", m, "qlearn", 6, r, trials=n) for m in plan.maps
            for r in tune_grid(plan.quick, plan.full_tune)]


def tuned_tasks(plan: Plan, ours: dict[str, tuple[float, float, float]]) -> list[Task]:
    out = []
    for m in plan.maps:
        out.append(_fixed(plan, "tuned", m, "homogeneous"))
        if m in PAPER_TUNED:
            out.append(_q(plan, "tuned", m, "qlearn_tuned", 6, PAPER_TUNED[m], tag="paper"))
        if m in ours:
            out.append(_q(plan, "tuned", m, "qlearn_tuned", 6, ours[m], tag="ours"))
    return out


def sweep_tasks(plan: Plan) -> list[Task]:
    sizes = QUICK_SWEEP_SIZES if plan.quick else SWEEP_SIZES
    rewards = ("R1", "R5") if plan.quick else SWEEP_REWARDS
    n = max(2, plan.trials // 2)    # 210 cells: each averages over the maps, so fewer worlds per cell
    return [_q(plan, "sweep", m, "qlearn", k, UNTUNED, reward_fn=r, trials=n)
            for m in plan.maps for k in sizes for r in rewards]


def policy_tasks(plan: Plan, maps: tuple[str, ...]) -> list[Task]:
    return [_q(plan, "policy", m, "qlearn", 2, PAPER_TUNED.get(m, UNTUNED), trials=1) for m in maps]
