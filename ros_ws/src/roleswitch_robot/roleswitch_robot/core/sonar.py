"""The Pioneer's sonar report and the echoes the percept takes from it.

A driver (p2os, RosAria) reports each transducer's reading as a point in the sonar frame,
float32 x, y in a PointCloud2. `sonar_point` makes that point from a range along a
transducer's axis; `echo_of_point` turns a point back into (bearing, distance from the
robot's rim), dropping max-range readings (no echo). The engine's sonar-percept robots
and the behaviour node both go through these two functions, so a simulated robot and a
node reading world_sim's clouds avoid obstacles from the same numbers, bit for bit.
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit

NO_ECHO_SLACK = 1e-3   # [m] a reading within this of the maximum range is "nothing there" (float32 points)


@njit
def sonar_point(angle: float, reading: float, radius: float) -> tuple[float, float]:
    """The point a driver reports for `reading` [m from the rim] along a transducer at
    `angle` [rad, robot frame], rounded to float32 as the cloud carries it."""
    d = reading + radius
    # np.float64 of the float32, not float(): inside numba float() of a float32 stays float32
    return np.float64(np.float32(d * math.cos(angle))), np.float64(np.float32(d * math.sin(angle)))


@njit
def echo_of_point(x: float, y: float, radius: float, max_range: float) -> tuple[bool, float, float]:
    """(is an echo, bearing [rad], distance from the rim [m]) of a reported point; readings
    at the maximum range (within NO_ECHO_SLACK) are no echo."""
    x, y = np.float64(x), np.float64(y)       # whatever the caller's float type: compute in float64
    if not (math.isfinite(x) and math.isfinite(y)):
        return False, 0.0, 0.0
    d = math.sqrt(x * x + y * y) - radius
    if d >= max_range - NO_ECHO_SLACK:
        return False, 0.0, 0.0
    return True, math.atan2(y, x), max(0.0, d)


@njit
def sonar_points(angles: np.ndarray, readings: np.ndarray, radius: float, out: np.ndarray) -> None:
    """sonar_point for every transducer into out (n, 2), float32."""
    for j in range(angles.shape[0]):
        out[j, 0], out[j, 1] = sonar_point(angles[j], readings[j], radius)
