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
The edge curve places poles 4-25 px wide at gaps of 0.5-5 px from a side of the frame
and tables the rate by the painted gap (columns between the pole and the side): the
smallest gap from which every larger one is read at >= 99 % is the sensor's margin.
The join curve places two poles whose middle bands share a colour (8-30 px wide, one 2 %
nearer) side by side and tables, by the painted gap between them, how often the camera
reads both: where the blur, mosaic and JPEG fill the gap with that colour the middle
bands join and the detector reads neither. The largest gap at which it reads both of
under half of the pairs is the sensor's join_px (a deterministic sensor errs least so).
The occlusion curve hides poles 8-25 px wide behind a nearer pole of no shared colour but
for a run of columns, and tables the rate by the run's spare columns beyond the
detector's width test (the sensor keeps a hidden pole from 0 spare columns); it is
printed, not written.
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

from ...experiments.protocol.stats import wilson
from ...world.camera_sensor import (
    _span,
    band_rows,
    camera_sensor,
    implied_width,
    painted_size,
    read_range,
    write_limits,
)
from ..camera_model import preset
from ..render import SENSOR_NOISE, Effects, Pole, Renderer

GOAL = 0.99
MATCH = math.radians(2.0)
WIDTHS = tuple(round(1.0 + 0.1 * k, 1) for k in range(51))     # 1.0 .. 6.0 px


def depth_of_width(width_px: float, camera: Camera, palette: Palette) -> float:
    """[m] the depth at which a pole is `width_px` wide on the optical axis (2 f r / X =
    width; the inverse of Camera.width_px at bearing 0)."""
    return 2.0 * camera.fx * palette.radius / width_px


def width_scenes(width_px: float, n: int, rng: np.random.Generator, palette: Palette,
                 camera: Camera) -> list[tuple[Pole, float, float]]:
    """n single poles (kinds in turn) exactly width_px wide, their whole width at least a
    pixel inside the frame, at random bearings: (pole, bearing, range)."""
    kinds = sorted(palette.codes)
    depth = depth_of_width(width_px, camera, palette)
    out = []
    for k in range(n):
        # lateral offset whose columns [u - w/2, u + w/2] stay within [1, W - 1]
        u = float(rng.uniform(1.0 + width_px / 2, camera.width - 1.0 - width_px / 2))
        y = (camera.cx - u) * depth / camera.fx
        out.append((Pole(kinds[k % len(kinds)], depth, y), math.atan2(y, depth), math.hypot(depth, y)))
    return out


EDGE_GAPS = tuple(0.5 + 0.25 * k for k in range(19))           # 0.5 .. 5.0 px
EDGE_WIDTHS = (4.0, 25.0)                                       # [px] poles the edge curve places


def edge_scenes(gap_px: float, n: int, rng: np.random.Generator, palette: Palette,
                camera: Camera) -> list[tuple[Pole, float, float, int]]:
    """n single poles (kinds in turn) of random widths in EDGE_WIDTHS, gap_px from the
    left or the right side of the frame (in turn): (pole, bearing, range, painted gap)."""
    kinds = sorted(palette.codes)
    out = []
    for k in range(n):
        w = float(rng.uniform(*EDGE_WIDTHS))
        depth = depth_of_width(w, camera, palette)
        u = gap_px + w / 2 if k % 2 == 0 else camera.width - gap_px - w / 2
        y = (camera.cx - u) * depth / camera.fx
        painted = np.rint(u - w / 2) if k % 2 == 0 else camera.width - np.rint(u + w / 2)
        out.append((Pole(kinds[k % len(kinds)], depth, y), math.atan2(y, depth), math.hypot(depth, y), int(painted)))
    return out


def _painting(camera: Camera, palette: Palette) -> np.ndarray:
    """A world parameter row with the camera's and the poles' geometry, for the painted
    columns and rows (camera_sensor's, the same whatever the model: any camera model is
    measured, also one the sensor has no limits for yet)."""
    return camera_sensor("ideal", camera, palette).row()


def _camera_path(model_name: str, seed: int, palette: Palette, camera: Camera):
    """A function poles, frame -> what the graph's camera path (world_sim's renderer with
    its noise and the camera model, blob_detector's detector) reads of them."""
    renderer = Renderer(palette, camera, Effects(noise_sigma=SENSOR_NOISE, seed=seed), preset(model_name))
    detector = BarcodeDetector(palette)

    def detect(poles: list[Pole], frame: tuple[int, int]):
        return detector.detect(renderer.render(0.0, 0.0, 0.0, poles, frame=frame), camera)
    return detect


