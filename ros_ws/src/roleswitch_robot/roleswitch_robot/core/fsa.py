"""The role FSAs of PAPER §5 (SOLDIER, MECHANIC, FORAGER with FIND_OBJECT and
COLLECT_OBJECT), one iteration at a time; every movement sums in AVOID_OBSTACLES.
"""
from __future__ import annotations

import numpy as np

from . import schemas as ms
from .jit import njit, njit_once
from .layout import (
    MARKER_NONE,
    MARKER_PLACE,
    MARKER_REMOVE,
    R_BASE_KNOWN,
    R_BASE_X,
    R_BASE_Y,
    R_ENEMY_T,
    R_ENEMY_VX,
    R_ENEMY_VY,
    R_ENEMY_X,
    R_ENEMY_Y,
    R_FSA,
    R_GOAL_X,
    R_GOAL_Y,
    R_HOLDING,
    R_ITER,
    R_MAGNET,
    R_MARKER_CMD,
    R_MARKER_ID,
    R_MARKER_X,
    R_MARKER_Y,
    R_MK_BEST,
    R_MK_WAIT,
    R_ROLE,
    R_V,
    R_W,
    R_X,
    R_Y,
)
from .params import (
    P_AVOID_GAIN,
    P_AVOID_PAST_GAIN,
    P_BASE_DROP_RADIUS,
    P_DT,
    P_ENEMY_TRACK_TIMEOUT,
    P_FIX_REACH,
    P_HERD_DISTANCE,
    P_HERD_GAIN,
    P_HERD_WANDER_GAIN,
    P_MARKER_CROWD,
    P_MARKER_OFFSET,
    P_MARKER_PATIENCE,
    P_MAX_SPEED,
    P_MOVE_TO_GAIN,
    P_NEAR_MARKER,
    P_PICKUP_REACH,
    P_SPHERE_OF_INFLUENCE,
    P_USE_MARKERS,
    P_WANDER_GAIN,
)
from .percept import (
    DD_COUNT,
    DD_X,
    DD_Y,
    EN_COUNT,
    MI_COUNT,
    MI_RANGE,
    MI_X,
    MI_Y,
    MK_COUNT,
    MK_ID,
    MK_RANGE,
    MK_X,
    MK_Y,
    RB_COUNT,
    RB_SX,
    RB_SY,
)
from .roles import FORAGER, MECHANIC, SOLDIER

# FSA states (R_FSA).
HERDING = 0
INTERCEPT = 1
MOVE_TO_DEAD = 2
EXPLORE = 3          # FORAGER / FIND_OBJECT
MOVE_TO_MARKER = 4
MOVE_TO_MINE = 5     # COLLECT_OBJECT / MOVE_TO_OBJECT(mine)
PICKUP = 6           # COLLECT_OBJECT / PICKUP_OBJECT
MOVE_TO_GOAL = 7     # COLLECT_OBJECT / MOVE_TO_GOAL(base)
DROP = 8             # COLLECT_OBJECT / DROP_IN_BASKET
STOPPED = 9          # dead: STOP
FSA_NAMES = ("HERDING", "INTERCEPT", "MOVE_TO_DEAD", "EXPLORE", "MOVE_TO_MARKER", "MOVE_TO_MINE",
             "PICKUP", "MOVE_TO_GOAL", "DROP", "STOPPED")
MARKER_PROGRESS = 0.1    # [m] coming this much closer to a marker is progress (the paper's 0.1 m)


@njit
def initial_state(role: int) -> int:
    return EXPLORE if role == FORAGER else HERDING


