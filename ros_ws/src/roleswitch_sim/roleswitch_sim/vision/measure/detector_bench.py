"""vision_bench: accuracy of the barcode detector against geometric truth, and speed.

    ros2 run roleswitch_sim vision_bench [--scenes 2000] [--seed 1] [--frames 3000]
    ros2 run roleswitch_sim vision_bench --degradations [--scenes 600]   # a real camera's (sweep.py)

Accuracy: random scenes (1-6 poles within 12 m, 0-3 obstacles, mild noise/blur/brightness);
a fully visible pole is detected when a detection of its kind lies within 2 deg of it.
Reports the detection rate per distance band, median bearing and range errors, and false
decodes (a detection with no pole of its kind there), also on scenes full of non-palette
patches and single/two-band palette distractors. Speed: frames/s of detect() alone and
of render() alone, at 320x240 and 640x480, one thread, median of 5 blocks.
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import cv2
import numpy as np

from roleswitch_robot.vision import BarcodeDetector, Camera, load_palette

from ..render import Effects, Renderer
from .truth import paint_distractors, pole_truth, random_scene

BANDS = ((0, 2), (2, 4), (4, 6), (6, 8), (8, 10), (10, 12))
MATCH = math.radians(2.0)


def accuracy(scenes: int, seed: int, camera: Camera = Camera()) -> dict:
    pal = load_palette()
    det = BarcodeDetector(pal)
    rng = np.random.default_rng(seed)
    hits = {b: [0, 0] for b in BANDS}
    berr, rerr, false = [], [], 0
    n_det = 0
    for s in range(scenes):
        fx = Effects(brightness=float(rng.uniform(0.75, 1.2)), blur_sigma=float(rng.choice([0.0, 0.0, 0.6])),
                     noise_sigma=float(rng.choice([0.0, 3.0, 6.0])), seed=seed * 100003 + s)
        ren = Renderer(pal, camera, fx)
        poles, obs = random_scene(rng, pal)
        dets = det.detect(ren.render(0.0, 0.0, 0.0, poles, obs), camera)
        n_det += len(dets)
        truth = pole_truth(camera, pal, 0.0, 0.0, 0.0, poles, obs)
        for t in truth:
            if t.state != "full" or t.range >= BANDS[-1][1]:
                continue
            band = next(b for b in BANDS if b[0] <= t.range < b[1])
            hits[band][1] += 1
            m = [d for d in dets if d.kind == t.pole.kind and abs(d.bearing - t.bearing) < MATCH]
            if m:
                hits[band][0] += 1
                d = min(m, key=lambda d: abs(d.bearing - t.bearing))
                if t.range < 10.0:
                    berr.append(abs(d.bearing - t.bearing))
                    rerr.append(abs(d.range - t.range) / t.range)
        for d in dets:   # a decode with no pole of that kind near its bearing (any visibility)
            if not any(t.pole.kind == d.kind and t.state != "out" and abs(d.bearing - t.bearing) < 3 * MATCH
                       for t in truth):
                false += 1
    distractor_false = 0
    for s in range(scenes // 2):
        ren = Renderer(pal, camera, Effects(noise_sigma=3.0, seed=seed + s))
        img = paint_distractors(ren.render(0.0, 0.0, 0.0, []), rng, pal, n=12)
        distractor_false += len(det.detect(img, camera))
    within10 = [hits[b] for b in BANDS if b[1] <= 10]
    return {"bands": hits, "rate_within_10m": sum(h[0] for h in within10) / max(1, sum(h[1] for h in within10)),
            "median_bearing_error_deg": math.degrees(statistics.median(berr)) if berr else float("nan"),
            "median_range_error": statistics.median(rerr) if rerr else float("nan"),
            "false_decodes": false, "detections": n_det, "distractor_scenes": scenes // 2,
            "distractor_false_decodes": distractor_false}


def speed(frames: int, size: tuple[int, int]) -> tuple[float, float]:
    cam = Camera(width=size[0], height=size[1])
    pal = load_palette()
    ren, det = Renderer(pal, cam), BarcodeDetector(pal)
    rng = np.random.default_rng(5)
    scenes = [random_scene(rng, pal) for _ in range(50)]
    imgs = [ren.render(0.0, 0.0, 0.0, p, o) for p, o in scenes]
    rates_d, rates_r = [], []
    for _ in range(5):
        t0 = time.perf_counter()
        for k in range(frames // 5):
            det.detect(imgs[k % 50], cam)
        rates_d.append((frames // 5) / (time.perf_counter() - t0))
        t0 = time.perf_counter()
        for k in range(frames // 5):
            ren.render(0.0, 0.0, 0.0, *scenes[k % 50])
        rates_r.append((frames // 5) / (time.perf_counter() - t0))
    return statistics.median(rates_d), statistics.median(rates_r)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="vision_bench", description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--frames", type=int, default=3000)
    ap.add_argument("--degradations", action="store_true",
                    help="instead: the detector under each camera degradation at its worst (roleswitch_sim.vision.measure.sweep)")
    a = ap.parse_args(argv)
    if a.degradations:
        from .sweep import main as sweep_main
        return sweep_main(["--scenes", str(a.scenes if "--scenes" in (argv or sys.argv) else 600), "--seed", str(a.seed)])
    cv2.setNumThreads(1)
    acc = accuracy(a.scenes, a.seed)
    print(f"# accuracy: {a.scenes} random scenes (seed {a.seed}), 320x240, fully visible poles")
    print(f"{'distance [m]':<14}{'detected':>10}{'of':>7}{'rate':>9}")
    for b, (hit, n) in acc["bands"].items():
        print(f"{f'{b[0]}-{b[1]}':<14}{hit:>10}{n:>7}{(hit / n if n else float('nan')):>9.2%}")
    print(f"within 10 m: {acc['rate_within_10m']:.2%}; median bearing error {acc['median_bearing_error_deg']:.3f} deg; "
          f"median range error {acc['median_range_error']:.2%}")
    print(f"false decodes: {acc['false_decodes']} of {acc['detections']} detections; "
          f"distractor scenes: {acc['distractor_false_decodes']} detections in {acc['distractor_scenes']} scenes")
    print("# speed: frames/s, one thread, median of 5 blocks")
    for size in ((320, 240), (640, 480)):
        d, r = speed(a.frames, size)
        print(f"{size[0]}x{size[1]}: detect {d:,.0f} frames/s, render {r:,.0f} frames/s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