def _reader(model_name: str, seed: int, palette: Palette, camera: Camera):
    """A function pole, bearing, frame -> the detection of that pole alone (or None)."""
    detect = _camera_path(model_name, seed, palette, camera)

    def read(pole: Pole, bearing: float, frame: tuple[int, int]):
        hits = [d for d in detect([pole], frame) if d.kind == pole.kind and abs(d.bearing - bearing) < MATCH]
        return hits[0] if hits else None
    return read


def edge_curve(model_name: str = "", per_gap: int = 40, seed: int = 1, palette: Palette | None = None,
               camera: Camera | None = None, gaps=EDGE_GAPS) -> dict[int, dict]:
    """{painted gap [px]: row} of poles near a side of the frame (edge_scenes)."""
    palette = palette or load_palette()
    camera = camera or Camera()
    read = _reader(model_name, seed, palette, camera)
    rng = np.random.default_rng(seed + 1)
    by_gap: dict = {}
    for g in gaps:
        for n, (pole, bearing, rng_m, painted) in enumerate(edge_scenes(g, per_gap, rng, palette, camera)):
            row = by_gap.setdefault(painted, _row())
            row["of"] += 1
            hit = read(pole, bearing, (5000 + int(g * 100), n))
            if hit is not None:
                row["read"] += 1
                row["errors"].append(hit.range / rng_m - 1.0)
    return dict(sorted(by_gap.items()))


JOIN_GAPS = tuple(range(0, 9))                                  # [px] painted gaps between two poles
JOIN_WIDTHS = (8.0, 30.0)


def middle_pairs(palette: Palette) -> list[tuple[str, str]]:
    """Pairs of kinds whose middle bands have one colour (their bands join when they touch)."""
    kinds = sorted(palette.codes)
    return [(a, b) for i, a in enumerate(kinds) for b in kinds[i + 1:] if palette.codes[a][1] == palette.codes[b][1]]


def join_curve(model_name: str = "", per_gap: int = 36, seed: int = 1, palette: Palette | None = None,
               camera: Camera | None = None) -> dict[int, dict]:
    """{painted gap [px]: {"both", "neither", "of"}} of two poles side by side (middle_pairs)."""
    palette = palette or load_palette()
    camera = camera or Camera()
    detect = _camera_path(model_name, seed, palette, camera)
    pairs = middle_pairs(palette)
    rng = np.random.default_rng(seed + 2)
    out: dict = {}
    for g in JOIN_GAPS:
        for n in range(per_gap):
            a, b = pairs[n % len(pairs)]
            w = float(rng.uniform(*JOIN_WIDTHS))
            depth = depth_of_width(w, camera, palette)
            u1 = float(rng.uniform(30.0, camera.width - 30.0 - 2 * w - g))
            u2 = u1 + w + g
            poles = [Pole(a, depth, (camera.cx - u1) * depth / camera.fx),
                     Pole(b, 1.02 * depth, 1.02 * (camera.cx - u2) * depth / camera.fx)]
            painted = int(np.rint(u2 - w / 2) - np.rint(u1 + w / 2))
            kinds = {d.kind for d in detect(poles, (7000 + g, n))}
            row = out.setdefault(painted, {"both": 0, "neither": 0, "of": 0})
            row["of"] += 1
            row["both"] += a in kinds and b in kinds
            row["neither"] += a not in kinds and b not in kinds
    return dict(sorted(out.items()))


OCCLUSION_WIDTHS = (8.0, 25.0)                                  # [px] poles the occlusion curve hides


def disjoint_pairs(palette: Palette) -> list[tuple[str, str]]:
    """(pole, occluder) kinds whose codes share no colour (their bands never join)."""
    kinds = sorted(palette.codes)
    return [(a, b) for a in kinds for b in kinds if a != b and not set(palette.codes[a]) & set(palette.codes[b])]


