"""B worlds of one map and one team as arrays (`Worlds`): create, reset, step, read out.

World k of a run with seed S draws from its own random streams keyed by (S, k) and, for
the world's layout, hazards and enemy, by the episode: its run is the same whether it is
stepped alone or in a batch of any size, and episode e of world k has the same mines,
hazard intervals and enemy draws for every team (paired comparisons).

Glossary of the arrays (B worlds, N robots; the index constants name every column):

    R  (B, N, N_ROBOT)   robot rows: pose, command, status, role, FSA, memories, Q-learner
                         bookkeeping (roleswitch_robot.core.layout, R_*)
    P  (B, N, N_PERCEPT) each robot's percept of this iteration (core.percept)
    Q  (B, N, 48, 3)     Q-tables over the 48 (triggers, role) states x 3 roles
    V  (B, N, 32, 32)    AVOID_PAST visited-cell counts (uint16)
    M  (B, mines, 4)     mines: x, y, state (ground / carried / delivered), carrier (M_*)
    K  (B, MAX_MARKERS, 3) markers: x, y, active (K_*)
    W  (B, N_W)          per-world scalars: iteration, done, result, counters, enemy, pole (W_*)
    H  (B, N)            the iteration of each robot's next terrain hazard
    E  (B, N, N_EV)      events of each world's last iteration (core.events, EV_*)
    S  (B, 3N + 1)       random stream states (uint64): 0 the world's, 1 + i robot i's (Q init, wander),
                         1 + N + i slot i's hazards, 1 + 2N + i robot i's learner (exploration)
    wp (N_WP,)           world parameters of the map (WP_*); obstacles (n, 3): x, y, radius
    params (B, N, N_PARAMS) each robot's parameters (core.params, P_*)

Outside the engine read them through the named accessors below (`done`, `iteration`,
`robot_status(b)`, `enemy_pose(b)`...), not by column.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np

from roleswitch_robot import compile_setup
from roleswitch_robot.core import qlearner as ql
from roleswitch_robot.core import rng as _rng
from roleswitch_robot.core.fsa import initial_state
from roleswitch_robot.core.layout import (
    N_ROBOT,
    R_FSA,
    VISITED_CELLS,
    new_robot_row,
)
from roleswitch_robot.core.params import N_PARAMS, RobotParams
from roleswitch_robot.core.percept import N_PERCEPT
from roleswitch_robot.core.roles import N_ROLES
from roleswitch_robot.core.states import N_STATES
from roleswitch_robot.core.teams import Team

from .access import WorldsAccess
from .bundles import WorldRows
from .camera_sensor import CameraSensor
from .driver import step_worlds
from .maps import DEAD_LOADS, MapSpec
from .rules import hazard_delay, hazard_stream, world_rules
from .world_layout import (
    ENEMY_HUNT,
    ENEMY_WAIT,
    K_ACTIVE,
    K_X,
    K_Y,
    M_CARRIER,
    M_STATE,
    M_X,
    M_Y,
    MAX_MARKERS,
    MINE_GROUND,
    N_EV,
    N_W,
    N_WP,
    W_CLEARED,
    W_DEAD_POLE,
    W_DONE,
    W_EN_MODE,
    W_EN_TARGET,
    W_EN_TIMER,
    W_EN_X,
    W_EN_Y,
    W_ITER,
    W_POLE_X,
    W_POLE_Y,
    W_RESULT,
    W_TRIAL,
    WP_BASE_R,
    WP_BASE_X,
    WP_BASE_Y,
    WP_DEAD_KEEPS_LOAD,
    WP_DEAD_SCORE,
    WP_DT,
    WP_ENEMY_FIRST_WAIT,
    WP_ENEMY_SEEN_RANGE,
    WP_ENEMY_SPEED,
    WP_ENEMY_TELEOP,
    WP_ENEMY_WAIT,
    WP_FIX_RADIUS,
    WP_FOV,
    WP_GRAB,
    WP_HAZARD_MAX_INTERVAL,
    WP_HEIGHT,
    WP_INTERCEPT_RADIUS,
    WP_KILL_RADIUS,
    WP_MARKER_MERGE,
    WP_MARKER_REACH,
    WP_MAX_ITER,
    WP_MAX_V,
    WP_MAX_W,
    WP_MINE_SENSE,
    WP_ROBOT_RADIUS,
    WP_SENSE,
    WP_SONAR_PERCEPT,
    WP_SONAR_RANGE,
    WP_WIDTH,
)

HAZARD_STREAM0 = 512        # the key of slot 0's hazard stream in an episode (teams up to 511 robots)
LAYOUT_STREAM = 1023        # the key of an episode's mine-layout stream
MAX_ITERATIONS = 1_000_000  # the paper's cap, also the score of a run in which every robot died
ROBOT_RADIUS = 0.25         # [m]
MAX_SPEED = 0.75            # [m/s] the world's clamp (the robots cruise at their own max_speed)
MAX_TURN = 1.75             # [rad/s]


def world_params(spec: MapSpec, max_iterations: int = MAX_ITERATIONS, fov: float = 2 * math.pi,
                 sonar_percept: bool = False) -> np.ndarray:
    wp = np.zeros(N_WP)
    wp[WP_WIDTH], wp[WP_HEIGHT] = spec.width, spec.height
    wp[WP_BASE_X], wp[WP_BASE_Y], wp[WP_BASE_R] = spec.base_x, spec.base_y, spec.base_radius
    wp[WP_ROBOT_RADIUS] = ROBOT_RADIUS
    wp[WP_DT] = 0.1
    wp[WP_MAX_V], wp[WP_MAX_W] = MAX_SPEED, MAX_TURN
    wp[WP_ENEMY_SPEED], wp[WP_ENEMY_WAIT], wp[WP_ENEMY_FIRST_WAIT] = spec.enemy_speed, spec.enemy_wait, spec.enemy_first_wait
    wp[WP_INTERCEPT_RADIUS], wp[WP_KILL_RADIUS] = spec.intercept_radius, spec.kill_radius
    wp[WP_HAZARD_MAX_INTERVAL] = spec.hazard_max_interval
    wp[WP_SENSE], wp[WP_MINE_SENSE] = spec.sense_range, spec.mine_sense_range
    wp[WP_ENEMY_SEEN_RANGE] = spec.sense_range
    if spec.dead_load not in DEAD_LOADS:
        raise ValueError(f"map {spec.name!r}: dead_load must be one of {', '.join(DEAD_LOADS)}, got {spec.dead_load!r}")
    wp[WP_DEAD_KEEPS_LOAD] = 1.0 if spec.dead_load == "keep" else 0.0
    wp[WP_GRAB] = ROBOT_RADIUS + 0.15       # the electromagnet reaches just past the bumper
    wp[WP_MARKER_MERGE] = 1.0
    wp[WP_MARKER_REACH] = 1.0
    wp[WP_FIX_RADIUS] = 2 * ROBOT_RADIUS + 0.1   # bumper contact plus the paper's 0.1 m
    wp[WP_MAX_ITER] = max_iterations
    wp[WP_DEAD_SCORE] = MAX_ITERATIONS
    wp[WP_FOV] = fov
    wp[WP_SONAR_RANGE] = 5.0                # [m] Pioneer sonar max range
    wp[WP_SONAR_PERCEPT] = 1.0 if sonar_percept else 0.0
    return wp


def start_positions(spec: MapSpec, n: int) -> np.ndarray:
    """A square-ish grid cluster around the start point."""
    cols = math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    out = np.empty((n, 2))
    for i in range(n):
        c, r = i % cols, i // cols
        out[i, 0] = spec.start_x + (c - (cols - 1) / 2) * spec.start_spacing
        out[i, 1] = spec.start_y + (r - (rows - 1) / 2) * spec.start_spacing
    out[:, 0] = np.clip(out[:, 0], ROBOT_RADIUS, spec.width - ROBOT_RADIUS)
    out[:, 1] = np.clip(out[:, 1], ROBOT_RADIUS, spec.height - ROBOT_RADIUS)
    return out


class Worlds(WorldsAccess):
    """B worlds of one map and one team, as arrays (see layout.py).

    fov: the blob sensor's field of view [rad] (2*pi = all round, as MissionLab's);
    sonar_percept: robots avoid obstacles from the 16 sonar ranges, as the real robot's
    `behaviour` node does, instead of from every object's nearest point (the default, faster);
    teleop_enemy: a human drives the enemy (move_teleop_enemy) instead of its script;
    camera_sensor: blobs as the camera path reads them (world/camera_sensor.py), not all
    that the geometry shows.
    """

    def __init__(self, spec: MapSpec, team: Team, n_worlds: int, seed: int,
                 params: RobotParams | Sequence[RobotParams] | None = None,
                 world_ids: Sequence[int] | None = None, max_iterations: int = MAX_ITERATIONS,
                 fov: float = 2 * math.pi, sonar_percept: bool = False, teleop_enemy: bool = False,
                 camera_sensor: CameraSensor | None = None) -> None:
        compile_setup.set_up()      # the engine's compiled code cached (once per process)
        if n_worlds < 1:
            raise ValueError(f"n_worlds must be >= 1, got {n_worlds}")
        if team.size > LAYOUT_STREAM - HAZARD_STREAM0:
            raise ValueError(f"teams of at most {LAYOUT_STREAM - HAZARD_STREAM0} robots, got {team.size}")
        self.spec, self.team, self.seed = spec, team, seed
        self.B, self.N = n_worlds, team.size
        self.world_ids = np.arange(n_worlds) if world_ids is None else np.asarray(world_ids, dtype=np.int64)
        if len(self.world_ids) != n_worlds:
            raise ValueError("world_ids must have one id per world")
        params = spec.robot_params() if params is None else params     # the map's robot by default
        plist = [params] * n_worlds if isinstance(params, RobotParams) else list(params)
        if len(plist) != n_worlds:
            raise ValueError(f"need one RobotParams per world ({n_worlds}), got {len(plist)}")
        B, N = self.B, self.N
        self.params = np.empty((B, N, N_PARAMS))
        for b, p in enumerate(plist):
            self.params[b, :, :] = p.array()
        self.wp = world_params(spec, max_iterations, fov, sonar_percept)
        self.wp[WP_ENEMY_TELEOP] = 1.0 if teleop_enemy else 0.0
        if camera_sensor is not None:
            camera_sensor.into(self.wp)
        self.obstacles = np.array([[o.x, o.y, o.radius] for o in spec.obstacles], dtype=np.float64).reshape(-1, 3)
        self.n_mines = spec.mines_total
        self.R = np.zeros((B, N, N_ROBOT))
        self.P = np.zeros((B, N, N_PERCEPT))
        self.Q = np.zeros((B, N, N_STATES, N_ROLES))
        self.V = np.zeros((B, N, VISITED_CELLS, VISITED_CELLS), dtype=np.uint16)
        self.M = np.zeros((B, self.n_mines, 4))
        self.K = np.zeros((B, MAX_MARKERS, 3))
        self.W = np.zeros((B, N_W))
        self.H = np.zeros((B, N))
        self.E = np.zeros((B, N, N_EV))   # events of the last iteration
        # streams (core.rng), keyed by (seed, world id): 0 the world's (enemy), 1 + i robot i's
        # (Q init, wander), 1 + N + i slot i's terrain hazards, 1 + 2N + i robot i's learner
        # (exploration; rng.learner_key, as the role_selector node draws). At each reset
        # the world's and the hazard streams restart from (seed, world id, episode), and the
        # mines are drawn from the episode's layout stream: a world's mines, hazard intervals
        # and enemy do not depend on the team or on earlier trials (paired comparisons).
        self.S = np.stack([_rng.stream_states(seed, [int(w) * 1024 + s for s in range(2 * N + 1)]
                                              + [_rng.learner_key(int(w), i) for i in range(N)])
                           for w in self.world_ids])
        for b in range(B):
            for i in range(N):
                ql.init_q(self.Q[b, i], self.params[b, i], self.S[b], 1 + i)
        self.trial = 0
        self.episode = 0
        self.reset(trial=0)

    def _episode_streams(self, b: int, episode: int) -> np.ndarray:
        """World b's streams of one episode: [world, hazards of slots 0..N-1, layout]."""
        w = int(self.world_ids[b])
        slots = (0, *(HAZARD_STREAM0 + i for i in range(self.N)), LAYOUT_STREAM)   # by slot, not by team size
        keys = [(episode + 1) * 2**36 + w * 1024 + s for s in slots]
        return _rng.stream_states(self.seed, keys)

    def reset(self, trial: int | None = None, episode: int | None = None,
              worlds: Sequence[int] | None = None) -> None:
        """Start a trial: fresh world and robots; Q-tables are kept; rates decay per trial.
        `episode` (default: the trial) picks the world's layout, hazards and enemy: the same
        episode of the same world id is the same world for every team. `worlds`: only these
        (default all; the others go on as they are: a world's run is its own)."""
        if trial is not None:
            self.trial = trial
        self.episode = self.trial if episode is None else episode
        spec, N = self.spec, self.N
        ctrl, roles = self.team.arrays()
        starts = start_positions(spec, N)
        for b in (range(self.B) if worlds is None else worlds):
            self.V[b] = 0
            self.K[b] = 0.0
            self.W[b] = 0.0
            self.E[b] = 0.0
            S = self.S[b]
            ep = self._episode_streams(b, self.episode)
            S[0] = ep[0]
            S[N + 1:2 * N + 1] = ep[1:N + 1]
            layout = ep[N + 1:]
            for i in range(N):
                self.R[b, i] = new_robot_row(starts[i, 0], starts[i, 1], spec.start_heading, roles[i], ctrl[i])
                self.R[b, i, R_FSA] = initial_state(int(roles[i]))
                ql.start_trial(self.R[b, i], self.trial, self.params[b, i])
                self.H[b, i] = hazard_delay(S, hazard_stream(i, N), self.wp)
            m = 0
            k = 0
            for patch in spec.patches:
                for _ in range(patch.mines):
                    r = patch.radius * math.sqrt(_rng.uniform(layout, 0))
                    a = 2 * math.pi * _rng.uniform(layout, 0)
                    self.M[b, m, M_X] = patch.x + r * math.cos(a)
                    self.M[b, m, M_Y] = patch.y + r * math.sin(a)
                    self.M[b, m, M_STATE] = MINE_GROUND
                    self.M[b, m, M_CARRIER] = -1
                    m += 1
                if patch.marked:
                    self.K[b, k, K_X], self.K[b, k, K_Y], self.K[b, k, K_ACTIVE] = patch.x, patch.y, 1.0
                    k += 1
            w = self.W[b]
            w[W_EN_X], w[W_EN_Y] = spec.enemy_x, spec.enemy_y
            w[W_EN_MODE], w[W_EN_TIMER], w[W_EN_TARGET] = ENEMY_WAIT, self.wp[WP_ENEMY_FIRST_WAIT], -1
            if self.wp[WP_ENEMY_TELEOP] > 0.0:    # a human's enemy is in the arena from the start, no script
                w[W_EN_MODE], w[W_EN_TIMER] = ENEMY_HUNT, 0.0
            w[W_TRIAL] = self.trial
            w[W_POLE_X], w[W_POLE_Y] = spec.dead_pole_x, spec.dead_pole_y
            w[W_DEAD_POLE] = 0.0

    def step(self, n: int = 1) -> None:
        """Advance every unfinished world by up to n iterations."""
        done_before = self.done
        threads = numba.get_num_threads()
        if self.R.shape[0] == 1 and threads > 1:
            # one world runs on one thread: waking the thread team for it costs up to tens of
            # ms per call on a loaded machine (the twin, vision_agreement); the result is the same
            numba.set_num_threads(1)
        try:
            step_worlds(self.R, self.P, self.Q, self.V, self.M, self.K, self.W, self.H, self.E, self.S,
                        self.obstacles, self.wp, self.params, n)
        finally:
            numba.set_num_threads(threads)
        self.E[done_before] = 0.0     # a finished world had no events in this call

    def apply_rules(self, b: int = 0) -> None:
        """World b's half of one iteration on the commands already in its robot rows
        (set_command): what the world_sim node does with its robots' topics."""
        world_rules(self.world_rows(b), self.obstacles, self.wp)

    def world_rows(self, b: int) -> WorldRows:
        """World b's state rows as the kernels take them (views, not copies)."""
        return WorldRows(self.R[b], self.P[b], self.Q[b], self.V[b], self.M[b], self.K[b], self.W[b], self.H[b],
                         self.E[b], self.S[b])

    # ------------------------------------------------------------------ named read-outs
    @property
    def done(self) -> np.ndarray:
        """(B,) bool: the world's run has ended (cleared, every robot dead, or the cap)."""
        return self.W[:, W_DONE] > 0.0

    @property
    def iteration(self) -> np.ndarray:
        """(B,) int: iterations done."""
        return self.W[:, W_ITER].astype(np.int64)

    @property
    def result(self) -> np.ndarray:
        """(B,) int: the paper's metric (iterations to clear; the dead score or the cap)."""
        return self.W[:, W_RESULT].astype(np.int64)

    @property
    def cleared(self) -> np.ndarray:
        return self.W[:, W_CLEARED] > 0.0
