"""envs_bench: the outside-learner APIs' speed beside the engine's own, in one run.

    rs_run roleswitch_sim tools envs_bench [--map map1] [--worlds 64] [--iterations 2000] [--rounds 3]

Per round, alternating: the engine with its own QLEARN (a qlearn team of 6, B worlds,
--iterations iterations); the batched API (envs.batched) over the same worlds with a
vectorised tabular epsilon-greedy learner in NumPy deciding every due robot; and the
PettingZoo parallel env on one world with random roles. Reports robot-steps/s (one
robot for one iteration) and decisions/s, medians over rounds, and each API's
robot-steps/s as a share of the engine's with as many worlds.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from roleswitch_robot.core.params import with_reward_fn
from roleswitch_robot.core.teams import qlearn_team

from ..envs.batched import RoleSwitchBatch
from ..envs.roleswitch_v0 import parallel_env
from ..world.maps import load_map
from ..world.state import Worlds


def engine_rate(map_name: str, worlds: int, iterations: int, seed: int) -> float:
    spec = load_map(map_name)
    w = Worlds(spec, qlearn_team(6), worlds, seed=seed, params=with_reward_fn(spec.robot_params(), "R4"))
    t0 = time.perf_counter()
    w.step(iterations)
    return float(w.iteration.sum()) * w.N / (time.perf_counter() - t0)


def batched_rate(map_name: str, worlds: int, iterations: int, seed: int) -> tuple[float, float]:
    """(robot-steps/s, decisions/s) with a vectorised tabular epsilon-greedy learner."""
    batch = RoleSwitchBatch(map=map_name, robots=6, worlds=worlds, seed=seed)
    rng = np.random.default_rng(seed)
    q = batch.initial_q.copy()
    b_idx, i_idx = np.indices((batch.B, batch.N))
    t0 = time.perf_counter()
    d = batch.reset()
    decisions = 0
    while not d.done.all() and d.iteration.min() < iterations:
        greedy = q[b_idx, i_idx, d.state].argmax(axis=2)
        roles = np.where(rng.random(greedy.shape) < 0.1, rng.integers(0, 3, greedy.shape), greedy)
        decisions += int(d.due.sum())
        d = batch.step(roles)
    dt = time.perf_counter() - t0
    return float(d.iteration.sum()) * batch.N / dt, decisions / dt


def pettingzoo_rate(map_name: str, decisions: int, seed: int) -> tuple[float, float]:
    """(robot-steps/s, decisions/s) of the PettingZoo parallel env on one world, random roles."""
    env = parallel_env(map=map_name, robots=6, seed=seed)
    rng = np.random.default_rng(seed)
    obs, infos = env.reset()
    n, steps, t0 = 0, 0, time.perf_counter()
    while n < decisions:
        if not env.agents:
            steps += int(env.batch.worlds.iteration[0]) * env.batch.N
            obs, infos = env.reset()
        due = [a for a in env.agents if infos[a]["due"]]
        n += len(due)
        obs, _, _, _, infos = env.step({a: int(rng.integers(3)) for a in due})
    dt = time.perf_counter() - t0
    return (steps + int(env.batch.worlds.iteration[0]) * env.batch.N) / dt, n / dt


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="envs_bench", description=__doc__.split("\n")[0])
    ap.add_argument("--map", default="map1")
    ap.add_argument("--worlds", type=int, default=64)
    ap.add_argument("--iterations", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--decisions", type=int, default=20000, help="PettingZoo decisions per round")
    a = ap.parse_args(argv)
    if min(a.worlds, a.iterations, a.rounds, a.decisions) < 1:
        ap.error("--worlds, --iterations, --rounds and --decisions must be >= 1")
    engine_rate(a.map, 1, 10, 0), batched_rate(a.map, 1, 10, 0), pettingzoo_rate(a.map, 10, 0)   # compile
    eng, bat, dec, pz, pzs, eng1 = [], [], [], [], [], []
    for r in range(a.rounds):
        eng.append(engine_rate(a.map, a.worlds, a.iterations, 1 + r))
        s, d = batched_rate(a.map, a.worlds, a.iterations, 1 + r)
        bat.append(s)
        dec.append(d)
        eng1.append(engine_rate(a.map, 1, a.iterations, 1 + r))
        s, d = pettingzoo_rate(a.map, a.decisions, 1 + r)
        pzs.append(s)
        pz.append(d)
        print(f"round {r + 1}: engine {eng[-1]:,.0f} robot-steps/s, batched {bat[-1]:,.0f} ({bat[-1] / eng[-1]:.2f}x), "
              f"{dec[-1]:,.0f} decisions/s; PettingZoo {pz[-1]:,.0f} decisions/s, {pzs[-1] / eng1[-1]:.2f}x "
              f"the engine's 1 world", flush=True)
    med = statistics.median
    print(f"# {a.map}, B = {a.worlds}, {a.iterations} iterations, median of {a.rounds} rounds")
    print("| | robot-steps/s | decisions/s | share of the engine's robot-steps/s |")
    print("|---|---|---|---|")
    print(f"| engine, its own QLEARN | {med(eng):,.0f} | — | 1.00 |")
    print(f"| batched API, NumPy tabular learner | {med(bat):,.0f} | {med(dec):,.0f} | "
          f"{med(b / e for b, e in zip(bat, eng)):.2f} |")
    print(f"| engine, its own QLEARN, 1 world | {med(eng1):,.0f} | — | 1.00 |")
    print(f"| PettingZoo parallel env, 1 world, random roles | {med(pzs):,.0f} | {med(pz):,.0f} | "
          f"{med(p / e for p, e in zip(pzs, eng1)):.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
