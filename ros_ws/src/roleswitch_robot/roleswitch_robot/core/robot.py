"""One robot's whole decision for one iteration: percept -> memories -> role -> FSA -> command.

`robot_step` is what the fast engine calls for every robot of every world, and what the
ROS nodes call for their one robot. Inputs: the robot row (pose, world status, event
flags), its percept row, its Q-table and visited map, the parameter row and a random
stream. Outputs (in the row): R_V, R_W, R_MAGNET, R_MARKER_CMD/X/Y/ID, R_ROLE, R_FSA.
"""
from __future__ import annotations

import math

import numpy as np

from . import qlearner as ql
from . import schemas as ms
from .fsa import STOPPED, initial_state, role_step
from .jit import njit
from .layout import (
    R_BASE_KNOWN,
    R_BASE_X,
    R_BASE_Y,
    R_CONTROLLER,
    R_COS_FOR,
    R_COS_TH,
    R_DELIVERED,
    R_ENEMY_T,
    R_ENEMY_VX,
    R_ENEMY_VY,
    R_ENEMY_X,
    R_ENEMY_Y,
    R_EV_DELIVERED,
    R_EV_FIXED,
    R_EV_REPAIRED,
    R_FIXES,
    R_FSA,
    R_FSA_T0,
    R_ITER,
    R_MAGNET,
    R_MARKER_CMD,
    R_QL_REWARD,
    R_QL_TIMER,
    R_ROLE,
    R_ROLE_T0,
    R_SIN_TH,
    R_STATUS,
    R_TH,
    R_V,
    R_W,
)
from .params import P_REWARD_FIX, P_REWARD_MINE
from .percept import BA_COUNT, BA_X, BA_Y, EN_COUNT, EN_X, EN_Y
from .roles import MECHANIC
from .states import DD_BIT, DE_BIT, state_index
from .teams import FIXED, HANDCODED, handcoded_role
from .triggers import trigger_bits_of

_TRACK_GAP = 5.0     # [iterations] enemy fixes further apart than this do not give a velocity
_TRACK_BLEND = 0.5   # smoothing of the velocity estimate


@njit
def update_memory(r: np.ndarray, p: np.ndarray) -> None:
    """Last-known base location (refreshed whenever the base is seen) and enemy track."""
    if p[BA_COUNT] > 0.0:
        r[R_BASE_KNOWN] = 1.0
        r[R_BASE_X], r[R_BASE_Y] = ms.to_odom_point(r, p[BA_X], p[BA_Y])
    if p[EN_COUNT] > 0.0:
        wx, wy = ms.to_odom_point(r, p[EN_X], p[EN_Y])
        gap = r[R_ITER] - r[R_ENEMY_T]
        if 0.0 < gap <= _TRACK_GAP:
            vx, vy = (wx - r[R_ENEMY_X]) / gap, (wy - r[R_ENEMY_Y]) / gap
            r[R_ENEMY_VX] = _TRACK_BLEND * vx + (1.0 - _TRACK_BLEND) * r[R_ENEMY_VX]
            r[R_ENEMY_VY] = _TRACK_BLEND * vy + (1.0 - _TRACK_BLEND) * r[R_ENEMY_VY]
        elif gap > _TRACK_GAP:
            r[R_ENEMY_VX] = 0.0
            r[R_ENEMY_VY] = 0.0
        r[R_ENEMY_T] = r[R_ITER]
        r[R_ENEMY_X] = wx
        r[R_ENEMY_Y] = wy


@njit
def accumulate_reward(r: np.ndarray, params: np.ndarray) -> bool:
    """The rewards of this iteration's events (last iteration's world), added to the one
    pending since the last decision; True when there was one."""
    reward = 0.0
    if r[R_EV_DELIVERED] > 0.0:
        reward += params[P_REWARD_MINE] * r[R_EV_DELIVERED]
    if r[R_EV_FIXED] > 0.0 and int(r[R_ROLE]) == MECHANIC:
        reward += params[P_REWARD_FIX] * r[R_EV_FIXED]
    r[R_QL_REWARD] += reward
    return reward > 0.0


