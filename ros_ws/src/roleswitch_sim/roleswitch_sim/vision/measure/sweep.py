"""The detector under each camera degradation: single unoccluded poles within 8 m, every
kind equally often, one degradation at a time at its worst setting (camera_model.WORST).

    python -m roleswitch_sim.vision.measure.sweep [--scenes 600] [--seed 1] [--palette FILE] [--widened]

Then the same poles partly hidden by a post (no detection goal: no wrong code may be read).
Per setting: the detection rate by distance band and by kind, the median bearing and range
errors within 8 m, and false decodes (a detection of a kind not there, also on distractor
scenes: non-palette patches and one- and two-band palette pieces). A pole counts as found
when a detection of its kind lies within 2 deg of it.

`--widened` varies, scene by scene, what the plain sweep holds fixed (another
renderer found misses it did not): anti-aliased pole edges (painted at 4x and averaged
down, as a lens and sensor integrate), pole width and band height, the background's
colours, the Bayer mosaic's phase against the pixel grid and the demosaicing algorithm,
the JPEG block grid's offset, and radial lens distortion; one row per degradation family.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import sys

import cv2
import numpy as np

from roleswitch_robot.vision import BarcodeDetector, Camera, Palette, load_palette

from ..camera_model import BAYER_CODES, DEMOSAIC, WORST, CameraModel, degrade
from ..render import Pole, Renderer
from .truth import paint_distractors, pole_truth

BANDS = ((0, 2), (2, 4), (4, 6), (6, 8))
MATCH = math.radians(2.0)
GOAL = 0.99


def single_pole_scenes(n: int, seed: int, palette: Palette, camera: Camera,
                       kind_index: int = 0) -> list[tuple[Pole, float]]:
    """n scenes of one pole each (kinds in turn, from the kind_index-th), 0.6-8 m away,
    fully inside the frame (checked against the geometric truth), at a random sub-pixel
    position."""
    rng = np.random.default_rng(seed)
    kinds = sorted(palette.codes)
    out = []
    while len(out) < n:
        kind = kinds[(kind_index + len(out)) % len(kinds)]
        d = float(rng.uniform(0.6, 8.0))
        half = camera.hfov / 2 - math.atan2(palette.radius + 0.05, d) - math.radians(2)
        b = float(rng.uniform(-half, half))
        pole = Pole(kind, d * math.cos(b), d * math.sin(b))
        t = pole_truth(camera, palette, 0.0, 0.0, 0.0, [pole])[0]
        if t.state == "full":
            out.append((pole, t.bearing))
    return out


def occluder(pole: Pole, rng: np.random.Generator, palette: Palette) -> tuple[float, float, float]:
    """A thin post (an obstacle cylinder, taller than the pole) halfway to the pole, hiding
    a random 30-70 % of the pole's width from one side: (x, y, radius)."""
    d = math.hypot(pole.x, pole.y)
    ux, uy = pole.x / d, pole.y / d                      # towards the pole; (-uy, ux) is its left
    R, f = palette.radius, float(rng.uniform(0.3, 0.7))
    # radius R/2 halfway subtends the pole's whole width; its centre sits 2R(1 - f) off the
    # pole's axis at the pole's depth, R(1 - f) at its own
    lateral = (1.0 if rng.random() < 0.5 else -1.0) * R * (1.0 - f)
    return 0.5 * pole.x - uy * lateral, 0.5 * pole.y + ux * lateral, 0.5 * R


def run_setting(model: CameraModel, scenes, detector: BarcodeDetector, renderer: Renderer, camera: Camera,
                seed: int, distractor_scenes: int, occlude: bool = False) -> dict:
    rng = np.random.default_rng(seed)
    by_band = {b: [0, 0] for b in BANDS}
    by_kind: dict[str, list[int]] = {}
    berr, rerr, false = [], [], 0
    for pole, bearing in scenes:
        obstacles = [occluder(pole, rng, renderer.palette)] if occlude else []
        img = degrade(renderer.render(0.0, 0.0, 0.0, [pole], obstacles), model, rng)
        dets = detector.detect(img, camera)
        rng_m = math.hypot(pole.x, pole.y)
        band = next(b for b in BANDS if b[0] <= rng_m < b[1])
        k = by_kind.setdefault(pole.kind, [0, 0])
        by_band[band][1] += 1
        k[1] += 1
        hits = [d for d in dets if d.kind == pole.kind and abs(d.bearing - bearing) < MATCH]
        # a partly hidden pole's visible part is off its axis: there only a wrong code is false
        false += sum(1 for d in dets if d.kind != pole.kind or (not occlude and abs(d.bearing - bearing) >= 3 * MATCH))
        if hits:
            d = min(hits, key=lambda d: abs(d.bearing - bearing))
            by_band[band][0] += 1
            k[0] += 1
            berr.append(abs(d.bearing - bearing))
            rerr.append(abs(d.range - rng_m) / rng_m)
    distractor_false = 0
    for _ in range(distractor_scenes):
        img = paint_distractors(renderer.render(0.0, 0.0, 0.0, []), rng, renderer.palette, n=12)
        distractor_false += len(detector.detect(degrade(img, model, rng), camera))
    found = sum(h for h, _ in by_band.values())
    return {"rate": found / max(1, len(scenes)), "bands": by_band, "kinds": by_kind,
            "bearing_deg": math.degrees(statistics.median(berr)) if berr else float("nan"),
            "range_err": statistics.median(rerr) if rerr else float("nan"),
            "false": false, "distractor_false": distractor_false}


