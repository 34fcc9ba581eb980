"""What each robot's triggers were, beside what the engine's geometric sensor and (for a
camera model the camera sensor is measured for) its camera sensor give in the same world
state: world_sim keeps them per iteration when it writes a trace (no ROS here).
`experiments transfer` reads them for the camera's per-trigger precision and recall."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from roleswitch_robot.core.percept import fold_blobs, new_percept
from roleswitch_robot.core.triggers import trigger_bits_of
from roleswitch_robot.files import atomic_path

from ..world.state import Worlds

UNKNOWN = -1     # no triggers message of that robot and iteration (or the robot was dead)


def triggers_path(trace_path: str | Path) -> Path:
    """The trigger log beside a trace: run.npz -> run.triggers.npz."""
    p = Path(trace_path)
    return p.with_name(p.stem + ".triggers.npz")


class TriggerLog:
    def __init__(self, n_robots: int, params: np.ndarray) -> None:
        self.n, self.params = n_robots, params
        self.geometric: dict[int, list[int]] = {}
        self.camera_sensor: dict[int, list[int]] = {}
        self.robots: dict[int, list[int]] = {}

    def world(self, k: int, worlds: Worlds, b: int, camera_wp: np.ndarray | None = None) -> None:
        """Iteration k's world state (its sensors are being sent): every live robot's bits
        from the engine's geometric sensor and, with `camera_wp` (a world parameter row with
        the camera sensor on), from the camera sensor."""
        self.geometric[k] = self._bits(worlds, b, None)
        if camera_wp is not None:
            self.camera_sensor[k] = self._bits(worlds, b, camera_wp)

    def _bits(self, worlds: Worlds, b: int, wp: np.ndarray | None) -> list[int]:
        alive = worlds.alive(b)
        row = []
        for i in range(self.n):
            if not alive[i]:
                row.append(UNKNOWN)
                continue
            p = new_percept()
            fold_blobs(p, worlds.blobs_seen(b, i, wp).tolist(), self.params)
            row.append(int(trigger_bits_of(p, self.params)))
        return row

    def robot(self, i: int, k: int, bits: int) -> None:
        self.robots.setdefault(k, [UNKNOWN] * self.n)[i] = bits

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ks = np.array(sorted(self.geometric), dtype=np.int64)
        geo = np.array([self.geometric[k] for k in ks], dtype=np.int64).reshape(-1, self.n)
        rob = np.array([self.robots.get(int(k), [UNKNOWN] * self.n) for k in ks], dtype=np.int64).reshape(-1, self.n)
        return ks, geo, rob

    def save(self, path: str | Path) -> None:
        ks, geo, rob = self.arrays()
        extra = {}
        if self.camera_sensor:
            extra["camera_sensor"] = np.array([self.camera_sensor.get(int(k), [UNKNOWN] * self.n) for k in ks],
                                              dtype=np.int64).reshape(-1, self.n)
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez_compressed(tmp, iteration=ks, geometric=geo, robot=rob, **extra)