def occlusion_curve(model_name: str = "", per_run: int = 40, seed: int = 1, palette: Palette | None = None,
                    camera: Camera | None = None, min_run: int = 1) -> dict[int, dict]:
    """{spare columns: row} of 24 * per_run poles 8-25 px wide that a pole of no shared
    colour, half as far, hides but for a run of `min_run` or more columns on one side.
    The spare columns are the run beyond the detector's width test (2 run + 2 >= the
    width the painted height implies): floor(run - implied / 2 + 1); 0 is the narrowest
    it passes."""
    palette = palette or load_palette()
    camera = camera or Camera()
    detect = _camera_path(model_name, seed, palette, camera)
    wp = _painting(camera, palette)
    pairs = disjoint_pairs(palette)
    rng = np.random.default_rng(seed + 3)
    out: dict = {}
    for n in range(per_run * 24):
        kind, other = pairs[n % len(pairs)]
        w = float(rng.uniform(*OCCLUSION_WIDTHS))
        depth = depth_of_width(w, camera, palette)
        u = float(rng.uniform(2.0 * w + 4.0, camera.width - 2.0 * w - 4.0))
        a, b = _span(depth, (camera.cx - u) * depth / camera.fx, palette.radius, wp)
        run = int(rng.integers(min_run, max(min_run + 1, int(b - a))))
        half2 = 2.0 * w / 2.0                     # the occluder, half as far, is twice as wide
        # it covers the pole's columns but `run` on the right (n even) or on the left
        u2 = b - run - half2 if n % 2 == 0 else a + run + half2
        poles = [Pole(kind, depth, (camera.cx - u) * depth / camera.fx),
                 Pole(other, depth / 2.0, (camera.cx - u2) * depth / 2.0 / camera.fx)]
        spare = math.floor(run - implied_width(depth, wp) / 2.0 + 1.0)
        row = out.setdefault(spare, _row())
        row["of"] += 1
        row["read"] += any(d.kind == kind for d in detect(poles, (9000 + run, n)))
    return dict(sorted(out.items()))


def join_limit(by_gap: dict[int, dict]) -> int:
    """The largest painted gap at which the camera reads both poles of under half of the
    pairs (-1 if none): a deterministic sensor errs least by joining them up to it."""
    joined = [g for g, r in by_gap.items() if r["both"] < 0.5 * r["of"]]
    return max(joined, default=-1)


def margin_limit(by_gap: dict[int, dict], goal: float = GOAL) -> float:
    """The smallest painted gap from which every larger one is read at >= goal (inf if none)."""
    return pixel_limit(by_gap, goal)


def curve(model_name: str = "", per_width: int = 40, seed: int = 1, palette: Palette | None = None,
          camera: Camera | None = None, widths=WIDTHS) -> dict[str, dict]:
    """{"by_width": {width: row}, "by_pixels": {painted pixels: row}, "by_class": {(kind,
    painted columns, painted rows per band): row}}, a row being read,
    of, and the read ranges' relative errors against the truth ("errors") and against the
    painted rows' range ("residuals", camera_sensor.read_range)."""
    palette = palette or load_palette()
    camera = camera or Camera()
    read = _reader(model_name, seed, palette, camera)
    wp = _painting(camera, palette)
    rng = np.random.default_rng(seed)
    by_width: dict = {}
    by_pixels: dict = {}
    by_class: dict = {}
    for w in widths:
        for n, (pole, bearing, rng_m) in enumerate(width_scenes(w, per_width, rng, palette, camera)):
            hit = read(pole, bearing, (int(w * 10), n))
            a, b = _span(pole.x, pole.y, palette.radius, wp)
            cols, rows = int(b - a), int(band_rows(pole.x, wp))
            for row in (by_width.setdefault(w, _row()), by_pixels.setdefault(int(painted_size(pole.x, pole.y, wp)), _row()),
                        by_class.setdefault((pole.kind, cols, rows), _row())):
                row["of"] += 1
                if hit is not None:
                    row["read"] += 1
                    row["errors"].append(hit.range / rng_m - 1.0)
                    row["residuals"].append(hit.range / read_range(rng_m, pole.x, wp) - 1.0)
    return {"by_width": by_width, "by_pixels": dict(sorted(by_pixels.items())), "by_class": dict(sorted(by_class.items()))}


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


