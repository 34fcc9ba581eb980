"""numba settings of the world's compiled modules: the core's decorators, cached under a
hash that also covers these modules (see roleswitch_robot.core.jit). Import it before
decorating anything in world/."""
from __future__ import annotations

from pathlib import Path

from roleswitch_robot.core.jit import njit, njit_once, set_cache_scope

_HERE = Path(__file__).resolve().parent
COMPILED = tuple(_HERE / f for f in ("jit.py", "layout.py", "geometry.py", "sensing.py", "casualties.py", "enemy.py",
                                        "rules.py", "driver.py", "camera_sensor.py", "decisions.py"))
set_cache_scope(*COMPILED)

__all__ = ["COMPILED", "njit", "njit_once", "set_cache_scope"]
