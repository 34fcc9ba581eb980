"""The four perceptual triggers of PAPER §3.

detect_enemy / detect_dead: an object of that kind within detect_range (30 m).
is_invasion / is_dieoff: sum_i 10000/d_i^2 over the detected objects of that kind exceeds
10000/safety_margin^2 — one object closer than safety_margin is enough, and so are many
farther ones. The sums run over detected objects only, so is_invasion => detect_enemy and
is_dieoff => detect_dead hold by construction.
"""
from __future__ import annotations

import numpy as np

from .jit import njit
from .params import P_SAFETY_MARGIN
from .percept import DD_COUNT, DD_SUM, EN_COUNT, EN_SUM
from .states import trigger_bits


@njit
def threshold(params: np.ndarray) -> float:
    sm = params[P_SAFETY_MARGIN]
    return 10000.0 / (sm * sm)


@njit
def detect_enemy(p: np.ndarray) -> bool:
    return p[EN_COUNT] > 0.0


@njit
def detect_dead(p: np.ndarray) -> bool:
    return p[DD_COUNT] > 0.0


@njit
def is_invasion(p: np.ndarray, params: np.ndarray) -> bool:
    return p[EN_COUNT] > 0.0 and p[EN_SUM] > threshold(params)


@njit
def is_dieoff(p: np.ndarray, params: np.ndarray) -> bool:
    return p[DD_COUNT] > 0.0 and p[DD_SUM] > threshold(params)


@njit
def trigger_bits_of(p: np.ndarray, params: np.ndarray) -> int:
    """The four triggers of percept p as the trigger bits of a state index (states.trigger_bits)."""
    return trigger_bits(detect_enemy(p), is_invasion(p, params), detect_dead(p), is_dieoff(p, params))
