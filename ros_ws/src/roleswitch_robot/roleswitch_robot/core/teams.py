"""Team controllers: who picks a robot's role.

FIXED      the role never changes (heterogeneous teams: 3/1/2, 2/2/2, any mix)
HANDCODED  the homogeneous hand-coded switcher of PAPER §6: FORAGER by default, SOLDIER
           when an enemy is seen, MECHANIC when a dead robot is seen. When both are seen,
           SOLDIER wins: an enemy not intercepted keeps killing, while a dead robot waits.
QLEARN     the robot's own Q-learner (qlearner.py)
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .jit import njit
from .roles import FORAGER, MECHANIC, ROLES, SOLDIER

FIXED, HANDCODED, QLEARN = 0, 1, 2
CONTROLLER_NAMES = ("FIXED", "HANDCODED", "QLEARN")


@njit
def handcoded_role(detect_enemy: bool, detect_dead: bool) -> int:
    if detect_enemy:
        return SOLDIER
    if detect_dead:
        return MECHANIC
    return FORAGER


@dataclasses.dataclass(frozen=True)
class Team:
    """Per-robot controller and starting role."""
    name: str
    controllers: tuple[int, ...]
    roles: tuple[int, ...]

    @property
    def size(self) -> int:
        return len(self.controllers)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.controllers, dtype=np.int64), np.array(self.roles, dtype=np.int64)


def fixed_team(foragers: int, soldiers: int, mechanics: int) -> Team:
    roles = (FORAGER,) * foragers + (SOLDIER,) * soldiers + (MECHANIC,) * mechanics
    if not roles:
        raise ValueError("a team needs at least one robot")
    return Team(f"het_{foragers}_{soldiers}_{mechanics}", (FIXED,) * len(roles), roles)


def homogeneous_team(size: int) -> Team:
    return Team("homogeneous", (HANDCODED,) * size, (FORAGER,) * size)


def qlearn_team(size: int) -> Team:
    return Team("qlearn", (QLEARN,) * size, (FORAGER,) * size)


def parse_team(spec: str, size: int = 6) -> Team:
    """'3/1/2' (foragers/soldiers/mechanics), 'het_2_2_2', 'homogeneous', 'qlearn'."""
    s = spec.strip().lower()
    if s == "homogeneous":
        return homogeneous_team(size)
    if s in ("qlearn", "qlearn_tuned"):
        return qlearn_team(size)
    parts = s.removeprefix("het_").replace("_", "/").split("/")
    if len(parts) == 3 and all(p.isdigit() for p in parts):
        return fixed_team(*(int(p) for p in parts))
    raise ValueError(f"unknown team {spec!r}: use F/S/M counts like '3/1/2', 'homogeneous' or 'qlearn' "
                     f"(roles are {', '.join(ROLES)})")
