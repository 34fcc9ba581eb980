"""What a robot perceives in one iteration, reduced to one float row (the percept).

The input is a blob list — (kind, bearing [rad, CCW from the heading], range [m], id) for
every object seen — and obstacle echoes (bearing, distance to the robot's surface). In the
fast engine the world computes them geometrically; on a robot they come from the barcode
detector and the sonars. Either way `add_blob` / `add_obstacle` fold them into the same
row, so everything downstream is one code path. The nearest object of a kind is kept as
its position in the robot frame (x ahead, y left), which is what the motor schemas use;
the engine's sensor hands that position over directly (`fold_blob`), with no angle.
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .params import P_AVOID_SAFETY, P_DETECT_RANGE, P_MINE_RANGE, P_SPHERE_OF_INFLUENCE
from .slots import Slots

# Object kinds (same numbers as roleswitch_msgs/Blob KIND_*).
KIND_UNKNOWN = 0
KIND_ENEMY = 1
KIND_BASE = 2
KIND_MINE = 3
KIND_MARKER = 4
KIND_ROBOT_ALIVE = 5
KIND_ROBOT_DEAD = 6
KIND_NAMES = ("UNKNOWN", "ENEMY", "BASE", "MINE", "MARKER", "ROBOT_ALIVE", "ROBOT_DEAD")

# Percept row layout. *_RANGE holds the nearest object's range (inf when none), *_X, *_Y
# its position in the robot frame.
_percept = Slots()
EN_COUNT, EN_RANGE, EN_X, EN_Y, EN_SUM, EN_ID = _percept(6)
DD_COUNT, DD_RANGE, DD_X, DD_Y, DD_SUM, DD_ID = _percept(6)
MI_COUNT, MI_RANGE, MI_X, MI_Y, MI_ID = _percept(5)
MK_COUNT, MK_RANGE, MK_X, MK_Y, MK_ID = _percept(5)
BA_COUNT, BA_RANGE, BA_X, BA_Y = _percept(4)
RB_COUNT, RB_SX, RB_SY = _percept(3)         # live robots seen: count and sum of relative (x, y)
OB_VX, OB_VY, OB_NEAREST = _percept(3)       # AVOID_OBSTACLES vector (robot frame), nearest surface distance
N_PERCEPT = _percept.count

# 10000 / d^2 is what the paper sums; d is clamped so one object at d ~ 0 stays finite.
_MIN_D = 0.01


def new_percept() -> np.ndarray:
    p = np.zeros(N_PERCEPT)
    clear_percept(p)
    return p


@njit
def clear_percept(p: np.ndarray) -> None:
    p[:] = 0.0
    for k in (EN_RANGE, DD_RANGE, MI_RANGE, MK_RANGE, BA_RANGE, OB_NEAREST):
        p[k] = np.inf
    for k in (EN_ID, DD_ID, MI_ID, MK_ID):
        p[k] = -1.0


@njit
def _nearest(p: np.ndarray, count: int, rng_i: int, x_i: int, rng: float, fx: float, fy: float) -> bool:
    p[count] += 1.0
    if rng < p[rng_i]:
        p[rng_i] = rng
        p[x_i] = fx
        p[x_i + 1] = fy
        return True
    return False


@njit
def add_blob(p: np.ndarray, kind: int, bearing: float, rng: float, obj_id: float, params: np.ndarray) -> None:
    """Fold one perceived object into the percept (objects out of their range are ignored)."""
    if not (math.isfinite(bearing) and math.isfinite(rng)) or rng < 0.0:
        return
    fold_blob(p, kind, rng * math.cos(bearing), rng * math.sin(bearing), rng, obj_id, params)


@njit
def fold_blob(p: np.ndarray, kind: int, fx: float, fy: float, rng: float, obj_id: float, params: np.ndarray) -> None:
    """add_blob for an object at (fx, fy) in the robot frame (x ahead, y to the left), `rng`
    away."""
    detect = params[P_DETECT_RANGE]
    if kind == KIND_ENEMY:
        if rng <= detect:
            if _nearest(p, EN_COUNT, EN_RANGE, EN_X, rng, fx, fy):
                p[EN_ID] = obj_id
            d = max(rng, _MIN_D)
            p[EN_SUM] += 10000.0 / (d * d)
    elif kind == KIND_ROBOT_DEAD:
        if rng <= detect:
            if _nearest(p, DD_COUNT, DD_RANGE, DD_X, rng, fx, fy):
                p[DD_ID] = obj_id
            d = max(rng, _MIN_D)
            p[DD_SUM] += 10000.0 / (d * d)
    elif kind == KIND_MINE:
        if rng <= params[P_MINE_RANGE]:
            if _nearest(p, MI_COUNT, MI_RANGE, MI_X, rng, fx, fy):
                p[MI_ID] = obj_id
    elif kind == KIND_MARKER:
        if rng <= detect:
            if _nearest(p, MK_COUNT, MK_RANGE, MK_X, rng, fx, fy):
                p[MK_ID] = obj_id
    elif kind == KIND_BASE:
        if rng <= detect:
            _nearest(p, BA_COUNT, BA_RANGE, BA_X, rng, fx, fy)
    elif kind == KIND_ROBOT_ALIVE:
        if rng <= detect:
            p[RB_COUNT] += 1.0
            p[RB_SX] += fx
            p[RB_SY] += fy


@njit
def add_obstacle(p: np.ndarray, bearing: float, surface_distance: float, params: np.ndarray) -> None:
    """AVOID_OBSTACLES for one echo: repulsion grows linearly from the sphere of influence
    to the safety distance, where it is 1 (then saturates), pointing away from the echo."""
    if not (math.isfinite(bearing) and math.isfinite(surface_distance)):
        return
    fold_obstacle(p, math.cos(bearing), math.sin(bearing), surface_distance, params)


@njit
def fold_obstacle(p: np.ndarray, ux: float, uy: float, surface_distance: float, params: np.ndarray) -> None:
    """add_obstacle for an echo in the direction of the unit vector (ux, uy), robot frame."""
    soi = params[P_SPHERE_OF_INFLUENCE]
    safe = params[P_AVOID_SAFETY]
    if surface_distance < p[OB_NEAREST]:
        p[OB_NEAREST] = surface_distance
    if surface_distance >= soi:
        return
    mag = 1.0 if surface_distance <= safe else (soi - surface_distance) / (soi - safe)
    p[OB_VX] -= mag * ux
    p[OB_VY] -= mag * uy


def fold_blobs(p: np.ndarray, rows, params: np.ndarray) -> None:
    """fold_blob for (kind, forward, left, range, id) rows, in their order (the sums of the
    triggers depend on it)."""
    for kind, fx, fy, rng, obj_id in rows:
        fold_blob(p, int(kind), float(fx), float(fy), float(rng), float(obj_id), params)


def percept_from_blobs(blobs, obstacles, params: np.ndarray) -> np.ndarray:
    """Python entry for nodes/tests: blobs = iterable of (kind, bearing, range, id);
    obstacles = iterable of (bearing, surface_distance)."""
    p = new_percept()
    for kind, bearing, rng, obj_id in blobs:
        add_blob(p, int(kind), float(bearing), float(rng), float(obj_id), params)
    for bearing, dist in obstacles:
        add_obstacle(p, float(bearing), float(dist), params)
    return p
