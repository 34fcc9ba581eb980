"""numba decorators of the world's compiled modules: the core's, cached under a hash that
also covers these modules (see roleswitch_robot.core.jit)."""
from __future__ import annotations

from pathlib import Path

from roleswitch_robot.core.jit import scoped

_HERE = Path(__file__).resolve().parent
COMPILED = tuple(_HERE / f for f in ("world_jit.py", "world_layout.py", "geometry.py", "sensing.py", "casualties.py", "enemy.py",
                                        "rules.py", "driver.py", "camera_sensor.py", "decisions.py"))
njit, njit_once = scoped(*COMPILED)

__all__ = ["COMPILED", "njit", "njit_once"]
