"""State encoding of the Q-learner: (4 triggers, current role) -> 48 states, 27 feasible.

index = role * 16 + DE * 8 + II * 4 + DD * 2 + ID. A state is infeasible when
is_invasion holds without detect_enemy, or is_dieoff without detect_dead (the triggers
imply each other by construction): 21 of the 48.
Names: "DE<0|1>-II<0|1>-DD<0|1>-ID<0|1>/<ROLE>".
"""
from __future__ import annotations

from .jit import njit
from .roles import N_ROLES, ROLES, role_index

N_STATES = 16 * N_ROLES


@njit
def trigger_bits(detect_enemy: bool, is_invasion: bool, detect_dead: bool, is_dieoff: bool) -> int:
    return int(detect_enemy) * 8 + int(is_invasion) * 4 + int(detect_dead) * 2 + int(is_dieoff)


@njit
def state_index(bits: int, role: int) -> int:
    return role * 16 + bits


def is_feasible(index: int) -> bool:
    bits = index % 16
    de, ii, dd, id_ = bits >> 3 & 1, bits >> 2 & 1, bits >> 1 & 1, bits & 1
    return not (ii and not de) and not (id_ and not dd)


FEASIBLE_STATES: tuple[int, ...] = tuple(s for s in range(N_STATES) if is_feasible(s))
# The states in which neither is_invasion nor is_dieoff holds (the paper's "common" ones).
COMMON_STATES: tuple[int, ...] = tuple(s for s in FEASIBLE_STATES if not (s >> 2 & 1) and not (s & 1))


def state_name(index: int) -> str:
    if not 0 <= index < N_STATES:
        raise ValueError(f"state index {index} outside 0..{N_STATES - 1}")
    bits, role = index % 16, index // 16
    return f"DE{bits >> 3 & 1}-II{bits >> 2 & 1}-DD{bits >> 1 & 1}-ID{bits & 1}/{ROLES[role]}"


def parse_state(name: str) -> int:
    """Inverse of state_name; raises ValueError naming the bad part."""
    try:
        trig, role = name.split("/")
        parts = trig.split("-")
        keys = ("DE", "II", "DD", "ID")
        if len(parts) != 4 or any(not p.startswith(k) or p[2:] not in ("0", "1") for p, k in zip(parts, keys)):
            raise ValueError
        bits = sum(int(p[2:]) << (3 - j) for j, p in enumerate(parts))
    except ValueError:
        raise ValueError(f"malformed state name {name!r}; expected like 'DE0-II0-DD1-ID0/FORAGER'") from None
    return role_index(role) * 16 + bits


FEASIBLE_NAMES: tuple[str, ...] = tuple(state_name(s) for s in FEASIBLE_STATES)
