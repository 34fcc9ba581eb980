"""The protocol of docs/REPRODUCTION.md as lists of tasks, full-sized or --quick.

    teams   Figure 5: het_3_1_2, het_2_2_2, homogeneous, qlearn (untuned) on each map
    tune    Table 2, staged: many cells on a few tuning worlds, then the best cells and the
            paper's on more tuning worlds (learning-rate decay is one of the parameters)
    tuned   Figure 6: qlearn_tuned with ours (from tune) and the paper's Table 2 on the
            evaluation worlds (paired with teams' homogeneous team)
    sweep   Figure 7 and beyond: reward functions R1-R5 x team sizes 2..12, and R4 up to 48
    enemy   the enemy study: every team of Figure 5 against the enemy's speed x seen range
    curves  the learning curves to twice the protocol's training trials (untuned Q-learning,
            the evaluation worlds): where each map's curve goes flat
    policy  §7: many independent 2-robot trainings on lab (and a random-table baseline);
            one pair on a map

Every task of one map meets the same worlds (task.py): comparisons are paired.
"""
from __future__ import annotations

import dataclasses
import itertools
from typing import NamedTuple

from .task import TUNING_FIRST_WORLD, Task

PAPER_MAPS = ("map1", "map2", "map3", "map4", "map5", "map6", "map7")



class Cell(NamedTuple):
    """A cell of Q-learning parameters, by the names of RobotParams and Task (a tuple: a
    cell read back from rows or tune_best.json compares and hashes as one)."""
    learning_rate: float
    exploration_rate: float
    exploration_decay: float
    learning_rate_decay: float


QLEARN_LEARNING_RATE_DECAY = 0.9     # MissionLab QLEARN's demo value; the paper gives none
_Q = QLEARN_LEARNING_RATE_DECAY
# Table 2: map -> (learning rate, exploration rate, exploration decay); its learning-rate decay is QLEARN's
PAPER_TUNED: dict[str, Cell] = {
    "map1": Cell(0.3, 0.1, 0.98, _Q), "map2": Cell(0.1, 0.3, 0.99, _Q), "map3": Cell(0.3, 0.2, 0.1, _Q),
    "map4": Cell(0.1, 0.3, 0.98, _Q), "map5": Cell(0.1, 0.2, 0.9995, _Q), "map6": Cell(0.1, 0.5, 0.9995, _Q),
    "map7": Cell(0.1, 0.3, 0.99, _Q),
}
# The untuned Q-learning team: MissionLab QLEARN's demo values (docs/PAPER.md §4).
UNTUNED = Cell(0.1, 0.1, 1.0, _Q)
# Tuning stage 1: Table 2's two learning rates, exploration rates at both ends of its range,
# decays from "gone after one trial" (0.1, map 3's) to "kept" (0.9995), and a learning rate
# that decays as QLEARN's (0.9) or stays (1.0): 24 cells, plus the map's Table 2 cell.
TUNE_LEARNING_RATES = (0.1, 0.3)
TUNE_EXPLORATION_RATES = (0.1, 0.3)
TUNE_EXPLORATION_DECAYS = (0.1, 0.98, 0.9995)
TUNE_LEARNING_RATE_DECAYS = (0.9, 1.0)
STAGE2_CELLS = 4             # the best stage-1 cells that go on to stage 2 (with the paper's)
STAGE3_CELLS = 2             # the finalists: stage 2's best two, on stage 3's worlds
QUICK_TUNE = (Cell(0.1, 0.3, 0.98, 0.9), Cell(0.3, 0.1, 0.9995, 1.0))
SWEEP_REWARDS = ("R1", "R2", "R3", "R4", "R5")
SWEEP_SIZES = (2, 4, 6, 8, 10, 12)             # Figure 7
LARGE_SIZES = (16, 24, 32, 48)                 # beyond the paper: R4 only
TEAM_SIZES = (2, 4, 6, 8, 12, 16, 24, 32, 48)  # the team-size study
ENEMY_SPEEDS = (0.3, 0.5, 0.75)                # [m/s] slower than, as fast as, faster than the robots
ENEMY_SEEN_RANGES = (10.0, 30.0)               # [m] seen late, seen at the paper's 30 m
ENEMY_MAPS = ("map1", "map3", "map4")
FIXED_TEAMS = ("het_3_1_2", "het_2_2_2", "homogeneous")


@dataclasses.dataclass(frozen=True)
class Plan:
    """Sizes shared by every experiment of one invocation (FULL / QUICK in command.py)."""
    maps: tuple[str, ...]
    worlds: int                       # evaluation worlds per Figure 5/6 cell
    training_trials: int              # training trials of a learning team before its evaluation
    seed: int
    max_iterations: int = 1_000_000
    quick: bool = False
    tune_worlds: tuple[int, int, int] = (4, 12, 36)   # tuning worlds in stage 1, 2, 3 (the finalists)
    sweep_worlds: int = 6
    sweep_training: int = 10
    enemy_worlds: int = 10
    enemy_training: int = 10
    policy_trainings: int = 50
    enemy_maps: tuple[str, ...] = ENEMY_MAPS
    curve_trials: int = 60
    choice: tuple | None = None       # an open choice's alternative every task runs under (experiments.choices)