@njit
def _drive(r: np.ndarray, p: np.ndarray, params: np.ndarray, gx: float, gy: float, goal_gain: float,
           wander_gain: float, past_gain: float, dock_reach: float, visited: np.ndarray,
           states: np.ndarray, k: int, has_goal: bool) -> None:
    """Weighted sum of schemas -> (v, w). gx, gy: goal in the robot frame.
    Near the goal object the avoidance of it fades (docking), or a mechanic could never
    touch the robot it must fix."""
    avx, avy = ms.avoid_obstacles(p)
    avoid_w = params[P_AVOID_GAIN]
    gd = 1e9
    vx = vy = 0.0
    if has_goal:
        gd = ms.norm(gx, gy)
        if dock_reach > 0.0:
            avoid_w *= max(0.0, min(1.0, (gd - dock_reach) / params[P_SPHERE_OF_INFLUENCE]))
        mx, my = ms.move_to(gx, gy)
        vx += goal_gain * mx
        vy += goal_gain * my
        r[R_GOAL_X], r[R_GOAL_Y] = ms.to_odom_point(r, gx, gy)
    vx += avoid_w * avx
    vy += avoid_w * avy
    if wander_gain > 0.0:
        wx, wy = ms.wander(r, params, states, k)
        vx += wander_gain * wx
        vy += wander_gain * wy
    if past_gain > 0.0:
        px, py = ms.avoid_past(r, visited, params)
        vx += past_gain * px
        vy += past_gain * py
    v, w = ms.to_command(vx, vy, gd, params)
    r[R_V] = v
    r[R_W] = w


# What an FSA state asks of the motor schemas this iteration (its "drive"): each role's
# step returns (drive, gx, gy, dock_reach) and role_step runs the one weighted sum. (One
# call site of _drive instead of one per state: every call site is a copy of the whole
# schema sum in the compiled engine.)
NO_DRIVE = 0       # the state set the command itself (PICKUP, DROP: stand still)
DRIVE_EXPLORE = 1  # AVOID_OBSTACLES + WANDER + AVOID_PAST
DRIVE_GOTO = 2     # AVOID_OBSTACLES + MOVE_TO(goal), the avoidance of the goal fading within dock_reach
DRIVE_HERD = 3     # AVOID_OBSTACLES + WANDER + MOVE_TO(centre of the robots seen)


@njit
def _herd_goal(p: np.ndarray, params: np.ndarray) -> tuple[float, float, bool]:
    """HERDING's goal: the centre of the robots seen, when it is further than herd_distance."""
    n = p[RB_COUNT]
    gx = gy = 0.0
    has = False
    if n > 0.0:
        gx, gy = p[RB_SX] / n, p[RB_SY] / n
        has = ms.norm(gx, gy) > params[P_HERD_DISTANCE]
    return gx, gy, has


@njit
def soldier_step(r, p, params) -> tuple[int, float, float, float]:
    """No enemy seen -> HERDING; enemy seen (or freshly tracked) -> INTERCEPT."""
    tracked = r[R_ITER] - r[R_ENEMY_T] <= params[P_ENEMY_TRACK_TIMEOUT]
    if p[EN_COUNT] > 0.0 or tracked:
        r[R_FSA] = INTERCEPT
        speed = params[P_MAX_SPEED] * params[P_DT]
        ix, iy = ms.intercept_point(r[R_ENEMY_X], r[R_ENEMY_Y], r[R_ENEMY_VX], r[R_ENEMY_VY],
                                    r[R_X], r[R_Y], speed)
        gx, gy = ms.point_in_robot_frame(r, ix, iy)
        return DRIVE_GOTO, gx, gy, 0.0
    r[R_FSA] = HERDING
    return DRIVE_HERD, 0.0, 0.0, 0.0


@njit
def mechanic_step(r, p, params) -> tuple[int, float, float, float]:
    """No stuck robot seen -> HERDING; one seen -> MOVE_TO_OBJECT(dead robot); the fix
    happens on contact (the world's repair)."""
    if p[DD_COUNT] > 0.0:
        r[R_FSA] = MOVE_TO_DEAD
        return DRIVE_GOTO, p[DD_X], p[DD_Y], params[P_FIX_REACH]
    r[R_FSA] = HERDING
    return DRIVE_HERD, 0.0, 0.0, 0.0


