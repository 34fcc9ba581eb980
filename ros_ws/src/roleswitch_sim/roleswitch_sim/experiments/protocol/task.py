"""One unit of experiment work (`Task`) and the function that runs it (`run_task`).

A task is one configuration — experiment, map, team, team size, reward function and
Q-learning rates — evaluated on `trials` independent worlds stepped as one batch. Its
random streams are keyed by a hash of the configuration and the global seed, so a task's
runs are the same whichever worker runs it, in whatever order, alone or with others.

Worlds are paired: a task's worlds are world ids first_world .. first_world + trials - 1
of the map, with random streams keyed by (global seed, map) only, so every team, every
parameter cell and every experiment meets the same worlds (same mines, hazard intervals
and enemy draws; world.state). Tuning draws its worlds from another range of ids than the
final comparisons (TUNING_FIRST_WORLD), so a tuned cell is not judged on the worlds that
chose it.

Training protocol (docs/REPRODUCTION.md): a Q-learning team first plays
`training_trials` trials, each in a fresh episode of its world (episodes 1..T), keeping
its Q-tables from trial to trial; the learning and exploration rates decay once per trial
(rate * decay**trial, as MissionLab's QLEARN applied the decay each time a learner was
constructed). Every training trial's result is kept (`training_curve` of the row). The
evaluated run is episode 0 of the world — the one the hand-coded teams are evaluated on —
played twice from the same trained tables: with learning on, as QLEARN did (`mode`
"learning"), and greedy with learning frozen (`mode` "greedy"). Each world trains its own
team, so the evaluated runs are independent samples.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from typing import Any

from roleswitch_robot.core.params import RobotParams, with_reward_fn
from roleswitch_robot.core.teams import Team, fixed_team, homogeneous_team, qlearn_team

from .run_row import Row

TEAM_NAMES = ("het_3_1_2", "het_2_2_2", "homogeneous", "qlearn", "qlearn_tuned")
LEARNING_TEAMS = ("qlearn", "qlearn_tuned")
EVALUATION_EPISODE = 0          # the episode every team is evaluated on (training uses 1..T)
TUNING_FIRST_WORLD = 100_000    # tuning's worlds: ids from here (the comparisons use 0, 1, ...)
# The robots' sensor: all_round = MissionLab's (poles seen all round, obstacles from their
# nearest points; the paper's simulations); camera = the node graph's robot (the camera's
# field of view, obstacles from the 16 sonars: the engine's twin of world_sim);
# camera_ideal / camera_real = what the graph's camera path reads with world_sim's ideal
# camera / the real-camera model (world/camera_sensor.py: whole poles in the frame, large
# enough, not hidden by nearer poles; bearing and range as the detector reads them).
SENSORS = ("all_round", "camera", "camera_ideal", "camera_real")
CAMERA_SENSOR_MODELS = {"camera_ideal": "ideal", "camera_real": "real_camera"}


def sensor_config(sensor: str) -> dict:
    """Worlds keyword arguments (fov, sonar_percept) of a sensor, and what a policy's
    provenance records of it."""
    import math

    from roleswitch_robot.vision import Camera
    if sensor == "all_round":
        return {"fov": 2 * math.pi, "sonar_percept": False}
    if sensor == "camera":
        return {"fov": Camera().hfov, "sonar_percept": True}
    if sensor in CAMERA_SENSOR_MODELS:
        from ...world.camera_sensor import camera_sensor
        return {"fov": Camera().hfov, "sonar_percept": True, "camera_sensor": camera_sensor(CAMERA_SENSOR_MODELS[sensor])}
    raise ValueError(f"unknown sensor {sensor!r}; expected one of {', '.join(SENSORS)}")


def sensor_provenance(sensor: str) -> dict:
    import math
    c = sensor_config(sensor)
    out = {"sensor": sensor, "sensor_fov_deg": round(math.degrees(c["fov"]), 3),
           "obstacles_from": "sonar" if c["sonar_percept"] else "nearest points"}
    if c.get("camera_sensor") is not None:
        cs = c["camera_sensor"]
        from ..provenance.version import sensor_version
        out.update(camera_model=cs.model, camera_min_pixels=cs.min_pixels, camera_range_sigma=cs.range_sigma,
                   camera_sensor_version=sensor_version(cs.model))
    return out


@dataclasses.dataclass(frozen=True, kw_only=True)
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
    learning_rate_decay: float | None = None
    first_world: int = 0              # world ids first_world .. first_world + trials - 1
    enemy_speed: float | None = None  # [m/s] the enemy study; None = the map's
    enemy_seen_range: float | None = None   # [m] range at which the enemy is seen; None = the map's
    sensor: str = "all_round"         # SENSORS: what the robots perceive with (the §7 pair may train with "camera")
    choice: tuple | None = None       # an open choice's alternative (experiments.choices); None = ours.
                                      # Not in key(): the engine version, probed under it, keeps its rows apart

    def __post_init__(self) -> None:
        if self.choice is not None:
            from . import choices
            choices.check(*self.choice)

    @property
    def learning(self) -> bool:
        return self.team in LEARNING_TEAMS

    def key(self) -> str:
        """A stable identity: same configuration, same key (and the same random streams)."""
        return json.dumps({k: v for k, v in dataclasses.asdict(self).items() if k != "choice"}, sort_keys=True)

    def stream_seed(self) -> int:
        """The worlds' seed: the global seed and the map only (paired worlds across tasks)."""
        key = json.dumps({"seed": self.seed, "map": self.map}, sort_keys=True)
        return int.from_bytes(hashlib.sha256(key.encode()).digest()[:8], "little") >> 1

    def make_team(self) -> Team:
        if self.team.startswith("het_"):
            f, s, m = (int(x) for x in self.team[4:].split("_"))
            return fixed_team(f, s, m)
        if self.team == "homogeneous":
            return homogeneous_team(self.team_size)
        if self.learning:
            return qlearn_team(self.team_size)
        raise ValueError(f"unknown team {self.team!r}; expected one of {', '.join(TEAM_NAMES)}")

    def spec(self):
        """The task's map as its open choice makes it (ours: as the map file has it)."""
        from ...world.maps import load_map
        from . import choices
        return choices.spec_of(load_map(self.map), self.choice)

    def robot_params(self) -> RobotParams:
        from . import choices
        spec = self.spec()
        p = choices.params_of(spec, spec.robot_params(), self.choice)   # the map's robot (the lab's: no markers, mine pole seen across)
        if self.learning:
            p = with_reward_fn(p, self.reward_fn or "R4")
            kw = {k: v for k, v in (("learning_rate", self.learning_rate),
                                    ("exploration_rate", self.exploration_rate),
                                    ("exploration_decay", self.exploration_decay),
                                    ("learning_rate_decay", self.learning_rate_decay)) if v is not None}
            p = p.replace(**kw)
        return p


