"""Run batches of worlds to the end and read out the paper's metric and counters."""
from __future__ import annotations

import numpy as np

from roleswitch_robot.core.layout import R_ROLE_T0

from .layout import (
    W_CLEARED,
    W_DEATHS,
    W_DELIVERED,
    W_DONE,
    W_INTERCEPTS,
    W_ITER,
    W_KILLS,
    W_MARKERS_PLACED,
    W_REPAIRS,
    W_RESULT,
    W_STUCK,
)
from .state import Worlds

CHUNK = 2000  # iterations per kernel call: small enough for a responsive progress bar


def run_to_end(worlds: Worlds, progress=None) -> None:
    """Step until every world is done (cleared, all dead, or the cap)."""
    while not (worlds.W[:, W_DONE] > 0.0).all():
        before = worlds.W[:, W_ITER].sum()
        worlds.step(CHUNK)
        if progress is not None:
            progress(int(worlds.W[:, W_ITER].sum() - before))


def results(worlds: Worlds) -> list[dict]:
    """One dict per world: the metric and what happened."""
    out = []
    for b in range(worlds.B):
        w = worlds.W[b]
        role_t = worlds.R[b, :, R_ROLE_T0:R_ROLE_T0 + 3].sum(axis=0)
        out.append({
            "world": int(worlds.world_ids[b]),
            "iterations": int(w[W_RESULT]),
            "steps": int(w[W_ITER]),
            "cleared": bool(w[W_CLEARED] > 0),
            "mines_delivered": int(w[W_DELIVERED]),
            "deaths": int(w[W_DEATHS]),
            "kills": int(w[W_KILLS]),
            "stuck": int(w[W_STUCK]),
            "repairs": int(w[W_REPAIRS]),
            "intercepts": int(w[W_INTERCEPTS]),
            "markers_placed": int(w[W_MARKERS_PLACED]),
            "role_share": [float(x) for x in role_t / max(1.0, role_t.sum())],
        })
    return out


def metric(worlds: Worlds) -> np.ndarray:
    return worlds.W[:, W_RESULT].astype(np.int64)
