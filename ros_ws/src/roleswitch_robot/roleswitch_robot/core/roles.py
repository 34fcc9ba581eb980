"""The three roles of the paper (the Q-learner's actions)."""
from __future__ import annotations

FORAGER = 0
SOLDIER = 1
MECHANIC = 2
NO_ROLE = 255  # a dead robot executes STOP; no role runs

ROLES = ("FORAGER", "SOLDIER", "MECHANIC")
N_ROLES = 3


def role_index(name: str) -> int:
    try:
        return ROLES.index(name.upper())
    except ValueError:
        raise ValueError(f"unknown role {name!r}; expected one of {', '.join(ROLES)}") from None
