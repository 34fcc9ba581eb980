"""One unit of experiment work (`Task`) and the function that runs it (`run_task`).

A task is one configuration — experiment, map, team, team size, reward function and
Q-learning rates — evaluated on `trials` independent worlds stepped as one batch. Its
random streams are keyed by a hash of the configuration and the global seed, so a task's
runs are the same whichever worker runs it, in whatever order, alone or with others.

Training protocol (docs/REPRODUCTION.md): a Q-learning team first plays
`training_trials` trials in its world, keeping its Q-tables from trial to trial; the
learning and exploration rates decay once per trial (rate * decay**trial, as MissionLab's
QLEARN applied the decay each time a learner was constructed). The evaluated run is the
next trial, and learning continues during it, as it did in QLEARN. Hand-coded and fixed
teams have nothing to train and are evaluated directly. Each of the `trials` worlds
trains its own team, so the evaluated runs are independent samples.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from typing import Any

from roleswitch_robot.core.params import RobotParams, with_reward_fn
from roleswitch_robot.core.teams import Team, fixed_team, homogeneous_team, qlearn_team

TEAM_NAMES = ("het_3_1_2", "het_2_2_2", "homogeneous", "qlearn", "qlearn_tuned")
LEARNING_TEAMS = ("qlearn", "qlearn_tuned")


@dataclasses.dataclass(frozen=True)
class Task:
    experiment: str                   # teams, tune, tuned, sweep, policy
    map: str
    team: str                         # one of TEAM_NAMES
    team_size: int
    seed: int                         # the global --seed
    trials: int                       # evaluated runs (independent worlds)
    training_trials: int = 0
    reward_fn: str | None = None      # R1..R5 (learning teams), None otherwise
    learning_rate: float | None = None
    exploration_rate: float | None = None
    exploration_decay: float | None = None
    max_iterations: int = 1_000_000   # the paper's cap per run
    tag: str = ""                     # free label (e.g. "paper" / "ours" for tuned parameters)

    @property
    def learning(self) -> bool:
        return self.team in LEARNING_TEAMS

    def key(self) -> str:
        """A stable identity: same configuration, same key (and the same random streams)."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True)

    def resume_key(self) -> str:
        """key() and the engine's version: a run of older code is not taken as done.
        (The random streams come from key() alone, so the same seed still means the same
        worlds.)"""
        return self.key() + "|" + engine_version()

    def stream_seed(self) -> int:
        return int.from_bytes(hashlib.sha256(self.key().encode()).digest()[:8], "little") >> 1

    def make_team(self) -> Team:
        if self.team.startswith("het_"):
            f, s, m = (int(x) for x in self.team[4:].split("_"))
            return fixed_team(f, s, m)
        if self.team == "homogeneous":
            return homogeneous_team(self.team_size)
        if self.learning:
            return qlearn_team(self.team_size)
        raise ValueError(f"unknown team {self.team!r}; expected one of {', '.join(TEAM_NAMES)}")

    def robot_params(self) -> RobotParams:
        p = RobotParams()
        if self.learning:
            p = with_reward_fn(p, self.reward_fn or "R4")
            kw = {k: v for k, v in (("learning_rate", self.learning_rate),
                                    ("exploration_rate", self.exploration_rate),
                                    ("exploration_decay", self.exploration_decay)) if v is not None}
            p = p.replace(**kw)
        return p


_ENGINE_VERSION: str | None = None


def engine_version() -> str:
    """12 hex digits over every source that decides a run's numbers: the robot core, the
    world package (rules, state, maps) and this module. It goes into every run row and
    into the resume key, so resuming after an engine change reruns instead of mixing."""
    global _ENGINE_VERSION
    if _ENGINE_VERSION is None:
        from pathlib import Path

        from roleswitch_robot.core import jit as core_jit
        pkg = Path(__file__).resolve().parents[1]
        _ENGINE_VERSION = hashlib.sha256((core_jit.source_hash(Path(core_jit.__file__).parent, pkg / "world", __file__)
                                          + core_jit.source_hash(pkg / "maps", pattern="*.yaml"))
                                         .encode()).hexdigest()[:12]
    return _ENGINE_VERSION


def fsa_shares(worlds, b: int) -> list[dict[str, float]]:
    """Each robot's share of its time alive in each FSA state (world b), 3 decimals; states
    it never was in are left out."""
    from roleswitch_robot.core.fsa import FSA_NAMES
    out = []
    for row in worlds.fsa_time(b):
        total = row.sum()
        out.append({FSA_NAMES[k]: round(float(v / total), 3) for k, v in enumerate(row) if v > 0} if total else {})
    return out


def run_task(task: Task, return_worlds: bool = False) -> Any:
    """Train (learning teams) and evaluate one task; one dict per evaluated run.
    With return_worlds, also return the Worlds (for policies and pictures)."""
    from ..world.maps import load_map
    from ..world.run import run_to_end
    from ..world.state import Worlds

    t0 = time.perf_counter()
    spec = load_map(task.map)
    worlds = Worlds(spec, task.make_team(), task.trials, seed=task.stream_seed(),
                    params=task.robot_params(), max_iterations=task.max_iterations)
    training = task.training_trials if task.learning else 0
    for t in range(training):
        worlds.reset(trial=t)
        run_to_end(worlds)
    worlds.reset(trial=training)
    run_to_end(worlds)
    wall = time.perf_counter() - t0
    rows = []
    for b in range(worlds.B):
        c = worlds.counters(b)
        rows.append({
            "experiment": task.experiment, "map": task.map, "team": task.team, "team_size": task.team_size,
            "reward_fn": task.reward_fn if task.learning else None,
            "learning_rate": task.learning_rate if task.learning else None,
            "exploration_rate": task.exploration_rate if task.learning else None,
            "exploration_decay": task.exploration_decay if task.learning else None,
            "training_trials": training, "tag": task.tag or None,
            "seed": task.seed, "trial": b,
            "iterations": c["result"], "cleared": c["cleared"],
            "mines_delivered": c["mines_delivered"], "mines_total": spec.mines_total,
            "deaths": c["deaths"], "kills": c["kills"], "stuck": c["stuck"],
            "repairs": c["repairs"], "intercepts": c["intercepts"],
            "end": worlds.end_reason(b), "since_last_delivery": c["iterations"] - c["last_delivery"],
            "fsa_shares": fsa_shares(worlds, b) if worlds.end_reason(b) == "cap" else None,
            "engine_version": engine_version(), "wall_s": round(wall / worlds.B, 4),
        })
    return (rows, worlds) if return_worlds else rows
