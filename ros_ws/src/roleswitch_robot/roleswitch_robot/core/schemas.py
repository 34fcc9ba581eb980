"""Motor schemas (PAPER §5): each returns a vector in the robot frame (x ahead, y left);
a behaviour is a weighted sum of them, turned into (v, w) by `to_command`.
"""
from __future__ import annotations

import math

import numpy as np

from . import rng as _rng
from .jit import njit
from .layout import R_COS_TH, R_SIN_TH, R_WANDER_COS, R_WANDER_DIR, R_WANDER_SIN, R_WANDER_T, R_X, R_Y
from .params import (
    P_ARENA_HEIGHT,
    P_ARENA_WIDTH,
    P_DT,
    P_MAX_SPEED,
    P_MAX_TURN,
    P_PAST_CELL,
    P_TURN_GAIN,
    P_WANDER_PERSISTENCE,
)
from .percept import OB_VX, OB_VY

_SLOW_RADIUS = 0.5  # [m] MOVE_TO's pull fades linearly inside this distance (stops overshoot)
_H = 1.0 / math.sqrt(2.0)
# the 8 neighbour cells: (di, dj) and the unit vector towards each
_NEIGHBOURS = ((1, 0, 1.0, 0.0), (1, 1, _H, _H), (0, 1, 0.0, 1.0), (-1, 1, -_H, _H), (-1, 0, -1.0, 0.0),
               (-1, -1, -_H, -_H), (0, -1, 0.0, -1.0), (1, -1, _H, -_H))


@njit
def norm(x: float, y: float) -> float:
    """Length of (x, y): sqrt, not math.hypot, which guards against overflows that cannot
    happen at arena scale and was the fast engine's most expensive call after sin/cos."""
    return math.sqrt(x * x + y * y)


@njit
def to_robot_frame(r: np.ndarray, wx: float, wy: float) -> tuple[float, float]:
    """A vector in the odom frame, rotated into the robot frame."""
    c, s = r[R_COS_TH], r[R_SIN_TH]
    return c * wx + s * wy, -s * wx + c * wy


@njit
def to_odom_point(r: np.ndarray, x: float, y: float) -> tuple[float, float]:
    """A point in the robot frame, in the odom frame."""
    c, s = r[R_COS_TH], r[R_SIN_TH]
    return r[R_X] + c * x - s * y, r[R_Y] + s * x + c * y


@njit
def point_in_robot_frame(r: np.ndarray, gx: float, gy: float) -> tuple[float, float]:
    return to_robot_frame(r, gx - r[R_X], gy - r[R_Y])


@njit
def avoid_obstacles(p: np.ndarray) -> tuple[float, float]:
    """The repulsion folded into the percept by percept.add_obstacle."""
    return p[OB_VX], p[OB_VY]


@njit
def move_to(dx: float, dy: float) -> tuple[float, float]:
    """Unit pull towards a point (dx, dy) in the robot frame, fading inside _SLOW_RADIUS."""
    d = norm(dx, dy)
    if d < 1e-9:
        return 0.0, 0.0
    mag = min(1.0, d / _SLOW_RADIUS)
    return mag * dx / d, mag * dy / d


@njit
def wander(r: np.ndarray, params: np.ndarray, states: np.ndarray, k: int) -> tuple[float, float]:
    """A random heading (odom frame) kept for wander_persistence iterations."""
    if r[R_WANDER_T] <= 0.0:
        r[R_WANDER_DIR] = 2.0 * math.pi * _rng.uniform(states, k) - math.pi
        r[R_WANDER_COS], r[R_WANDER_SIN] = math.cos(r[R_WANDER_DIR]), math.sin(r[R_WANDER_DIR])
        r[R_WANDER_T] = params[P_WANDER_PERSISTENCE]
    r[R_WANDER_T] -= 1.0
    return to_robot_frame(r, r[R_WANDER_COS], r[R_WANDER_SIN])


@njit
def wrap_cell(i: int, size: int) -> int:
    """i % size for i in [-size, 2 size): a compare instead of an integer division (which
    cost more than the rest of avoid_past together)."""
    if i < 0:
        return i + size
    if i >= size:
        return i - size
    return i


