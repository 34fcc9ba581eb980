"""pole_curve: the detector's own curve — how often the graph's camera path reads a pole
against the pole's size in pixels, and the range it reads from the pole's height.

    python -m roleswitch_sim.vision.measure.pole_curve [--per-width 40] [--seed 1]
        [--camera-model NAME ...] [--write FILE]

For each pole width on a grid (1-6 px in steps of 0.1; a pole of radius r at depth X is
2 f r / X px wide on a camera of focal length f px), single unoccluded poles of every kind
at random bearings whose whole width is inside the frame, rendered as world_sim renders
them (its sensor noise, the camera model's degradations) and read by blob_detector's
detector. A pole is read when a detection of its kind lies within 2 deg of it. The rates
are tabled by width and by painted size: the fewer of the columns and of any band's rows
the renderer paints it in. The smallest painted size from which every larger one is read
at >= 99 % is the camera sensor's pixel limit for that camera model; the read ranges,
against the range the painted rows give, give the relative error the sensor adds.
`--write FILE` stores the limits (world/camera_sensor.yaml is the sensor's), with this
command and the vision version they were measured on.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from roleswitch_robot.vision import BarcodeDetector, Camera, Palette, load_palette

from ...experiments.stats import wilson
from ...world.camera_sensor import camera_sensor, painted_size, read_range, write_limits
from ..camera_model import preset
from ..render import SENSOR_NOISE, Effects, Pole, Renderer

GOAL = 0.99
MATCH = math.radians(2.0)
WIDTHS = tuple(round(1.0 + 0.1 * k, 1) for k in range(51))     # 1.0 .. 6.0 px


def width_scenes(width_px: float, n: int, rng: np.random.Generator, palette: Palette,
                 camera: Camera) -> list[tuple[Pole, float, float]]:
    """n single poles (kinds in turn) exactly width_px wide, their whole width at least a
    pixel inside the frame, at random bearings: (pole, bearing, range)."""
    kinds = sorted(palette.codes)
    depth = 2.0 * camera.fx * palette.radius / width_px
    out = []
    for k in range(n):
        # lateral offset whose columns [u - w/2, u + w/2] stay within [1, W - 1]
        u = float(rng.uniform(1.0 + width_px / 2, camera.width - 1.0 - width_px / 2))
        y = (camera.cx - u) * depth / camera.fx
        out.append((Pole(kinds[k % len(kinds)], depth, y), math.atan2(y, depth), math.hypot(depth, y)))
    return out


def curve(model_name: str = "", per_width: int = 40, seed: int = 1, palette: Palette | None = None,
          camera: Camera | None = None, widths=WIDTHS) -> dict[str, dict]:
    """{"by_width": {width: row}, "by_pixels": {painted pixels: row}}, a row being read,
    of, and the read ranges' relative errors against the truth ("errors") and against the
    painted rows' range ("residuals", camera_sensor.read_range)."""
    palette = palette or load_palette()
    camera = camera or Camera()
    model = preset(model_name)
    renderer = Renderer(palette, camera, Effects(noise_sigma=SENSOR_NOISE, seed=seed), model)
    detector = BarcodeDetector(palette)
    wp = camera_sensor(model_name or "ideal", camera, palette).row()
    rng = np.random.default_rng(seed)
    by_width: dict = {}
    by_pixels: dict = {}
    for w in widths:
        for n, (pole, bearing, rng_m) in enumerate(width_scenes(w, per_width, rng, palette, camera)):
            img = renderer.render(0.0, 0.0, 0.0, [pole], frame=(int(w * 10), n))
            hits = [d for d in detector.detect(img, camera) if d.kind == pole.kind and abs(d.bearing - bearing) < MATCH]
            for row in (by_width.setdefault(w, _row()), by_pixels.setdefault(int(painted_size(pole.x, pole.y, wp)), _row())):
                row["of"] += 1
                if hits:
                    row["read"] += 1
                    row["errors"].append(hits[0].range / rng_m - 1.0)
                    row["residuals"].append(hits[0].range / read_range(rng_m, pole.x, wp) - 1.0)
    return {"by_width": by_width, "by_pixels": dict(sorted(by_pixels.items()))}


def _row() -> dict:
    return {"read": 0, "of": 0, "errors": [], "residuals": []}


def pixel_limit(by_pixels: dict[int, dict], goal: float = GOAL) -> float:
    """The smallest painted size from which every larger one is read at >= goal (inf if none)."""
    limit = math.inf
    for px in sorted(by_pixels, reverse=True):
        row = by_pixels[px]
        if row["read"] < goal * row["of"]:
            break
        limit = px
    return limit


def range_error(by_pixels: dict[int, dict], limit: float, key: str = "errors") -> tuple[float, float]:
    """(median |e|, RMS e) of the relative range errors of poles painted at least `limit` px
    (key "residuals": against the range the painted rows give, camera_sensor.read_range)."""
    e = np.array([x for px, r in by_pixels.items() if px >= limit for x in r[key]])
    if e.size == 0:
        return math.nan, math.nan
    return float(np.median(np.abs(e))), float(np.sqrt(np.mean(e * e)))


def _line(label, row) -> str:
    lo, hi = wilson(row["read"], row["of"])
    e = np.array(row["errors"] or [math.nan])
    return (f"  {label:>6}  {row['read']:5d} {row['of']:5d}  {row['read'] / max(1, row['of']):7.1%}"
            f"  [{lo:.3f}, {hi:.3f}]   {np.median(np.abs(e)):.4f} / {np.sqrt(np.mean(e * e)):.4f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="pole_curve", description=__doc__.split("\n")[0])
    ap.add_argument("--per-width", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--camera-model", action="append", default=None,
                    help="'' (ideal) or a camera_model.WORST name; repeat for several (default: ideal and real_camera)")
    ap.add_argument("--write", default=None, metavar="FILE", help="store the limits in the camera sensor's file")
    a = ap.parse_args(argv)
    models = a.camera_model if a.camera_model is not None else ["", "real_camera"]
    found = {}
    for m in models:
        res = curve(m, a.per_width, a.seed)
        limit = pixel_limit(res["by_pixels"])
        med, rms = range_error(res["by_pixels"], limit)
        _, residual = range_error(res["by_pixels"], limit, "residuals")
        found[m or "ideal"] = {"min_pixels": limit, "range_sigma": round(residual, 4)}
        head = "  read    of     rate   Wilson 95 %      range error median / RMS"
        print(f"camera {m or 'ideal'}: by the pole's width [px]\n   width{head}")
        for w, row in res["by_width"].items():
            print(_line(f"{w:.1f}", row))
        print(f"camera {m or 'ideal'}: by the painted size (the fewer of its columns and any band's rows)\n"
              f"  pixels{head}")
        for px, row in res["by_pixels"].items():
            print(_line(str(px), row))
        print(f"  -> read at >= {GOAL:.0%} from {limit} painted px; range error median {med:.2%}, RMS {rms:.2%}; "
              f"beyond the painted rows' rounding RMS {residual:.2%}", flush=True)
    if a.write:
        write_limits(Path(a.write), found, " ".join(["pole_curve"] + (argv if argv is not None else sys.argv[1:])))
        print(f"wrote {a.write}")
    return 0 if all(math.isfinite(v["min_pixels"]) for v in found.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
