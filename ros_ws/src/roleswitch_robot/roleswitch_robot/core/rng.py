"""Counter-based random streams: one uint64 state per stream (per world, per robot node).

splitmix64 (Steele, Lea & Flood 2014): each draw adds the golden-ratio increment to the
state and mixes it. Streams for world k of a run with seed S start from mix(S, k), so a
world's run depends on (S, k) only — not on the batch it was stepped in.
"""
from __future__ import annotations

import numpy as np

from .jit import njit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53


@njit
def mix64(z: np.uint64) -> np.uint64:
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit
def next_u64(states: np.ndarray, k: int) -> np.uint64:
    states[k] = states[k] + _GOLDEN
    return mix64(states[k])


@njit
def uniform(states: np.ndarray, k: int) -> float:
    """A float in [0, 1) from stream k."""
    return float(next_u64(states, k) >> _S11) * _INV53


@njit
def randint(states: np.ndarray, k: int, n: int) -> int:
    """An int in [0, n) from stream k (n > 0)."""
    return min(int(uniform(states, k) * n), n - 1)


# Stream keys of world w's robot i (0-based; the node graph is world 0, robot_index = i + 1):
# its behaviour (wander; it first draws the robot's initial Q-table) and its learner
# (exploration), apart because on a robot they are two processes (behaviour, role_selector).
LEARNER_KEY0 = 2**35        # above every world's 1024 keys (world ids < 2**25)


def robot_key(world: int, i: int) -> int:
    return world * 1024 + 1 + i


def learner_key(world: int, i: int) -> int:
    return LEARNER_KEY0 + world * 1024 + 1 + i


@njit
def skip(states: np.ndarray, k: int, n: int) -> None:
    """Advance stream k past n draws (splitmix64: a draw adds the increment once)."""
    states[k] = states[k] + np.uint64(n) * _GOLDEN


def stream_states(seed: int, indices: np.ndarray | list[int]) -> np.ndarray:
    """Initial states of the streams `indices` of run `seed` (uint64 array)."""
    idx = np.asarray(indices, dtype=np.uint64)
    with np.errstate(over="ignore"):
        base = np.uint64(seed & 0xFFFFFFFFFFFFFFFF) * _GOLDEN
        out = np.empty(len(idx), dtype=np.uint64)
        for j, k in enumerate(idx):
            out[j] = mix64(np.uint64(base ^ mix64(np.uint64(k + np.uint64(1)) * _M1)))
    return out
