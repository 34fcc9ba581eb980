"""Sensing: what each robot perceives of the world in one iteration.

Owns the robots' sensors, computed geometrically as MissionLab's DETECT_OBJECT did: the
blob list (every pole within sensing range and field of view and not hidden by an
obstacle: enemy, base, dead-robot pole, robots, markers, mines), obstacle echoes (the
nearest point of walls, obstacles and robots within sonar range) or the 16 Pioneer sonar
ranges, and `perceive`, which folds them into a robot's percept row (the same row the
ROS nodes build from images and sonar clouds). Reads the world, never changes it.

Scratch buffers, one per world: `blobs` (BLOB_ROWS x n: kind, x, y in the robot frame,
range, id) and `echoes` (ECHO_ROWS x n: unit vector x, y in the robot frame, distance
from the robot's rim); `new_scratch` makes them.
"""
from __future__ import annotations

import math

import numpy as np

from roleswitch_robot.core.layout import R_STATUS, R_TH, R_X, R_Y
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
from roleswitch_robot.core.robot import cache_heading
from roleswitch_robot.core.sonar import echo_of_point, sonar_point
from roleswitch_robot.core.status import ALIVE

from .bundles import Scratch, Tables, WorldRows
from .camera_sensor import OCCLUDER_ROWS, camera_reads, column_capacity, occluder_capacity
from .geometry import far_occluded, line_of_sight_table, near_obstacles, near_reach, near_table, occluded, ray_circle
from .world_jit import njit
from .world_layout import (
    B_ID,
    B_KIND,
    B_RANGE,
    B_X,
    B_Y,
    BLOB_ROWS,
    ENEMY_WAIT,
    ID_BASE,
    ID_DEAD_POLE,
    ID_ENEMY,
    ID_MARKER0,
    ID_MINE0,
    K_ACTIVE,
    K_X,
    K_Y,
    M_STATE,
    M_X,
    M_Y,
    MINE_GROUND,
    SONAR_ANGLES_DEG,
    W_DEAD_POLE,
    W_EN_MODE,
    W_EN_X,
    W_EN_Y,
    W_POLE_X,
    W_POLE_Y,
    WP_BASE_X,
    WP_BASE_Y,
    WP_CAMERA,
    WP_ENEMY_SEEN_RANGE,
    WP_FOV,
    WP_HEIGHT,
    WP_MINE_SENSE,
    WP_ROBOT_RADIUS,
    WP_SENSE,
    WP_SONAR_PERCEPT,
    WP_SONAR_RANGE,
    WP_WIDTH,
)

SONAR_ANGLES = np.radians(np.array(SONAR_ANGLES_DEG))
E_UX, E_UY, E_DIST = 0, 1, 2                         # rows of the echo buffer
ECHO_ROWS = 3


