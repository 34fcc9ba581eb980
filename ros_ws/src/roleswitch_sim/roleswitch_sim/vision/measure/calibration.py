"""camera_calibration: the engine's camera sensor against the graph's camera path, per
trigger, camera and map — the calibration table.

    rs_run roleswitch_sim tools vision_calibration [--workers 2] [--dead-load keep]
        [--maps lab,map1] [--cameras ideal,real_camera] [--limits FILE] [--detector-floor PX]
        [--write-doc docs/PERFORMANCE.md [--section camera_calibration]]

Four vision_agreement runs with the robots sensing through the camera sensor (lab: 60
runs of a Q-learning pair from fresh tables, learning, up to 6,000 iterations each,
sampled every 2 — the hand-coded pair is never killed there, and a calibration needs dead
robots in sight; map 1: 2 runs of the hand-coded team of 6, 40,000 iterations each,
sampled every 20), for world_sim's ideal camera and the real-camera model. Per trigger: the camera sensor's precision and recall
against the camera path's triggers in the same world states, with Wilson 95 % intervals,
and the camera path's recall against the geometric truth (the field of view alone).
The goal is >= 97 % precision and recall for every trigger; the command exits 1 when a
cell with camera 1s misses it. `--write-doc` puts the table in the doc's
`camera_calibration` section (or `--section`). `--limits` runs the sensor with another
limits file (a written alternative to world/camera_sensor.yaml's measured limits);
`--detector-floor` runs the camera path with the detector refusing poles narrower than PX
(blob_detector's min_width_px: a written alternative; 0, the default, refuses none).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from roleswitch_robot.vision import Camera

from ...experiments.protocol.stats import wilson
from ...world.camera_sensor import CameraSensorError, load_limits
from ...world.maps import DEAD_LOADS
from .agreement import TRIGGERS, agreement

GOAL = 0.97
RUNS = (("lab", "qlearn", 2, 60, 6000, 2), ("map1", "homogeneous", 6, 2, 40000, 20))   # map, team, size, runs, ...
CAMERAS = ("ideal", "real_camera")


def _one(args: tuple) -> tuple[str, str, dict]:
    (map_name, team, size, runs, iterations, every), model, dead_load, limits, floor = args
    res = agreement(map_name, team, size, iterations, every, Camera(), seed=1, runs=runs, model_name=model,
                    sensor="camera", dead_load=dead_load, limits=limits, detector_floor=floor)
    return map_name, model or "ideal", res


def table(results: list[tuple[str, str, dict]]) -> tuple[str, bool]:
    """The markdown table and whether every cell with camera 1s meets the goal."""
    lines = ["| map | camera | samples | trigger | camera 1s | sensor precision (95 %) | sensor recall (95 %) | "
             "camera recall of the geometry (95 %) |", "|---|---|---|---|---|---|---|---|"]
    met = True
    for map_name, model, res in results:
        for name in TRIGGERS:
            c, g = res["calibration"][name], res["camera_recall"][name]
            ones = c["both"] + c["only_camera"]
            geo = g["both"] + g["only_predicted"]
            if ones and (c["precision"] < GOAL or c["recall"] < GOAL):
                met = False
            recall = g["both"] / geo if geo else float("nan")
            lines.append(f"| {map_name} | {model} | {res['samples']} | {name} | {ones} | "
                         f"{_pct(c['precision'], c['precision_ci'], c['both'] + c['only_predicted'])} | "
                         f"{_pct(c['recall'], c['recall_ci'], ones)} | "
                         f"{_pct(recall, wilson(g['both'], geo), geo)} of {geo} |")
    return "\n".join(lines), met


def causes_table(results: list[tuple[str, str, dict]]) -> str:
    """The samples where the sensor and the camera path differ on detect_enemy or
    detect_dead, by cause (agreement.disagreement_cause)."""
    lines = ["| map | camera | trigger | why the sensor and the camera differ | samples |", "|---|---|---|---|---|"]
    for map_name, model, res in results:
        for key, n in res["causes"].items():
            trigger, cause = key.split(": ", 1)
            lines.append(f"| {map_name} | {model} | {trigger} | {cause} | {n} |")
    return "\n".join(lines) if len(lines) > 2 else "No detect_enemy or detect_dead sample differs."


def _pct(v: float, ci: tuple[float, float], n: int) -> str:
    return "—" if n == 0 else f"{v:.1%} [{ci[0]:.1%}, {ci[1]:.1%}]"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="vision_calibration", description=__doc__.split("\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--dead-load", default="keep", choices=DEAD_LOADS,
                    help="what a robot killed carrying does with its mine (keep: no mine pole hides it)")
    ap.add_argument("--maps", default=",".join(r[0] for r in RUNS), help="comma-separated, of: "
                    + ", ".join(r[0] for r in RUNS))
    ap.add_argument("--cameras", default=",".join(CAMERAS), help="comma-separated, of: " + ", ".join(CAMERAS))
    ap.add_argument("--limits", default=None, metavar="YAML", help="the camera sensor's limits (default: "
                    "world/camera_sensor.yaml)")
    ap.add_argument("--detector-floor", type=float, default=0.0, metavar="PX",
                    help="the detector refuses poles narrower than this [px] (blob_detector min_width_px)")
    ap.add_argument("--write-doc", default=None, metavar="MD")
    ap.add_argument("--section", default="camera_calibration", help="the doc's section to replace")
    a = ap.parse_args(argv)
    maps, cameras = a.maps.split(","), a.cameras.split(",")
    bad = [m for m in maps if m not in {r[0] for r in RUNS}] + [c for c in cameras if c not in CAMERAS]
    if bad:
        ap.error(f"unknown map or camera: {', '.join(bad)}")
    if not (math.isfinite(a.detector_floor) and a.detector_floor >= 0.0):
        ap.error(f"--detector-floor must be a number >= 0 [px], got {a.detector_floor}")
    if a.limits is not None:
        try:
            load_limits(Path(a.limits))
        except CameraSensorError as e:                    # names the file, the field and the value
            ap.error(str(e))
    jobs = [(run, "" if model == "ideal" else model, a.dead_load, a.limits, a.detector_floor)
            for run in RUNS if run[0] in maps for model in cameras]
    results, t0 = [], time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, a.workers)) as pool:
        for res in pool.map(_one, jobs):
            results.append(res)
            print(f"vision_calibration: {res[0]} {res[1]} done ({len(results)}/{len(jobs)}, "
                  f"{(time.perf_counter() - t0) / 60:.1f} min)", file=sys.stderr, flush=True)
    text, met = table(results)
    text += "\n\n" + causes_table(results)
    flags = f"--dead-load {a.dead_load}" + (f" --limits {a.limits}" if a.limits else "") + \
        (f" --detector-floor {a.detector_floor:g}" if a.detector_floor else "")
    text += (f"\n\n`vision_calibration {flags}`: goal (>= {GOAL:.0%} precision and recall, every "
             f"trigger with camera 1s) {'met' if met else 'NOT met'}.")
    print(text)
    if a.write_doc:
        from ...experiments.protocol.report import replace_section
        replace_section(a.write_doc, a.section, text)
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
