"""A run's world state, iteration by iteration (`Trace`), and where two runs part
(`first_divergence`).

The world state is what the world owns, the same whether the robots decide inside the
engine or in the node graph: each robot's pose, command, status, role, magnet and load;
the world's scalars (counters, enemy, pole), its mines, markers and hazard schedule. (The
robots' own memories live in the nodes on the graph, so they are not part of it.) A
graph run of a seed in lockstep with geometric perception and the engine's run of the
same world must give equal traces, row by row: `roleswitch_sim divergence` says where
they do not.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roleswitch_robot.core.layout import R_HOLDING, R_MAGNET, R_ROLE, R_STATUS, R_TH, R_V, R_W, R_X, R_Y
from roleswitch_robot.files import atomic_path

from . import world_layout
from .state import Worlds
from .world_layout import K_ACTIVE, K_X, K_Y, M_CARRIER, M_STATE, M_X, M_Y, N_W

W_NAMES = tuple(next((n[2:].lower() for n, v in vars(world_layout).items()
                      if n.startswith("W_") and not n.startswith("WP_") and v == k), f"w{k}") for k in range(N_W))

ROBOT_FIELDS = (("x", R_X), ("y", R_Y), ("heading", R_TH), ("v", R_V), ("omega", R_W), ("status", R_STATUS),
                ("role", R_ROLE), ("holding", R_HOLDING), ("magnet", R_MAGNET))
MINE_FIELDS = (("x", M_X), ("y", M_Y), ("state", M_STATE), ("carrier", M_CARRIER))
MARKER_FIELDS = (("x", K_X), ("y", K_Y), ("active", K_ACTIVE))
PARTS = ("robots", "world", "mines", "markers", "hazards")


class TraceError(ValueError):
    """A trace file is missing, malformed or of another shape; the message names the file."""


def world_rows(worlds: Worlds, b: int = 0) -> dict[str, np.ndarray]:
    """World b's state now, by part (see the module doc)."""
    return {"robots": worlds.R[b][:, [c for _, c in ROBOT_FIELDS]].copy(),
            "world": worlds.W[b].copy(),
            "mines": worlds.M[b][:, [c for _, c in MINE_FIELDS]].copy(),
            "markers": worlds.K[b][:, [c for _, c in MARKER_FIELDS]].copy(),
            "hazards": worlds.H[b].copy()}


def digest_of(rows: dict[str, np.ndarray]) -> str:
    h = hashlib.blake2b(digest_size=12)
    for part in PARTS:
        h.update(np.ascontiguousarray(rows[part]).tobytes())
    return h.hexdigest()


class RunDigest:
    """A run's state digest (world_sim's summary.json `state_digest`, the engine twin's):
    a hash over every iteration's digest_of, in order."""

    def __init__(self) -> None:
        self._h = hashlib.blake2b(digest_size=12)

    def add(self, iteration_digest: str) -> None:
        self._h.update(bytes.fromhex(iteration_digest))

    def add_world(self, worlds: Worlds, b: int = 0) -> None:
        self.add(digest_of(world_rows(worlds, b)))

    def hexdigest(self) -> str:
        return self._h.hexdigest()


@dataclass
class Trace:
    """The state after every iteration of one run (row t: after iteration t + 1) and the
    run's description (map, robots, seed, what decided, ...)."""
    rows: dict[str, list[np.ndarray]]
    meta: dict

    @classmethod
    def new(cls, **meta) -> Trace:
        return cls({p: [] for p in PARTS}, dict(meta))

    def record(self, worlds: Worlds, b: int = 0) -> str:
        """Append world b's state; returns its digest."""
        rows = world_rows(worlds, b)
        for p in PARTS:
            self.rows[p].append(rows[p])
        return digest_of(rows)

    def run_digest(self) -> str:
        """The run digest of this trace's iterations (RunDigest)."""
        d = RunDigest()
        for t in range(len(self)):
            d.add(digest_of({p: rows[t] for p, rows in self.rows.items()}))
        return d.hexdigest()

    def __len__(self) -> int:
        return len(self.rows["world"])

    def arrays(self) -> dict[str, np.ndarray]:
        return {p: np.array(v) for p, v in self.rows.items()}

    def save(self, path: str | Path) -> None:
        import json
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez_compressed(tmp, meta=np.array(json.dumps(self.meta, sort_keys=True)), **self.arrays())

    @classmethod
    def load(cls, path: str | Path) -> Trace:
        import json
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [p for p in (*PARTS, "meta") if p not in z.files]
                if missing:
                    raise TraceError(f"{path}: not a roleswitch trace (no '{missing[0]}' array)")
                rows = {p: list(z[p]) for p in PARTS}
                meta = json.loads(str(z["meta"]))
        except (OSError, ValueError) as e:
            if isinstance(e, TraceError):
                raise
            raise TraceError(f"{path}: cannot read a trace: {e}") from None
        return cls(rows, meta)


@dataclass(frozen=True)
class Divergence:
    iteration: int        # the first iteration after which the states differ
    part: str             # robots, world, mines, markers, hazards
    index: int            # robot / mine / marker number (0-based; -1 for the world's scalars)
    field: str
    a: float
    b: float

    def __str__(self) -> str:
        who = {"robots": f"robot{self.index + 1}", "mines": f"mine {self.index}", "markers": f"marker {self.index}",
               "hazards": f"robot{self.index + 1}", "world": "world"}[self.part]
        return (f"runs part after iteration {self.iteration}: {who} {self.field}: {self.a!r} vs {self.b!r} "
                f"(difference {self.b - self.a:.3g})")


def _field_name(part: str, col: int) -> str:
    names = {"robots": [n for n, _ in ROBOT_FIELDS], "mines": [n for n, _ in MINE_FIELDS],
             "markers": [n for n, _ in MARKER_FIELDS], "hazards": None, "world": list(W_NAMES)}[part]
    return "next hazard" if names is None else names[col]


def first_divergence(a: Trace, b: Trace) -> Divergence | None:
    """Where traces a and b first differ (bit for bit), or None when they are equal over
    the iterations both have; a run that ended earlier parts at its end."""
    A, B = a.arrays(), b.arrays()
    n = min(len(a), len(b))
    for t in range(n):
        for part in PARTS:
            x, y = A[part][t], B[part][t]
            if x.shape != y.shape:
                return Divergence(t + 1, part, -1, f"shape {x.shape} vs {y.shape}", float("nan"), float("nan"))
            neq = np.flatnonzero((x != y).ravel() & ~(np.isnan(x) & np.isnan(y)).ravel())
            if neq.size:
                flat = int(neq[0])
                if x.ndim == 1:
                    idx, col = (-1, flat) if part == "world" else (flat, 0)
                else:
                    idx, col = divmod(flat, x.shape[1])
                return Divergence(t + 1, part, idx, _field_name(part, col), float(x.ravel()[flat]),
                                  float(y.ravel()[flat]))
    if len(a) != len(b):
        return Divergence(n + 1, "world", -1, "iterations (one run ended)", float(len(a)), float(len(b)))
    return None
