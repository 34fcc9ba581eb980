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

import numpy as np

from roleswitch_robot.core import qlearner as ql
from roleswitch_robot.core import rng as _rng
from roleswitch_robot.core.fsa import FSA_NAMES, initial_state
from roleswitch_robot.core.layout import (
    MARKER_NONE,
    N_ROBOT,
    R_FSA,
    R_FSA_T0,
    R_HOLDING,
    R_MAGNET,
    R_MARKER_CMD,
    R_MARKER_ID,
    R_MARKER_X,
    R_MARKER_Y,
    R_ROLE,
    R_ROLE_T0,
    R_STATUS,
    R_TH,
    R_V,
    R_W,
    R_X,
    R_Y,
    VISITED_CELLS,
    new_robot_row,
)
from roleswitch_robot.core.params import N_PARAMS, RobotParams
from roleswitch_robot.core.percept import N_PERCEPT
from roleswitch_robot.core.roles import N_ROLES
from roleswitch_robot.core.states import N_STATES
from roleswitch_robot.core.status import ALIVE
from roleswitch_robot.core.teams import Team

from .driver import step_worlds
from .geometry import new_near_tables
from .layout import (
    END_NAMES,
    END_STOPPED,
    ENEMY_HUNT,
    ENEMY_WAIT,
    EVENT_NAMES,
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
    N_SONAR,
    N_W,
    N_WP,
    W_CLEARED,
    W_DEAD_POLE,
    W_DEATHS,
    W_DELIVERED,
    W_DONE,
    W_EN_HEADING,
    W_EN_MODE,
    W_EN_TARGET,
    W_EN_TIMER,
    W_EN_X,
    W_EN_Y,
    W_END,
    W_INTERCEPTS,
    W_ITER,
    W_KILLS,
    W_LAST_DELIVERY,
    W_MARKERS_PLACED,
    W_MARKERS_REMOVED,
    W_PICKED,
    W_POLE_X,
    W_POLE_Y,
    W_REPAIRS,
    W_RESULT,
    W_STUCK,
    W_TRIAL,
    WP_BASE_R,
    WP_BASE_X,
    WP_BASE_Y,
    WP_DEAD_SCORE,
    WP_DT,
    WP_EN_FIRST_WAIT,
    WP_EN_SENSE,
    WP_EN_SPEED,
    WP_EN_TELEOP,
    WP_EN_WAIT,
    WP_FIX_RADIUS,
    WP_FOV,
    WP_GRAB,
    WP_HAZARD_MAX,
    WP_HEIGHT,
    WP_INTERCEPT,
    WP_KILL,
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
from .maps import MapSpec
from .rules import hazard_delay, hazard_stream, world_rules
from .sensing import B_ID, B_KIND, B_RANGE, B_X, B_Y, BLOB_ROWS, SONAR_ANGLES, sense_blobs, sonar_ranges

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
    wp[WP_EN_SPEED], wp[WP_EN_WAIT], wp[WP_EN_FIRST_WAIT] = spec.enemy_speed, spec.enemy_wait, spec.enemy_first_wait
    wp[WP_INTERCEPT], wp[WP_KILL] = spec.intercept_radius, spec.kill_radius
    wp[WP_HAZARD_MAX] = spec.hazard_max_interval
    wp[WP_SENSE], wp[WP_MINE_SENSE] = spec.sense_range, spec.mine_sense_range
    wp[WP_EN_SENSE] = spec.sense_range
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


class Worlds:
    """B worlds of one map and one team, as arrays (see layout.py).

    fov: the blob sensor's field of view [rad] (2*pi = all round, as MissionLab's);
    sonar_percept: robots avoid obstacles from the 16 sonar ranges, as the real robot's
    `behaviour` node does, instead of from every object's nearest point (the default, faster);
    teleop_enemy: a human drives the enemy (move_teleop_enemy) instead of its script.
    """

    def __init__(self, spec: MapSpec, team: Team, n_worlds: int, seed: int,
                 params: RobotParams | Sequence[RobotParams] | None = None,
                 world_ids: Sequence[int] | None = None, max_iterations: int = MAX_ITERATIONS,
                 fov: float = 2 * math.pi, sonar_percept: bool = False, teleop_enemy: bool = False) -> None:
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
        self.wp[WP_EN_TELEOP] = 1.0 if teleop_enemy else 0.0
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

    def reset(self, trial: int | None = None, episode: int | None = None) -> None:
        """Start a trial: fresh world and robots; Q-tables are kept; rates decay per trial.
        `episode` (default: the trial) picks the world's layout, hazards and enemy: the same
        episode of the same world id is the same world for every team."""
        if trial is not None:
            self.trial = trial
        self.episode = self.trial if episode is None else episode
        spec, B, N = self.spec, self.B, self.N
        ctrl, roles = self.team.arrays()
        starts = start_positions(spec, N)
        self.V[:] = 0
        self.K[:] = 0.0
        self.W[:] = 0.0
        self.E[:] = 0.0
        for b in range(B):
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
            w[W_EN_MODE], w[W_EN_TIMER], w[W_EN_TARGET] = ENEMY_WAIT, self.wp[WP_EN_FIRST_WAIT], -1
            if self.wp[WP_EN_TELEOP] > 0.0:    # a human's enemy is in the arena from the start, no script
                w[W_EN_MODE], w[W_EN_TIMER] = ENEMY_HUNT, 0.0
            w[W_TRIAL] = self.trial
            w[W_POLE_X], w[W_POLE_Y] = spec.dead_pole_x, spec.dead_pole_y
            w[W_DEAD_POLE] = 0.0

    def step(self, n: int = 1) -> None:
        """Advance every unfinished world by up to n iterations."""
        done_before = self.done
        step_worlds(self.R, self.P, self.Q, self.V, self.M, self.K, self.W, self.H, self.E, self.S,
                    self.obstacles, self.wp, self.params, n)
        self.E[done_before] = 0.0     # a finished world had no events in this call

    def apply_rules(self, b: int = 0) -> None:
        """World b's half of one iteration on the commands already in its robot rows
        (set_command): what the world_sim node does with its robots' topics."""
        world_rules(self.R[b], self.M[b], self.K[b], self.W[b], self.H[b], self.S[b], self.obstacles, self.wp,
                    self.E[b])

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

    def counters(self, b: int = 0) -> dict[str, int]:
        """World b's running totals."""
        w = self.W[b]
        return {"iterations": int(w[W_ITER]), "result": int(w[W_RESULT]), "cleared": bool(w[W_CLEARED] > 0),
                "mines_delivered": int(w[W_DELIVERED]), "mines_picked": int(w[W_PICKED]),
                "deaths": int(w[W_DEATHS]), "kills": int(w[W_KILLS]), "stuck": int(w[W_STUCK]),
                "repairs": int(w[W_REPAIRS]), "intercepts": int(w[W_INTERCEPTS]),
                "markers_placed": int(w[W_MARKERS_PLACED]), "markers_removed": int(w[W_MARKERS_REMOVED]),
                "last_delivery": int(w[W_LAST_DELIVERY])}

    def end_reason(self, b: int = 0) -> str:
        """Why world b ended: 'cleared', 'all_dead', 'cap' (the iteration cap), 'stopped'
        (end_run), or 'running'."""
        return END_NAMES[int(self.W[b, W_END])]

    def fsa_time(self, b: int = 0) -> np.ndarray:
        """(N, len(FSA_NAMES)) iterations each robot of world b spent alive in each FSA state."""
        return self.R[b, :, R_FSA_T0:R_FSA_T0 + len(FSA_NAMES)].copy()

    def role_time(self, b: int = 0) -> np.ndarray:
        """(N, 3) iterations each robot of world b spent alive in each role."""
        return self.R[b, :, R_ROLE_T0:R_ROLE_T0 + N_ROLES].copy()

    def robot_status(self, b: int = 0) -> np.ndarray:
        """(N,) each robot's status (core.status: ALIVE, KILLED, STUCK)."""
        return self.R[b, :, R_STATUS].copy()

    def alive(self, b: int = 0) -> np.ndarray:
        return self.R[b, :, R_STATUS] == ALIVE

    def robot_poses(self, b: int = 0) -> np.ndarray:
        """(N, 3) x, y [m], heading [rad] of world b's robots."""
        return self.R[b][:, [R_X, R_Y, R_TH]].copy()

    def robot_commands(self, b: int = 0) -> np.ndarray:
        """(N, 2) each robot's command of its last decision: v [m/s], omega [rad/s]."""
        return self.R[b][:, [R_V, R_W]].copy()

    def holding(self, b: int = 0) -> np.ndarray:
        """(N,) bool: the robot's electromagnet holds a mine."""
        return self.R[b, :, R_HOLDING] > 0.0

    @property
    def robot_radius(self) -> float:
        return float(self.wp[WP_ROBOT_RADIUS])

    def robot_roles(self, b: int = 0) -> np.ndarray:
        return self.R[b, :, R_ROLE].astype(np.int64)

    def enemy_pose(self, b: int = 0) -> tuple[float, float]:
        return float(self.W[b, W_EN_X]), float(self.W[b, W_EN_Y])

    def enemy_mode(self, b: int = 0) -> int:
        """layout.ENEMY_WAIT (hidden at the edge), ENEMY_HUNT or ENEMY_RETREAT."""
        return int(self.W[b, W_EN_MODE])

    def enemy_active(self, b: int = 0) -> bool:
        return self.enemy_mode(b) != ENEMY_WAIT

    def mines_left(self, b: int = 0) -> int:
        return self.n_mines - int(self.W[b, W_DELIVERED])

    def mines(self, b: int = 0) -> np.ndarray:
        """(mines, 4) x, y, state, carrier of world b's mines (layout M_*)."""
        return self.M[b].copy()

    def active_markers(self, b: int = 0) -> list[tuple[int, float, float]]:
        """(slot, x, y) of world b's markers that stand."""
        K = self.K[b]
        return [(int(k), float(K[k, K_X]), float(K[k, K_Y])) for k in np.flatnonzero(K[:, K_ACTIVE] > 0.0)]

    def dead_pole(self, b: int = 0) -> tuple[bool, float, float]:
        """Whether the operator's dead-robot pole stands, and where."""
        w = self.W[b]
        return bool(w[W_DEAD_POLE] > 0.0), float(w[W_POLE_X]), float(w[W_POLE_Y])

    # ------------------------------------------------------------------ named writes
    def set_dead_pole(self, b: int, present: bool, x: float, y: float) -> None:
        self.W[b, W_DEAD_POLE] = 1.0 if present else 0.0
        self.W[b, W_POLE_X], self.W[b, W_POLE_Y] = x, y

    def set_command(self, b: int, i: int, v: float, omega: float, magnet: bool, role: int | None = None,
                    marker: tuple[float, float, float, float] | None = None) -> None:
        """Robot i's commands for world b's next apply_rules, as its drivers would take
        them: velocity, electromagnet, the role it runs (None: unchanged) and a marker
        request (command MARKER_PLACE / MARKER_REMOVE, x, y, marker id or -1 = nearest)."""
        r = self.R[b, i]
        r[R_V], r[R_W] = v, omega
        r[R_MAGNET] = 1.0 if magnet else 0.0
        if role is not None:
            r[R_ROLE] = role
        r[R_MARKER_CMD] = MARKER_NONE
        if marker is not None:
            r[R_MARKER_CMD], r[R_MARKER_X], r[R_MARKER_Y], r[R_MARKER_ID] = marker

    def set_q_table(self, b: int, i: int, q: np.ndarray) -> None:
        """Robot i of world b plays from table q (48 x 3; a loaded policy)."""
        q = np.asarray(q, dtype=np.float64)
        if q.shape != self.Q.shape[2:]:
            raise ValueError(f"a Q-table has shape {self.Q.shape[2:]}, got {q.shape}")
        self.Q[b, i] = q

    def set_enemy(self, speed: float | None = None, seen_range: float | None = None) -> None:
        """Change the enemy of every world (the enemy study): its speed [m/s] and the range
        [m] at which robots see it (at most the pole sensing range); None keeps the map's."""
        if speed is not None:
            if not (math.isfinite(speed) and speed > 0.0):
                raise ValueError(f"enemy speed must be > 0 m/s, got {speed}")
            self.wp[WP_EN_SPEED] = speed
        if seen_range is not None:
            if not (math.isfinite(seen_range) and 0.0 < seen_range <= self.wp[WP_SENSE]):
                raise ValueError(f"enemy seen range must be in (0, {self.wp[WP_SENSE]:g}] m, got {seen_range}")
            self.wp[WP_EN_SENSE] = seen_range

    def end_run(self, b: int = 0) -> None:
        """Stop world b where it is (a wall-clock limit): its result is the iterations done."""
        self.W[b, W_DONE] = 1.0
        self.W[b, W_RESULT] = self.W[b, W_ITER]
        self.W[b, W_END] = END_STOPPED

    def move_teleop_enemy(self, b: int, v: float, omega: float, dt: float) -> None:
        """A human drives the enemy (unicycle, heading in W_EN_HEADING), kept in the arena;
        a hidden enemy moves too (a person carries the AmigoBot to where it comes back)."""
        w = self.W[b]
        th = w[W_EN_HEADING]
        w[W_EN_X] = min(max(w[W_EN_X] + v * math.cos(th) * dt, 0.0), self.spec.width)
        w[W_EN_Y] = min(max(w[W_EN_Y] + v * math.sin(th) * dt, 0.0), self.spec.height)
        w[W_EN_HEADING] = th + omega * dt

    def set_enemy_shown(self, b: int, shown: bool) -> None:
        """Put the teleop enemy into the arena (seen, dangerous) or take it out (unseen,
        harmless) where it stands; a scripted enemy keeps its script (ValueError)."""
        if self.wp[WP_EN_TELEOP] <= 0.0:
            raise ValueError("the enemy is scripted: only a teleop enemy (teleop_enemy=True) is shown or hidden by hand")
        self.W[b, W_EN_MODE] = ENEMY_HUNT if shown else ENEMY_WAIT
        self.W[b, W_EN_TIMER] = 0.0
        self.W[b, W_EN_TARGET] = -1.0

    def events(self, b: int = 0) -> list[tuple[str, int]]:
        """World b's events of its last iteration, as (event name, robot index) pairs
        (core.events.EVENT_NAMES); step one iteration at a time to see every event."""
        out = []
        for i in range(self.N):
            for e in range(N_EV):
                out.extend([(EVENT_NAMES[e], i)] * int(self.E[b, i, e]))
        return out

    def event_counts(self, b: int, i: int) -> np.ndarray:
        """(N_EV,) how many of each event robot i had in world b's last iteration."""
        return self.E[b, i].astype(np.int64)

    def sonar(self, b: int = 0) -> np.ndarray:
        """(N, 16) sonar ranges [m from the rim] of world b's robots (sensing.SONAR_ANGLES)."""
        out = np.empty((self.N, N_SONAR))
        for i in range(self.N):
            sonar_ranges(i, self.R[b], self.obstacles, self.wp, out[i])
        return out

    sonar_angles = SONAR_ANGLES

    def blobs_seen(self, b: int, i: int) -> np.ndarray:
        """(n, 5) robot i's geometric blob list in world b, in the engine's order: kind,
        forward, left [m, robot frame], range [m], object id — what the engine's robot
        perceives (world_sim's geometric perception publishes it as the robot's blobs)."""
        buf = np.empty((BLOB_ROWS, self.N + self.K.shape[1] + self.n_mines + 4))
        n = sense_blobs(i, self.R[b], self.M[b], self.K[b], self.W[b], self.obstacles, self.wp, buf)
        return buf[[B_KIND, B_X, B_Y, B_RANGE, B_ID], :n].T.copy()

    def near_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """Fresh near-obstacle tables for one world's robots (geometry.new_near_tables)."""
        return new_near_tables(self.N, self.obstacles)
