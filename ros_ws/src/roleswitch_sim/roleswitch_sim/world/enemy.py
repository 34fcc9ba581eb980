"""The enemy (PAPER §2): the scripted one (waits hidden at the edge, hunts the nearest live
robot, kills within the kill radius, retreats to a random edge point; a SOLDIER within the
intercept radius makes the world relocate it) and the human-driven one (teleop)."""
from __future__ import annotations

import math

import numpy as np

from roleswitch_robot.core import rng as _rng
from roleswitch_robot.core.layout import (
    R_ROLE,
    R_STATUS,
    R_X,
    R_Y,
)
from roleswitch_robot.core.roles import SOLDIER
from roleswitch_robot.core.status import ALIVE, KILLED

from .casualties import die
from .world_jit import njit
from .world_layout import (
    ENEMY_HUNT,
    ENEMY_RETREAT,
    ENEMY_WAIT,
    EV_INTERCEPTED,
    W_EN_MODE,
    W_EN_TARGET,
    W_EN_TIMER,
    W_EN_TX,
    W_EN_TY,
    W_EN_X,
    W_EN_Y,
    W_INTERCEPTS,
    W_KILLS,
    WP_DT,
    WP_ENEMY_SPEED,
    WP_ENEMY_TELEOP,
    WP_ENEMY_WAIT,
    WP_HEIGHT,
    WP_INTERCEPT_RADIUS,
    WP_KILL_RADIUS,
    WP_WIDTH,
)


@njit
def random_edge_point(states: np.ndarray, k: int, wp: np.ndarray) -> tuple[float, float]:
    """A point on the arena's edge, uniform along the perimeter."""
    w, h = wp[WP_WIDTH], wp[WP_HEIGHT]
    t = _rng.uniform(states, k) * 2.0 * (w + h)
    if t < w:
        return t, 0.0
    t -= w
    if t < h:
        return w, t
    t -= h
    if t < w:
        return w - t, h
    return 0.0, h - (t - w)


@njit
def relocate_enemy(Wb, wp, states) -> None:
    ex, ey = random_edge_point(states, 0, wp)
    Wb[W_EN_X], Wb[W_EN_Y] = ex, ey
    Wb[W_EN_MODE] = ENEMY_WAIT
    Wb[W_EN_TIMER] = wp[WP_ENEMY_WAIT]
    Wb[W_EN_TARGET] = -1.0


@njit
def soldier_intercepts(R, i, Wb, wp) -> bool:
    """Robot i is a live SOLDIER within the intercept radius of the enemy (PAPER §2)."""
    if R[i, R_STATUS] != ALIVE or R[i, R_ROLE] != SOLDIER:
        return False
    dx, dy = R[i, R_X] - Wb[W_EN_X], R[i, R_Y] - Wb[W_EN_Y]
    return dx * dx + dy * dy <= wp[WP_INTERCEPT_RADIUS] * wp[WP_INTERCEPT_RADIUS]


@njit
def count_intercept(i, Wb, E) -> None:
    Wb[W_INTERCEPTS] += 1.0
    E[i, EV_INTERCEPTED] += 1.0


@njit
def nearest_live_robot(R, Wb) -> int:
    """The live robot nearest the enemy (the first of equals), -1 when none lives."""
    best, best_d2 = -1, np.inf
    for i in range(R.shape[0]):
        if R[i, R_STATUS] == ALIVE:
            dx, dy = R[i, R_X] - Wb[W_EN_X], R[i, R_Y] - Wb[W_EN_Y]
            if dx * dx + dy * dy < best_d2:
                best, best_d2 = i, dx * dx + dy * dy
    return best


@njit
def enemy(R, M, wp, Wb, E, states) -> None:
    mode = Wb[W_EN_MODE]
    step = wp[WP_ENEMY_SPEED] * wp[WP_DT]          # [m] the enemy_speed of one iteration
    if wp[WP_ENEMY_TELEOP] > 0.0:
        teleop_enemy(R, M, wp, Wb, E, states)
        return
    if mode == ENEMY_WAIT:
        Wb[W_EN_TIMER] -= 1.0
        if Wb[W_EN_TIMER] <= 0.0:
            Wb[W_EN_MODE] = ENEMY_HUNT
        return
    # a soldier close enough intercepts it: the environment removes and relocates it
    for i in range(R.shape[0]):
        if soldier_intercepts(R, i, Wb, wp):
            count_intercept(i, Wb, E)
            relocate_enemy(Wb, wp, states)
            return
    if mode == ENEMY_HUNT:
        best = nearest_live_robot(R, Wb)
        Wb[W_EN_TARGET] = best
        if best < 0:
            return
        tx, ty = R[best, R_X], R[best, R_Y]
    else:
        tx, ty = Wb[W_EN_TX], Wb[W_EN_TY]
    dx, dy = tx - Wb[W_EN_X], ty - Wb[W_EN_Y]
    d = math.sqrt(dx * dx + dy * dy)
    if d <= step:
        Wb[W_EN_X], Wb[W_EN_Y] = tx, ty
        d = 0.0
    else:
        Wb[W_EN_X] += step * dx / d
        Wb[W_EN_Y] += step * dy / d
        d -= step
    if mode == ENEMY_HUNT:
        if d <= wp[WP_KILL_RADIUS]:
            die(best, KILLED, R, M, wp, Wb, E)
            Wb[W_KILLS] += 1.0
            Wb[W_EN_MODE] = ENEMY_RETREAT
            Wb[W_EN_TX], Wb[W_EN_TY] = random_edge_point(states, 0, wp)
    elif d <= 0.0:
        Wb[W_EN_MODE] = ENEMY_WAIT
        Wb[W_EN_TIMER] = wp[WP_ENEMY_WAIT]


@njit
def teleop_enemy(R, M, wp, Wb, E, states) -> None:
    """A human drives the enemy (its pose is written from /enemy/cmd_vel) and shows or hides
    it (Worlds.set_enemy_shown): hidden (ENEMY_WAIT) it is unseen and harmless, and stays
    hidden until shown, with no timer. Shown, a soldier close enough intercepts it and the
    world takes it out of the arena where it stands (the paper's operator "removes the
    enemy after an intercept"; showing it again is the operator's key); a robot it touches
    is killed, and it stays where it is."""
    if Wb[W_EN_MODE] == ENEMY_WAIT:
        return
    k2 = wp[WP_KILL_RADIUS] * wp[WP_KILL_RADIUS]
    for i in range(R.shape[0]):
        if soldier_intercepts(R, i, Wb, wp):
            count_intercept(i, Wb, E)
            Wb[W_EN_MODE] = ENEMY_WAIT
            Wb[W_EN_TARGET] = -1.0
            return
        dx, dy = R[i, R_X] - Wb[W_EN_X], R[i, R_Y] - Wb[W_EN_Y]
        if R[i, R_STATUS] == ALIVE and dx * dx + dy * dy <= k2:
            die(i, KILLED, R, M, wp, Wb, E)
            Wb[W_KILLS] += 1.0