@njit
def select_role_bits(r: np.ndarray, q: np.ndarray, params: np.ndarray, states: np.ndarray, k: int,
                     bits: int) -> int:
    """The controller's role for this iteration from the four trigger bits (core.states)
    and the event flags in r (QLEARN: consult only when due). Exploration
    draws from stream k, the learner's own (rng.learner_key): the role_selector node
    and the behaviour node each have their own stream, so the engine's robot does too.
    The ROS role_selector calls this with the bits of a Triggers message."""
    ctrl = int(r[R_CONTROLLER])
    role = int(r[R_ROLE])
    if ctrl == FIXED:
        return role
    if ctrl == HANDCODED:
        return handcoded_role((bits & DE_BIT) != 0, (bits & DD_BIT) != 0)
    # QLEARN: rewards of this iteration's events, then consult if an event, a trigger
    # change or the action timeout says so.
    reason = ql.consult_reason(r, bits, accumulate_reward(r, params), params)
    if reason >= 0:
        role = ql.decide(r, q, state_index(bits, role), reason, params, states, k)
    r[R_QL_TIMER] += 1.0
    return role


@njit
def select_role(r: np.ndarray, p: np.ndarray, q: np.ndarray, params: np.ndarray,
                states: np.ndarray, k_learner: int) -> int:
    return select_role_bits(r, q, params, states, k_learner, trigger_bits_of(p, params))


@njit
def cache_heading(r: np.ndarray) -> tuple[float, float]:
    """cos and sin of the heading, kept in the row for the schemas (the pose is fixed for
    the step); computed only when the heading changed since they last were."""
    if r[R_COS_FOR] != r[R_TH]:
        r[R_COS_TH], r[R_SIN_TH] = math.cos(r[R_TH]), math.sin(r[R_TH])
        r[R_COS_FOR] = r[R_TH]
    return r[R_COS_TH], r[R_SIN_TH]


@njit
def begin_step(r: np.ndarray) -> bool:
    """Totals and the dead/repaired bookkeeping; False when the robot is dead (it STOPs).
    Also caches the heading's cos / sin for the schemas."""
    cache_heading(r)
    r[R_DELIVERED] += r[R_EV_DELIVERED]
    r[R_FIXES] += r[R_EV_FIXED]
    if r[R_STATUS] != 0.0:
        r[R_V] = 0.0
        r[R_W] = 0.0
        r[R_MAGNET] = 0.0
        r[R_MARKER_CMD] = 0.0
        r[R_FSA] = STOPPED
        return False
    if r[R_EV_REPAIRED] > 0.0:
        ql.restart(r)                 # the decision process restarts; the table is kept
        r[R_FSA] = initial_state(int(r[R_ROLE]))
    return True


@njit
def behave(r: np.ndarray, p: np.ndarray, role: int, params: np.ndarray, visited: np.ndarray,
           states: np.ndarray, k: int) -> None:
    """Run `role`'s FSA for one iteration (switching FSA when the role changed)."""
    if role != int(r[R_ROLE]) or r[R_FSA] == STOPPED:
        r[R_ROLE] = role
        r[R_FSA] = initial_state(role)
    role_step(r, p, params, visited, states, k)
    ms.mark_visited(r, visited, params)
    r[R_ROLE_T0 + role] += 1.0
    r[R_FSA_T0 + int(r[R_FSA])] += 1.0


@njit
def robot_step(r: np.ndarray, p: np.ndarray, q: np.ndarray, visited: np.ndarray,
               params: np.ndarray, states: np.ndarray, k: int, k_learner: int) -> None:
    """One iteration of one robot (see module doc). Dead robots execute STOP. The ROS
    graph runs the same three parts in two nodes: select_role_bits in role_selector
    (random stream k_learner), begin_step / update_memory / behave in behaviour (stream k)."""
    if not begin_step(r):
        return
    update_memory(r, p)
    role = select_role(r, p, q, params, states, k_learner)
    behave(r, p, role, params, visited, states, k)
