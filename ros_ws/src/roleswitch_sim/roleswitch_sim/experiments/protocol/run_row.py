"""One evaluated run of the protocol as a row of runs.jsonl: its fields, written once.

`Row` lists every field in the order task.run_task writes it; `CELL` is the part that
names a configuration cell (what report.summarise groups by and runner sorts by), so the
three lists of fields that once lived in task, runner and report are this one.
"""
from __future__ import annotations

from typing import NotRequired, TypedDict


class Row(TypedDict):
    experiment: str
    map: str
    team: str
    team_size: int
    reward_fn: str | None
    learning_rate: float | None
    exploration_rate: float | None
    exploration_decay: float | None
    learning_rate_decay: float | None
    enemy_speed: float | None
    enemy_seen_range: float | None
    training_trials: int
    tag: str | None
    mode: str | None                     # learning teams: "learning" or "greedy"
    seed: int
    trial: int                           # the world's index in its task's batch
    world: int                           # the world's id (paired across tasks)
    iterations: int                      # the paper's metric (1,000,000 when every robot died)
    cleared: bool
    mines_delivered: int
    mines_total: int
    deaths: int
    kills: int
    stuck: int
    repairs: int
    intercepts: int
    end: str                             # cleared / all_dead / cap / stopped
    since_last_delivery: int
    fsa_shares: list[dict[str, float]] | None     # capped runs only
    role_shares: list[list[float]] | None         # teams of 1-2 robots and policy teams only
    training_curve: list[int] | None
    engine_version: str | None           # set when stored (runner.RunStore.add): the engine's behaviour version
    wall_s: float
    policy: NotRequired[list[str]]       # greedy rows of 2-robot teams: the learned tables
    visited: NotRequired[list[str]]
    task: NotRequired[str]               # added by runner.RunStore: the task's resume hash


ROW_FIELDS: tuple[str, ...] = tuple(k for k in Row.__annotations__ if k not in ("policy", "visited", "task"))
CELL: tuple[str, ...] = ROW_FIELDS[:ROW_FIELDS.index("enemy_seen_range") + 1] + ("tag",)
