"""The barcode detector's speed against an earlier commit's, side by side.

    python -m roleswitch_sim.vision.measure.speed_compare --base REV [--frames 400] [--blocks 7]

Takes REV's detector.py and palette.yaml (`git show`), renders 50 random scenes for each
with its own palette, and times alternating blocks of `frames` detections, one thread:
prints the median frames/s of each and their ratio at 320x240 and 640x480 (a shared,
noisy machine slows both alike within a block pair).
"""
from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from roleswitch_robot.vision import BarcodeDetector, Camera, load_palette

from ..render import Renderer
from .truth import random_scene

DETECTOR = "ros_ws/src/roleswitch_robot/roleswitch_robot/vision/detector.py"
PALETTE = "ros_ws/src/roleswitch_robot/roleswitch_robot/config/palette.yaml"


def _git_show(root: Path, rev: str, path: str) -> str:
    out = subprocess.run(["git", "-C", str(root), "show", f"{rev}:{path}"], capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"speed_compare: --base {rev}: {out.stderr.strip()}")
    return out.stdout


def _load_detector_class(source: str, folder: Path):
    f = folder / "detector_base.py"
    f.write_text(source)
    name = "roleswitch_robot.vision._detector_base"        # inside the package: its relative imports work
    spec = importlib.util.spec_from_file_location(name, f)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod.BarcodeDetector


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m roleswitch_sim.vision.measure.speed_compare", description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="git revision of the detector to compare with")
    ap.add_argument("--frames", type=int, default=400)
    ap.add_argument("--blocks", type=int, default=7)
    a = ap.parse_args(argv)
    cv2.setNumThreads(1)
    root = Path(subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True,
                               cwd=Path(__file__).parent).stdout.strip())
    with tempfile.TemporaryDirectory() as tmp:
        base_cls = _load_detector_class(_git_show(root, a.base, DETECTOR), Path(tmp))
        (Path(tmp) / "palette.yaml").write_text(_git_show(root, a.base, PALETTE))
        base_pal = load_palette(Path(tmp) / "palette.yaml", warn=False)
        for size in ((320, 240), (640, 480)):
            cam = Camera(width=size[0], height=size[1])
            setups = []
            for name, cls, pal in ((a.base, base_cls, base_pal), ("now", BarcodeDetector, load_palette())):
                ren, rng = Renderer(pal, cam), np.random.default_rng(5)
                setups.append((name, cls(pal), [ren.render(0.0, 0.0, 0.0, *random_scene(rng, pal)) for _ in range(50)]))
            rates: dict[str, list[float]] = {n: [] for n, _, _ in setups}
            for _ in range(a.blocks):
                for name, det, imgs in setups:
                    t0 = time.perf_counter()
                    for k in range(a.frames):
                        det.detect(imgs[k % 50], cam)
                    rates[name].append(a.frames / (time.perf_counter() - t0))
            b, n = statistics.median(rates[a.base]), statistics.median(rates["now"])
            print(f"{size[0]}x{size[1]}: {a.base} {b:,.0f} frames/s, now {n:,.0f} frames/s, now/{a.base} {n / b:.2f}",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
