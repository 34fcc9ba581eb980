"""The bundles the engine's kernels pass one world in: its state rows (WorldRows), the
tables it looks objects up in (Tables) and sensing's work buffers (Scratch). The driver
builds them once per world and call (driver.step_worlds); sensing and the rules take
them whole, so a kernel's signature names what it works on, not a dozen arrays.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .world_jit import njit


class WorldRows(NamedTuple):
    """One world's state: the slices b of state.Worlds' arrays (its glossary)."""
    R: np.ndarray
    P: np.ndarray
    Q: np.ndarray
    V: np.ndarray
    M: np.ndarray
    K: np.ndarray
    W: np.ndarray
    H: np.ndarray
    E: np.ndarray
    S: np.ndarray


class Tables(NamedTuple):
    """What sensing looks objects up in: the obstacles (n, 3), the line-of-sight table and
    its index (geometry.line_of_sight_table), the robots' near tables (near, near_at:
    geometry.new_near_tables) and the x-sorted mine index (mine_order, mine_xs)."""
    obstacles: np.ndarray
    sight: np.ndarray
    index: np.ndarray
    near: np.ndarray
    near_at: np.ndarray
    mine_order: np.ndarray
    mine_xs: np.ndarray


class Scratch(NamedTuple):
    """Sensing's work buffers for one robot at a time (new_scratch)."""
    blobs: np.ndarray
    echoes: np.ndarray
    sonar: np.ndarray
    occluders: np.ndarray       # the camera sensor's (empty when it is off)
    columns: np.ndarray


@njit
def rule_tables(obstacles: np.ndarray, near: np.ndarray, near_at: np.ndarray) -> Tables:
    """Tables for the rules alone (world_rules): the obstacles and near tables they read;
    the line-of-sight table and mine index, which only sensing reads, left empty."""
    return Tables(obstacles, np.empty((0, obstacles.shape[1])), np.empty((3, 0)), near, near_at,
                  np.empty(0, np.int64), np.empty(0))
