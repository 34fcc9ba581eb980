"""What a calibrated palette finds across range: on the user's own photos, and on scenes
made from them, each photo's pole shrunk (far_poles) to distances from 1 m to the
camera's full range (where a pole is 4 px wide) and placed into the photo's own plain
background with its noise. Those scenes share the far-pole model with the calibration:
they check the boxes, not the model (the rendered sweep and the tests do that)."""
from __future__ import annotations

import math

import numpy as np

from .camera import Camera
from .detector import BarcodeDetector
from .far_poles import place, shrink
from .palette import Palette

RANGE_BANDS = ((1.0, 2.0), (2.0, 4.0), (4.0, 6.0), (6.0, 8.0))     # [m]; then 8 m to the full range
SMALLEST_PX = 4.0          # [px] the smallest pole width the detector reads
MATCH = math.radians(2.0)  # a pole counts as found when a detection of its kind is this near


def full_range(palette: Palette, camera: Camera) -> float:
    """[m] where the pole is SMALLEST_PX wide on `camera`."""
    return 2 * palette.radius * camera.fx / SMALLEST_PX


def bands(palette: Palette, camera: Camera) -> list[tuple[float, float]]:
    far = full_range(palette, camera)
    return [b for b in RANGE_BANDS if b[0] < far] + ([(RANGE_BANDS[-1][1], far)] if far > RANGE_BANDS[-1][1] else [])


def noise_level(img: np.ndarray) -> float:
    """[grey levels] the sensor noise of a plain background: the robust spread of
    neighbouring pixels' differences along rows, over sqrt 2."""
    d = np.diff(img.astype(np.float32), axis=1).ravel()
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / math.sqrt(2.0))


def found(detector: BarcodeDetector, img: np.ndarray, camera: Camera, kind: str, bearing: float) -> bool:
    return any(d.kind == kind and abs(d.bearing - bearing) < MATCH for d in detector.detect(img, camera))


def range_table(palette: Palette, photos, hfov: float, per_band: int = 8,
                seed: int = 0) -> tuple[dict, dict]:
    """({kind: [(distance, found)]} on the photos themselves, {kind: {band: [found, n]}} on
    scenes made from them)."""
    detector = BarcodeDetector(palette, read_cut_ends=True)
    rng = np.random.default_rng(seed)
    own: dict[str, list] = {}
    scenes: dict[str, dict] = {}
    for ph in photos:
        h, w = ph.image.shape[:2]
        camera = Camera(width=w, height=h, hfov=hfov)
        x, y, bw, bh = ph.box
        own.setdefault(ph.kind, []).append(
            (ph.distance, found(detector, ph.image, camera, ph.kind, camera.bearing(x + 0.5 * bw, y + 0.5 * bh))))
        background = np.repeat(np.median(ph.image, axis=1, keepdims=True).astype(np.float32), w, axis=1)
        sigma = noise_level(ph.image[:max(1, y - 2)]) if y > 4 else 2.0
        table = scenes.setdefault(ph.kind, {b: [0, 0] for b in bands(palette, camera)})
        for band in table:
            for k in range(per_band):
                d = float(rng.uniform(*band))
                if d <= ph.distance / 0.9:
                    continue                          # a photo only shrinks: nearer than it, no scene
                far = shrink(ph.image, ph.box, 2 * palette.radius * camera.fx / d, k / per_band, ph.blur)
                if far is None:
                    continue
                canvas = background.copy()
                top = camera.cy + (y - camera.cy) * far.scale
                u = place(canvas, far, float(rng.uniform(0.1 * w, 0.9 * w)), top)
                canvas += rng.normal(0.0, sigma, canvas.shape).astype(np.float32)
                img = np.clip(canvas + 0.5, 0, 255).astype(np.uint8)
                table[band][1] += 1
                table[band][0] += found(detector, img, camera, ph.kind, camera.bearing(u, top))
    return own, scenes


def range_lines(own: dict, scenes: dict) -> list[str]:
    out = ["what the palette finds, on your photos:"]
    for kind in sorted(own):
        out.append(f"  {kind:<12} " + ", ".join(f"{d:.1f} m {'found' if ok else 'MISSED'}" for d, ok in sorted(own[kind])))
    out.append("on scenes made from your photos (each pole shrunk to the distance; found/scenes):")
    header = next(iter(scenes.values()), {})
    out.append("  " + " " * 12 + " " + "".join(f"{f'{a:g}-{round(b, 1):g} m':>12}" for a, b in header))
    for kind in sorted(scenes):
        out.append(f"  {kind:<12} " + "".join(f"{(f'{f}/{n}' if n else 'n/a'):>12}" for f, n in scenes[kind].values()))
    total = [sum(v[i] for t in scenes.values() for v in t.values()) for i in (0, 1)]
    if total[1]:
        out.append(f"  in all {total[0]}/{total[1]} ({100 * total[0] / total[1]:.1f} %)")
    return out