def sweep(n_scenes: int = 600, seed: int = 1, palette: Palette | None = None, camera: Camera | None = None,
          models: dict[str, CameraModel] | None = None, detector: BarcodeDetector | None = None,
          distractor_scenes: int = 50, occlusion: bool = False) -> dict[str, dict]:
    palette = palette or load_palette()
    camera = camera or Camera()
    detector = detector or BarcodeDetector(palette, read_cut_ends=True)
    renderer = Renderer(palette, camera)
    scenes = single_pole_scenes(n_scenes, seed, palette, camera)
    out = {name: run_setting(m, scenes, detector, renderer, camera, seed + 7, distractor_scenes)
           for name, m in (models or WORST).items()}
    if occlusion:
        out["partial occlusion (no goal)"] = run_setting(CameraModel(), scenes, detector, renderer, camera, seed + 7,
                                                         distractor_scenes, occlude=True)
    return out


# what the widened sweep draws from, scene by scene
POLE_SCALES = ((1.0, 1.0), (0.6, 1.0), (1.5, 1.0), (1.0, 0.7), (1.0, 1.4))   # (radius, band height) x the palette's
BACKGROUNDS = (((60, 64, 70), (170, 172, 175)), ((40, 40, 40), (230, 230, 230)), ((70, 90, 110), (150, 160, 140)),
               ((120, 110, 100), (90, 100, 120)))        # (floor, wall) BGR: ours, dark/bright, warm, cool
WIDENED = {     # family -> a function of the scene's generator giving its CameraModel
    "bayer + demosaic": lambda r: CameraModel(bayer=True, bayer_pattern=str(r.choice(list(BAYER_CODES))),
                                              demosaic=str(r.choice(list(DEMOSAIC)))),
    "jpeg 60": lambda r: CameraModel(jpeg_quality=60, jpeg_offset=(int(r.integers(8)), int(r.integers(8)))),
    "jpeg 50": lambda r: CameraModel(jpeg_quality=50, jpeg_offset=(int(r.integers(8)), int(r.integers(8)))),
    "lens distortion": lambda r: CameraModel(distortion_k1=float(r.uniform(-0.2, 0.05))),
    "blur 1.5 px": lambda r: CameraModel(blur_sigma=1.5),
    "real camera": lambda r: dataclasses.replace(WORST["real camera"], bayer_pattern=str(r.choice(list(BAYER_CODES))),
                                                 demosaic=str(r.choice(list(DEMOSAIC))),
                                                 jpeg_offset=(int(r.integers(8)), int(r.integers(8))),
                                                 distortion_k1=float(r.uniform(-0.1, 0.0))),
}


