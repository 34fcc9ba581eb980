"""Slot numbers for a row layout, in the order the slots are declared.

A layout module declares its slots one after the other, `R_X, R_Y, R_TH = row(3)`, and
the numbers follow from that order: no slot is numbered by hand, none can be given twice,
and inserting one renumbers those after it (the compiled kernels read the constants at
compile time, and the numba cache is keyed by these files). `row.count` is the row's width.
"""
from __future__ import annotations


class Slots:
    """Hands out the next n slot numbers of a row: an int for one, a tuple for several."""

    def __init__(self) -> None:
        self.count = 0

    def __call__(self, n: int = 1) -> int | tuple[int, ...]:
        first = self.count
        self.count += n
        return first if n == 1 else tuple(range(first, first + n))
