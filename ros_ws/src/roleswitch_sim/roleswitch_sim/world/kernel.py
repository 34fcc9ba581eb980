"""The world step: B worlds x N robots, compiled with numba, one world per thread.

Per iteration and world: sense (geometric blob list + obstacle echoes, with occlusion)
-> robot_step of roleswitch_robot.core for every robot -> kinematics and collisions ->
electromagnet (pickup / drop / delivery) -> markers -> enemy -> hazards -> repairs ->
termination. Each world touches only its own rows and its own random streams, so a
world's run does not depend on the batch it is stepped in, nor on thread scheduling.
"""
from __future__ import annotations

import math
from pathlib import Path

import numba
import numpy as np

from roleswitch_robot.core import rng as _rng
from roleswitch_robot.core.jit import njit, set_cache_scope
from roleswitch_robot.core.layout import (
    R_EV_DELIVERED,
    R_EV_FIXED,
    R_EV_REPAIRED,
    R_HOLDING,
    R_ITER,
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
from roleswitch_robot.core.percept import (
    KIND_BASE,
    KIND_ENEMY,
    KIND_MARKER,
    KIND_MINE,
    KIND_ROBOT_ALIVE,
    KIND_ROBOT_DEAD,
    add_obstacle,
    clear_percept,
    fold_blob,
    fold_obstacle,
)
from roleswitch_robot.core.robot import cache_heading, robot_step
from roleswitch_robot.core.roles import MECHANIC, SOLDIER

from .layout import (
    ENEMY_HUNT,
    ENEMY_RETREAT,
    ENEMY_WAIT,
    EV_DELIVERED,
    EV_DROPPED,
    EV_FIXED,
    EV_INTERCEPTED,
    EV_KILLED,
    EV_MARKER_PLACED,
    EV_MARKER_REMOVED,
    EV_PICKED,
    EV_REPAIRED,
    EV_STUCK,
    ID_BASE,
    ID_DEAD_POLE,
    ID_ENEMY,
    ID_MARKER0,
    ID_MINE0,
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
    SONAR_ANGLES_DEG,
    W_CLEARED,
    W_DEAD_POLE,
    W_DEATHS,
    W_DELIVERED,
    W_DONE,
    W_EN_MODE,
    W_EN_TARGET,
    W_EN_TIMER,
    W_EN_TX,
    W_EN_TY,
    W_EN_X,
    W_EN_Y,
    W_INTERCEPTS,
    W_ITER,
    W_KILLS,
    W_MARKERS_PLACED,
    W_MARKERS_REMOVED,
    W_PICKED,
    W_POLE_X,
    W_POLE_Y,
    W_REPAIRS,
    W_RESULT,
    W_STUCK,
    WP_BASE_R,
    WP_BASE_X,
    WP_BASE_Y,
    WP_DEAD_SCORE,
    WP_DT,
    WP_EN_SPEED,
    WP_EN_TELEOP,
    WP_EN_WAIT,
    WP_FIX_RADIUS,
    WP_FOV,
    WP_FROZEN_COMMANDS,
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

_HERE = Path(__file__).resolve().parent
set_cache_scope(_HERE / "kernel.py", _HERE / "layout.py")   # the compiled world and its constants

# Robot status values (RobotStatus.msg)
ALIVE, KILLED, STUCK = 0.0, 1.0, 2.0


@njit
def wrap_angle(a: float) -> float:
    """a in [-pi, pi). A heading changes by a small step per iteration, so one add or
    subtract almost always does; the float modulo (a libm call) only for the rest."""
    if -math.pi <= a < math.pi:
        return a
    if math.pi <= a < 3.0 * math.pi:
        return a - 2.0 * math.pi
    if -3.0 * math.pi <= a < -math.pi:
        return a + 2.0 * math.pi
    return (a + math.pi) % (2.0 * math.pi) - math.pi


SONAR_ANGLES = np.radians(np.array(SONAR_ANGLES_DEG))


NEAR_SLACK = 0.5   # [m] a robot's near-obstacle table reaches this much further than it must, so it
                   # is rebuilt only after the robot moved that far (10 iterations at cruise speed)
LOS_BUCKETS = 64   # per axis, to find the slice of an axis-sorted obstacle table a line of sight spans


@njit
def obstacle_rows(obstacles: np.ndarray, order: np.ndarray) -> np.ndarray:
    """Obstacles as rows x, y, radius^2, radius (4 x n, contiguous) in `order`: the form
    the line-of-sight, echo and collision loops scan."""
    t = np.empty((4, order.shape[0]))
    for k in range(order.shape[0]):
        o = order[k]
        t[0, k], t[1, k] = obstacles[o, 0], obstacles[o, 1]
        t[2, k], t[3, k] = obstacles[o, 2] * obstacles[o, 2], obstacles[o, 2]
    return t


@njit
def near_obstacles(rx: float, ry: float, obstacles: np.ndarray, reach: float, near: np.ndarray, start: int) -> int:
    """The obstacles whose rim is within reach (+1 cm) of (rx, ry), in their order, into
    near[:, start:start + count] as obstacle_rows. No line of sight shorter than reach can
    be cut by another obstacle, nor can another obstacle echo or touch within it, so tests
    against this table (or any superset of it in the same order) give exactly the answers
    of the whole one."""
    n = start
    for o in range(obstacles.shape[0]):
        dx, dy = obstacles[o, 0] - rx, obstacles[o, 1] - ry
        lim = reach + obstacles[o, 2] + 0.01
        if dx * dx + dy * dy <= lim * lim:
            near[0, n], near[1, n] = obstacles[o, 0], obstacles[o, 1]
            near[2, n], near[3, n] = obstacles[o, 2] * obstacles[o, 2], obstacles[o, 2]
            n += 1
    return n - start


@njit
def new_near_tables(n_robots: int, obstacles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every robot's near-obstacle table, not built yet: (near, near_at). Robot i's table
    is near[:, i*O : i*O + count] (O obstacles), built around near_at[i] = (x, y, count).
    (Arrays, not a tuple of them, go down the hot path: unpacking a tuple costs reference
    count updates, which measured slower than the whole table scan they spare.)"""
    return np.empty((4, n_robots * obstacles.shape[0])), np.full((n_robots, 3), np.nan)


@njit
def near_table(i: int, rx: float, ry: float, obstacles: np.ndarray, reach: float, near: np.ndarray,
               near_at: np.ndarray) -> int:
    """Robot i's near-obstacle table (of new_near_tables), whose columns end at the returned
    stop: built for reach + NEAR_SLACK and rebuilt only once the robot is NEAR_SLACK from
    where it was, so it always holds every obstacle near_obstacles(rx, ry, reach) would."""
    dx, dy = rx - near_at[i, 0], ry - near_at[i, 1]
    if not dx * dx + dy * dy <= NEAR_SLACK * NEAR_SLACK:       # NaN (never built) rebuilds too
        near_at[i, 2] = near_obstacles(rx, ry, obstacles, reach + NEAR_SLACK, near, i * obstacles.shape[0])
        near_at[i, 0], near_at[i, 1] = rx, ry
    return i * obstacles.shape[0] + int(near_at[i, 2])


@njit
def near_reach(wp: np.ndarray) -> float:
    """How far near_obstacles must reach: the mine range and the sonar's echoes."""
    return max(wp[WP_MINE_SENSE], wp[WP_SONAR_RANGE] + wp[WP_ROBOT_RADIUS])


@njit
def _bucket(v: float, per_metre: float) -> int:
    return max(0, min(LOS_BUCKETS - 1, int(math.floor(v * per_metre))))


@njit
def line_of_sight_table(obstacles: np.ndarray, wp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sight, index): the obstacles twice as obstacle_rows, sorted by x (columns 0..n-1)
    and by y (n..2n-1); index[axis, b] is the first column of the arena's slice b of
    LOS_BUCKETS along that axis, index[2, :3] = (buckets per metre in x, in y, pad = the
    largest radius + 1 um). Only an obstacle whose centre lies within a segment's extent
    padded by its radius can cut it, so `far_occluded` tests just that slice of one table."""
    n = obstacles.shape[0]
    index = np.zeros((3, LOS_BUCKETS + 1))
    index[2, 0] = LOS_BUCKETS / max(wp[WP_WIDTH], 1e-9)
    index[2, 1] = LOS_BUCKETS / max(wp[WP_HEIGHT], 1e-9)
    index[2, 2] = (obstacles[:, 2].max() if n > 0 else 0.0) + 1e-6
    sight = np.empty((4, 2 * n))
    for axis in range(2):
        order = np.argsort(obstacles[:, axis], kind="mergesort")
        sight[:, axis * n:(axis + 1) * n] = obstacle_rows(obstacles, order)
        k = 0
        for b in range(LOS_BUCKETS + 1):
            while k < n and _bucket(obstacles[order[k], axis], index[2, axis]) < b:
                k += 1
            index[axis, b] = axis * n + k
    return sight, index


@njit
def occluded(ax: float, ay: float, bx: float, by: float, rows: np.ndarray, start: int, stop: int) -> bool:
    """Does any obstacle cylinder in columns start..stop-1 of `rows` (obstacle_rows) cut the
    segment a-b (the line of sight)? The loop has no early exit so that it vectorises
    (3-4x faster on map 6 than testing one obstacle at a time)."""
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    inv = 0.0 if L2 == 0.0 else 1.0 / L2
    xs, ys, r2 = rows[0], rows[1], rows[2]
    hits = 0
    for o in range(np.uint64(start), np.uint64(stop)):     # unsigned: no negative-index wrap, so it vectorises
        cx, cy = xs[o] - ax, ys[o] - ay
        t = max(0.0, min(1.0, (cx * dx + cy * dy) * inv))
        px, py = t * dx - cx, t * dy - cy
        hits += (px * px + py * py) < r2[o]
    return hits > 0


@njit
def far_occluded(ax: float, ay: float, bx: float, by: float, sight: np.ndarray, index: np.ndarray) -> bool:
    """occluded() against every obstacle of line_of_sight_table, testing only the slice
    along the axis in which the segment a-b is narrower: the others cannot reach it."""
    axis = 0 if abs(bx - ax) <= abs(by - ay) else 1
    lo, hi = (min(ax, bx), max(ax, bx)) if axis == 0 else (min(ay, by), max(ay, by))
    per_metre, pad = index[2, axis], index[2, 2]
    start = int(index[axis, _bucket(lo - pad, per_metre)])
    stop = int(index[axis, _bucket(hi + pad, per_metre) + 1])
    return occluded(ax, ay, bx, by, sight, start, stop)


@njit
def _ray_circle(ox: float, oy: float, ux: float, uy: float, cx: float, cy: float, r: float) -> float:
    """Distance along the unit ray (o, u) to the circle (c, r); inf when it misses."""
    fx, fy = cx - ox, cy - oy
    tp = fx * ux + fy * uy
    f2 = fx * fx + fy * fy
    if f2 <= r * r:
        return 0.0
    if tp <= 0.0:
        return np.inf
    d2 = f2 - tp * tp
    if d2 >= r * r:
        return np.inf
    return tp - math.sqrt(r * r - d2)


@njit
def sonar_ranges(i: int, R: np.ndarray, obstacles: np.ndarray, wp: np.ndarray, out: np.ndarray) -> None:
    """The 16 Pioneer2-DXE sonar ranges of robot i [m from the robot's rim], each a ray
    along its transducer's axis against walls, obstacles and other robots; nothing within
    WP_SONAR_RANGE reads as the maximum range, as a real sonar does."""
    rx, ry, th = R[i, R_X], R[i, R_Y], R[i, R_TH]
    rad, reach = wp[WP_ROBOT_RADIUS], wp[WP_SONAR_RANGE]
    w, h = wp[WP_WIDTH], wp[WP_HEIGHT]
    for s in range(SONAR_ANGLES.shape[0]):
        a = th + SONAR_ANGLES[s]
        ux, uy = math.cos(a), math.sin(a)
        t = np.inf
        if ux > 1e-12:
            t = min(t, (w - rx) / ux)
        elif ux < -1e-12:
            t = min(t, -rx / ux)
        if uy > 1e-12:
            t = min(t, (h - ry) / uy)
        elif uy < -1e-12:
            t = min(t, -ry / uy)
        for o in range(obstacles.shape[0]):
            if abs(obstacles[o, 0] - rx) < reach + rad + obstacles[o, 2] and \
                    abs(obstacles[o, 1] - ry) < reach + rad + obstacles[o, 2]:
                t = min(t, _ray_circle(rx, ry, ux, uy, obstacles[o, 0], obstacles[o, 1], obstacles[o, 2]))
        for j in range(R.shape[0]):
            if j != i:
                t = min(t, _ray_circle(rx, ry, ux, uy, R[j, R_X], R[j, R_Y], rad))
        out[s] = max(0.0, min(reach, t - rad))


@njit
def _emit(kinds, fxs, fys, ranges, ids, n, kind, rx, ry, c, s, ox, oy, oid, max_range, cos_half_fov,
          sight, index, near, n0, n1, reach) -> int:
    """Append the object at (ox, oy) when robot (rx, ry, heading cos c / sin s) sees it:
    within max_range, inside the field of view (cos_half_fov < -1: all round), not hidden."""
    dx, dy = ox - rx, oy - ry
    d = math.sqrt(dx * dx + dy * dy)
    if d > max_range or n >= kinds.shape[0]:
        return n
    fx, fy = dx * c + dy * s, dy * c - dx * s      # in the robot frame: no atan2 needed
    if fx < d * cos_half_fov:
        return n
    if occluded(rx, ry, ox, oy, near, n0, n1) if d <= reach else far_occluded(rx, ry, ox, oy, sight, index):
        return n
    kinds[n] = kind
    fxs[n] = fx
    fys[n] = fy
    ranges[n] = d
    ids[n] = oid
    return n + 1


@njit
def mine_index(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mines sorted by x (order, x): sensing scans only the slice within mine range of a
    robot instead of every mine (map 2 has 146). Ground mines move only when dropped, so
    the index is rebuilt after a drop; picked and delivered ones are skipped by state."""
    order = np.argsort(M[:, M_X], kind="mergesort")
    return order, M[order, M_X].copy()


@njit
def sense_blobs(i, R, M, K, Wb, obstacles, wp, mine_order, mine_xs, kinds, fxs, fys, ranges, ids) -> int:
    """Robot i's geometric blob list (what MissionLab's DETECT_OBJECT gave): every object
    within its sensing range and field of view and not hidden by an obstacle, as kind,
    position in the robot frame (x ahead, y left; bearing = atan2(y, x)), range and id.
    `mine_order, mine_xs` = mine_index(M). Returns the count."""
    reach = near_reach(wp)
    near = np.empty((4, obstacles.shape[0]))
    m_near = near_obstacles(R[i, R_X], R[i, R_Y], obstacles, reach, near, 0)
    sight, index = line_of_sight_table(obstacles, wp)
    return _sense_blobs(i, R, M, K, markers_in_use(K), Wb, sight, index, near, 0, m_near, reach, wp,
                        math.cos(R[i, R_TH]), math.sin(R[i, R_TH]), mine_order, mine_xs, kinds, fxs, fys, ranges, ids)


@njit
def markers_in_use(K: np.ndarray) -> int:
    """1 + the highest active marker slot: sensing scans only those (of MAX_MARKERS)."""
    hi = 0
    for k in range(K.shape[0]):
        if K[k, K_ACTIVE] > 0.0:
            hi = k + 1
    return hi


@njit
def _sense_blobs(i, R, M, K, k_hi, Wb, sight, index, near, n0, n1, reach, wp, c, s, mine_order, mine_xs, kinds, fxs,
                 fys, ranges, ids) -> int:
    rx, ry = R[i, R_X], R[i, R_Y]
    sense, fov = wp[WP_SENSE], wp[WP_FOV]
    cf = math.cos(0.5 * fov) if fov < 2.0 * math.pi else -2.0
    n = 0
    if Wb[W_EN_MODE] != ENEMY_WAIT:
        n = _emit(kinds, fxs, fys, ranges, ids, n, KIND_ENEMY, rx, ry, c, s, Wb[W_EN_X], Wb[W_EN_Y], ID_ENEMY,
                  sense, cf, sight, index, near, n0, n1, reach)
    n = _emit(kinds, fxs, fys, ranges, ids, n, KIND_BASE, rx, ry, c, s, wp[WP_BASE_X], wp[WP_BASE_Y], ID_BASE,
              sense, cf, sight, index, near, n0, n1, reach)
    if Wb[W_DEAD_POLE] > 0.0:
        n = _emit(kinds, fxs, fys, ranges, ids, n, KIND_ROBOT_DEAD, rx, ry, c, s, Wb[W_POLE_X], Wb[W_POLE_Y],
                  ID_DEAD_POLE, sense, cf, sight, index, near, n0, n1, reach)
    for j in range(R.shape[0]):
        if j == i:
            continue
        kind = KIND_ROBOT_ALIVE if R[j, R_STATUS] == ALIVE else KIND_ROBOT_DEAD
        n = _emit(kinds, fxs, fys, ranges, ids, n, kind, rx, ry, c, s, R[j, R_X], R[j, R_Y], j + 1,
                  sense, cf, sight, index, near, n0, n1, reach)
    for k in range(k_hi):
        if K[k, K_ACTIVE] > 0.0:
            n = _emit(kinds, fxs, fys, ranges, ids, n, KIND_MARKER, rx, ry, c, s, K[k, K_X], K[k, K_Y],
                      ID_MARKER0 + k, sense, cf, sight, index, near, n0, n1, reach)
    ms = wp[WP_MINE_SENSE]
    for q in range(np.searchsorted(mine_xs, rx - ms), mine_xs.shape[0]):
        if mine_xs[q] > rx + ms:
            break
        m = mine_order[q]
        if M[m, M_STATE] == MINE_GROUND and abs(M[m, M_Y] - ry) <= ms:
            n = _emit(kinds, fxs, fys, ranges, ids, n, KIND_MINE, rx, ry, c, s, M[m, M_X], M[m, M_Y],
                      ID_MINE0 + m, ms, cf, sight, index, near, n0, n1, reach)
    return n


@njit
def sense_obstacles(i, R, near, n0, n1, wp, c, s, ob_ux, ob_uy, ob_dist) -> int:
    """Obstacle echoes of robot i (heading cos c, sin s): nearest point of each wall,
    obstacle (of a near table, columns n0..n1-1) and other robot within sonar range,
    as the unit vector towards it (robot frame) and the distance from the robot's surface."""
    rx, ry = R[i, R_X], R[i, R_Y]
    rad = wp[WP_ROBOT_RADIUS]
    reach = wp[WP_SONAR_RANGE]
    n = 0
    # walls: (distance to the wall, its outward normal in the world frame)
    for wd, nx, ny in ((rx, -1.0, 0.0), (wp[WP_WIDTH] - rx, 1.0, 0.0), (ry, 0.0, -1.0), (wp[WP_HEIGHT] - ry, 0.0, 1.0)):
        if wd - rad <= reach and n < ob_dist.shape[0]:
            ob_ux[n], ob_uy[n] = nx * c + ny * s, ny * c - nx * s
            ob_dist[n] = wd - rad
            n += 1
    for o in range(np.uint64(n0), np.uint64(n1)):
        dx, dy = near[0, o] - rx, near[1, o] - ry
        dc = math.sqrt(dx * dx + dy * dy)
        d = dc - near[3, o] - rad
        if d <= reach and n < ob_dist.shape[0] and dc > 0.0:
            ob_ux[n], ob_uy[n] = (dx * c + dy * s) / dc, (dy * c - dx * s) / dc
            ob_dist[n] = d
            n += 1
    for j in range(R.shape[0]):
        if j == i:
            continue
        dx, dy = R[j, R_X] - rx, R[j, R_Y] - ry
        dc = math.sqrt(dx * dx + dy * dy)
        d = dc - 2.0 * rad
        if d <= reach and n < ob_dist.shape[0] and dc > 0.0:
            ob_ux[n], ob_uy[n] = (dx * c + dy * s) / dc, (dy * c - dx * s) / dc
            ob_dist[n] = d
            n += 1
    return n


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
def hazard_delay(states: np.ndarray, k: int, wp: np.ndarray) -> float:
    """Iterations until a robot's next terrain hazard: uniform on [1, max_interval]."""
    return 1.0 + float(_rng.randint(states, k, int(wp[WP_HAZARD_MAX])))


@njit
def _drop_mine(i, R, M, wp, Wb, E) -> bool:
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
                E[i, EV_DELIVERED] += 1.0
                return True
            M[m, M_STATE] = MINE_GROUND
            E[i, EV_DROPPED] += 1.0
            return False
    return False


@njit
def _die(i, status, R, M, wp, Wb, E) -> None:
    R[i, R_STATUS] = status
    R[i, R_V] = 0.0
    R[i, R_W] = 0.0
    if R[i, R_HOLDING] > 0.0:
        _drop_mine(i, R, M, wp, Wb, E)   # a dead carrier leaves its mine on the ground
    Wb[W_DEATHS] += 1.0
    E[i, EV_KILLED if status == KILLED else EV_STUCK] += 1.0


@njit
def _move_and_collide(R, wp, obstacles, near, near_at) -> None:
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
def _electromagnets(R, M, wp, Wb, E) -> None:
    grab2 = wp[WP_GRAB] * wp[WP_GRAB]
    for i in range(R.shape[0]):
        if R[i, R_STATUS] != ALIVE:
            continue
        if R[i, R_HOLDING] > 0.0:
            if R[i, R_MAGNET] <= 0.0 and _drop_mine(i, R, M, wp, Wb, E):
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
def _markers(R, K, wp, Wb, E) -> None:
    merge2 = wp[WP_MARKER_MERGE] * wp[WP_MARKER_MERGE]
    reach2 = wp[WP_MARKER_REACH] * wp[WP_MARKER_REACH]
    for i in range(R.shape[0]):
        cmd = R[i, R_MARKER_CMD]
        if R[i, R_STATUS] != ALIVE or cmd == 0.0:
            continue
        if cmd == 1.0:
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
        elif cmd == 2.0:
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
def _relocate_enemy(Wb, wp, states) -> None:
    ex, ey = random_edge_point(states, 0, wp)
    Wb[W_EN_X], Wb[W_EN_Y] = ex, ey
    Wb[W_EN_MODE] = ENEMY_WAIT
    Wb[W_EN_TIMER] = wp[WP_EN_WAIT]
    Wb[W_EN_TARGET] = -1.0


@njit
def _enemy(R, M, wp, Wb, E, states) -> None:
    mode = Wb[W_EN_MODE]
    step = wp[WP_EN_SPEED] * wp[WP_DT]
    if wp[WP_EN_TELEOP] > 0.0:
        _teleop_enemy(R, M, wp, Wb, E, states)
        return
    if mode == ENEMY_WAIT:
        Wb[W_EN_TIMER] -= 1.0
        if Wb[W_EN_TIMER] <= 0.0:
            Wb[W_EN_MODE] = ENEMY_HUNT
        return
    # a soldier close enough intercepts it: the environment removes and relocates it
    ic2 = wp[WP_INTERCEPT] * wp[WP_INTERCEPT]
    for i in range(R.shape[0]):
        if R[i, R_STATUS] == ALIVE and R[i, R_ROLE] == SOLDIER:
            dx, dy = R[i, R_X] - Wb[W_EN_X], R[i, R_Y] - Wb[W_EN_Y]
            if dx * dx + dy * dy <= ic2:
                Wb[W_INTERCEPTS] += 1.0
                E[i, EV_INTERCEPTED] += 1.0
                _relocate_enemy(Wb, wp, states)
                return
    if mode == ENEMY_HUNT:
        best, best_d2 = -1, np.inf
        for i in range(R.shape[0]):
            if R[i, R_STATUS] == ALIVE:
                dx, dy = R[i, R_X] - Wb[W_EN_X], R[i, R_Y] - Wb[W_EN_Y]
                if dx * dx + dy * dy < best_d2:
                    best, best_d2 = i, dx * dx + dy * dy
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
        if d <= wp[WP_KILL]:
            _die(best, KILLED, R, M, wp, Wb, E)
            Wb[W_KILLS] += 1.0
            Wb[W_EN_MODE] = ENEMY_RETREAT
            Wb[W_EN_TX], Wb[W_EN_TY] = random_edge_point(states, 0, wp)
    elif d <= 0.0:
        Wb[W_EN_MODE] = ENEMY_WAIT
        Wb[W_EN_TIMER] = wp[WP_EN_WAIT]


@njit
def _teleop_enemy(R, M, wp, Wb, E, states) -> None:
    """A human drives the enemy (its pose is written from /enemy/cmd_vel): the world only
    removes it on an intercept and applies its kills; after a kill it stays where it is."""
    if Wb[W_EN_MODE] == ENEMY_WAIT:
        Wb[W_EN_TIMER] -= 1.0
        if Wb[W_EN_TIMER] <= 0.0:
            Wb[W_EN_MODE] = ENEMY_HUNT
        return
    ic2 = wp[WP_INTERCEPT] * wp[WP_INTERCEPT]
    k2 = wp[WP_KILL] * wp[WP_KILL]
    for i in range(R.shape[0]):
        if R[i, R_STATUS] != ALIVE:
            continue
        dx, dy = R[i, R_X] - Wb[W_EN_X], R[i, R_Y] - Wb[W_EN_Y]
        d2 = dx * dx + dy * dy
        if R[i, R_ROLE] == SOLDIER and d2 <= ic2:
            Wb[W_INTERCEPTS] += 1.0
            E[i, EV_INTERCEPTED] += 1.0
            _relocate_enemy(Wb, wp, states)
            return
        if d2 <= k2:
            _die(i, KILLED, R, M, wp, Wb, E)
            Wb[W_KILLS] += 1.0


@njit
def _hazards_and_repairs(R, M, H, wp, Wb, E, states) -> None:
    it = Wb[W_ITER]
    n = R.shape[0]
    for i in range(n):
        if R[i, R_STATUS] == ALIVE and it >= H[i]:
            _die(i, STUCK, R, M, wp, Wb, E)
            Wb[W_STUCK] += 1.0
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
                    H[j] = it + hazard_delay(states, 0, wp)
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
def world_iteration(R, P, Q, V, M, K, Wb, H, E, states, obstacles, sight, index, near, near_at, wp, params,
                    mine_order, mine_xs, buf_k, buf_x, buf_y, buf_r, buf_i, ob_x, ob_y, ob_d, sonar) -> None:
    """One iteration of one world (arrays are that world's slices); E gets its events.
    (sight, index) = line_of_sight_table(obstacles, wp), (near, near_at) = new_near_tables,
    kept between iterations. 30 arguments at most: CPython passes more as *args, which
    numba cannot inline."""
    n = R.shape[0]
    it = Wb[W_ITER]
    frozen = wp[WP_FROZEN_COMMANDS] > 0.0
    k_hi = markers_in_use(K)
    reach = near_reach(wp)
    # each robot senses, then decides (consuming last iteration's event flags). Deciding
    # changes no position or status, so robot i+1 senses the same world as robot i. The
    # rows are sliced once per robot: every slice is a reference-count update on the
    # arrays shared by all threads.
    for i in range(n):
        ri, pi, prm = R[i], P[i], params[i]
        ri[R_ITER] = it
        clear_percept(pi)
        if ri[R_STATUS] == ALIVE:
            c, s = cache_heading(ri)        # for both senses and the robot's schemas
            n0 = i * obstacles.shape[0]
            n1 = near_table(i, ri[R_X], ri[R_Y], obstacles, reach, near, near_at)
            nb = _sense_blobs(i, R, M, K, k_hi, Wb, sight, index, near, n0, n1, reach, wp, c, s, mine_order, mine_xs,
                              buf_k, buf_x, buf_y, buf_r, buf_i)
            for j in range(nb):
                fold_blob(pi, buf_k[j], buf_x[j], buf_y[j], buf_r[j], buf_i[j], prm)
            if wp[WP_SONAR_PERCEPT] > 0.0:
                sonar_ranges(i, R, obstacles, wp, sonar)
                for j in range(sonar.shape[0]):
                    if sonar[j] < wp[WP_SONAR_RANGE]:
                        add_obstacle(pi, SONAR_ANGLES[j], sonar[j], prm)
            else:
                no = sense_obstacles(i, R, near, n0, n1, wp, c, s, ob_x, ob_y, ob_d)
                for j in range(no):
                    fold_obstacle(pi, ob_x[j], ob_y[j], ob_d[j], prm)
        if not frozen:
            robot_step(ri, pi, Q[i], V[i], prm, states, 1 + i)
        ri[R_EV_DELIVERED] = 0.0
        ri[R_EV_FIXED] = 0.0
        ri[R_EV_REPAIRED] = 0.0
    _world_rules(R, M, K, Wb, H, states, obstacles, wp, E, near, near_at)


@njit
def world_rules(R, M, K, Wb, H, states, obstacles, wp, E) -> None:
    """The world's half of an iteration, after the robots chose their commands (R_V, R_W,
    R_MAGNET, R_MARKER_*): motion, electromagnets, markers, enemy, hazards, repairs, the
    end of the run. The world_sim node calls it with commands from cmd_vel topics."""
    near, near_at = new_near_tables(R.shape[0], obstacles)
    _world_rules(R, M, K, Wb, H, states, obstacles, wp, E, near, near_at)


@njit
def _world_rules(R, M, K, Wb, H, states, obstacles, wp, E, near, near_at) -> None:
    n = R.shape[0]
    it = Wb[W_ITER]
    E[:] = 0.0
    _move_and_collide(R, wp, obstacles, near, near_at)
    _electromagnets(R, M, wp, Wb, E)
    _markers(R, K, wp, Wb, E)
    _enemy(R, M, wp, Wb, E, states)
    _hazards_and_repairs(R, M, H, wp, Wb, E, states)
    it += 1.0
    Wb[W_ITER] = it
    total = 0
    for m in range(M.shape[0]):
        if M[m, M_STATE] != MINE_DELIVERED:
            total += 1
    alive = 0
    for i in range(n):
        if R[i, R_STATUS] == ALIVE:
            alive += 1
    if total == 0:
        Wb[W_DONE], Wb[W_CLEARED], Wb[W_RESULT] = 1.0, 1.0, it
    elif alive == 0 and Wb[W_DEAD_POLE] == 0.0:
        Wb[W_DONE], Wb[W_RESULT] = 1.0, wp[WP_DEAD_SCORE]
    elif it >= wp[WP_MAX_ITER]:
        Wb[W_DONE], Wb[W_RESULT] = 1.0, wp[WP_MAX_ITER]


@numba.njit(cache=True, nogil=True, parallel=True)
def step_worlds(R, P, Q, V, M, K, W, H, E, S, obstacles, wp, params, n_steps: int) -> None:
    """Advance every unfinished world by up to n_steps iterations (one world per thread).
    E holds the events of each world's last iteration."""
    B = R.shape[0]
    sight, index = line_of_sight_table(obstacles, wp)
    nbuf = R.shape[1] + K.shape[1] + M.shape[1] + 4
    for b in numba.prange(B):
        buf_k = np.empty(nbuf, np.int64)
        buf_x = np.empty(nbuf)
        buf_y = np.empty(nbuf)
        buf_r = np.empty(nbuf)
        buf_i = np.empty(nbuf)
        nob = R.shape[1] + obstacles.shape[0] + 4
        ob_x, ob_y, ob_d = np.empty(nob), np.empty(nob), np.empty(nob)
        sonar = np.empty(SONAR_ANGLES.shape[0])
        near, near_at = new_near_tables(R.shape[1], obstacles)
        # this world's slices, taken once (see world_iteration)
        Rb, Pb, Qb, Vb, Mb, Kb, Wb, Hb, Eb, Sb, pb = R[b], P[b], Q[b], V[b], M[b], K[b], W[b], H[b], E[b], S[b], params[b]
        mine_order, mine_xs = mine_index(Mb)
        for _ in range(n_steps):
            if Wb[W_DONE] > 0.0:
                break
            world_iteration(Rb, Pb, Qb, Vb, Mb, Kb, Wb, Hb, Eb, Sb, obstacles, sight, index, near, near_at, wp, pb,
                            mine_order, mine_xs, buf_k, buf_x, buf_y, buf_r, buf_i, ob_x, ob_y, ob_d, sonar)
            for i in range(Rb.shape[0]):
                if Eb[i, EV_DROPPED] > 0.0:       # a mine lies somewhere new
                    mine_order, mine_xs = mine_index(Mb)
                    break
