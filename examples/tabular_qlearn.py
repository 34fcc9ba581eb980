"""The paper's tabular Q-learner (QLEARN), written outside the engine against its batched API.

One table per robot over the 48 states (4 triggers x held role), consulted only when the
engine says a robot is due; the backup uses the reward accumulated since the robot's last
decision. Drawing from the robot's own learner stream, it makes the engine's own choices:
tests/test_envs.py checks its tables and iterations against the engine's, bit for bit.

    python examples/tabular_qlearn.py --map map3 --trials 30 --seed 1
"""
import argparse

import numpy as np

from roleswitch_sim.envs.batched import RoleSwitchBatch


def train(map: str = "map3", robots: int | None = None, seed: int = 1, trials: int = 30):
    """Train one world for `trials` trials; returns (Q-tables (N, 48, 3), iterations per trial)."""
    batch = RoleSwitchBatch(map=map, robots=robots, worlds=1, seed=seed)
    n, gamma = batch.N, batch.params.discount
    q = batch.initial_q[0].copy()
    streams = [batch.learner_stream(0, i) for i in range(n)]
    lengths = []
    for _ in range(trials):
        d = batch.reset()
        alpha, eps = (x[0] for x in batch.schedule())
        last = [None] * n                               # (state, role) of each robot's last decision
        while not d.done[0]:
            roles = np.zeros((1, n), np.int64)
            for i in np.flatnonzero(d.due[0]):
                s = d.state[0, i]
                if d.reason[0, i] == 0:                 # a (re)start: nothing to back up
                    last[i] = None
                if last[i] is not None:
                    ps, pa = last[i]
                    q[i, ps, pa] += alpha[i] * (d.reward[0, i] + gamma * q[i, s].max() - q[i, ps, pa])
                if eps[i] > 0.0 and streams[i].uniform() < eps[i]:
                    a = streams[i].randint(3)           # explore
                else:
                    a = int(np.argmax(q[i, s]))         # the first best, as QLEARN's greedy
                last[i] = (s, a)
                roles[0, i] = a
            d = batch.step(roles)
        lengths.append(int(d.iteration[0]))
    return q, lengths


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default="map3")
    ap.add_argument("--robots", type=int, default=None)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--trials", type=int, default=30)
    a = ap.parse_args()
    _, lengths = train(a.map, a.robots, a.seed, a.trials)
    print("iterations per trial:", lengths)