def bias_by_band_rows(by_class: dict) -> dict[int, tuple[int, float, float]]:
    """{rows per band: (reads, mean, RMS)} of the read ranges' relative errors against
    the painted rows' range (camera_sensor.read_range), every kind and column count
    together: how far the detector's halfway-to-the-background ends sit from the painted
    ends (on a band too thin for the blur to leave its full colour, the halfway point lies
    outside it and the pole reads near)."""
    out: dict = {}
    for (_, _, rows), row in by_class.items():
        out.setdefault(rows, []).extend(row["residuals"])
    return {rows: (len(e), float(np.mean(e)), float(np.sqrt(np.mean(np.square(e)))))
            for rows, e in sorted(out.items()) if e}


def _line(label, row) -> str:
    return f"  {label:>6}" + _rates(row)


def _rates(row) -> str:
    """A row's read, of, rate with its Wilson interval, and range error median / RMS."""
    lo, hi = wilson(row["read"], row["of"])
    e = np.array(row["errors"] or [math.nan])
    return (f"  {row['read']:5d} {row['of']:5d}  {row['read'] / max(1, row['of']):7.1%}"
            f"  [{lo:.3f}, {hi:.3f}]   {np.median(np.abs(e)):.4f} / {np.sqrt(np.mean(e * e)):.4f}")


def _print_classes(model: str, by_class: dict, limit: float, head: str) -> None:
    """The rates just below and at the pixel limit by kind and painted columns and rows:
    whether a deterministic size rule could follow the camera there."""
    if not math.isfinite(limit):
        return
    print(f"camera {model}: by kind, painted columns and rows per band, the fewer of them {int(limit) - 1} or {int(limit)}\n"
          f"  kind         cols rows{head}")
    for (kind, cols, rows), row in by_class.items():
        if min(cols, rows) in (limit - 1, limit) and max(cols, rows) <= limit:
            print(f"  {kind:<12} {cols:4d} {rows:4d}" + _rates(row))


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
        edges = edge_curve(m, a.per_width, a.seed)
        margin = margin_limit(edges)
        joins = join_curve(m, seed=a.seed)
        found[m or "ideal"] = {"min_pixels": limit, "range_sigma": round(residual, 4), "margin_px": float(margin),
                               "join_px": float(max(0, join_limit(joins)))}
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
        _print_classes(m or "ideal", res["by_class"], limit, head)
        print(f"camera {m or 'ideal'}: the read range against the painted rows' range, by rows per band\n"
              f"    rows  reads     mean     RMS")
        for rows, (n, mean_e, rms_e) in bias_by_band_rows(res["by_class"]).items():
            print(f"  {rows:6d}  {n:5d}  {mean_e:+7.2%}  {rms_e:6.2%}")
        print(f"camera {m or 'ideal'}: poles {EDGE_WIDTHS[0]:.0f}-{EDGE_WIDTHS[1]:.0f} px wide by the painted gap "
              f"to the frame's side [px]\n     gap{head}")
        for g, row in edges.items():
            print(_line(str(g), row))
        print(f"  -> read at >= {GOAL:.0%} from a gap of {margin} px", flush=True)
        print(f"camera {m or 'ideal'}: two poles whose middle bands share a colour, by the painted gap between them [px]\n"
              f"     gap   both  neither    of")
        for g, row in joins.items():
            print(f"  {g:>6}  {row['both']:5d}  {row['neither']:7d} {row['of']:5d}")
        print(f"  -> both read of under half of the pairs up to a gap of {join_limit(joins)} px", flush=True)
        hidden = occlusion_curve(m, a.per_width, a.seed, min_run=int(limit) if math.isfinite(limit) else 1)
        print(f"camera {m or 'ideal'}: poles {OCCLUSION_WIDTHS[0]:.0f}-{OCCLUSION_WIDTHS[1]:.0f} px wide hidden "
              f"but a run of >= {limit} columns by a nearer pole of no shared colour, by the run's spare columns "
              f"beyond the detector's width test\n   spare{head}")
        for k, row in hidden.items():
            print(_line(str(k), row))
        print(f"  -> read at >= {GOAL:.0%} from {pixel_limit(hidden)} spare columns (the sensor keeps from 0)",
              flush=True)
    if a.write:
        from ...experiments.provenance.version import vision_version
        write_limits(Path(a.write), found, " ".join(["pole_curve"] + (argv if argv is not None else sys.argv[1:])),
                     {m: vision_version(m) for m in found})
        print(f"wrote {a.write}")
    return 0 if all(math.isfinite(v["min_pixels"]) and math.isfinite(v["margin_px"]) for v in found.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
