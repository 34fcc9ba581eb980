"""Compile (or load from the on-disk cache) every core function the ROS nodes call, so a
node started afterwards answers at once instead of compiling for a minute first.

    python -m roleswitch_sim.warmup
"""
from __future__ import annotations

import time

import numpy as np


def warm() -> float:
    t0 = time.perf_counter()
    from roleswitch_robot.core import qlearner as ql
    from roleswitch_robot.core import rng
    from roleswitch_robot.core.layout import VISITED_CELLS, new_robot_row
    from roleswitch_robot.core.params import RobotParams
    from roleswitch_robot.core.percept import percept_from_blobs
    from roleswitch_robot.core.robot import begin_step, behave, select_role_bits, update_memory
    from roleswitch_robot.core.teams import QLEARN, homogeneous_team
    from roleswitch_robot.core.triggers import detect_dead, detect_enemy, is_dieoff, is_invasion, threshold

    from .world import kernel
    from .world.maps import load_map
    from .world.state import Worlds

    params = RobotParams().array()
    states = rng.stream_states(1, [1])
    r = new_robot_row(1.0, 1.0, 0.0, 0, QLEARN)
    q = np.zeros((48, 3))
    ql.init_q(q, params, states, 0)
    ql.start_trial(r, 0, params)
    p = percept_from_blobs([(1, 0.1, 5.0, -1.0), (2, 0.0, 3.0, -1.0)], [(0.2, 0.5)], params)
    detect_enemy(p), detect_dead(p), is_invasion(p, params), is_dieoff(p, params), threshold(params)
    select_role_bits(r, q, params, states, 0, 8)
    visited = np.zeros((VISITED_CELLS, VISITED_CELLS), np.uint16)
    if begin_step(r):
        update_memory(r, p)
        behave(r, p, 0, params, visited, states, 0)
    w = Worlds(load_map("lab"), homogeneous_team(2), 1, 1)
    w.sonar(0)
    kernel.world_rules(w.R[0], w.M[0], w.K[0], w.W[0], w.H[0], w.S[0], w.obstacles, w.wp, w.E[0])
    return time.perf_counter() - t0


def main() -> int:
    print(f"warmup: node kernels ready in {warm():.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
