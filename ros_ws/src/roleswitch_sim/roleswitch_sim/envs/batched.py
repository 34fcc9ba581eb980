"""B worlds at once with every robot's role chosen outside: NumPy arrays in and out.

    batch = RoleSwitchBatch(map="map1", robots=6, worlds=64, seed=1)
    d = batch.reset()                       # every robot's first decision is due
    while not d.done.all():
        roles = my_policy(d.state, d.due)   # (B, N) ints in 0..2; read where d.due
        d = batch.step(roles)

A robot is asked for a role only when the paper's QLEARN would consult its learner
(an event, a trigger change, the action timeout, a (re)start); between decisions every
world steps in the engine's compiled loop (world/decisions.py). `step` runs each world
until one of its robots is due again, or until it ends. Decisions carries what a
semi-MDP learner needs: the state, why it was consulted, the reward accumulated since
the robot's last decision and how many iterations that was. A dead robot is never due:
it waits, STOPped, to be repaired, and is consulted again (reason "start") once it is.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from roleswitch_robot.core import rng as _rng
from roleswitch_robot.core.params import DEFAULT_REWARD_FN, REWARD_FUNCTIONS, with_reward_fn
from roleswitch_robot.core.roles import N_ROLES, ROLES
from roleswitch_robot.core.teams import qlearn_team

from ..world.decisions import (
    NOT_DUE,
    learner_rates,
    learner_stream_state,
    learner_view,
    new_buffers,
    reward_at_end,
    step_until_decisions,
    step_until_decisions_serial,
)
from ..world.maps import MapError, load_map
from ..world.state import MAX_ITERATIONS, Worlds

SENSORS = ("all_round", "camera", "camera_ideal", "camera_real")
REASONS = ("start", "event", "triggers", "timeout")    # qlearner.REASON_* by code
_FOREVER = 2**62


class Decisions(NamedTuple):
    """What `reset` and `step` return; (B, N) arrays unless said (B,)."""
    due: np.ndarray          # bool: this robot's role is asked for now
    state: np.ndarray        # int: the QLEARN state index (role * 16 + DE*8 + II*4 + DD*2 + ID), live robots
    reason: np.ndarray       # int: why it is due (REASONS index), -1 when not due
    reward: np.ndarray       # float: reward accumulated since its last decision (due), or its last (ended world)
    duration: np.ndarray     # int: iterations since its last decision (due)
    alive: np.ndarray        # bool
    done: np.ndarray         # (B,) bool: the world's run ended (cleared, all dead, or the cap)
    end: np.ndarray          # (B,) int: why (END_NAMES index; 0 running)
    iteration: np.ndarray    # (B,) int


def _robots_default(map_name: str) -> int:
    return 2 if map_name == "lab" else 6


class RoleSwitchBatch:
    """B worlds of one map, every robot's role chosen outside (module doc).

    map: a shipped map name or a map YAML path; robots: team size (default 6, the lab 2);
    worlds: B; seed: the run's seed (world b is world id b of it, as in the engine);
    max_iterations: the cap (a truncation); reward: the paper's reward function R1..R5;
    sensor: "all_round" (the paper's MissionLab sensor), "camera" (the 80° field of view),
    "camera_ideal" / "camera_real" (what the camera path reads, world/camera_sensor.py)."""

    def __init__(self, map: str = "map3", robots: int | None = None, worlds: int = 1, seed: int = 0,
                 max_iterations: int = MAX_ITERATIONS, reward: str = DEFAULT_REWARD_FN,
                 sensor: str = "all_round", world_ids=None) -> None:
        try:
            spec = load_map(map)
        except MapError as e:
            raise ValueError(f"map: {e}") from None
        robots = _robots_default(spec.name) if robots is None else robots
        if not isinstance(robots, (int, np.integer)) or robots < 1:
            raise ValueError(f"robots must be a team size >= 1, got {robots!r}")
        if not isinstance(worlds, (int, np.integer)) or worlds < 1:
            raise ValueError(f"worlds must be >= 1, got {worlds!r}")
        if not isinstance(max_iterations, (int, np.integer)) or max_iterations < 1:
            raise ValueError(f"max_iterations must be >= 1, got {max_iterations!r}")
        if reward not in REWARD_FUNCTIONS:
            raise ValueError(f"unknown reward {reward!r}; the paper's are {', '.join(REWARD_FUNCTIONS)}")
        if sensor not in SENSORS:
            raise ValueError(f"unknown sensor {sensor!r}; expected one of {', '.join(SENSORS)}")
        from ..experiments.protocol.task import sensor_config
        self.map, self.sensor, self.reward_fn = spec.name, sensor, reward
        self.params = with_reward_fn(spec.robot_params(), reward)
        self.worlds = Worlds(spec, qlearn_team(int(robots)), int(worlds), seed=seed, params=self.params,
                             world_ids=world_ids, max_iterations=int(max_iterations), **sensor_config(sensor))
        w = self.worlds
        self.B, self.N = w.B, w.N
        self.initial_q = w.Q.copy()      # QLEARN's initial tables, drawn as the engine draws them
        self._buffers = new_buffers(w.B, w.N, w.n_mines, w.K.shape[1], w.obstacles, w.wp)
        self._outside = np.ones(w.N, np.int64)
        self._due = np.full((w.B, w.N), NOT_DUE, np.int64)
        self._state = np.zeros((w.B, w.N), np.int64)
        self._role_now = np.zeros((w.B, w.N), np.int64)
        self._action = np.zeros((w.B, w.N), np.int64)
        self._paused = np.zeros(w.B, np.int64)
        self._reported = np.zeros(w.B, bool)    # an ended world's last rewards were handed out
        self.trial = np.zeros(w.B, np.int64)
        self._started = np.zeros(w.B, bool)

    # ------------------------------------------------------------------ the loop
    def reset(self, worlds=None, trial: int | None = None) -> Decisions:
        """Start the next trial of `worlds` (default all), or trial `trial`. A world's first
        reset starts its trial 0; trial t of a world is its episode t + 1 (the engine's
        training convention, world/run.run_trials). The robots' Q-tables and rates are the
        outside's. Every robot of those worlds is then due (reason start)."""
        idx = list(range(self.B)) if worlds is None else [int(b) for b in np.atleast_1d(worlds)]
        if trial is not None and (not isinstance(trial, (int, np.integer)) or trial < 0):
            raise ValueError(f"trial must be an int >= 0, got {trial!r}")
        for b in idx:
            if not 0 <= b < self.B:
                raise ValueError(f"world {b} outside 0..{self.B - 1}")
            t = int(trial) if trial is not None else (int(self.trial[b]) + 1 if self._started[b] else 0)
            self.trial[b], self._started[b] = t, True
            self.worlds.reset(trial=t, episode=t + 1, worlds=[b])
            self._due[b], self._paused[b], self._reported[b] = NOT_DUE, 0, False
        go = np.zeros(self.B, np.int64)
        go[idx] = 1
        return self._advance(go)

    def step(self, roles) -> Decisions:
        """Give the due robots their roles ((B, N) ints in 0..2; entries of robots not due are
        not read) and run every unfinished world to its next decision or its end."""
        if not self._started.any():
            raise RuntimeError("step() before reset()")
        roles = np.asarray(roles)
        if roles.shape != (self.B, self.N):
            raise ValueError(f"roles must have shape ({self.B}, {self.N}), got {roles.shape}")
        due = self._due != NOT_DUE
        picked = roles[due]
        if picked.size:
            if not np.issubdtype(picked.dtype, np.integer):
                raise ValueError(f"a role must be an int in 0..{N_ROLES - 1} ({', '.join(ROLES)}), "
                                 f"got {picked.flat[0]!r} ({picked.dtype})")
            bad = picked[(picked < 0) | (picked >= N_ROLES)]
            if bad.size:
                raise ValueError(f"a role must be an int in 0..{N_ROLES - 1} ({', '.join(ROLES)}), got {bad.flat[0]}")
        if self.worlds.done.all():
            raise RuntimeError("every world has ended: reset() before stepping again")
        self._action[due] = picked
        return self._advance((~self.worlds.done).astype(np.int64))

    def _advance(self, go: np.ndarray) -> Decisions:
        w = self.worlds
        step = step_until_decisions_serial if self.B == 1 else step_until_decisions
        step(w.R, w.P, w.Q, w.V, w.M, w.K, w.W, w.H, w.E, w.S, w.obstacles, w.wp, w.params, self._buffers,
             self._outside, self._due, self._state, self._role_now, self._action, self._paused, go, _FOREVER)
        return self._decisions()

    def _decisions(self) -> Decisions:
        w = self.worlds
        due = self._due != NOT_DUE
        view = learner_view(w.R, w.W)
        reward = np.where(due, view.reward, 0.0)
        ended = w.done & ~self._reported
        if ended.any():      # the reward pending at the end, with the last iteration's events
            reward[ended] = reward_at_end(w.R[ended], w.params[ended])
            self._reported |= ended
        return Decisions(due=due, state=self._state.copy(), reason=np.where(due, self._due, -1), reward=reward,
                         duration=np.where(due, view.duration, 0), alive=view.alive, done=w.done, end=view.end,
                         iteration=w.iteration)

    # ------------------------------------------------------------------ read-outs
    def schedule(self) -> tuple[np.ndarray, np.ndarray]:
        """(alpha, epsilon), each (B, N): the paper's rates of each world's current trial
        (initial rate * decay**trial), as the engine's QLEARN would use them."""
        return learner_rates(self.worlds.R)

    def percept(self) -> np.ndarray:
        """(B, N, N_PERCEPT) each robot's percept row of this iteration (zero when dead)."""
        return self.worlds.P.copy()

    def learner_stream(self, b: int, i: int) -> LearnerStream:
        """The random stream the engine's QLEARN of robot i in world b explores with: an
        outside learner drawing from it draws what the engine's own would."""
        w = self.worlds
        return LearnerStream(learner_stream_state(w.S, w.N, b, i))


class LearnerStream:
    """core.rng's splitmix64 stream in plain Python: uniform() and randint(n), as QLEARN draws."""

    def __init__(self, state: int) -> None:
        self.state = np.array([state], dtype=np.uint64)

    def uniform(self) -> float:
        return float(_rng.uniform(self.state, 0))

    def randint(self, n: int) -> int:
        return int(_rng.randint(self.state, 0, n))


__all__ = ["REASONS", "SENSORS", "Decisions", "LearnerStream", "RoleSwitchBatch"]