def widened(n_scenes: int = 300, seed: int = 1, palette: Palette | None = None, camera: Camera | None = None,
            families: dict | None = None, supersample: int = 4) -> dict[str, dict]:
    """Per family: the detection rate of n single unoccluded poles within 8 m, each drawn
    with its own pole size, background, sub-pixel position and camera (see the module
    doc), by kind and by distance; false decodes. The rate counts the poles the camera
    resolves as well as the standard pole at 8 m; "small" = (found, scenes) of the others."""
    base = palette or load_palette()
    camera = camera or Camera()
    # the goal's scope: poles at least as wide and with bands at least as tall in the image
    # as the standard pole at 8 m (the range the goal is stated for); a thinner pole at 7 m
    # is ~3 px wide, under one 4:2:0 JPEG chroma block pair: its colour is not in the image
    resolvable = min(2 * base.radius, base.band_height) * camera.fx / 8.0
    renderers: dict = {}
    detectors: dict = {}
    out = {}
    for family, make in (families or WIDENED).items():
        rng = np.random.default_rng([seed, len(family)])
        by_band = {b: [0, 0] for b in BANDS}
        by_kind: dict[str, list[int]] = {}
        false, small, berr, rerr = 0, [0, 0], [], []
        for s in range(n_scenes):
            size = int(rng.integers(len(POLE_SCALES)))
            bg = int(rng.integers(len(BACKGROUNDS)))
            rs, hs = POLE_SCALES[size]
            pal = dataclasses.replace(base, radius=base.radius * rs, band_height=base.band_height * hs)
            key = (size, bg)
            if key not in renderers:
                renderers[key] = Renderer(pal, camera, supersample=supersample, floor_bgr=BACKGROUNDS[bg][0],
                                          wall_bgr=BACKGROUNDS[bg][1])
            if size not in detectors:
                detectors[size] = BarcodeDetector(pal, read_cut_ends=True)
            (pole, bearing), = single_pole_scenes(1, int(rng.integers(2**31)), pal, camera, kind_index=s)
            model = make(rng)
            img = degrade(renderers[key].render(0.0, 0.0, 0.0, [pole]), model, rng, camera)
            dets = detectors[size].detect(img, model.calibrated(camera))     # the lens's D, as camera_info gives it
            d = math.hypot(pole.x, pole.y)
            false += sum(1 for x in dets if x.kind != pole.kind or abs(x.bearing - bearing) >= 3 * MATCH)
            hits = [x for x in dets if x.kind == pole.kind and abs(x.bearing - bearing) < MATCH]
            if min(2 * pal.radius, pal.band_height) * camera.fx / d < resolvable:
                small[0] += bool(hits)     # thinner than the standard pole at 8 m: counted apart, no goal
                small[1] += 1
                continue
            band = next(b for b in BANDS if b[0] <= d < b[1])
            k = by_kind.setdefault(pole.kind, [0, 0])
            by_band[band][1] += 1
            k[1] += 1
            if hits:
                x = min(hits, key=lambda x: abs(x.bearing - bearing))
                by_band[band][0] += 1
                k[0] += 1
                berr.append(abs(x.bearing - bearing))
                rerr.append(abs(x.range - d) / d)
        found, n = sum(h for h, _ in by_band.values()), sum(m for _, m in by_band.values())
        out[family] = {"rate": found / max(1, n), "bands": by_band, "kinds": by_kind,
                       "bearing_deg": math.degrees(statistics.median(berr)) if berr else float("nan"),
                       "range_err": statistics.median(rerr) if rerr else float("nan"),
                       "false": false, "distractor_false": 0,
                       "small": tuple(small)}     # (found, scenes) below the resolution
    return out


def print_table(results: dict[str, dict], out=sys.stdout) -> None:
    kinds = sorted(next(iter(results.values()))["kinds"])
    head = f"{'setting':<26}{'found':>8}" + "".join(f"{f'{a}-{b} m':>9}" for a, b in BANDS) + \
        "".join(f"{k[:9]:>11}" for k in kinds) + f"{'bearing':>9}{'range':>8}{'false':>7}"
    print(head, file=out)
    for name, r in results.items():
        row = f"{name:<26}{r['rate']:>8.1%}" + "".join(f"{(h / n if n else float('nan')):>9.1%}"
                                                      for h, n in r["bands"].values())
        row += "".join(f"{r['kinds'][k][0]:>6}/{r['kinds'][k][1]:<4}" for k in kinds)
        row += f"{r['bearing_deg']:>8.3f}°{r['range_err']:>8.2%}{r['false'] + r['distractor_false']:>7}"
        print(row, file=out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m roleswitch_sim.vision.measure.sweep", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=600, help="single-pole scenes per setting (default 600)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--palette", default=None, help="palette YAML (default: the installed one)")
    ap.add_argument("--widened", action="store_true", help="vary pole size, background, edges, mosaic phase, "
                    "demosaicing, JPEG grid and lens distortion scene by scene")
    a = ap.parse_args(argv)
    if a.scenes < 1:
        ap.error(f"--scenes: expected >= 1, got {a.scenes}")
    cv2.setNumThreads(1)
    if a.widened:
        res = widened(a.scenes, a.seed, load_palette(a.palette))
        print(f"# widened: {a.scenes} single poles within 8 m per family (seed {a.seed}), 320x240, anti-aliased; "
              f"goal: >= {GOAL:.0%} found in every family, no false decode")
        print_table(res)
        print("below the resolution (thinner or shorter-banded in the image than the standard pole at 8 m; "
              "no goal): " + ", ".join(f"{n} {h}/{m}" for n, r in res.items() for h, m in [r["small"]]))
        return 0 if all(r["rate"] >= GOAL and r["false"] == 0 for r in res.values()) else 1
    res = sweep(a.scenes, a.seed, load_palette(a.palette), occlusion=True)
    print(f"# {a.scenes} single unoccluded poles within 8 m per setting (seed {a.seed}), 320x240; "
          f"goal: >= {GOAL:.0%} found at every setting")
    print_table(res)
    print("partial occlusion: a post halfway hides 30-70 % of the pole's width; found = read anyway "
          "(no goal), false = a wrong code read (goal: none)")
    goals = [r["rate"] >= GOAL for n, r in res.items() if "occlusion" not in n]
    return 0 if all(goals) and all(r["false"] + r["distractor_false"] == 0 for r in res.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
