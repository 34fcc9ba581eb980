"""The detector on small poles: read rate against the pole's width in pixels, under a
Bayer mosaic (each of OpenCV's demosaicing algorithms) and JPEG 50 and 60, on the
robot's 80-degree camera and a 90-degree one.

    tools vision_small_poles [--scenes 120] [--seed 1] [--widths 3.5,4,4.5,5,6,8]

Each scene: one pole (kinds in turn) at the distance that makes it `width` px wide, at a
random bearing inside the frame, painted anti-aliased (4x supersampled) over one of the
widened sweep's backgrounds; the mosaic's phase or the JPEG block grid's offset is drawn
per scene. Found: a detection of its kind within 2 degrees of it; false: any other
detection. Goal: from 4 px up, >= 99 % found in every family and camera, 0 false.
"""
from __future__ import annotations

import argparse
import math
import sys

import cv2
import numpy as np

from roleswitch_robot.vision import BarcodeDetector, Camera, Palette, load_palette

from ...experiments.protocol.stats import wilson
from ..camera_model import BAYER_CODES, CameraModel, degrade
from ..render import Pole, Renderer
from .sweep import BACKGROUNDS, GOAL, MATCH

GOAL_WIDTH = 4.0        # [px] the goal holds from this width up
FAMILIES = {
    "bayer bilinear": lambda r: CameraModel(bayer=True, bayer_pattern=str(r.choice(list(BAYER_CODES)))),
    "bayer vng": lambda r: CameraModel(bayer=True, bayer_pattern=str(r.choice(list(BAYER_CODES))), demosaic="vng"),
    "bayer ea": lambda r: CameraModel(bayer=True, bayer_pattern=str(r.choice(list(BAYER_CODES))), demosaic="ea"),
    "jpeg 60": lambda r: CameraModel(jpeg_quality=60, jpeg_offset=(int(r.integers(8)), int(r.integers(8)))),
    "jpeg 50": lambda r: CameraModel(jpeg_quality=50, jpeg_offset=(int(r.integers(8)), int(r.integers(8)))),
}
CAMERAS = {"80 deg": Camera(), "90 deg": Camera(hfov=math.radians(90.0))}


def small_pole_cell(family: str, camera: Camera, width: float, n: int, seed: int, palette: Palette,
                    renderers: dict, detector: BarcodeDetector) -> tuple[int, int, int]:
    """(found, scenes, false) of n scenes of one pole `width` px wide."""
    rng = np.random.default_rng([seed, int(width * 10), len(family), int(math.degrees(camera.hfov))])
    kinds = sorted(palette.codes)
    d = 2 * palette.radius * camera.fx / width
    found = false = 0
    for s in range(n):
        bg = int(rng.integers(len(BACKGROUNDS)))
        key = (camera, bg)
        if key not in renderers:
            renderers[key] = Renderer(palette, camera, supersample=4, floor_bgr=BACKGROUNDS[bg][0],
                                      wall_bgr=BACKGROUNDS[bg][1])
        kind = kinds[s % len(kinds)]
        half = camera.hfov / 2 - math.atan2(palette.radius + 0.05, d) - math.radians(3)
        b = float(rng.uniform(-half, half))
        img = degrade(renderers[key].render(0.0, 0.0, 0.0, [Pole(kind, d * math.cos(b), d * math.sin(b))]),
                      FAMILIES[family](rng), rng, camera)
        dets = detector.detect(img, camera)
        hit = any(x.kind == kind and abs(x.bearing - b) < MATCH for x in dets)
        found += hit
        false += len(dets) - hit
    return found, n, false


def small_poles(n: int = 120, seed: int = 1, widths=(3.5, 4.0, 4.5, 5.0, 6.0, 8.0),
                palette: Palette | None = None, families=None, cameras=None) -> dict:
    """{(family, camera name): {width: (found, scenes, false)}}."""
    palette = palette or load_palette()
    detector = BarcodeDetector(palette, read_cut_ends=True)
    renderers: dict = {}
    return {(f, c): {w: small_pole_cell(f, cam, w, n, seed, palette, renderers, detector) for w in widths}
            for f in (families or FAMILIES) for c, cam in (cameras or CAMERAS).items()}


def met(results: dict) -> bool:
    return all(h >= GOAL * m and fa == 0 for cells in results.values() for w, (h, m, fa) in cells.items()
               if w >= GOAL_WIDTH)


def print_table(results: dict, out=sys.stdout) -> None:
    widths = list(next(iter(results.values())))
    print(f"{'family':<16}{'camera':<8}" + "".join(f"{f'{w:g} px':>17}" for w in widths), file=out)
    for (family, cam), cells in results.items():
        row = f"{family:<16}{cam:<8}"
        for w in widths:
            h, m, fa = cells[w]
            lo = wilson(h, m)[0]
            row += f"{h / m:>8.1%} ≥{lo:>5.1%}{'' if not fa else f' f{fa}':>3}"
        print(row, file=out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="tools vision_small_poles", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=120, help="scenes per family, camera and width (default 120)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--widths", default="3.5,4,4.5,5,6,8", help="pole widths [px], comma-separated")
    a = ap.parse_args(argv)
    if a.scenes < 1:
        ap.error(f"--scenes: expected >= 1, got {a.scenes}")
    try:
        widths = tuple(float(w) for w in a.widths.split(","))
    except ValueError:
        ap.error(f"--widths: expected numbers separated by commas, got {a.widths!r}")
    if not all(1.0 <= w <= 40.0 for w in widths):
        ap.error(f"--widths: each in [1, 40] px, got {a.widths!r}")
    cv2.setNumThreads(1)
    res = small_poles(a.scenes, a.seed, widths)
    print(f"# small poles: {a.scenes} scenes per cell (seed {a.seed}), 320x240, anti-aliased, the widened sweep's "
          f"backgrounds; found (its 95 % Wilson lower bound), f = false decodes; goal from {GOAL_WIDTH:g} px: "
          f">= {GOAL:.0%}, no false decode")
    print_table(res)
    return 0 if met(res) else 1


if __name__ == "__main__":
    sys.exit(main())
