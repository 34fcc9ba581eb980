"""Compile (or load from the on-disk cache) every core function the ROS nodes call, so a
node started afterwards answers at once instead of compiling first.

    python -m roleswitch_sim.tools.warmup          # the node kernels
    python -m roleswitch_sim.tools.warmup --all    # and the fast engine with the camera sensor's own functions,
                                                   # in a second process at the same time, then the engine
                                                   # with outside decisions (envs/)

numba compiles on one core, so `--all` compiles both at once on two cores. Times on a
cold cache here are in docs/PERFORMANCE.md (compile time). scripts/test.sh runs it
before pytest.
"""
from __future__ import annotations

import time

import numpy as np

from roleswitch_robot.core.roles import N_ROLES
from roleswitch_robot.core.states import N_STATES

from ..world.engine_load import COLD_ENGINE, COLD_NODES, warm_engine


def warm() -> float:
    """The robot's node kernels (roleswitch_robot.warm) and world_sim's own calls."""
    t0 = time.perf_counter()
    from roleswitch_robot.core.teams import homogeneous_team
    from roleswitch_robot.warm import warm_kernels

    from ..world.maps import load_map
    from ..world.state import Worlds
    warm_kernels()
    w = Worlds(load_map("lab"), homogeneous_team(2), 1, 1)
    w.sonar(0)
    w.apply_rules(0)
    w.blobs_seen(0, 0)                  # geometric perception (a minute to compile on its own)
    return time.perf_counter() - t0


def warm_camera_sensor() -> float:
    """The camera sensor's functions that tools and tests call one by one (pole_curve,
    the calibration): compiled apart from the engine's step, which inlines them."""
    t0 = time.perf_counter()
    from roleswitch_robot.vision import Camera, load_palette

    from ..world.camera_sensor import _span, band_rows, camera_sensor, implied_width, painted_size, read_range
    wp = camera_sensor("ideal", Camera(), load_palette()).row()
    _span(4.0, 0.5, 0.1, wp)
    band_rows(4.0, wp)
    implied_width(4.0, wp)
    painted_size(4.0, 0.5, wp)
    read_range(4.0, 4.0, wp)
    return time.perf_counter() - t0


def warm_robot_step() -> float:
    t0 = time.perf_counter()
    from roleswitch_robot.core import rng
    from roleswitch_robot.core.layout import VISITED_CELLS, new_robot_row
    from roleswitch_robot.core.params import RobotParams
    from roleswitch_robot.core.percept import percept_from_blobs
    from roleswitch_robot.core.robot import robot_step
    from roleswitch_robot.core.teams import QLEARN
    params = RobotParams().array()
    r = new_robot_row(1.0, 1.0, 0.0, 0, QLEARN)
    robot_step(r, percept_from_blobs([], [], params), np.zeros((N_STATES, N_ROLES)),
               np.zeros((VISITED_CELLS, VISITED_CELLS), np.uint16), params, rng.stream_states(1, [1, 2]), 0, 1)
    return time.perf_counter() - t0


def warm_decisions() -> float:
    """The engine with outside decisions (world/decisions.py, envs/): lab worlds to their
    first decision and one step on; seconds taken."""
    t0 = time.perf_counter()
    from ..envs.batched import RoleSwitchBatch
    for worlds in (1, 2):            # one world steps on this thread, more in parallel
        b = RoleSwitchBatch(map="lab", worlds=worlds, seed=1, max_iterations=5)
        b.reset()
        b.step(np.zeros((worlds, b.N), np.int64))
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    import subprocess
    import sys
    argv = sys.argv[1:] if argv is None else argv
    if argv not in ([], ["--all"], ["--engine"]):
        print("usage: python -m roleswitch_sim.tools.warmup [--all | --engine]", file=sys.stderr)
        return 2
    if argv == ["--engine"]:
        print(f"warmup: engine ready in {warm_engine():.1f} s", flush=True)
        print(f"warmup: the camera sensor's own functions ready in {warm_camera_sensor():.1f} s", flush=True)
        return 0
    engine = subprocess.Popen([sys.executable, "-m", "roleswitch_sim.tools.warmup", "--engine"]) if argv else None
    try:
        print(f"warmup: loading or compiling the node kernels (cold cache: {COLD_NODES})"
              + (f" and the engine ({COLD_ENGINE}, in a second process)" if engine else ""), flush=True)
        print(f"warmup: node kernels ready in {warm():.1f} s", flush=True)
        if engine is not None:
            print(f"warmup: robot_step ready in {warm_robot_step():.1f} s", flush=True)
            print(f"warmup: the engine with outside decisions (envs) ready in {warm_decisions():.1f} s", flush=True)
            return engine.wait()
    finally:
        if engine is not None and engine.poll() is None:
            engine.terminate()
            engine.wait()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
