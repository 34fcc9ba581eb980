"""Geometry of the arena: obstacle tables, lines of sight and ray casts.

Owns nothing of the paper's rules: only "what is where" questions that sensing and the
rules ask — which obstacles are near a point (a robot's near table, kept between
iterations), whether an obstacle cuts a line of sight (near table for short lines, an
axis-sorted table with a bucket index for long ones), where a ray meets a circle. Every
table here is a plain float array (rows x, y, radius^2, radius), so numba passes it
without reference counting.
"""
from __future__ import annotations

import math

import numpy as np

from .world_jit import njit
from .world_layout import WP_HEIGHT, WP_MINE_SENSE, WP_ROBOT_RADIUS, WP_SONAR_RANGE, WP_WIDTH

NEAR_SLACK = 0.5   # [m] a robot's near-obstacle table reaches this much further than it must, so it
                   # is rebuilt only after the robot moved that far (10 iterations at cruise speed)
LOS_BUCKETS = 64   # per axis, to find the slice of an axis-sorted obstacle table a line of sight spans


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
def bucket(v: float, per_metre: float) -> int:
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
            while k < n and bucket(obstacles[order[k], axis], index[2, axis]) < b:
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
    start = int(index[axis, bucket(lo - pad, per_metre)])
    stop = int(index[axis, bucket(hi + pad, per_metre) + 1])
    return occluded(ax, ay, bx, by, sight, start, stop)


@njit
def ray_circle(ox: float, oy: float, ux: float, uy: float, cx: float, cy: float, r: float) -> float:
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


