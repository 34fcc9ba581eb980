"""The engine with its learners' decisions taken from outside (envs/: PettingZoo, batched).

The same iteration as driver.world_iteration, in two halves, so that a world can stop
between them while a decision is asked for:
- `sense_and_consult`: every robot perceives and begins its step (memories, the rewards of
  last iteration's events); a robot the outside decides for is *due* when QLEARN would be
  consulted (qlearner.consult_reason: start, an event, a trigger change, the timeout);
  every other robot picks its role as in the engine (select_role_bits).
- `act_and_apply`: the due robots take the roles given (qlearner.record_decision: the
  learner's bookkeeping, without decide's update or draw: those are the outside's),
  then every robot runs its FSA and the world applies its rules.
Deciding moves no robot, so robot j perceives the same world whether robot i < j has run
its FSA yet or not: the halves give the engine's iteration (tests/test_envs.py holds an
outside tabular QLEARN to the engine's tables, bit for bit). A world's work tables are
kept between calls (Buffers), so a call per decision costs no rebuilding.
"""
from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from roleswitch_robot.core import qlearner as ql
from roleswitch_robot.core.layout import (
    R_EV_DELIVERED,
    R_EV_FIXED,
    R_EV_REPAIRED,
    R_ITER,
    R_QL_EXPLORATION_RATE,
    R_QL_LEARNING_RATE,
    R_QL_REWARD,
    R_QL_TIMER,
    R_ROLE,
    R_STATUS,
)
from roleswitch_robot.core.params import P_REWARD_FIX, P_REWARD_MINE
from roleswitch_robot.core.robot import accumulate_reward, begin_step, behave, select_role_bits, update_memory
from roleswitch_robot.core.roles import MECHANIC
from roleswitch_robot.core.states import state_index
from roleswitch_robot.core.status import ALIVE
from roleswitch_robot.core.triggers import trigger_bits_of

from .bundles import Scratch, Tables, WorldRows
from .camera_sensor import OCCLUDER_ROWS, column_capacity, occluder_capacity
from .driver import reindex_dropped_mines
from .geometry import line_of_sight_table, near_reach
from .rules import apply_rules
from .sensing import BLOB_ROWS, ECHO_ROWS, SONAR_ANGLES, markers_in_use, mine_index_into, perceive
from .world_jit import njit, njit_once
from .world_layout import W_DONE, W_END, W_ITER

NOT_DUE = -1      # due[b, i] when robot i of world b has no decision pending
DEAD = -2         # role_now[b, i] of a robot that is not alive this iteration


class LearnerView(NamedTuple):
    """What an outside learner reads of B worlds' robots, (B, N) arrays unless said."""
    reward: np.ndarray       # the reward accumulated since each robot's last decision
    duration: np.ndarray     # iterations since its last decision
    alive: np.ndarray        # bool
    end: np.ndarray          # (B,) why each world ended (layout.END_*; 0 running)


def learner_view(R: np.ndarray, W: np.ndarray) -> LearnerView:
    return LearnerView(R[:, :, R_QL_REWARD].copy(), R[:, :, R_QL_TIMER].astype(np.int64), R[:, :, R_STATUS] == ALIVE,
                       W[:, W_END].astype(np.int64))


def reward_at_end(R: np.ndarray, params: np.ndarray) -> np.ndarray:
    """(k, N): each robot's pending reward with its world's last iteration's events (the
    ones the engine's learner never sees: its run is over), for the k worlds given."""
    mechanic = R[:, :, R_ROLE] == MECHANIC
    return R[:, :, R_QL_REWARD] + params[:, :, P_REWARD_MINE] * R[:, :, R_EV_DELIVERED] \
        + np.where(mechanic, params[:, :, P_REWARD_FIX] * R[:, :, R_EV_FIXED], 0.0)


def learner_rates(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, epsilon), each (B, N): the rates of each robot's current trial."""
    return R[:, :, R_QL_LEARNING_RATE].copy(), R[:, :, R_QL_EXPLORATION_RATE].copy()


def learner_stream_state(S: np.ndarray, N: int, b: int, i: int) -> int:
    """The state of robot i's learner stream in world b (state.Worlds: stream 1 + 2N + i)."""
    return int(S[b, 1 + 2 * N + i])


class Buffers(NamedTuple):
    """Every world's work arrays, kept between calls (driver.step_worlds allocates the same
    per call): sensing's scratch, the near tables, the mine index, the line-of-sight table."""
    sight: np.ndarray
    index: np.ndarray
    blobs: np.ndarray
    echoes: np.ndarray
    sonar: np.ndarray
    occluders: np.ndarray
    columns: np.ndarray
    near: np.ndarray
    near_at: np.ndarray
    mine_order: np.ndarray
    mine_xs: np.ndarray


def new_buffers(B: int, N: int, n_mines: int, n_markers: int, obstacles: np.ndarray, wp: np.ndarray) -> Buffers:
    n_obst = obstacles.shape[0]
    sight, index = line_of_sight_table(obstacles, wp)
    return Buffers(sight, index, np.empty((B, BLOB_ROWS, N + n_markers + n_mines + 4)),
                   np.empty((B, ECHO_ROWS, N + n_obst + 4)), np.empty((B, SONAR_ANGLES.shape[0])),
                   np.empty((B, OCCLUDER_ROWS, occluder_capacity(N, n_markers, n_mines, n_obst, wp))),
                   np.empty((B, column_capacity(wp)), np.uint8), np.empty((B, 4, N * n_obst)),
                   np.full((B, N, 3), np.nan), np.empty((B, n_mines), np.int64), np.empty((B, n_mines)))


