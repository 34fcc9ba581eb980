"""vision_agreement: do triggers from camera images agree with triggers from the world's
geometric blob list, and with the engine's camera sensor?

    ros2 run roleswitch_sim vision_agreement [--map lab] [--team homogeneous] [--size 2]
        [--iterations 20000] [--every 10] [--width 320 --height 240] [--seed 1] [--runs 4]
        [--camera-model NAME] [--sensor fov|camera]

Runs worlds whose robots perceive with the camera's field of view (`--sensor fov`, the
default) or with the engine's camera sensor for the same camera model (`--sensor camera`,
world/camera_sensor.py); every --every iterations, for every live robot, computes the four
triggers (1) from the geometric blob list (the camera's field of view, nothing else),
(2) from the engine's camera sensor and (3) from BarcodeDetector on that robot's rendered
camera image, all in the same world state. It counts the robot-iterations where (1) and
(3) agree on all four, lists the disagreements by cause, and each missed detect_enemy /
detect_dead by where the nearest such pole stood (beyond FAR, at the frame's edge, or
neither); and per trigger, the camera sensor's precision and recall against the camera
path (the calibration), and the camera path's recall against the geometric truth.
"""
from __future__ import annotations

import argparse
import collections
import dataclasses
import sys

import numpy as np

from roleswitch_robot.core.percept import KIND_ENEMY, KIND_ROBOT_DEAD, percept_from_blobs
from roleswitch_robot.core.states import DD_BIT, DE_BIT, ID_BIT, II_BIT
from roleswitch_robot.core.teams import parse_team
from roleswitch_robot.core.triggers import trigger_bits_of
from roleswitch_robot.vision import BarcodeDetector, Camera, detections_to_blobs, load_palette

from ...experiments.protocol.stats import wilson
from ...world.camera_sensor import CAMERA_SENSOR_FILE, camera_sensor, without_camera
from ...world.maps import DEAD_LOADS, VISITED_MAPS, load_map
from ...world.state import Worlds
from ..camera_model import CameraModel, preset
from ..render import SENSOR_NOISE, Effects, Renderer, render_robot_view

TRIGGER_BITS = {"detect_enemy": DE_BIT, "is_invasion": II_BIT, "detect_dead": DD_BIT, "is_dieoff": ID_BIT}
TRIGGERS = tuple(TRIGGER_BITS)
POLE_OF = {"detect_enemy": KIND_ENEMY, "detect_dead": KIND_ROBOT_DEAD}   # the pole a detect_* miss failed to see
FAR = 20.0          # [m] a pole this far is drawn ~2-3 px per band at 320 x 240
EDGE = 0.1          # [rad] a pole this close to the frame's edge may be cut by it


def geometric_blobs(w: Worlds, b: int, i: int, wp: np.ndarray | None = None) -> list[tuple[int, float, float, float]]:
    """Robot i's geometric blob list in world b: (kind, bearing [rad], range [m], id)."""
    kind, fx, fy, r, ids = w.blobs_seen(b, i, wp).T
    return list(zip(kind.astype(int).tolist(), np.arctan2(fy, fx).tolist(), r.tolist(), ids.tolist()))


def agreement(map_name: str, team: str, size: int, iterations: int, every: int, camera: Camera, seed: int,
              runs: int = 1, noise: float = SENSOR_NOISE, model: CameraModel | None = None,
              visited_map: str = "arena", model_name: str = "", sensor: str = "fov", dead_load: str = "keep",
              limits: str | None = None, detector_floor: float = 0.0) -> dict:
    """Sampled over `runs` runs (world ids 0..runs-1 of `seed`), each up to `iterations`
    iterations; `model`: the camera's degradations (default: preset(model_name), ideal);
    `visited_map` "literal": robots blind to the arena's walls (the scenes before the
    searching-stall fix; they explore otherwise, so they meet other scenes); `sensor`
    "camera": the robots perceive with the engine's camera sensor (else the field of view);
    `dead_load`: the map's rule for a dead carrier's mine (world.maps.DEAD_LOADS); `limits`:
    another file of the camera sensor's limits (default world/camera_sensor.yaml);
    `detector_floor`: the detector's min_width_px (0: none, as blob_detector by default)."""
    if sensor not in SENSORS:
        raise ValueError(f"sensor must be one of {', '.join(SENSORS)}, got {sensor!r}")
    spec = dataclasses.replace(load_map(map_name), dead_load=dead_load)
    robots = spec.robot_params(visited_map)
    pal = load_palette()
    model = model if model is not None else preset(model_name)
    ren = Renderer(pal, camera, Effects(noise_sigma=noise, seed=seed), model)
    det = BarcodeDetector(pal, read_cut_ends=True, min_width_px=detector_floor)   # as blob_detector reads
    cam_sensor = camera_sensor(model_name or "ideal", camera, pal, path=limits or CAMERA_SENSOR_FILE)
    tally = Tally()
    done = 0
    for run in range(runs):
        w = Worlds(spec, parse_team(team, size), 1, seed=seed, world_ids=[run], fov=camera.hfov,
                   max_iterations=iterations, params=robots, camera_sensor=cam_sensor if sensor == "camera" else None)
        _sample_run(w, every, ren, det, camera, cam_sensor, tally, pal.radius)
        done += int(w.iteration[0])
    return {"map": map_name, "samples": tally.total, "agree": tally.agree, "rate": tally.agree / max(1, tally.total),
            "disagreements": dict(tally.wrong), "missed_poles": dict(tally.places), "iterations": done,
            "calibration": tally.scores("sensor"), "camera_recall": tally.scores("geometric"),
            "causes": {f"{t}: {c}": n for (t, c), n in sorted(tally.causes.items())}}