@njit
def forager_step(r, p, params) -> tuple[int, float, float, float]:
    """FORAGER: FIND_OBJECT (EXPLORE; a mine seen -> drop a marker next to it), MOVE_TO
    the marker (near it: mine seen -> COLLECT_OBJECT, else remove the marker), and
    COLLECT_OBJECT: MOVE_TO(mine) -> PICKUP -> MOVE_TO_GOAL(last known base) -> DROP."""
    r[R_MARKER_CMD] = MARKER_NONE
    was = int(r[R_FSA])
    state = _after_pickup_or_loss(r, p, was)
    state = _find_object(r, p, params, state)
    state = _at_marker(r, p, params, state, was)
    state = _collect_object(r, p, params, state)
    r[R_FSA] = state
    return _forager_drive(r, p, params, state)


@njit
def _after_pickup_or_loss(r, p, state: int) -> int:
    """Holding a mine -> MOVE_TO_GOAL (until DROP); after a drop, a failed pickup or a mine
    or marker lost from sight -> the marker if one is seen, else FIND_OBJECT."""
    marker_seen, mine_seen = p[MK_COUNT] > 0.0, p[MI_COUNT] > 0.0
    if r[R_HOLDING] > 0.0:
        if state != DROP:
            state = MOVE_TO_GOAL
        r[R_MAGNET] = 1.0
    elif state == DROP or state == PICKUP or state == MOVE_TO_GOAL:
        state = MOVE_TO_MARKER if marker_seen else EXPLORE
        r[R_MAGNET] = 0.0
    if state == MOVE_TO_MINE and not mine_seen:
        state = MOVE_TO_MARKER if marker_seen else EXPLORE
    if state == MOVE_TO_MARKER and not marker_seen:
        state = EXPLORE
    return state


@njit
def _find_object(r, p, params, state: int) -> int:
    """FIND_OBJECT (from EXPLORE or another role's state): a marker seen -> MOVE_TO it; a
    mine seen -> drop a marker short of it and MOVE_TO that (no markers, as on the real
    robots: COLLECT_OBJECT at once)."""
    if not (state == EXPLORE or state == HERDING or state == INTERCEPT or state == MOVE_TO_DEAD
            or state == STOPPED):
        return state
    if p[MK_COUNT] > 0.0:
        return MOVE_TO_MARKER
    if p[MI_COUNT] <= 0.0:
        return EXPLORE
    if params[P_USE_MARKERS] <= 0.0:
        return MOVE_TO_MINE
    f = (p[MI_RANGE] - params[P_MARKER_OFFSET]) / max(p[MI_RANGE], 1e-9)   # short of the mine
    r[R_MARKER_CMD] = MARKER_PLACE
    r[R_MARKER_X], r[R_MARKER_Y] = ms.to_odom_point(r, f * p[MI_X], f * p[MI_Y])
    return MOVE_TO_MARKER


@njit
def _at_marker(r, p, params, state: int, was: int) -> int:
    """Near the marker (or held off it by a crowd): a mine seen -> MOVE_TO it, else remove
    the marker and FIND_OBJECT again."""
    marker_seen = p[MK_COUNT] > 0.0
    if state == MOVE_TO_MARKER and marker_seen:
        # progress towards the marker: others around it can hold a forager off the last 0.1 m
        # for ever (docs/MODEL.md), so no progress for marker_patience within marker_crowd is "near"
        if was != MOVE_TO_MARKER or p[MK_RANGE] < r[R_MK_BEST] - MARKER_PROGRESS:
            r[R_MK_BEST], r[R_MK_WAIT] = p[MK_RANGE], 0.0
        else:
            r[R_MK_WAIT] += 1.0
    crowded = (params[P_MARKER_PATIENCE] > 0.0 and r[R_MK_WAIT] >= params[P_MARKER_PATIENCE]
               and p[MK_RANGE] < params[P_MARKER_CROWD])
    if state == MOVE_TO_MARKER and marker_seen and (p[MK_RANGE] < params[P_NEAR_MARKER] or crowded):
        if p[MI_COUNT] > 0.0:
            return MOVE_TO_MINE
        r[R_MARKER_CMD] = MARKER_REMOVE
        r[R_MARKER_ID] = p[MK_ID]
        return EXPLORE
    return state


