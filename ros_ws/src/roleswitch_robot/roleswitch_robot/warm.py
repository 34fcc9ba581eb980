"""Load every compiled kernel the robot's nodes call, once, before their first answer.

numba loads a kernel from its on-disk cache at the kernel's first call (~40 ms each here,
longer on a slower machine). A node that first meets a blob, an echo or a repair in the
middle of a real-time run would pay that inside a 100 ms period and answer late (every
robot of a 6-robot run missed one step that way, just after start-up). So each node calls
`warm_kernels()` while it starts, on scratch arrays of its own: nothing of the node's
state is touched. On a cold cache this is where the kernels compile
(roleswitch_sim.tools.warmup does it ahead, for every node at once).
"""
from __future__ import annotations

import time

import numpy as np


def warm_kernels() -> float:
    """Call every kernel the nodes call from Python with the argument types they pass;
    seconds taken (a few ms once they are loaded: each node of a composed process calls it)."""
    t0 = time.perf_counter()
    from .compile_setup import set_up
    from .core import qlearner as ql
    from .core import rng
    from .core.fsa import initial_state
    from .core.layout import VISITED_CELLS, new_robot_row
    from .core.params import RobotParams
    from .core.percept import add_blob, add_obstacle, fold_blob, new_percept
    from .core.robot import begin_step, behave, select_role_bits, update_memory
    from .core.roles import N_ROLES
    from .core.sonar import echo_of_point, sonar_points
    from .core.states import N_STATES, state_index, trigger_bits
    from .core.teams import QLEARN
    from .core.triggers import detect_dead, detect_enemy, is_dieoff, is_invasion, threshold, trigger_bits_of

    set_up()
    params = RobotParams().array()
    states = rng.stream_states(1, [1, 2])
    rng.skip(states, 0, 3)
    initial_state(0)
    r = new_robot_row(1.0, 1.0, 0.0, 0, QLEARN)
    q = np.zeros((N_STATES, N_ROLES))
    ql.init_q(q, params, states, 0)
    ql.start_trial(r, 0, params)
    ql.restart(r)
    p = new_percept()
    add_blob(p, 1, 0.1, 5.0, -1.0, params)
    fold_blob(p, 2, 3.0, 0.5, 3.04, 1.0, params)
    add_obstacle(p, 0.2, 0.5, params)
    detect_enemy(p), detect_dead(p), is_invasion(p, params), is_dieoff(p, params), threshold(params)
    trigger_bits_of(p, params)
    state_index(int(trigger_bits(True, False, True, False)), 0)
    select_role_bits(r, q, params, states, 1, 8)
    visited = np.zeros((VISITED_CELLS, VISITED_CELLS), np.uint16)
    if begin_step(r):
        update_memory(r, p)
        behave(r, p, 0, params, visited, states, 0)
    xy = np.empty((2, 2))
    sonar_points(np.array([0.0, 1.0]), np.array([1.0, 2.0]), 0.25, xy)
    echo_of_point(0.5, 0.1, 0.25, 5.0)
    return time.perf_counter() - t0
