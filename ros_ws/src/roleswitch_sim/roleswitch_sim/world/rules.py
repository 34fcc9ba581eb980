"""The paper's scenario rules (PAPER §2), one function per rule, applied in this order
after the robots chose their commands:

    motion_and_collisions  kinematics (clamped to the Pioneer's limits), robots pushed apart
                           and out of obstacles, kept inside the arena
    electromagnets         a robot holding a mine lets go (a delivery inside the base) or
                           grabs the nearest ground mine within reach
    markers                a forager's place / remove marker command
    enemy                  the scripted enemy (waits at the edge, hunts the nearest robot,
                           kills within its kill radius, retreats; a SOLDIER within the
                           intercept radius makes the world relocate it), or the teleop one
    hazards                terrain hazards: a robot gets stuck at its hazard time
    repairs                a MECHANIC's contact repairs a dead robot
    termination            count the iteration; cleared, all dead or the cap

The enemy's rules live in enemy.py, a robot's death in casualties.py. `scenario_rules`
runs them but termination, `apply_rules` all of them for one world; `world_rules` does so with fresh near tables (the
world_sim node's call). Every rule touches only its world's arrays and draws only from
the world's random stream (stream 0), so a world's run never depends on its batch.
"""
from __future__ import annotations

import math

import numpy as np

from roleswitch_robot.core import rng as _rng
from roleswitch_robot.core.layout import (
    MARKER_NONE,
    MARKER_PLACE,
    MARKER_REMOVE,
    R_EV_DELIVERED,
    R_EV_FIXED,
    R_EV_REPAIRED,
    R_HOLDING,
    R_MAGNET,
    R_MARKER_CMD,
    R_MARKER_ID,
    R_MARKER_X,
    R_MARKER_Y,
    R_ROLE,
    R_STATUS,
    R_TH,
    R_V,
    R_W,
    R_X,
    R_Y,
)
from roleswitch_robot.core.roles import MECHANIC
from roleswitch_robot.core.status import ALIVE, STUCK

from .bundles import Tables, WorldRows, rule_tables
from .casualties import die, drop_mine
from .enemy import enemy
from .geometry import near_reach, near_table, new_near_tables, wrap_angle
from .world_jit import njit
from .world_layout import (
    END_ALL_DEAD,
    END_CAP,
    END_CLEARED,
    EV_FIXED,
    EV_MARKER_PLACED,
    EV_MARKER_REMOVED,
    EV_PICKED,
    EV_REPAIRED,
    ID_MARKER0,
    K_ACTIVE,
    K_X,
    K_Y,
    M_CARRIER,
    M_STATE,
    M_X,
    M_Y,
    MINE_CARRIED,
    MINE_DELIVERED,
    MINE_GROUND,
    W_CLEARED,
    W_DEAD_POLE,
    W_DONE,
    W_END,
    W_ITER,
    W_MARKERS_PLACED,
    W_MARKERS_REMOVED,
    W_PICKED,
    W_POLE_X,
    W_POLE_Y,
    W_REPAIRS,
    W_RESULT,
    W_STUCK,
    WP_DEAD_SCORE,
    WP_DT,
    WP_FIX_RADIUS,
    WP_GRAB,
    WP_HAZARD_MAX_INTERVAL,
    WP_HEIGHT,
    WP_MARKER_MERGE,
    WP_MARKER_REACH,
    WP_MAX_ITER,
    WP_MAX_V,
    WP_MAX_W,
    WP_ROBOT_RADIUS,
    WP_WIDTH,
)


@njit
def hazard_stream(i: int, n_robots: int) -> int:
    """The stream of robot slot i's terrain hazards (state.py: 0 world, 1..N robots, N+1.. hazards):
    its own, so a slot's hazard intervals do not depend on what the team did."""
    return 1 + n_robots + i


@njit
def hazard_delay(states: np.ndarray, k: int, wp: np.ndarray) -> float:
    """Iterations until a robot's next terrain hazard: uniform on [1, max_interval]."""
    return 1.0 + float(_rng.randint(states, k, int(wp[WP_HAZARD_MAX_INTERVAL])))