@njit
def past_cell(x: float, y: float, params: np.ndarray, size: int) -> tuple[int, int]:
    """Cell of the visited map; the map wraps (a torus), so no origin is needed."""
    cell = params[P_PAST_CELL]
    i, j = int(math.floor(x / cell)), int(math.floor(y / cell))
    if not (0 <= i < size and 0 <= j < size):
        i, j = i % size, j % size
    return i, j


@njit
def mark_visited(r: np.ndarray, visited: np.ndarray, params: np.ndarray) -> None:
    i, j = past_cell(r[R_X], r[R_Y], params, visited.shape[0])
    if visited[i, j] < 60000:
        visited[i, j] += 1


@njit
def avoid_past(r: np.ndarray, visited: np.ndarray, params: np.ndarray) -> tuple[float, float]:
    """Away from the visited neighbour cells, weighted by how often each was visited.

    A neighbour cell wholly outside the arena (when the arena is known) counts as visited
    as often as the robot's own cell: it is no place to go, so it neither pulls (never
    visited) nor pushes. Counted as 0, it pulled a robot near a wall into the wall, for
    ever in a corner (docs/MODEL.md "the searching stall")."""
    n = visited.shape[0]
    i, j = past_cell(r[R_X], r[R_Y], params, n)
    width, height, cell = params[P_ARENA_WIDTH], params[P_ARENA_HEIGHT], params[P_PAST_CELL]
    bounded = width > 0.0 and height > 0.0
    fi, fj = int(math.floor(r[R_X] / cell)), int(math.floor(r[R_Y] / cell))
    own = float(visited[i, j])
    vx = vy = 0.0
    total = 1.0
    for di, dj, ux, uy in _NEIGHBOURS:
        if bounded and ((fi + di + 1) * cell <= 0.0 or (fi + di) * cell >= width
                        or (fj + dj + 1) * cell <= 0.0 or (fj + dj) * cell >= height):
            c = own
        else:
            c = float(visited[wrap_cell(i + di, n), wrap_cell(j + dj, n)])
        vx -= c * ux
        vy -= c * uy
        total += c
    return to_robot_frame(r, vx / total, vy / total)


@njit
def intercept_point(ex: float, ey: float, evx: float, evy: float, rx: float, ry: float,
                    speed: float) -> tuple[float, float]:
    """Nearest-distance intercept point: where a robot at (rx, ry) moving at `speed`
    [m/iteration] meets an enemy at (ex, ey) moving at (evx, evy) [m/iteration] soonest.
    Falls back to the enemy's position when it cannot be caught."""
    dx, dy = ex - rx, ey - ry
    a = evx * evx + evy * evy - speed * speed
    b = 2.0 * (dx * evx + dy * evy)
    c = dx * dx + dy * dy
    t = -1.0
    if abs(a) < 1e-12:
        if b < 0.0:
            t = -c / b
    else:
        disc = b * b - 4.0 * a * c
        if disc >= 0.0:
            sq = math.sqrt(disc)
            t1, t2 = (-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)
            lo, hi = min(t1, t2), max(t1, t2)
            t = lo if lo > 0.0 else hi
    if t <= 0.0:
        return ex, ey
    return ex + evx * t, ey + evy * t


@njit
def to_command(vx: float, vy: float, goal_distance: float, params: np.ndarray) -> tuple[float, float]:
    """Differential-drive command from a robot-frame vector: turn towards it, drive in
    proportion to its length and to how well we face it, never past the goal in one step."""
    mag = norm(vx, vy)
    if mag < 1e-9:
        return 0.0, 0.0
    err = math.atan2(vy, vx)
    w = max(-params[P_MAX_TURN], min(params[P_MAX_TURN], params[P_TURN_GAIN] * err))
    v = params[P_MAX_SPEED] * min(1.0, mag) * max(0.0, math.cos(err))
    v = min(v, goal_distance / params[P_DT])
    return v, w