def fsa_shares(worlds, b: int) -> list[dict[str, float]]:
    """Each robot's share of its time alive in each FSA state (world b), 3 decimals; states
    it never was in are left out."""
    from roleswitch_robot.core.fsa import FSA_NAMES
    out = []
    for row in worlds.fsa_time(b):
        total = row.sum()
        out.append({FSA_NAMES[k]: round(float(v / total), 3) for k, v in enumerate(row) if v > 0} if total else {})
    return out


def _row(task: Task, worlds, b: int, spec, training: int, mode: str | None, curve: list[int] | None,
         wall: float) -> Row:
    c = worlds.counters(b)
    learning = task.learning
    return {
        "experiment": task.experiment, "map": task.map, "team": task.team, "team_size": task.team_size,
        "reward_fn": task.reward_fn if learning else None,
        "learning_rate": task.learning_rate if learning else None,
        "exploration_rate": task.exploration_rate if learning else None,
        "exploration_decay": task.exploration_decay if learning else None,
        "learning_rate_decay": task.learning_rate_decay if learning else None,
        "enemy_speed": task.enemy_speed, "enemy_seen_range": task.enemy_seen_range,
        "training_trials": training, "tag": task.tag or None, "mode": mode,
        "seed": task.seed, "trial": b, "world": int(worlds.world_ids[b]),
        "iterations": c["result"], "cleared": c["cleared"],
        "mines_delivered": c["mines_delivered"], "mines_total": spec.mines_total,
        "deaths": c["deaths"], "kills": c["kills"], "stuck": c["stuck"],
        "repairs": c["repairs"], "intercepts": c["intercepts"],
        "end": worlds.end_reason(b), "since_last_delivery": c["iterations"] - c["last_delivery"],
        "fsa_shares": fsa_shares(worlds, b) if worlds.end_reason(b) == "cap" else None,
        "role_shares": role_shares(worlds, b) if _per_robot(task) else None,
        "training_curve": curve,
        "engine_version": None, "wall_s": round(wall / worlds.B, 4),
    }