@njit
def new_scratch(n_robots: int, n_markers: int, n_mines: int, n_obstacles: int,
                wp: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(blobs, echoes, sonar, occluders, columns) buffers big enough for one robot of such
    a world (the last two are the camera sensor's, empty when it is off)."""
    return (np.empty((BLOB_ROWS, n_robots + n_markers + n_mines + 4)),
            np.empty((ECHO_ROWS, n_robots + n_obstacles + 4)), np.empty(SONAR_ANGLES.shape[0]),
            np.empty((OCCLUDER_ROWS, occluder_capacity(n_robots, n_markers, n_mines, n_obstacles, wp))),
            np.empty(column_capacity(wp), np.uint8))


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
                t = min(t, ray_circle(rx, ry, ux, uy, obstacles[o, 0], obstacles[o, 1], obstacles[o, 2]))
        for j in range(R.shape[0]):
            if j != i:
                t = min(t, ray_circle(rx, ry, ux, uy, R[j, R_X], R[j, R_Y], rad))
        out[s] = max(0.0, min(reach, t - rad))


@njit
def _emit(blobs, n, kind, rx, ry, c, s, ox, oy, oid, max_range, cos_half_fov, sight, index, near, n0, n1,
          reach) -> int:
    """Append the object at (ox, oy) when robot (rx, ry, heading cos c / sin s) sees it:
    within max_range, inside the field of view (cos_half_fov < -1: all round), not hidden."""
    dx, dy = ox - rx, oy - ry
    d = math.sqrt(dx * dx + dy * dy)
    if d > max_range or n >= blobs.shape[1]:
        return n
    fx, fy = dx * c + dy * s, dy * c - dx * s      # in the robot frame: no atan2 needed
    if fx < d * cos_half_fov:
        return n
    if occluded(rx, ry, ox, oy, near, n0, n1) if d <= reach else far_occluded(rx, ry, ox, oy, sight, index):
        return n
    blobs[B_KIND, n] = kind
    blobs[B_X, n] = fx
    blobs[B_Y, n] = fy
    blobs[B_RANGE, n] = d
    blobs[B_ID, n] = oid
    return n + 1


@njit
def mine_index(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mines sorted by x (order, x): sensing scans only the slice within mine range of a
    robot instead of every mine (map 2 has 146). Ground mines move only when dropped, so
    the index is rebuilt after a drop; picked and delivered ones are skipped by state."""
    order, xs = np.empty(M.shape[0], np.int64), np.empty(M.shape[0])
    mine_index_into(M, order, xs)
    return order, xs


@njit
def mine_index_into(M: np.ndarray, order: np.ndarray, xs: np.ndarray) -> None:
    """The mine index (see mine_index) written into the engine's own arrays."""
    order[:] = np.argsort(M[:, M_X], kind="mergesort")
    for q in range(order.shape[0]):
        xs[q] = M[order[q], M_X]


@njit
def markers_in_use(K: np.ndarray) -> int:
    """1 + the highest active marker slot: sensing scans only those (of MAX_MARKERS)."""
    hi = 0
    for k in range(K.shape[0]):
        if K[k, K_ACTIVE] > 0.0:
            hi = k + 1
    return hi


@njit
def sense_blobs(i, R, M, K, Wb, obstacles, wp, blobs) -> int:
    """Robot i's geometric blob list into `blobs` (what MissionLab's DETECT_OBJECT gave):
    every object within its sensing range and field of view and not hidden by an obstacle,
    as kind, position in the robot frame (x ahead, y left; bearing = atan2(y, x)), range
    and id. Builds every table it needs (slow; the engine keeps them: see blobs_seen).
    Returns the count."""
    reach = near_reach(wp)
    near = np.empty((4, obstacles.shape[0]))
    m_near = near_obstacles(R[i, R_X], R[i, R_Y], obstacles, reach, near, 0)
    sight, index = line_of_sight_table(obstacles, wp)
    mine_order, mine_xs = mine_index(M)
    _, _, _, occ, cols = new_scratch(R.shape[0], K.shape[0], M.shape[0], obstacles.shape[0], wp)
    return blobs_seen(i, R, M, K, markers_in_use(K), Wb, obstacles, sight, index, near, 0, m_near, reach, wp,
                      math.cos(R[i, R_TH]), math.sin(R[i, R_TH]), mine_order, mine_xs, blobs, occ, cols)


@njit
def blobs_seen(i, R, M, K, k_hi, Wb, obstacles, sight, index, near, n0, n1, reach, wp, c, s, mine_order, mine_xs,
               blobs, occ, cols) -> int:
    """sense_blobs with the tables kept by the engine: (sight, index) of
    line_of_sight_table, robot i's near table in columns n0..n1-1 of `near` (reaching
    `reach`), k_hi = markers_in_use(K), heading cos c / sin s, (mine_order, mine_xs) =
    mine_index(M); with the camera sensor on (WP_CAMERA), only what the camera path reads
    (camera_sensor.camera_reads, with its buffers occ and cols)."""
    rx, ry = R[i, R_X], R[i, R_Y]
    sense, fov, ms = wp[WP_SENSE], wp[WP_FOV], wp[WP_MINE_SENSE]
    cf = math.cos(0.5 * fov) if fov < 2.0 * math.pi else -2.0
    # Every object that may be seen, in one loop with one _emit (each call site of _emit is
    # a copy of the line-of-sight tests in the compiled engine), in this order: enemy, base,
    # dead-robot pole, the other robots, markers, then the ground mines whose x is within
    # mine range (the slice q0..q1 of the x-sorted mine index).
    n_robots = R.shape[0]
    first_marker = 3 + n_robots
    first_mine = first_marker + k_hi
    q0 = np.searchsorted(mine_xs, rx - ms)
    q1 = np.searchsorted(mine_xs, rx + ms, side="right")
    n = 0
    for t in range(first_mine + max(0, q1 - q0)):
        max_range = sense
        if t == 0:
            if Wb[W_EN_MODE] == ENEMY_WAIT:
                continue
            kind, ox, oy, oid, max_range = KIND_ENEMY, Wb[W_EN_X], Wb[W_EN_Y], ID_ENEMY, wp[WP_ENEMY_SEEN_RANGE]
        elif t == 1:
            kind, ox, oy, oid = KIND_BASE, wp[WP_BASE_X], wp[WP_BASE_Y], ID_BASE
        elif t == 2:
            if Wb[W_DEAD_POLE] <= 0.0:
                continue
            kind, ox, oy, oid = KIND_ROBOT_DEAD, Wb[W_POLE_X], Wb[W_POLE_Y], ID_DEAD_POLE
        elif t < first_marker:
            j = t - 3
            if j == i:
                continue
            kind = KIND_ROBOT_ALIVE if R[j, R_STATUS] == ALIVE else KIND_ROBOT_DEAD
            ox, oy, oid = R[j, R_X], R[j, R_Y], j + 1
        elif t < first_mine:
            k = t - first_marker
            if K[k, K_ACTIVE] <= 0.0:
                continue
            kind, ox, oy, oid = KIND_MARKER, K[k, K_X], K[k, K_Y], ID_MARKER0 + k
        else:
            m = mine_order[q0 + t - first_mine]
            if M[m, M_STATE] != MINE_GROUND or abs(M[m, M_Y] - ry) > ms:
                continue
            kind, ox, oy, oid, max_range = KIND_MINE, M[m, M_X], M[m, M_Y], ID_MINE0 + m, ms
        n = _emit(blobs, n, kind, rx, ry, c, s, ox, oy, oid, max_range, cf, sight, index, near, n0, n1, reach)
    if wp[WP_CAMERA] > 0.0:
        n = camera_reads(i, R, M, K, k_hi, Wb, obstacles, wp, c, s, blobs, n, occ, cols)
    return n


@njit
def sense_obstacles(i, R, near, n0, n1, wp, c, s, echoes) -> int:
    """Obstacle echoes of robot i (heading cos c, sin s) into `echoes`: nearest point of
    each wall, obstacle (of a near table, columns n0..n1-1) and other robot within sonar
    range, as the unit vector towards it (robot frame) and the distance from the robot's
    surface. Returns the count."""
    rx, ry = R[i, R_X], R[i, R_Y]
    rad = wp[WP_ROBOT_RADIUS]
    reach = wp[WP_SONAR_RANGE]
    cap = echoes.shape[1]
    n = 0
    # walls: (distance to the wall, its outward normal in the world frame)
    for wd, nx, ny in ((rx, -1.0, 0.0), (wp[WP_WIDTH] - rx, 1.0, 0.0), (ry, 0.0, -1.0), (wp[WP_HEIGHT] - ry, 0.0, 1.0)):
        if wd - rad <= reach and n < cap:
            echoes[E_UX, n], echoes[E_UY, n] = nx * c + ny * s, ny * c - nx * s
            echoes[E_DIST, n] = wd - rad
            n += 1
    for o in range(np.uint64(n0), np.uint64(n1)):
        dx, dy = near[0, o] - rx, near[1, o] - ry
        dc = math.sqrt(dx * dx + dy * dy)
        d = dc - near[3, o] - rad
        if d <= reach and n < cap and dc > 0.0:
            echoes[E_UX, n], echoes[E_UY, n] = (dx * c + dy * s) / dc, (dy * c - dx * s) / dc
            echoes[E_DIST, n] = d
            n += 1
    for j in range(R.shape[0]):
        if j == i:
            continue
        dx, dy = R[j, R_X] - rx, R[j, R_Y] - ry
        dc = math.sqrt(dx * dx + dy * dy)
        d = dc - 2.0 * rad
        if d <= reach and n < cap and dc > 0.0:
            echoes[E_UX, n], echoes[E_UY, n] = (dx * c + dy * s) / dc, (dy * c - dx * s) / dc
            echoes[E_DIST, n] = d
            n += 1
    return n


@njit
def perceive(i: int, world: WorldRows, tables: Tables, scratch: Scratch, wp: np.ndarray, prm: np.ndarray,
             k_hi: int, reach: float) -> int:
    """Robot i's percept row world.P[i] for this iteration (its parameters prm): cleared,
    then, when it is alive, its blob list and its echoes (or sonar ranges) folded in. Also
    caches its heading's cos / sin for the schemas. k_hi = markers_in_use(K), reach =
    geometry.near_reach(wp). Returns the blob count."""
    R, pi, obstacles = world.R, world.P[i], tables.obstacles
    near, blobs, echoes, sonar = tables.near, scratch.blobs, scratch.echoes, scratch.sonar
    ri = R[i]
    clear_percept(pi)
    if ri[R_STATUS] != ALIVE:
        return 0
    c, s = cache_heading(ri)        # for both senses and the robot's schemas
    n0 = i * obstacles.shape[0]
    n1 = near_table(i, ri[R_X], ri[R_Y], obstacles, reach, near, tables.near_at)
    nb = blobs_seen(i, R, world.M, world.K, k_hi, world.W, obstacles, tables.sight, tables.index, near, n0, n1, reach,
                    wp, c, s, tables.mine_order, tables.mine_xs, blobs, scratch.occluders, scratch.columns)
    for j in range(nb):
        fold_blob(pi, int(blobs[B_KIND, j]), blobs[B_X, j], blobs[B_Y, j], blobs[B_RANGE, j], blobs[B_ID, j], prm)
    if wp[WP_SONAR_PERCEPT] > 0.0:
        # as the behaviour node reads a driver's cloud: float32 points, back to echoes
        sonar_ranges(i, R, obstacles, wp, sonar)
        rad, sonar_reach = wp[WP_ROBOT_RADIUS], wp[WP_SONAR_RANGE]
        for j in range(sonar.shape[0]):
            x, y = sonar_point(SONAR_ANGLES[j], sonar[j], rad)
            echo, bearing, dist = echo_of_point(x, y, rad, sonar_reach)
            if echo:
                add_obstacle(pi, bearing, dist, prm)
    else:
        no = sense_obstacles(i, R, near, n0, n1, wp, c, s, echoes)
        for j in range(no):
            fold_obstacle(pi, echoes[E_UX, j], echoes[E_UY, j], echoes[E_DIST, j], prm)
    return nb
