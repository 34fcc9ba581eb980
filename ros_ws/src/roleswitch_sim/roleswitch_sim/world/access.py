"""What callers outside the engine read from and write into the worlds, by name: the
read-outs (counters, poses, enemy, mines...) and the few hands-on changes a node, an
experiment or a tool makes (commands, the dead-robot pole, the teleop enemy, hazards,
Q-tables, frozen learning, carried streams). `Worlds` (state.py) inherits them; nothing
outside world/ indexes a state array by column (tests/test_vocabulary.py checks)."""
from __future__ import annotations

import math

import numpy as np

from roleswitch_robot.core.fsa import FSA_NAMES
from roleswitch_robot.core.layout import (
    MARKER_NONE,
    R_FSA_T0,
    R_GOAL_Y,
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
)
from roleswitch_robot.core.roles import N_ROLES
from roleswitch_robot.core.status import ALIVE

from .access_objects import LearningAccess, ObjectsAccess, SensingAccess
from .world_layout import (
    END_NAMES,
    END_STOPPED,
    ENEMY_HUNT,
    ENEMY_WAIT,
    EVENT_NAMES,
    N_EV,
    N_W_HASHED,
    W_CLEARED,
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
    W_REPAIRS,
    W_RESULT,
    W_STUCK,
    WP_ENEMY_SEEN_RANGE,
    WP_ENEMY_SPEED,
    WP_ENEMY_TELEOP,
    WP_FROZEN_COMMANDS,
    WP_ROBOT_RADIUS,
    WP_SENSE,
)

STATE_ARRAYS = ("R", "P", "Q", "V", "M", "K", "W", "H", "S")     # what digest() covers


class CountersAccess:
    """World b's counters, how its run ended, time per FSA state and role, events, the state digest."""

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

    def end_run(self, b: int = 0) -> None:
        """Stop world b where it is (a wall-clock limit): its result is the iterations done."""
        self.W[b, W_DONE] = 1.0
        self.W[b, W_RESULT] = self.W[b, W_ITER]
        self.W[b, W_END] = END_STOPPED

    def digest(self) -> str:
        """16 hex digits of a SHA-256 over every state array of the worlds: robot rows up to
        R_GOAL_Y (the cached cos/sin fields after it may be added or moved), world rows up
        to N_W_HASHED (the teleop enemy's heading, added later, is never touched by the
        engine), streams up to 2N + 1 (the learners' own streams came after). Two runs
        with the same digest are the same run (tools.state_hashes, experiments.version)."""
        import hashlib
        h = hashlib.sha256()
        for name in STATE_ARRAYS:
            a = getattr(self, name)
            if name == "R":
                a = a[:, :, :R_GOAL_Y + 1]
            elif name == "W":
                a = a[:, :N_W_HASHED]
            elif name == "S":
                a = a[:, :2 * self.N + 1]
            h.update(np.ascontiguousarray(a).tobytes())
        return h.hexdigest()[:16]


class RobotsAccess:
    """The robots: status, poses, commands, loads, roles, parameters, and the hands-on commands and hazards."""

    def robot_status(self, b: int = 0) -> np.ndarray:
        """(N,) each robot's status (core.status: ALIVE, KILLED, STUCK)."""
        return self.R[b, :, R_STATUS].copy()

    def alive(self, b: int = 0) -> np.ndarray:
        return self.R[b, :, R_STATUS] == ALIVE

    def robot_parameters(self, b: int, i: int) -> np.ndarray:
        """Robot i's parameter row in world b (a view: core.params names its slots)."""
        return self.params[b, i]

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

    def freeze_commands(self, frozen: bool = True) -> None:
        """The robots drive on with the commands they have (a bench of the world alone)."""
        self.wp[WP_FROZEN_COMMANDS] = 1.0 if frozen else 0.0

    def set_hazard_at(self, b: int, i: int, iteration: int) -> None:
        """Robot i of world b gets stuck at `iteration` (its next terrain hazard)."""
        self.H[b, i] = iteration


class EnemyAccess:
    """The enemy: where it is, what it does, and the study's and the teleop operator's changes."""

    def enemy_pose(self, b: int = 0) -> tuple[float, float]:
        return float(self.W[b, W_EN_X]), float(self.W[b, W_EN_Y])

    def enemy_mode(self, b: int = 0) -> int:
        """layout.ENEMY_WAIT (hidden at the edge), ENEMY_HUNT or ENEMY_RETREAT."""
        return int(self.W[b, W_EN_MODE])

    def enemy_active(self, b: int = 0) -> bool:
        return self.enemy_mode(b) != ENEMY_WAIT

    def set_enemy(self, enemy_speed: float | None = None, enemy_seen_range: float | None = None) -> None:
        """Change the enemy of every world (the enemy study): its speed [m/s] and the range
        [m] at which robots see it (at most the pole sensing range); None keeps the map's."""
        if enemy_speed is not None:
            if not (math.isfinite(enemy_speed) and enemy_speed > 0.0):
                raise ValueError(f"enemy_speed must be > 0 m/s, got {enemy_speed}")
            self.wp[WP_ENEMY_SPEED] = enemy_speed
        if enemy_seen_range is not None:
            if not (math.isfinite(enemy_seen_range) and 0.0 < enemy_seen_range <= self.wp[WP_SENSE]):
                raise ValueError(f"enemy_seen_range must be in (0, {self.wp[WP_SENSE]:g}] m, got {enemy_seen_range}")
            self.wp[WP_ENEMY_SEEN_RANGE] = enemy_seen_range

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
        if self.wp[WP_ENEMY_TELEOP] <= 0.0:
            raise ValueError("the enemy is scripted: only a teleop enemy (teleop_enemy=True) is shown or hidden by hand")
        self.W[b, W_EN_MODE] = ENEMY_HUNT if shown else ENEMY_WAIT
        self.W[b, W_EN_TIMER] = 0.0
        self.W[b, W_EN_TARGET] = -1.0








class WorldsAccess(CountersAccess, RobotsAccess, EnemyAccess, ObjectsAccess, LearningAccess, SensingAccess):
    """Named access to a Worlds' arrays, in groups (mixed into Worlds)."""