@njit
def motion_and_collisions(R, wp, obstacles, near, near_at) -> None:
    """Kinematics, then robots pushed apart and out of obstacles (those of each robot's
    near table: the others cannot touch it)."""
    n = R.shape[0]
    dt, rad = wp[WP_DT], wp[WP_ROBOT_RADIUS]
    for i in range(n):
        if R[i, R_STATUS] != ALIVE:
            continue
        v = max(-wp[WP_MAX_V], min(wp[WP_MAX_V], R[i, R_V]))
        w = max(-wp[WP_MAX_W], min(wp[WP_MAX_W], R[i, R_W]))
        mid = R[i, R_TH] + 0.5 * w * dt
        R[i, R_X] += v * math.cos(mid) * dt
        R[i, R_Y] += v * math.sin(mid) * dt
        R[i, R_TH] = wrap_angle(R[i, R_TH] + w * dt)
    # robots push each other apart (a dead robot does not move)
    for i in range(n):
        for j in range(i + 1, n):
            dx, dy = R[j, R_X] - R[i, R_X], R[j, R_Y] - R[i, R_Y]
            if dx * dx + dy * dy >= 4.0 * rad * rad:      # not touching: no sqrt
                continue
            d = math.sqrt(dx * dx + dy * dy)
            over = 2.0 * rad - d
            if over > 0.0:
                if d < 1e-9:
                    dx, dy, d = 1.0, 0.0, 1.0
                ai, aj = R[i, R_STATUS] == ALIVE, R[j, R_STATUS] == ALIVE
                si = 0.5 if (ai and aj) else (1.0 if ai else 0.0)
                sj = 0.5 if (ai and aj) else (1.0 if aj else 0.0)
                R[i, R_X] -= si * over * dx / d
                R[i, R_Y] -= si * over * dy / d
                R[j, R_X] += sj * over * dx / d
                R[j, R_Y] += sj * over * dy / d
    sensed = near_reach(wp)
    for i in range(n):
        stop = near_table(i, R[i, R_X], R[i, R_Y], obstacles, sensed, near, near_at)
        for o in range(np.uint64(i * obstacles.shape[0]), np.uint64(stop)):
            dx, dy = R[i, R_X] - near[0, o], R[i, R_Y] - near[1, o]
            reach = near[3, o] + rad
            if dx * dx + dy * dy >= reach * reach:      # not touching: no sqrt
                continue
            d = math.sqrt(dx * dx + dy * dy)
            over = near[3, o] + rad - d
            if over > 0.0 and d > 1e-9:
                R[i, R_X] += over * dx / d
                R[i, R_Y] += over * dy / d
        R[i, R_X] = max(rad, min(wp[WP_WIDTH] - rad, R[i, R_X]))
        R[i, R_Y] = max(rad, min(wp[WP_HEIGHT] - rad, R[i, R_Y]))


@njit
def electromagnets(R, M, wp, Wb, E) -> None:
    grab2 = wp[WP_GRAB] * wp[WP_GRAB]
    for i in range(R.shape[0]):
        if R[i, R_STATUS] != ALIVE:
            continue
        if R[i, R_HOLDING] > 0.0:
            if R[i, R_MAGNET] <= 0.0 and drop_mine(i, R, M, wp, Wb, E):
                R[i, R_EV_DELIVERED] += 1.0
        elif R[i, R_MAGNET] > 0.0:
            best, best_d2 = -1, grab2
            for m in range(M.shape[0]):
                if M[m, M_STATE] == MINE_GROUND:
                    dx, dy = M[m, M_X] - R[i, R_X], M[m, M_Y] - R[i, R_Y]
                    d2 = dx * dx + dy * dy
                    if d2 <= best_d2:
                        best, best_d2 = m, d2
            if best >= 0:
                M[best, M_STATE] = MINE_CARRIED
                M[best, M_CARRIER] = i
                R[i, R_HOLDING] = 1.0
                Wb[W_PICKED] += 1.0
                E[i, EV_PICKED] += 1.0


@njit
def markers(R, K, wp, Wb, E) -> None:
    merge2 = wp[WP_MARKER_MERGE] * wp[WP_MARKER_MERGE]
    reach2 = wp[WP_MARKER_REACH] * wp[WP_MARKER_REACH]
    for i in range(R.shape[0]):
        cmd = R[i, R_MARKER_CMD]
        if R[i, R_STATUS] != ALIVE or cmd == MARKER_NONE:
            continue
        if cmd == MARKER_PLACE:
            x = max(0.0, min(wp[WP_WIDTH], R[i, R_MARKER_X]))
            y = max(0.0, min(wp[WP_HEIGHT], R[i, R_MARKER_Y]))
            free = -1
            near = False
            for k in range(K.shape[0]):
                if K[k, K_ACTIVE] > 0.0:
                    dx, dy = K[k, K_X] - x, K[k, K_Y] - y
                    if dx * dx + dy * dy < merge2:
                        near = True
                        break
                elif free < 0:
                    free = k
            if not near and free >= 0:
                K[free, K_X], K[free, K_Y], K[free, K_ACTIVE] = x, y, 1.0
                Wb[W_MARKERS_PLACED] += 1.0
                E[i, EV_MARKER_PLACED] += 1.0
        elif cmd == MARKER_REMOVE:
            want = int(R[i, R_MARKER_ID]) - ID_MARKER0
            best, best_d2 = -1, reach2
            for k in range(K.shape[0]):
                if K[k, K_ACTIVE] > 0.0 and (want < 0 or k == want):
                    dx, dy = K[k, K_X] - R[i, R_X], K[k, K_Y] - R[i, R_Y]
                    d2 = dx * dx + dy * dy
                    if d2 <= best_d2:
                        best, best_d2 = k, d2
            if best >= 0:
                K[best, K_ACTIVE] = 0.0
                Wb[W_MARKERS_REMOVED] += 1.0
                E[i, EV_MARKER_REMOVED] += 1.0