SENSORS = ("fov", "camera")


@dataclasses.dataclass
class Tally:
    """Counts over the samples: all four geometric and camera triggers equal (agree of
    total), and per trigger the confusion of the camera sensor and of the geometry
    against the camera path: {"sensor"|"geometric": {trigger: [both, only it, only the camera]}}."""
    total: int = 0
    agree: int = 0
    wrong: collections.Counter = dataclasses.field(default_factory=collections.Counter)
    places: collections.Counter = dataclasses.field(default_factory=collections.Counter)
    causes: collections.Counter = dataclasses.field(default_factory=collections.Counter)   # (trigger, cause)
    confusion: dict = dataclasses.field(default_factory=lambda: {k: {t: [0, 0, 0] for t in TRIGGERS}
                                                                 for k in ("sensor", "geometric")})

    def count(self, which: str, predicted: int, camera: int) -> None:
        for name, bit in TRIGGER_BITS.items():
            p, c = bool(predicted & bit), bool(camera & bit)
            if p or c:
                self.confusion[which][name][0 if p and c else (1 if p else 2)] += 1

    def scores(self, which: str) -> dict[str, dict]:
        """Per trigger: precision (of `which`'s 1s, the camera's too) and recall (of the
        camera's 1s, `which`'s too), each with its Wilson 95 % interval."""
        out = {}
        for name, (both, only_p, only_c) in self.confusion[which].items():
            out[name] = {"both": both, "only_predicted": only_p, "only_camera": only_c,
                         "precision": both / max(1, both + only_p), "precision_ci": wilson(both, both + only_p),
                         "recall": both / max(1, both + only_c), "recall_ci": wilson(both, both + only_c)}
        return out


def _place(blobs: list[tuple[int, float, float, float]], kind: int, hfov: float) -> str:
    """Where the nearest geometric pole of `kind` stood: far, at the frame's edge, or neither."""
    _, bearing, rng, _ = min((b for b in blobs if b[0] == kind), key=lambda b: b[2])
    if rng > FAR:
        return f"beyond {FAR:g} m"
    if abs(bearing) > hfov / 2 - EDGE:
        return f"within {EDGE:g} rad of the frame's edge"
    return "nearer and inside the frame"


def disagreement_cause(kind: int, sensed: bool, fov_blobs: list, sensor_blobs: list, camera_blobs: list,
                       min_width: float, camera: Camera, radius: float) -> str:
    """Why the camera sensor and the camera path differ on a detect_* trigger for poles of
    `kind`: what the field of view holds of that kind and which side sees one (widths in
    the image, Camera.width_px, against the sensor's min_pixels)."""
    seen = {name: any(b[0] == kind for b in blobs) for name, blobs in
            (("fov", fov_blobs), ("sensor", sensor_blobs), ("camera", camera_blobs))}
    if seen["sensor"] and seen["camera"]:
        return "both see one: its range differs across the trigger's threshold"
    if sensed:
        return "the camera misses one that the sensor keeps"
    if not seen["fov"]:
        return "the camera reads one where none is in view (a misdecode)"
    widths = [camera.width_px(radius, b[2], b[1]) for b in fov_blobs if b[0] == kind]
    if max(widths) < min_width:
        return "the camera reads one narrower than the sensor's min_pixels"
    return "the camera reads one that the sensor finds hidden, joined or at the frame's side"


