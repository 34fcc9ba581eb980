"""State encoding of the Q-learner: (4 triggers, current role) -> 48 states, 27 feasible.

index = role * 16 + DE * 8 + II * 4 + DD * 2 + ID. A state is infeasible when
is_invasion holds without detect_enemy, or is_dieoff without detect_dead (the triggers
imply each other by construction): 21 of the 48.
Names: "DE<0|1>-II<0|1>-DD<0|1>-ID<0|1>/<ROLE>".
"""
from __future__ import annotations

from .jit import njit
from .roles import N_ROLES, ROLES, role_index

# The trigger bits of a state index, written here once: index = role * N_TRIGGER_STATES + bits.
DE_BIT, II_BIT, DD_BIT, ID_BIT = 8, 4, 2, 1
N_TRIGGER_STATES = 16
N_STATES = N_TRIGGER_STATES * N_ROLES


@njit
def trigger_bits(detect_enemy: bool, is_invasion: bool, detect_dead: bool, is_dieoff: bool) -> int:
    return (int(detect_enemy) * DE_BIT + int(is_invasion) * II_BIT
            + int(detect_dead) * DD_BIT + int(is_dieoff) * ID_BIT)


@njit
def state_index(bits: int, role: int) -> int:
    return role * N_TRIGGER_STATES + bits


@njit
def bits_of_state(index: int) -> int:
    return index % N_TRIGGER_STATES


@njit
def role_of_state(index: int) -> int:
    return index // N_TRIGGER_STATES


def triggers_of_bits(bits: int) -> tuple[bool, bool, bool, bool]:
    """(detect_enemy, is_invasion, detect_dead, is_dieoff) of the four trigger bits."""
    return (bits & DE_BIT != 0, bits & II_BIT != 0, bits & DD_BIT != 0, bits & ID_BIT != 0)


def is_feasible(index: int) -> bool:
    de, ii, dd, id_ = triggers_of_bits(bits_of_state(index))
    return not (ii and not de) and not (id_ and not dd)


FEASIBLE_STATES: tuple[int, ...] = tuple(s for s in range(N_STATES) if is_feasible(s))
# The states in which neither is_invasion nor is_dieoff holds (the paper's "common" ones).
COMMON_STATES: tuple[int, ...] = tuple(s for s in FEASIBLE_STATES if not s & II_BIT and not s & ID_BIT)


def state_name(index: int) -> str:
    if not 0 <= index < N_STATES:
        raise ValueError(f"state index {index} outside 0..{N_STATES - 1}")
    de, ii, dd, id_ = triggers_of_bits(bits_of_state(index))
    return f"DE{de:d}-II{ii:d}-DD{dd:d}-ID{id_:d}/{ROLES[role_of_state(index)]}"


def parse_state(name: str) -> int:
    """Inverse of state_name; raises ValueError naming the bad part."""
    try:
        trig, role = name.split("/")
        parts = trig.split("-")
        keys = ("DE", "II", "DD", "ID")
        if len(parts) != 4 or any(not p.startswith(k) or p[2:] not in ("0", "1") for p, k in zip(parts, keys)):
            raise ValueError
        bits = trigger_bits(*(p[2:] == "1" for p in parts))
    except ValueError:
        raise ValueError(f"malformed state name {name!r}; expected like 'DE0-II0-DD1-ID0/FORAGER'") from None
    return state_index(bits, role_index(role))


FEASIBLE_NAMES: tuple[str, ...] = tuple(state_name(s) for s in FEASIBLE_STATES)
