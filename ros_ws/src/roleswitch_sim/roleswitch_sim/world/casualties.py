"""What happens to a robot that dies (killed by the enemy, or stuck by a hazard): it stops,
and the mine it holds is dropped where it stands or, with WP_DEAD_KEEPS_LOAD, stays on its
magnet (the lab robots' load is a metal object with no pole of its own, so their dead-robot
pole stays in sight); the rules of world/rules.py and world/enemy.py call it."""
from __future__ import annotations

from roleswitch_robot.core.layout import (
    R_HOLDING,
    R_STATUS,
    R_V,
    R_W,
    R_X,
    R_Y,
)
from roleswitch_robot.core.status import KILLED

from .world_jit import njit
from .world_layout import (
    EV_DELIVERED,
    EV_DROPPED,
    EV_KILLED,
    EV_STUCK,
    M_CARRIER,
    M_STATE,
    M_X,
    M_Y,
    MINE_CARRIED,
    MINE_DELIVERED,
    MINE_GROUND,
    W_DEATHS,
    W_DELIVERED,
    W_ITER,
    W_LAST_DELIVERY,
    WP_BASE_R,
    WP_BASE_X,
    WP_BASE_Y,
    WP_DEAD_KEEPS_LOAD,
)


@njit
def drop_mine(i, R, M, wp, Wb, E) -> bool:
    """Robot i lets go of its mine at its position; True when that is in the base."""
    R[i, R_HOLDING] = 0.0
    for m in range(M.shape[0]):
        if M[m, M_STATE] == MINE_CARRIED and M[m, M_CARRIER] == i:
            M[m, M_X] = R[i, R_X]
            M[m, M_Y] = R[i, R_Y]
            M[m, M_CARRIER] = -1.0
            bx, by = R[i, R_X] - wp[WP_BASE_X], R[i, R_Y] - wp[WP_BASE_Y]
            if bx * bx + by * by <= wp[WP_BASE_R] * wp[WP_BASE_R]:
                M[m, M_STATE] = MINE_DELIVERED
                Wb[W_DELIVERED] += 1.0
                Wb[W_LAST_DELIVERY] = Wb[W_ITER] + 1.0     # this iteration's number (termination counts it)
                E[i, EV_DELIVERED] += 1.0
                return True
            M[m, M_STATE] = MINE_GROUND
            E[i, EV_DROPPED] += 1.0
            return False
    return False


@njit
def die(i, status, R, M, wp, Wb, E) -> None:
    R[i, R_STATUS] = status
    R[i, R_V] = 0.0
    R[i, R_W] = 0.0
    if R[i, R_HOLDING] > 0.0 and wp[WP_DEAD_KEEPS_LOAD] <= 0.0:
        drop_mine(i, R, M, wp, Wb, E)   # a dead carrier leaves its mine on the ground
    Wb[W_DEATHS] += 1.0
    E[i, EV_KILLED if status == KILLED else EV_STUCK] += 1.0
