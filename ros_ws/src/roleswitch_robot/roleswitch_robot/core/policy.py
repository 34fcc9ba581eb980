"""Policy files: one robot's Q-table over the 27 feasible states, as YAML.

    format: roleswitch-policy/1
    roles: [FORAGER, SOLDIER, MECHANIC]
    q:
      DE0-II0-DD0-ID0/FORAGER: [1.52, 1.10, 1.31]
      ...                                  # all 27 feasible states
    provenance: {map: ..., team_size: ..., robot_index: ..., seed: ..., trials: ..., ...}

Loading refuses (PolicyError, naming the file and the state) a wrong format or role list,
missing / extra / infeasible / malformed states, wrong value counts and non-finite values.
Saving is atomic: a temp file in the same folder, then rename.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..files import atomic_path, read_yaml
from .roles import N_ROLES, ROLES
from .states import FEASIBLE_NAMES, FEASIBLE_STATES, N_STATES, is_feasible, parse_state, state_name

FORMAT = "roleswitch-policy/1"
PROVENANCE_KEYS = ("map", "team_size", "robot_index", "seed", "trials", "learning_rate", "exploration_rate",
                   "exploration_decay", "discount", "reward_fn", "code_version")


class PolicyError(ValueError):
    """A policy file is malformed; the message names the file and the state or field."""


def q_to_dict(q: np.ndarray) -> dict[str, list[float]]:
    return {state_name(s): [float(v) for v in q[s]] for s in FEASIBLE_STATES}


def save_policy(path: str | Path, q: np.ndarray, provenance: dict[str, Any]) -> None:
    q = np.asarray(q, dtype=np.float64)
    if q.shape != (N_STATES, N_ROLES):
        raise ValueError(f"Q-table must have shape ({N_STATES}, {N_ROLES}), got {q.shape}")
    if not np.isfinite(q[list(FEASIBLE_STATES)]).all():
        raise ValueError("Q-table has non-finite values in feasible states; not saving")
    doc = {"format": FORMAT, "roles": list(ROLES), "q": q_to_dict(q),
           "provenance": {k: provenance.get(k) for k in PROVENANCE_KEYS} | dict(provenance)}
    with atomic_path(path) as tmp, open(tmp, "w") as f:
        f.write("# roleswitch Q-table: values in the order of `roles`; regenerate, don't hand-edit\n")
        yaml.safe_dump(doc, f, sort_keys=False, default_flow_style=None, width=120)
        f.flush()
        os.fsync(f.fileno())


def parse_policy(doc: Any, src: str = "<policy>") -> tuple[np.ndarray, dict[str, Any]]:
    """Validate a loaded document; returns (Q (48, 3), zeros in infeasible states; provenance)."""
    if not isinstance(doc, dict):
        raise PolicyError(f"{src}: expected a mapping with format/roles/q/provenance, got {type(doc).__name__}")
    unknown = sorted(set(doc) - {"format", "roles", "q", "provenance"})
    if unknown:
        raise PolicyError(f"{src}: unknown key '{unknown[0]}'")
    if doc.get("format") != FORMAT:
        raise PolicyError(f"{src}: field 'format': expected '{FORMAT}', got {doc.get('format')!r}")
    if doc.get("roles") != list(ROLES):
        raise PolicyError(f"{src}: field 'roles': expected {list(ROLES)}, got {doc.get('roles')!r}")
    table = doc.get("q")
    if not isinstance(table, dict):
        raise PolicyError(f"{src}: field 'q': expected a mapping of state name -> 3 values, got {table!r}")
    q = np.zeros((N_STATES, N_ROLES))   # infeasible states never occur; 0 keeps argmax defined
    for name, values in table.items():
        try:
            s = parse_state(str(name))
        except ValueError as e:
            raise PolicyError(f"{src}: state '{name}': {e}") from None
        if not is_feasible(s):
            raise PolicyError(f"{src}: state '{name}': infeasible (is_invasion needs detect_enemy, "
                              "is_dieoff needs detect_dead)")
        if not isinstance(values, list) or len(values) != N_ROLES:
            raise PolicyError(f"{src}: state '{name}': expected {N_ROLES} values ({', '.join(ROLES)}), got {values!r}")
        for j, v in enumerate(values):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise PolicyError(f"{src}: state '{name}': value for {ROLES[j]} must be a finite number, got {v!r}")
            q[s, j] = float(v)
    missing = [n for n in FEASIBLE_NAMES if n not in table]
    if missing:
        raise PolicyError(f"{src}: missing state '{missing[0]}' ({len(missing)} of the 27 feasible states missing)")
    prov = doc.get("provenance", {})
    if not isinstance(prov, dict):
        raise PolicyError(f"{src}: field 'provenance': expected a mapping, got {prov!r}")
    return q, prov


def load_policy(path: str | Path) -> tuple[np.ndarray, dict[str, Any]]:
    return parse_policy(read_yaml(path, PolicyError), str(path))
