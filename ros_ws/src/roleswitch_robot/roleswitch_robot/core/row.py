"""A robot's rows by name, for code outside the kernels (the nodes, the ROS adapters).

The compiled core reads a robot's state row and parameter row by index constant
(core.layout R_*, core.params P_*); a node holds the same arrays and reads and writes them
through these views instead: `RobotRow(r).fsa` is `r[R_FSA]`, `ParamRow(p).learning` is
`p[P_LEARNING]`, `PerceptRow(p).en_sum` is `p[EN_SUM]`. The attribute names are generated from the constants (R_QL_EXPLORATION_RATE ->
`ql_exploration_rate`; P_EXPLORATION_RATE -> `exploration_rate`, RobotParams' own field names), so a
slot added to a layout is at once a name here, and nothing outside the core has to know
a column (tests/test_vocabulary.py checks that nothing does).
"""
from __future__ import annotations

import numpy as np

from . import layout, params, percept


class _Row:
    __slots__ = ("array",)

    def __init__(self, array: np.ndarray) -> None:
        self.array = array

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={self.array[i]:g}' for k, i in self._slots.items())})"


def _named(cls: type, module, prefixes: tuple[str, ...], count: str, strip: bool) -> type:
    slots = {(name.split("_", 1)[1] if strip else name).lower(): value for name, value in vars(module).items()
             if name.startswith(prefixes) and name.isupper() and isinstance(value, int)
             and value < getattr(module, count)}

    def prop(i: int) -> property:
        def get(self) -> float:
            return float(self.array[i])

        def put(self, value: float) -> None:
            self.array[i] = value
        return property(get, put)

    for name, i in slots.items():
        setattr(cls, name, prop(i))
    cls._slots = dict(sorted(slots.items(), key=lambda kv: kv[1]))
    return cls


class RobotRow(_Row):
    """A robot's state row (N_ROBOT floats, core.layout) by name: .x .y .th .status .role
    .fsa .holding .magnet .marker_cmd ... .ql_exploration_rate .ev_delivered ... (R_<NAME> -> name)."""
    __slots__ = ()


class ParamRow(_Row):
    """A robot's parameter row (N_PARAMS floats, core.params) by RobotParams field name."""
    __slots__ = ()


class PerceptRow(_Row):
    """A robot's percept of one iteration (N_PERCEPT floats, core.percept) by name: .en_count
    .en_sum .dd_sum .mi_range ... (EN_SUM -> en_sum)."""
    __slots__ = ()


_named(RobotRow, layout, ("R_",), "N_ROBOT", strip=True)
_named(ParamRow, params, ("P_",), "N_PARAMS", strip=True)
_named(PerceptRow, percept, ("EN_", "DD_", "MI_", "MK_", "BA_", "RB_", "OB_"), "N_PERCEPT", strip=False)