def _per_robot(task: Task) -> bool:
    """Rows with each robot's shares and policy: teams of 1-2, and every team trained to ship."""
    return task.team_size <= 2 or task.experiment == "policy"


def role_shares(worlds, b: int) -> list[list[float]]:
    """Each robot's share of its time alive in FORAGER, SOLDIER, MECHANIC (world b), 3 decimals."""
    out = []
    for row in worlds.role_time(b):
        total = row.sum()
        out.append([round(float(v / total), 3) for v in row] if total else [0.0, 0.0, 0.0])
    return out


def policy_strings(q, q0) -> tuple[list[str], list[str]]:
    """Per robot, over the 27 feasible states (core.states.FEASIBLE_STATES): the greedy role
    (F / S / M) and whether the state was visited (its Q row moved from the initial one)."""
    import numpy as np

    from roleswitch_robot.core.states import FEASIBLE_STATES
    letters = "FSM"
    pol = ["".join(letters[int(np.argmax(q[i, s]))] for s in FEASIBLE_STATES) for i in range(q.shape[0])]
    vis = ["".join("1" if np.any(q[i, s] != q0[i, s]) else "0" for s in FEASIBLE_STATES) for i in range(q.shape[0])]
    return pol, vis


def task_worlds(task: Task):
    """The task's batch of worlds as the protocol builds them: its map as its open choice
    makes it, its team and robots, its paired world ids and streams, its sensor and enemy
    (run_task, and replays of one of its runs)."""
    from ...world.state import Worlds
    worlds = Worlds(task.spec(), task.make_team(), task.trials, seed=task.stream_seed(),
                    params=task.robot_params(), max_iterations=task.max_iterations,
                    world_ids=range(task.first_world, task.first_world + task.trials), **sensor_config(task.sensor))
    worlds.set_enemy(enemy_speed=task.enemy_speed, enemy_seen_range=task.enemy_seen_range)
    return worlds


def run_task(task: Task, return_worlds: bool = False) -> Any:
    """Train (learning teams) and evaluate one task; one dict per evaluated run (learning
    teams: two per world, `mode` learning and greedy). With return_worlds, also return the
    Worlds as they were after training (Q-tables of the trained team; for policies)."""
    from ...world.run import run_to_end, run_trials

    t0 = time.perf_counter()
    worlds = task_worlds(task)
    spec = worlds.spec
    training = task.training_trials if task.learning else 0
    initial_q = worlds.q_tables()
    curves = run_trials(worlds, training)
    trained_q = worlds.q_tables()
    worlds.reset(trial=training, episode=EVALUATION_EPISODE)
    run_to_end(worlds)
    wall = time.perf_counter() - t0
    if not task.learning:
        rows = [_row(task, worlds, b, spec, training, None, None, wall) for b in range(worlds.B)]
        return (rows, worlds) if return_worlds else rows
    rows = [_row(task, worlds, b, spec, training, "learning", curves[b], wall) for b in range(worlds.B)]
    # the same episode again from the trained tables, greedy and frozen (transfer to a robot)
    worlds.set_q_tables(trained_q)
    worlds.freeze_learning()
    worlds.reset(trial=training, episode=EVALUATION_EPISODE)
    run_to_end(worlds)
    wall = time.perf_counter() - t0
    greedy = [_row(task, worlds, b, spec, training, "greedy", None, wall) for b in range(worlds.B)]
    if _per_robot(task):             # §7: the learned tables, state by state
        for b, row in enumerate(greedy):
            row["policy"], row["visited"] = policy_strings(trained_q[b], initial_q[b])
    rows += greedy
    if return_worlds:
        worlds.set_q_tables(trained_q)
        return rows, worlds
    return rows