def _q(plan: Plan, experiment: str, m: str, team: str, size: int, cell: Cell, reward_fn: str = "R4",
       tag: str = "", worlds: int | None = None, training: int | None = None, first_world: int = 0,
       **kw) -> Task:
    return Task(experiment=experiment, map=m, team=team, team_size=size, seed=plan.seed,
                trials=worlds or plan.worlds, training_trials=plan.training_trials if training is None else training,
                reward_fn=reward_fn, **Cell(*cell)._asdict(), max_iterations=plan.max_iterations, tag=tag,
                first_world=first_world, choice=plan.choice, **kw)


def _fixed(plan: Plan, experiment: str, m: str, team: str, size: int = 6, worlds: int | None = None,
           **kw) -> Task:
    return Task(experiment=experiment, map=m, team=team, team_size=size, seed=plan.seed,
                trials=worlds or plan.worlds, max_iterations=plan.max_iterations, choice=plan.choice, **kw)


def teams_tasks(plan: Plan) -> list[Task]:
    out = []
    for m in plan.maps:
        out += [_fixed(plan, "teams", m, t) for t in FIXED_TEAMS]
        out.append(_q(plan, "teams", m, "qlearn", 6, UNTUNED))
    return out


def tune_grid(quick: bool) -> list[Cell]:
    """Stage 1's cells (without the map's Table 2 cell, which tune_tasks adds)."""
    if quick:
        return list(QUICK_TUNE)
    return [Cell(*c) for c in itertools.product(TUNE_LEARNING_RATES, TUNE_EXPLORATION_RATES,
                                                TUNE_EXPLORATION_DECAYS, TUNE_LEARNING_RATE_DECAYS)]


def _cells_with_paper(plan: Plan, m: str, cells) -> list[Cell]:
    return list(dict.fromkeys([*cells, *([PAPER_TUNED[m]] if m in PAPER_TUNED else [])]))


def tune_tasks(plan: Plan, stage: int = 1, best: dict[str, list[Cell]] | None = None) -> list[Task]:
    """Stage 1: every cell (and the map's Table 2 cell) on tune_worlds[0] tuning worlds;
    stage 2: `best` (each map's best stage-1 cells) and the Table 2 cell on tune_worlds[1];
    stage 3: `best` (each map's two best stage-2 cells, the finalists) on tune_worlds[2]."""
    n = plan.tune_worlds[stage - 1]
    out = []
    for m in plan.maps:
        cells = tune_grid(plan.quick) if stage == 1 else (best or {}).get(m, [])
        if stage < 3:
            cells = _cells_with_paper(plan, m, cells)
        out += [_q(plan, "tune", m, "qlearn", 6, c, worlds=n, first_world=TUNING_FIRST_WORLD, tag=f"stage{stage}")
                for c in cells]
    return out


def tuned_tasks(plan: Plan, ours: dict[str, Cell]) -> list[Task]:
    out = []
    for m in plan.maps:
        if m in PAPER_TUNED:
            out.append(_q(plan, "tuned", m, "qlearn_tuned", 6, PAPER_TUNED[m], tag="paper"))
        if m in ours:
            out.append(_q(plan, "tuned", m, "qlearn_tuned", 6, ours[m], tag="ours"))
    return out


def sweep_tasks(plan: Plan) -> list[Task]:
    if plan.quick:
        cells = [(k, r) for k in (2, 6) for r in ("R1", "R5")] + [(12, "R4")]
    else:
        cells = [(k, r) for k in SWEEP_SIZES for r in SWEEP_REWARDS] + [(k, "R4") for k in LARGE_SIZES]
    return [_q(plan, "sweep", m, "qlearn", k, UNTUNED, reward_fn=r, worlds=plan.sweep_worlds,
               training=plan.sweep_training) for m in plan.maps for k, r in cells]


def curves_tasks(plan: Plan) -> list[Task]:
    return [_q(plan, "curves", m, "qlearn", 6, UNTUNED, training=plan.curve_trials) for m in plan.maps]


def enemy_tasks(plan: Plan) -> list[Task]:
    out = []
    for m in plan.enemy_maps:
        for speed, seen in itertools.product(ENEMY_SPEEDS if not plan.quick else (0.3, 0.75),
                                             ENEMY_SEEN_RANGES if not plan.quick else (30.0,)):
            kw = {"enemy_speed": speed, "enemy_seen_range": seen}
            out += [_fixed(plan, "enemy", m, t, worlds=plan.enemy_worlds, **kw) for t in FIXED_TEAMS]
            out.append(_q(plan, "enemy", m, "qlearn", 6, UNTUNED, worlds=plan.enemy_worlds,
                          training=plan.enemy_training, **kw))
    return out


def policy_tasks(plan: Plan, maps: tuple[str, ...], sensor: str = "all_round", team_size: int = 2) -> list[Task]:
    """Per map: its trainings of `team_size` robots (lab: policy_trainings of them) and, on
    lab, the same number of untrained teams (random tables, greedy) as the baseline; the
    robots perceive with `sensor` (task.SENSORS). §7's pair: team_size 2."""
    out = []
    for m in maps:
        cell = PAPER_TUNED.get(m, UNTUNED)
        if m == "lab":      # the baseline first: the trained team's provenance quotes it
            out.append(_q(plan, "policy", m, "qlearn", team_size, cell, worlds=plan.policy_trainings, training=0,
                          tag="random_tables", sensor=sensor))
            out.append(_q(plan, "policy", m, "qlearn", team_size, cell, worlds=plan.policy_trainings,
                          tag="trained", sensor=sensor))
        else:
            out.append(_q(plan, "policy", m, "qlearn", team_size, cell, worlds=1, tag="trained", sensor=sensor))
    return out
