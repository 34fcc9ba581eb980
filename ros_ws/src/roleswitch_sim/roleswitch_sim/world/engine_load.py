"""Load the fast engine's compiled step in this process (compiling it on a cold cache),
so that a run's clock, a worker's first task or a benchmark do not pay for it."""
from __future__ import annotations

import time

# what a cold compile takes (docs/PERFORMANCE.md §5, §6): the engine 38 s, the node kernels
# 26 s on a quiet machine of this project's kind
COLD_ENGINE = "30 s to 1 min"
COLD_NODES = "15 to 30 s"


def engine_loaded() -> bool:
    """The engine's step is compiled or loaded in this process (numba's record of it: the
    step's signatures; never, with NUMBA_DISABLE_JIT, where there is nothing to load)."""
    from .driver import step_worlds
    return bool(getattr(step_worlds, "signatures", ()))


def warm_engine() -> float:
    """Step a 2-robot lab world twice (Worlds.step: the whole engine); seconds taken."""
    t0 = time.perf_counter()
    from roleswitch_robot.compile_setup import set_up
    from roleswitch_robot.core.teams import homogeneous_team
    set_up()

    from .maps import load_map
    from .state import Worlds
    Worlds(load_map("lab"), homogeneous_team(2), 1, 1).step(2)
    return time.perf_counter() - t0