@njit_once
def sense_and_consult(world: WorldRows, tables: Tables, scratch: Scratch, wp: np.ndarray, params: np.ndarray,
                      outside: np.ndarray, due: np.ndarray, state: np.ndarray, role_now: np.ndarray) -> int:
    """The first half of an iteration (module doc); returns how many decisions are due."""
    R, P, Q, S = world.R, world.P, world.Q, world.S
    N = R.shape[0]
    it = world.W[W_ITER]
    k_hi = markers_in_use(world.K)
    reach = near_reach(wp)
    n_due = 0
    for i in range(N):
        ri, prm = R[i], params[i]
        ri[R_ITER] = it
        perceive(i, world, tables, scratch, wp, prm, k_hi, reach)
        due[i] = NOT_DUE
        if not begin_step(ri):
            role_now[i] = DEAD
            continue
        update_memory(ri, P[i])
        bits = trigger_bits_of(P[i], prm)
        state[i] = state_index(bits, int(ri[R_ROLE]))
        if outside[i]:
            reason = ql.consult_reason(ri, bits, accumulate_reward(ri, prm), prm)
            role_now[i] = int(ri[R_ROLE])
            if reason >= 0:
                due[i] = reason
                n_due += 1
            else:
                ri[R_QL_TIMER] += 1.0
        else:
            role_now[i] = select_role_bits(ri, Q[i], prm, S, 1 + 2 * N + i, bits)
    return n_due


@njit_once
def act_and_apply(world: WorldRows, tables: Tables, wp: np.ndarray, params: np.ndarray, due: np.ndarray,
                  state: np.ndarray, role_now: np.ndarray, action: np.ndarray) -> None:
    """The second half: the due robots take `action`, every robot acts, the rules apply."""
    R, P, V, S = world.R, world.P, world.V, world.S
    for i in range(R.shape[0]):
        ri = R[i]
        role = role_now[i]
        if role != DEAD:
            if due[i] != NOT_DUE:
                role = action[i]
                ql.record_decision(ri, state[i], role, due[i])
                ri[R_QL_TIMER] += 1.0
                due[i] = NOT_DUE
            behave(ri, P[i], role, params[i], V[i], S, 1 + i)
        ri[R_EV_DELIVERED] = 0.0
        ri[R_EV_FIXED] = 0.0
        ri[R_EV_REPAIRED] = 0.0
    apply_rules(world, tables, wp)


@njit
def advance_world(b, R, P, Q, V, M, K, W, H, E, S, obstacles, wp, params, buffers, outside, due, state, role_now,
                  action, paused, n_steps: int) -> None:
    """World b of step_until_decisions."""
    world = WorldRows(R[b], P[b], Q[b], V[b], M[b], K[b], W[b], H[b], E[b], S[b])
    tables = Tables(obstacles, buffers.sight, buffers.index, buffers.near[b], buffers.near_at[b],
                    buffers.mine_order[b], buffers.mine_xs[b])
    scratch = Scratch(buffers.blobs[b], buffers.echoes[b], buffers.sonar[b], buffers.occluders[b],
                      buffers.columns[b])
    mine_index_into(world.M, tables.mine_order, tables.mine_xs)
    for _ in range(n_steps):
        if world.W[W_DONE] > 0.0:
            break
        if paused[b] == 0:
            if sense_and_consult(world, tables, scratch, wp, params[b], outside, due[b], state[b],
                                 role_now[b]) > 0:
                paused[b] = 1
                break
        paused[b] = 0
        act_and_apply(world, tables, wp, params[b], due[b], state[b], role_now[b], action[b])
        reindex_dropped_mines(world, tables)


@numba.njit(cache=True, nogil=True, parallel=True)
def step_until_decisions(R, P, Q, V, M, K, W, H, E, S, obstacles, wp, params, buffers, outside, due, state,
                         role_now, action, paused, go, n_steps: int) -> None:
    """Advance every unfinished world with go[b] until one of its robots' decisions is due
    (it then waits, paused[b] = 1, with due[b] and state[b] set), or by n_steps iterations.
    A paused world first finishes its iteration with the roles in action[b]. E: each
    world's last iteration's events. One world per thread."""
    for b in numba.prange(R.shape[0]):
        if go[b] != 0:
            advance_world(b, R, P, Q, V, M, K, W, H, E, S, obstacles, wp, params, buffers, outside, due, state,
                          role_now, action, paused, n_steps)


@numba.njit(cache=True, nogil=True)
def step_until_decisions_serial(R, P, Q, V, M, K, W, H, E, S, obstacles, wp, params, buffers, outside, due, state,
                                role_now, action, paused, go, n_steps: int) -> None:
    """step_until_decisions on this thread: for one world, a call per decision costs no
    thread pool's wake-up (milliseconds on a busy machine)."""
    for b in range(R.shape[0]):
        if go[b] != 0:
            advance_world(b, R, P, Q, V, M, K, W, H, E, S, obstacles, wp, params, buffers, outside, due, state,
                          role_now, action, paused, n_steps)
