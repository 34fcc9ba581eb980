"""vision_agreement: do triggers from camera images agree with triggers from the world's
geometric blob list?

    ros2 run roleswitch_sim vision_agreement [--map lab] [--team homogeneous] [--size 2]
        [--iterations 20000] [--every 10] [--width 320 --height 240] [--seed 1] [--runs 4]

Runs worlds whose geometric sensor has the camera's field of view; every --every
iterations, for every live robot, computes the four triggers (1) from the geometric blob
list the engine uses and (2) from BarcodeDetector on that robot's rendered camera image,
and counts the robot-iterations where all four agree. Disagreements are listed by cause,
and each missed detect_enemy / detect_dead by where the nearest such pole stood (beyond
FAR, at the frame's edge, or neither).
"""
from __future__ import annotations

import argparse
import collections
import sys

import numpy as np

from roleswitch_robot.core.percept import KIND_ENEMY, KIND_ROBOT_DEAD, percept_from_blobs
from roleswitch_robot.core.teams import parse_team
from roleswitch_robot.core.triggers import trigger_bits_of
from roleswitch_robot.vision import BarcodeDetector, Camera, detections_to_blobs, load_palette

from ...world.maps import VISITED_MAPS, load_map
from ...world.state import Worlds
from ..camera_model import CameraModel, preset
from ..render import SENSOR_NOISE, Effects, Renderer, render_robot_view

TRIGGERS = ("detect_enemy", "is_invasion", "detect_dead", "is_dieoff")
POLE_OF = {"detect_enemy": KIND_ENEMY, "detect_dead": KIND_ROBOT_DEAD}   # the pole a detect_* miss failed to see
FAR = 20.0          # [m] a pole this far is drawn ~2-3 px per band at 320 x 240
EDGE = 0.1          # [rad] a pole this close to the frame's edge may be cut by it


def geometric_blobs(w: Worlds, b: int, i: int) -> list[tuple[int, float, float, float]]:
    """Robot i's geometric blob list in world b: (kind, bearing [rad], range [m], id)."""
    kind, fx, fy, r, ids = w.blobs_seen(b, i).T
    return list(zip(kind.astype(int).tolist(), np.arctan2(fy, fx).tolist(), r.tolist(), ids.tolist()))


def agreement(map_name: str, team: str, size: int, iterations: int, every: int, camera: Camera, seed: int,
              runs: int = 1, noise: float = SENSOR_NOISE, model: CameraModel | None = None,
              visited_map: str = "arena") -> dict:
    """Sampled over `runs` runs (world ids 0..runs-1 of `seed`), each up to `iterations`
    iterations; `model`: the camera's degradations (default ideal); `visited_map`
    "literal": robots blind to the arena's walls (the scenes before the searching-stall
    fix; they explore otherwise, so they meet other scenes)."""
    spec = load_map(map_name)
    robots = spec.robot_params(visited_map)
    pal = load_palette()
    ren = Renderer(pal, camera, Effects(noise_sigma=noise, seed=seed), model)
    det = BarcodeDetector(pal)
    agree = total = 0
    wrong: collections.Counter = collections.Counter()
    places: collections.Counter = collections.Counter()
    done = 0
    for run in range(runs):
        w = Worlds(spec, parse_team(team, size), 1, seed=seed, world_ids=[run], fov=camera.hfov,
                   max_iterations=iterations, params=robots)
        a, t = _sample_run(w, every, ren, det, camera, wrong, places)
        agree, total, done = agree + a, total + t, done + int(w.iteration[0])
    return {"map": map_name, "samples": total, "agree": agree, "rate": agree / max(1, total),
            "disagreements": dict(wrong), "missed_poles": dict(places), "iterations": done}


def _place(blobs: list[tuple[int, float, float, float]], kind: int, hfov: float) -> str:
    """Where the nearest geometric pole of `kind` stood: far, at the frame's edge, or neither."""
    _, bearing, rng, _ = min((b for b in blobs if b[0] == kind), key=lambda b: b[2])
    if rng > FAR:
        return f"beyond {FAR:g} m"
    if abs(bearing) > hfov / 2 - EDGE:
        return f"within {EDGE:g} rad of the frame's edge"
    return "nearer and inside the frame"


def _sample_run(w: Worlds, every: int, ren: Renderer, det: BarcodeDetector, camera: Camera,
                wrong: collections.Counter, places: collections.Counter) -> tuple[int, int]:
    agree = total = 0
    b = 0
    while not w.done[b]:
        w.step(every)
        alive = w.alive(b)
        for i in range(w.N):
            if not alive[i]:
                continue
            params = w.robot_parameters(b, i)
            blobs = geometric_blobs(w, b, i)
            geo = trigger_bits_of(percept_from_blobs(blobs, [], params), params)
            img = render_robot_view(ren, w, b, i)
            vis = trigger_bits_of(percept_from_blobs(detections_to_blobs(det.detect(img, camera)), [], params), params)
            total += 1
            if geo == vis:
                agree += 1
            else:
                for t, name in enumerate(TRIGGERS):
                    bit = 1 << (3 - t)
                    if geo & bit != vis & bit:
                        wrong[f"{name} {'missed' if geo & bit else 'extra'}"] += 1
                        if geo & bit and name in POLE_OF:
                            places[_place(blobs, POLE_OF[name], camera.hfov)] += 1
    return agree, total


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="vision_agreement", description=__doc__.split("\n")[0])
    ap.add_argument("--map", default="lab")
    ap.add_argument("--team", default="homogeneous")
    ap.add_argument("--size", type=int, default=None, help="team size (default: 2 in lab, 6 elsewhere)")
    ap.add_argument("--iterations", type=int, default=20000)
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--runs", type=int, default=4, help="runs sampled (one world each)")
    ap.add_argument("--camera-model", default="", help="a degraded camera (camera_model.WORST name, e.g. real_camera)")
    ap.add_argument("--visited-map", default="arena", choices=VISITED_MAPS,
                    help="literal: robots blind to the arena's walls, the scenes before the searching-stall fix")
    a = ap.parse_args(argv)
    try:
        model = preset(a.camera_model)
    except ValueError as e:
        ap.error(f"--camera-model: {e}")
    size = a.size or (2 if a.map == "lab" else 6)
    res = agreement(a.map, a.team, size, a.iterations, a.every, Camera(width=a.width, height=a.height), a.seed,
                    a.runs, model=model, visited_map=a.visited_map)
    print(f"{res['map']}: {a.team} team of {size} ({a.visited_map} visited map), "
          f"camera {a.width}x{a.height} ({a.camera_model or 'ideal'}), "
          f"{a.runs} runs, "
          f"{res['iterations']} iterations, "
          f"every {a.every}: triggers agree on {res['agree']} of {res['samples']} robot-iterations "
          f"({res['rate']:.2%}); disagreements: {res['disagreements'] or 'none'}"
          + (f"; the detect_* misses' nearest pole: {res['missed_poles']}" if res["missed_poles"] else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