def _sample_run(w: Worlds, every: int, ren: Renderer, det: BarcodeDetector, camera: Camera, cam_sensor,
                tally: Tally, radius: float) -> None:
    b = 0
    fov_wp = without_camera(w.wp)           # the field of view alone: the geometric truth
    sensor_wp = cam_sensor.row(w.wp)
    while not w.done[b]:
        w.step(every)
        alive = w.alive(b)
        for i in range(w.N):
            if not alive[i]:
                continue
            params = w.robot_parameters(b, i)
            blobs = geometric_blobs(w, b, i, fov_wp)
            geo = trigger_bits_of(percept_from_blobs(blobs, [], params), params)
            sensor_blobs = geometric_blobs(w, b, i, sensor_wp)
            sensed = trigger_bits_of(percept_from_blobs(sensor_blobs, [], params), params)
            img = render_robot_view(ren, w, b, i)
            camera_blobs = detections_to_blobs(det.detect(img, camera))
            vis = trigger_bits_of(percept_from_blobs(camera_blobs, [], params), params)
            tally.total += 1
            tally.count("sensor", sensed, vis)
            for name, bit in TRIGGER_BITS.items():
                if name in POLE_OF and sensed & bit != vis & bit:
                    tally.causes[name, disagreement_cause(POLE_OF[name], bool(sensed & bit), blobs, sensor_blobs,
                                                          camera_blobs, cam_sensor.min_pixels, camera, radius)] += 1
            tally.count("geometric", geo, vis)
            if geo == vis:
                tally.agree += 1
            else:
                for name, bit in TRIGGER_BITS.items():
                    if geo & bit != vis & bit:
                        tally.wrong[f"{name} {'missed' if geo & bit else 'extra'}"] += 1
                        if geo & bit and name in POLE_OF:
                            tally.places[_place(blobs, POLE_OF[name], camera.hfov)] += 1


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
    ap.add_argument("--dead-load", default="keep", choices=DEAD_LOADS,
                    help="what a robot that dies carrying does with its mine (the map's rule)")
    ap.add_argument("--sensor", default="fov", choices=SENSORS,
                    help="what the robots perceive with: the camera's field of view, or the engine's camera sensor")
    a = ap.parse_args(argv)
    try:
        model = preset(a.camera_model)
    except ValueError as e:
        ap.error(f"--camera-model: {e}")
    size = a.size or (2 if a.map == "lab" else 6)
    res = agreement(a.map, a.team, size, a.iterations, a.every, Camera(width=a.width, height=a.height), a.seed,
                    a.runs, model=model, visited_map=a.visited_map, model_name=a.camera_model, sensor=a.sensor,
                    dead_load=a.dead_load)
    print(f"{res['map']}: {a.team} team of {size} ({a.visited_map} visited map, dead carrier: {a.dead_load}, "
          f"robots sense with {a.sensor}), "
          f"camera {a.width}x{a.height} ({a.camera_model or 'ideal'}), "
          f"{a.runs} runs, "
          f"{res['iterations']} iterations, "
          f"every {a.every}: triggers agree on {res['agree']} of {res['samples']} robot-iterations "
          f"({res['rate']:.2%}); disagreements: {res['disagreements'] or 'none'}"
          + (f"; the detect_* misses' nearest pole: {res['missed_poles']}" if res["missed_poles"] else ""))
    print(calibration_table(res))
    return 0


def calibration_table(res: dict) -> str:
    """Per trigger: the camera sensor's precision and recall against the camera path, and
    the camera path's recall against the geometric truth (Wilson 95 % intervals)."""
    lines = [f"{'trigger':<13} {'camera 1s':>9}  {'sensor precision':>24}  {'sensor recall':>24}  "
             f"{'camera recall of geometry':>26}"]
    for name in TRIGGERS:
        c, g = res["calibration"][name], res["camera_recall"][name]
        cam_ones = c["both"] + c["only_camera"]
        geo_ones = g["both"] + g["only_predicted"]
        recall = g["both"] / max(1, geo_ones)
        lo, hi = wilson(g["both"], geo_ones)
        lines.append(f"{name:<13} {cam_ones:>9}  {c['precision']:>8.2%} [{c['precision_ci'][0]:.3f}, "
                     f"{c['precision_ci'][1]:.3f}]  {c['recall']:>8.2%} [{c['recall_ci'][0]:.3f}, "
                     f"{c['recall_ci'][1]:.3f}]  {recall:>8.2%} of {geo_ones:>5} [{lo:.3f}, {hi:.3f}]")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
