"""phase_profile: time each phase of the world iteration separately (a profile of the
compiled kernel, which sampling profilers see only as native addresses).

    python -m roleswitch_sim.tools.phase_profile [--map map1] [--iterations 3000]

Runs one world single-threaded to a mid-run state, then repeats each phase on that state
and reports ns per robot-step and its share.
"""
from __future__ import annotations

import argparse
import time

from roleswitch_robot.core.jit import scoped
from roleswitch_robot.core.robot import robot_step
from roleswitch_robot.core.teams import parse_team

from ..world import bundles, geometry, rules, sensing
from ..world.maps import load_map
from ..world.state import Worlds
from ..world.world_jit import COMPILED

njit, njit_once = scoped(*COMPILED, __file__)   # these loops call the world's compiled modules

# The timed loops are compiled as the engine's world_iteration is (njit_once: no reference
# counting), so a phase costs here what it costs in the engine; their tables and copies
# are made outside, in Python.


@njit
def _restore(R, M, K, Wb, H, saved) -> None:
    """Copy the saved mid-run state back, element by element (no allocation: these loops
    run without reference counting)."""
    R0, M0, K0, W0, H0 = saved
    for a, b in ((R, R0), (M, M0), (K, K0)):
        for i in range(a.shape[0]):
            for j in range(a.shape[1]):
                a[i, j] = b[i, j]
    for i in range(Wb.shape[0]):
        Wb[i] = W0[i]
    for i in range(H.shape[0]):
        H[i] = H0[i]


@njit_once
def _sense_once(world, tables, scratch, wp, params) -> int:
    """Every robot's percept, with the engine's own function (sensing.perceive)."""
    c = 0
    k_hi, reach = sensing.markers_in_use(world.K), geometry.near_reach(wp)
    for i in range(world.R.shape[0]):
        c += sensing.perceive(i, world, tables, scratch, wp, params[i], k_hi, reach)
    return c


@njit_once
def _sense(world, tables, scratch, wp, params, reps) -> int:
    c = 0
    for _ in range(reps):
        c += _sense_once(world, tables, scratch, wp, params)
    return c


@njit_once
def _decide(R, R0, P, Q, V, params, S, reps) -> int:
    for _ in range(reps):
        for i in range(R.shape[0]):
            robot_step(R[i], P[i], Q[i], V[i], params[i], S, 1 + i, 1 + 2 * R.shape[0] + i)
        for i in range(R.shape[0]):
            for j in range(R.shape[1]):
                R[i, j] = R0[i, j]
    return 0


@njit_once
def _physics(world, tables, wp, saved, reps) -> int:
    """The scenario rules but termination (rules.scenario_rules: the engine's own order)."""
    for _ in range(reps):
        rules.scenario_rules(world, tables, wp)
        _restore(world.R, world.M, world.K, world.W, world.H, saved)
    return 0


@njit_once
def _world_alone(world, tables, scratch, wp, params, saved, reps) -> int:
    """Sensing + world rules with the robots' last commands frozen: the world's own cost."""
    R, M, K, Wb, H = world.R, world.M, world.K, world.W, world.H
    for rep in range(reps):
        _sense_once(world, tables, scratch, wp, params)
        rules.apply_rules(world, tables, wp)
        if rep % 200 == 199:          # back to the mid-run state now and then
            _restore(R, M, K, Wb, H, saved)
    _restore(R, M, K, Wb, H, saved)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="phase_profile")
    ap.add_argument("--map", default="map1")
    ap.add_argument("--iterations", type=int, default=3000)
    ap.add_argument("--reps", type=int, default=20000)
    a = ap.parse_args(argv)
    if a.reps < 1 or a.iterations < 0:
        ap.error(f"--reps >= 1 and --iterations >= 0 expected, got {a.reps}, {a.iterations}")
    w = Worlds(load_map(a.map), parse_team("homogeneous", 6), 1, seed=1)
    w.step(a.iterations)
    b = 0
    R, P, Q, V, M, K, Wb, H, E, S, params = (w.R[b], w.P[b], w.Q[b], w.V[b], w.M[b], w.K[b], w.W[b], w.H[b], w.E[b],
                                             w.S[b], w.params[b])
    sight, index = geometry.line_of_sight_table(w.obstacles, w.wp)
    near, near_at = w.near_tables()
    order, xs = sensing.mine_index(M)
    blobs, echoes, sonar, occ, cols = sensing.new_scratch(w.N, K.shape[0], M.shape[0], w.obstacles.shape[0], w.wp)
    saved = (R.copy(), M.copy(), K.copy(), Wb.copy(), H.copy())
    world = bundles.WorldRows(R, P, Q, V, M, K, Wb, H, E, S)
    tables = bundles.Tables(w.obstacles, sight, index, near, near_at, order, xs)
    scratch = bundles.Scratch(blobs, echoes, sonar, occ, cols)
    args = {
        "sense (blobs + echoes + percept)": lambda r: _sense(world, tables, scratch, w.wp, params, r),
        "decide (robot_step)": lambda r: _decide(R, saved[0], P, Q, V, params, S, r),
        "world rules (move, magnet, markers, enemy, hazards)": lambda r: _physics(world, tables, w.wp, saved, r),
    }
    for f in args.values():
        f(10)
    full_reps = max(1, a.reps // 10)
    t_full0 = time.perf_counter()
    w.step(full_reps)
    full = (time.perf_counter() - t_full0) / full_reps / w.N * 1e9
    rows = []
    for name, f in args.items():
        t0 = time.perf_counter()
        f(a.reps)
        rows.append((name, (time.perf_counter() - t0) / a.reps / w.N * 1e9))
    _world_alone(world, tables, scratch, w.wp, params, saved, 10)
    t0 = time.perf_counter()
    _world_alone(world, tables, scratch, w.wp, params, saved, a.reps)
    alone = (time.perf_counter() - t0) / a.reps / w.N * 1e9
    total = sum(ns for _, ns in rows)
    print(f"# {a.map}, homogeneous team of 6, state after {a.iterations} iterations, single thread")
    print(f"full iteration: {full:8.0f} ns per robot-step")
    for name, ns in sorted(rows, key=lambda x: -x[1]):
        print(f"{name:<55} {ns:8.0f} ns  {100 * ns / total:5.1f} %")
    print(f"world alone (sense + world rules, commands frozen):  {alone:8.0f} ns per robot-step = "
          f"{1e9 / alone / 1e6:.2f}M robot-steps/s on one thread")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
