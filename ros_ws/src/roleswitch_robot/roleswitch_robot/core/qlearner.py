"""The per-robot Q-learner over roles (PAPER §4, MissionLab QLEARN semantics).

Consulted only when (a) a reward event happened, (b) the trigger bits changed, (c) the
current role ran for action_timeout iterations, or (d) it (re)starts — not every
iteration. On a consultation in state s' with reward r accumulated since the last one:
    Q(s,a) <- Q(s,a) + alpha * (r + gamma * max_a' Q(s',a') - Q(s,a))
then a role is chosen: uniformly at random with probability epsilon, else argmax.
alpha and epsilon decay once per trial (`start_trial`), not per step.
A dead robot's learner pauses; after repair it restarts (no pending update), keeping Q.
"""
from __future__ import annotations

import numpy as np

from . import rng as _rng
from .jit import njit
from .layout import (
    R_QL_BITS,
    R_QL_DECISIONS,
    R_QL_EXPLORATION_RATE,
    R_QL_EXPLORED,
    R_QL_LEARNING_RATE,
    R_QL_PREV_A,
    R_QL_PREV_S,
    R_QL_REASON,
    R_QL_REWARD,
    R_QL_TIMER,
)
from .params import (
    P_ACTION_TIMEOUT,
    P_DISCOUNT,
    P_EXPLORATION_DECAY,
    P_EXPLORATION_RATE,
    P_LEARNING,
    P_LEARNING_RATE,
    P_LEARNING_RATE_DECAY,
    P_Q_INIT_HIGH,
    P_Q_INIT_LOW,
)
from .roles import N_ROLES
from .states import N_STATES, bits_of_state

REASON_START, REASON_EVENT, REASON_TRIGGERS, REASON_TIMEOUT = 0, 1, 2, 3


@njit
def init_q(q: np.ndarray, params: np.ndarray, states: np.ndarray, k: int) -> None:
    lo, hi = params[P_Q_INIT_LOW], params[P_Q_INIT_HIGH]
    for s in range(N_STATES):
        for a in range(N_ROLES):
            q[s, a] = lo + (hi - lo) * _rng.uniform(states, k)


@njit
def start_trial(r: np.ndarray, trial: int, params: np.ndarray) -> None:
    """Rates of trial `trial` (0-based): initial rate * decay**trial, as QLEARN's
    constructor applied the decay once per construction."""
    r[R_QL_LEARNING_RATE] = params[P_LEARNING_RATE] * params[P_LEARNING_RATE_DECAY] ** trial
    r[R_QL_EXPLORATION_RATE] = params[P_EXPLORATION_RATE] * params[P_EXPLORATION_DECAY] ** trial
    restart(r)


@njit
def restart(r: np.ndarray) -> None:
    """Begin the decision process again (start of a trial, or after a repair)."""
    r[R_QL_PREV_S] = -1.0
    r[R_QL_PREV_A] = -1.0
    r[R_QL_TIMER] = 0.0
    r[R_QL_REWARD] = 0.0
    r[R_QL_BITS] = -1.0


@njit
def greedy(q: np.ndarray, s: int) -> int:
    best = 0
    for a in range(1, N_ROLES):
        if q[s, a] > q[s, best]:
            best = a
    return best


@njit
def q_update(q: np.ndarray, s: int, a: int, reward: float, s_next: int, alpha: float, gamma: float) -> float:
    """One Q-learning backup; returns the new Q(s, a)."""
    best_next = q[s_next, 0]
    for b in range(1, N_ROLES):
        if q[s_next, b] > best_next:
            best_next = q[s_next, b]
    q[s, a] += alpha * (reward + gamma * best_next - q[s, a])
    return q[s, a]


@njit
def consult_reason(r: np.ndarray, bits: int, had_event: bool, params: np.ndarray) -> int:
    """-1 when the learner is not consulted this iteration, else the REASON_* code."""
    if r[R_QL_PREV_A] < 0.0:
        return REASON_START
    if had_event:
        return REASON_EVENT
    if bits != int(r[R_QL_BITS]):
        return REASON_TRIGGERS
    if r[R_QL_TIMER] >= params[P_ACTION_TIMEOUT]:
        return REASON_TIMEOUT
    return -1


@njit
def decide(r: np.ndarray, q: np.ndarray, s: int, reason: int, params: np.ndarray,
           states: np.ndarray, k: int) -> int:
    """Back up the last decision (if any, and if learning), then choose the next role."""
    learning = params[P_LEARNING] > 0.0
    if learning and r[R_QL_PREV_A] >= 0.0:
        q_update(q, int(r[R_QL_PREV_S]), int(r[R_QL_PREV_A]), r[R_QL_REWARD], s,
                 r[R_QL_LEARNING_RATE], params[P_DISCOUNT])
    if learning and r[R_QL_EXPLORATION_RATE] > 0.0 and _rng.uniform(states, k) < r[R_QL_EXPLORATION_RATE]:
        a = _rng.randint(states, k, N_ROLES)
        r[R_QL_EXPLORED] += 1.0
    else:
        a = greedy(q, s)
    record_decision(r, s, a, reason)
    return a


@njit
def record_decision(r: np.ndarray, s: int, a: int, reason: int) -> None:
    """The learner's bookkeeping of role `a` chosen in state `s`: the pending backup, the
    timer and reward restarted (also for roles chosen outside: world/decisions.py)."""
    r[R_QL_PREV_S] = s
    r[R_QL_PREV_A] = a
    r[R_QL_TIMER] = 0.0
    r[R_QL_REWARD] = 0.0
    r[R_QL_BITS] = bits_of_state(s)
    r[R_QL_DECISIONS] += 1.0
    r[R_QL_REASON] = reason