@njit
def _collect_object(r, p, params, state: int) -> int:
    """COLLECT_OBJECT: the mine within reach -> PICKUP; the base within its drop radius -> DROP."""
    if state == MOVE_TO_MINE and p[MI_RANGE] < params[P_PICKUP_REACH]:
        return PICKUP
    if state == MOVE_TO_GOAL and r[R_BASE_KNOWN] > 0.0:
        bx, by = ms.point_in_robot_frame(r, r[R_BASE_X], r[R_BASE_Y])
        if ms.norm(bx, by) < params[P_BASE_DROP_RADIUS]:
            return DROP
    return state


@njit
def _forager_drive(r, p, params, state: int) -> tuple[int, float, float, float]:
    """What the forager's state asks of the motor schemas (drive, goal, docking reach)."""
    if state == EXPLORE:
        r[R_MAGNET] = 0.0
        return DRIVE_EXPLORE, 0.0, 0.0, 0.0
    if state == MOVE_TO_MARKER:
        if r[R_MARKER_CMD] == MARKER_PLACE:
            gx, gy = ms.point_in_robot_frame(r, r[R_MARKER_X], r[R_MARKER_Y])
        else:
            gx, gy = p[MK_X], p[MK_Y]
        return DRIVE_GOTO, gx, gy, 0.0
    if state == MOVE_TO_MINE:
        return DRIVE_GOTO, p[MI_X], p[MI_Y], params[P_PICKUP_REACH]
    if state == PICKUP:
        r[R_MAGNET] = 1.0
        r[R_V] = 0.0
        r[R_W] = 0.0
        return NO_DRIVE, 0.0, 0.0, 0.0
    if state == MOVE_TO_GOAL:
        if r[R_BASE_KNOWN] > 0.0:
            gx, gy = ms.point_in_robot_frame(r, r[R_BASE_X], r[R_BASE_Y])
            return DRIVE_GOTO, gx, gy, params[P_BASE_DROP_RADIUS]
        return DRIVE_EXPLORE, 0.0, 0.0, 0.0      # base never seen yet: look for it
    # DROP
    r[R_MAGNET] = 0.0
    r[R_V] = 0.0
    r[R_W] = 0.0
    return NO_DRIVE, 0.0, 0.0, 0.0


@njit_once
def role_step(r, p, params, visited, states, k) -> None:
    """One iteration of the robot's role FSA, then the motor schemas its state asks for.
    Compiled once and called (not inlined): numba's inliner copies a callee's IR again at
    every level above it, and this is the robot's largest subtree; as a call it costs
    nothing measurable (docs/PERFORMANCE.md §5) and the engine compiles 12 % faster."""
    role = int(r[R_ROLE])
    if role == SOLDIER:
        drive, gx, gy, dock_reach = soldier_step(r, p, params)
    elif role == MECHANIC:
        drive, gx, gy, dock_reach = mechanic_step(r, p, params)
    else:
        drive, gx, gy, dock_reach = forager_step(r, p, params)
    if role != FORAGER:
        r[R_MARKER_CMD] = MARKER_NONE
    if drive == NO_DRIVE:
        return
    if drive == DRIVE_GOTO:
        goal_gain, wander_gain, past_gain, has_goal = params[P_MOVE_TO_GAIN], 0.0, 0.0, True
    elif drive == DRIVE_EXPLORE:
        goal_gain, wander_gain, past_gain, has_goal = 0.0, params[P_WANDER_GAIN], params[P_AVOID_PAST_GAIN], False
    else:
        gx, gy, has_goal = _herd_goal(p, params)
        goal_gain, wander_gain, past_gain = params[P_HERD_GAIN], params[P_HERD_WANDER_GAIN], 0.0
    _drive(r, p, params, gx, gy, goal_gain, wander_gain, past_gain, dock_reach, visited, states, k, has_goal)