@njit
def hazards(R, M, H, wp, Wb, E) -> None:
    """Terrain hazards (PAPER §2): a live robot whose hazard time H[i] has come gets stuck."""
    it = Wb[W_ITER]
    for i in range(R.shape[0]):
        if R[i, R_STATUS] == ALIVE and it >= H[i]:
            die(i, STUCK, R, M, wp, Wb, E)
            Wb[W_STUCK] += 1.0


@njit
def repairs(R, H, wp, Wb, E, states) -> None:
    """A live MECHANIC touching a dead robot repairs it (it draws its next hazard time);
    touching the operator's dead-robot pole counts as a fix and the pole is taken away."""
    it = Wb[W_ITER]
    n = R.shape[0]
    fix2 = wp[WP_FIX_RADIUS] * wp[WP_FIX_RADIUS]
    for j in range(n):
        if R[j, R_STATUS] == ALIVE:
            continue
        for i in range(n):
            if i != j and R[i, R_STATUS] == ALIVE and R[i, R_ROLE] == MECHANIC:
                dx, dy = R[i, R_X] - R[j, R_X], R[i, R_Y] - R[j, R_Y]
                if dx * dx + dy * dy <= fix2:
                    R[j, R_STATUS] = ALIVE
                    R[j, R_EV_REPAIRED] = 1.0
                    R[i, R_EV_FIXED] += 1.0
                    E[j, EV_REPAIRED] += 1.0
                    E[i, EV_FIXED] += 1.0
                    Wb[W_REPAIRS] += 1.0
                    H[j] = it + hazard_delay(states, hazard_stream(j, R.shape[0]), wp)
                    break
    if Wb[W_DEAD_POLE] > 0.0:
        for i in range(n):
            if R[i, R_STATUS] == ALIVE and R[i, R_ROLE] == MECHANIC:
                dx, dy = R[i, R_X] - Wb[W_POLE_X], R[i, R_Y] - Wb[W_POLE_Y]
                if dx * dx + dy * dy <= fix2:
                    Wb[W_DEAD_POLE] = 0.0     # the operator takes the pole away after the bump
                    R[i, R_EV_FIXED] += 1.0
                    E[i, EV_FIXED] += 1.0
                    Wb[W_REPAIRS] += 1.0
                    break


@njit
def termination(R, M, wp, Wb) -> None:
    """The iteration is counted; the run ends when every mine is delivered (the metric is
    the iteration count), when every robot is dead and no operator's pole stands (scored
    WP_DEAD_SCORE, the paper's 1,000,000) or at the cap WP_MAX_ITER."""
    it = Wb[W_ITER] + 1.0
    Wb[W_ITER] = it
    total = 0
    for m in range(M.shape[0]):
        if M[m, M_STATE] != MINE_DELIVERED:
            total += 1
    alive = 0
    for i in range(R.shape[0]):
        if R[i, R_STATUS] == ALIVE:
            alive += 1
    if total == 0:
        Wb[W_DONE], Wb[W_CLEARED], Wb[W_RESULT], Wb[W_END] = 1.0, 1.0, it, END_CLEARED
    elif alive == 0 and Wb[W_DEAD_POLE] == 0.0:
        Wb[W_DONE], Wb[W_RESULT], Wb[W_END] = 1.0, wp[WP_DEAD_SCORE], END_ALL_DEAD
    elif it >= wp[WP_MAX_ITER]:
        Wb[W_DONE], Wb[W_RESULT], Wb[W_END] = 1.0, wp[WP_MAX_ITER], END_CAP


@njit
def scenario_rules(world: WorldRows, tables: Tables, wp: np.ndarray) -> None:
    """The scenario rules in their order, all but termination (tools.phase_profile times
    exactly this). Of tables only the obstacles and the robots' near tables are read."""
    R, M, K, Wb, H, E, S = world.R, world.M, world.K, world.W, world.H, world.E, world.S
    motion_and_collisions(R, wp, tables.obstacles, tables.near, tables.near_at)
    electromagnets(R, M, wp, Wb, E)
    markers(R, K, wp, Wb, E)
    enemy(R, M, wp, Wb, E, S)
    hazards(R, M, H, wp, Wb, E)
    repairs(R, H, wp, Wb, E, S)


@njit
def apply_rules(world: WorldRows, tables: Tables, wp: np.ndarray) -> None:
    """The world's half of an iteration, after the robots chose their commands (R_V, R_W,
    R_MAGNET, R_MARKER_*), rule by rule; world.E gets the iteration's events. The near
    tables (geometry.new_near_tables) are kept between calls."""
    world.E[:] = 0.0
    scenario_rules(world, tables, wp)
    termination(world.R, world.M, wp, world.W)


@njit
def world_rules(world: WorldRows, obstacles: np.ndarray, wp: np.ndarray) -> None:
    """apply_rules for one world with fresh near tables: what the world_sim node calls
    with the commands of its robots' topics (the rules read no other table)."""
    near, near_at = new_near_tables(world.R.shape[0], obstacles)
    apply_rules(world, rule_tables(obstacles, near, near_at), wp)
