"""Poles painted without the project's renderer or camera model (vision.render,
vision.camera_model): numpy shaded cylinders integrated over sub-pixel samples, blurred
in linear light as a lens does, lit dimmer with distance, then cast by a lab's light and
given sensor noise. The palette calibration's tests and its table (vision_casts) hold
the detector to these images, so what they show does not share the renderer's blind
spots."""
from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from roleswitch_robot.vision import Camera, Palette

CASTS = {                      # gains on (R, G, B) and an exposure: a lab's light
    "warm": ((1.35, 1.0, 0.65), 1.0),
    "strong warm": ((1.5, 1.0, 0.5), 1.0),
    "tungsten": ((1.4, 1.0, 0.6), 1.0),
    "cool": ((0.7, 1.0, 1.35), 1.0),
    "cool dim": ((0.8, 1.0, 1.25), 0.55),
    "green": ((0.85, 1.3, 0.85), 1.0),
    "dim": ((1.0, 1.0, 1.0), 0.5),
    "dim warm": ((1.25, 1.0, 0.75), 0.6),
}


def paint_pole(img: np.ndarray, palette: Palette, kind: str, u: float, width: float, camera: Camera,
               light: float = 1.0, sub: int = 8) -> tuple[int, int, int, int]:
    """Paint one pole into the float BGR image `img` (over what is there); its box (x, y, w, h)."""
    d = 2 * palette.radius * camera.fx / width
    top = camera.cy - camera.fy * (palette.base_height + palette.pole_height - camera.mount_height) / d
    bottom = camera.cy - camera.fy * (palette.base_height - camera.mount_height) / d
    x0, x1 = max(0, int(u - width / 2) - 1), min(camera.width, int(math.ceil(u + width / 2)) + 1)
    y0, y1 = max(0, int(top) - 1), min(camera.height, int(math.ceil(bottom)) + 1)
    xs = x0 + (np.arange((x1 - x0) * sub) + 0.5) / sub              # sample centres [px]
    ys = y0 + (np.arange((y1 - y0) * sub) + 0.5) / sub
    crop = np.repeat(np.repeat(img[y0:y1, x0:x1], sub, axis=0), sub, axis=1)
    s = (xs - u) / (0.5 * width)                                    # -1..1 across the pole
    inside = np.abs(s) < 1
    shade = light * (0.55 + 0.45 * np.sqrt(np.clip(1 - s * s, 0, 1)))
    for k, name in enumerate(palette.codes[kind]):
        z_top = palette.base_height + (3 - k) * palette.band_height
        v0 = camera.cy - camera.fy * (z_top - camera.mount_height) / d
        v1 = camera.cy - camera.fy * (z_top - palette.band_height - camera.mount_height) / d
        rows = (ys >= v0) & (ys < v1)
        crop[np.ix_(rows, inside)] = np.array(palette.colour(name).bgr, np.float32) * shade[inside][:, None]
    img[y0:y1, x0:x1] = crop.reshape(y1 - y0, sub, x1 - x0, sub, 3).mean(axis=(1, 3))
    return x0, y0, x1 - x0, y1 - y0


def plain_background(camera: Camera, rng: np.random.Generator) -> np.ndarray:
    """A wall over a floor, each a plain near-grey, the horizon at the camera's height."""
    img = np.empty((camera.height, camera.width, 3), np.float32)
    wall, floor = (np.clip(int(rng.integers(70, 200)) + rng.integers(-15, 16, 3), 0, 255) for _ in range(2))
    horizon = int(round(camera.cy))
    img[:horizon], img[horizon:] = wall, floor
    return img


@dataclasses.dataclass(frozen=True)
class Lens:
    blur: float = 0.8            # [px] Gaussian sigma of the optics
    noise: float = 2.0           # [grey levels] sensor noise
    linear: bool = True          # blur in linear light (as light mixes), not on the encoded values
    bayer: bool = False          # sampled through an RGGB mosaic, demosaiced bilinearly
    jpeg: int = 0                # JPEG quality of the delivered image (0: raw)


