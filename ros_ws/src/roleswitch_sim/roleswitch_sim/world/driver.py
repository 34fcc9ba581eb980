"""The batched driver: B worlds x N robots stepped together, one world per thread.

Per iteration and world: every robot perceives (sensing.perceive) and decides
(roleswitch_robot.core.robot.robot_step: triggers, role, FSA, motor schemas), then the
world applies its rules (rules.apply_rules). Deciding changes no position or status, so
robot i+1 senses the same world as robot i. Each world touches only its own rows and its
own random streams, so a world's run does not depend on the batch it is stepped in, nor
on thread scheduling. The arrays are those of state.Worlds (its docstring is the glossary).

world_iteration is compiled once (jit.njit_once: no reference counting, so it may not
allocate) and called from the parallel loop, instead of being inlined into it: the
parallel loop's passes over the whole inlined engine were most of its compile time. So
every work array of a world (sensing's scratch, the near tables, the mine index) is a
slice of one allocated before the loop.
"""
from __future__ import annotations

import numba
import numpy as np

from roleswitch_robot.core.layout import R_EV_DELIVERED, R_EV_FIXED, R_EV_REPAIRED, R_ITER
from roleswitch_robot.core.robot import robot_step

from .bundles import Scratch, Tables, WorldRows
from .camera_sensor import OCCLUDER_ROWS, column_capacity, occluder_capacity
from .geometry import line_of_sight_table, near_reach
from .rules import apply_rules
from .sensing import BLOB_ROWS, ECHO_ROWS, SONAR_ANGLES, markers_in_use, mine_index_into, perceive
from .world_jit import njit, njit_once
from .world_layout import EV_DROPPED, W_DONE, W_ITER, WP_FROZEN_COMMANDS


@njit_once
def world_iteration(world: WorldRows, tables: Tables, scratch: Scratch, wp: np.ndarray, params: np.ndarray) -> None:
    """One iteration of one world; world.E gets its events. tables and scratch are kept
    between iterations (their near tables and mine index are the world's)."""
    R, P, Q, V, S, Wb = world.R, world.P, world.Q, world.V, world.S, world.W
    it = Wb[W_ITER]
    frozen = wp[WP_FROZEN_COMMANDS] > 0.0
    k_hi = markers_in_use(world.K)
    reach = near_reach(wp)
    for i in range(R.shape[0]):
        ri, prm = R[i], params[i]
        ri[R_ITER] = it
        perceive(i, world, tables, scratch, wp, prm, k_hi, reach)
        if not frozen:
            robot_step(ri, P[i], Q[i], V[i], prm, S, 1 + i, 1 + 2 * R.shape[0] + i)   # consumes last iteration's events
        ri[R_EV_DELIVERED] = 0.0
        ri[R_EV_FIXED] = 0.0
        ri[R_EV_REPAIRED] = 0.0
    apply_rules(world, tables, wp)


@njit
def reindex_dropped_mines(world: WorldRows, tables: Tables) -> None:
    """After an iteration: the mine index again when a mine lies somewhere new."""
    for i in range(world.E.shape[0]):
        if world.E[i, EV_DROPPED] > 0.0:
            mine_index_into(world.M, tables.mine_order, tables.mine_xs)
            return


@numba.njit(cache=True, nogil=True, parallel=True)
def step_worlds(R, P, Q, V, M, K, W, H, E, S, obstacles, wp, params, n_steps: int) -> None:
    """Advance every unfinished world by up to n_steps iterations (one world per thread).
    E holds the events of each world's last iteration."""
    B, N, n_mines, n_markers, n_obst = R.shape[0], R.shape[1], M.shape[1], K.shape[1], obstacles.shape[0]
    sight, index = line_of_sight_table(obstacles, wp)
    # every world's work arrays, allocated here (see the module doc): sensing's scratch, the
    # robots' near-obstacle tables (geometry.new_near_tables: rebuilt at each call), the mine index
    blobs = np.empty((B, BLOB_ROWS, N + n_markers + n_mines + 4))
    echoes = np.empty((B, ECHO_ROWS, N + n_obst + 4))
    sonar = np.empty((B, SONAR_ANGLES.shape[0]))
    occluders = np.empty((B, OCCLUDER_ROWS, occluder_capacity(N, n_markers, n_mines, n_obst, wp)))
    columns = np.empty((B, column_capacity(wp)), np.uint8)
    near = np.empty((B, 4, N * n_obst))
    near_at = np.full((B, N, 3), np.nan)
    mine_order = np.empty((B, n_mines), np.int64)
    mine_xs = np.empty((B, n_mines))
    for b in numba.prange(B):
        world = WorldRows(R[b], P[b], Q[b], V[b], M[b], K[b], W[b], H[b], E[b], S[b])
        tables = Tables(obstacles, sight, index, near[b], near_at[b], mine_order[b], mine_xs[b])
        scratch = Scratch(blobs[b], echoes[b], sonar[b], occluders[b], columns[b])
        mine_index_into(world.M, tables.mine_order, tables.mine_xs)
        for _ in range(n_steps):
            if world.W[W_DONE] > 0.0:
                break
            world_iteration(world, tables, scratch, wp, params[b])
            reindex_dropped_mines(world, tables)