def photograph(img: np.ndarray, cast: str, rng: np.random.Generator, lens: Lens = Lens()) -> np.ndarray:
    """The camera's picture of the lit scene: the lens's blur, the lab's cast, sensor noise."""
    gains, exposure = CASTS[cast]
    if lens.linear:
        f = 255.0 * (img / 255.0) ** 2.2
        f = cv2.GaussianBlur(f, (0, 0), lens.blur) if lens.blur > 0 else f
        f = 255.0 * (np.clip(f, 0, 255) / 255.0) ** (1 / 2.2)
    else:
        f = cv2.GaussianBlur(img, (0, 0), lens.blur) if lens.blur > 0 else img.copy()
    f = f * exposure * np.array(gains[::-1], np.float32)
    f += rng.normal(0.0, lens.noise, f.shape).astype(np.float32)
    out = np.clip(f + 0.5, 0, 255).astype(np.uint8)
    if lens.bayer:
        raw = np.empty(out.shape[:2], np.uint8)
        raw[0::2, 0::2], raw[0::2, 1::2] = out[0::2, 0::2, 2], out[0::2, 1::2, 1]
        raw[1::2, 0::2], raw[1::2, 1::2] = out[1::2, 0::2, 1], out[1::2, 1::2, 0]
        out = cv2.cvtColor(raw, cv2.COLOR_BayerBG2BGR)          # OpenCV's name for RGGB
    if lens.jpeg:
        out = cv2.imdecode(cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, lens.jpeg])[1], cv2.IMREAD_COLOR)
    return out


def light_at(distance: float) -> float:
    """How bright a pole is lit at `distance` [m] from the camera: a lab's lights over the
    near end of the room, fading to 70 % at 8 m (a far pole is darker as well as smaller)."""
    return float(1.0 - 0.3 * np.clip((distance - 1.0) / 7.0, 0.0, 1.0))


def pole_photo(palette: Palette, kind: str, distance: float, camera: Camera, cast: str,
               rng: np.random.Generator, lens: Lens = Lens()) -> np.ndarray:
    """A calibration photo: one pole of `kind` at `distance`, near the image centre."""
    img = plain_background(camera, rng)
    u = camera.cx + float(rng.uniform(-30, 30))
    paint_pole(img, palette, kind, u, 2 * palette.radius * camera.fx / distance, camera, light_at(distance))
    return photograph(img, cast, rng, lens)


def pole_scene(palette: Palette, camera: Camera, cast: str, rng: np.random.Generator,
               n_poles: tuple[int, int] = (1, 3), distances: tuple[float, float] = (1.0, 8.0), lens: Lens = Lens()):
    """(image, [(kind, bearing, distance)]) of 1-3 poles at 1-8 m, wholly in the frame and
    apart from each other in it, the farthest painted first."""
    kinds = sorted(palette.codes)
    img = plain_background(camera, rng)
    placed: list[tuple[str, float, float, float, float]] = []
    for _ in range(int(rng.integers(n_poles[0], n_poles[1] + 1))):
        for _attempt in range(50):
            d = float(rng.uniform(*distances))
            width = 2 * palette.radius * camera.fx / d
            u = float(rng.uniform(width + 3, camera.width - width - 3))
            if all(abs(u - pu) > 0.5 * (width + pw) + 6 for _, _, _, pu, pw in placed):
                placed.append((kinds[int(rng.integers(len(kinds)))], math.atan2(camera.cx - u, camera.fx), d, u, width))
                break
    for kind, _, d, u, width in sorted(placed, key=lambda p: -p[2]):
        paint_pole(img, palette, kind, u, width, camera, light_at(d))
    return photograph(img, cast, rng, lens), [(k, b, d) for k, b, d, _, _ in placed]
