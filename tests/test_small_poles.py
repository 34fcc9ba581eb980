"""Small poles (4-8 px wide) through a Bayer mosaic and a JPEG: the project's own sweep, and
an independent path (a shaded cylinder painted here with numpy, a mosaic sampled here,
OpenCV's demosaicing, Pillow's JPEG encoder) that shares nothing with the renderer."""
from __future__ import annotations

import io
import math

import cv2
import numpy as np
import pytest

from roleswitch_robot.vision import BarcodeDetector, Camera, load_palette

PAL = load_palette()
DET = BarcodeDetector(PAL, read_cut_ends=True)
CAM90 = Camera(hfov=math.radians(90.0))


def shaded_pole(kind: str, u: float, width: float, camera: Camera, background=(128, 128, 128),
                sub: int = 8) -> np.ndarray:
    """A BGR image of one pole `width` px wide centred on column u over a plain background,
    its bands where the pinhole puts them for a level camera, each column shaded as a matte
    cylinder lit from the camera (brightness 0.55 + 0.45 cos of the surface's angle), the
    silhouette and band edges integrated over sub x sub samples per pixel."""
    d = 2 * PAL.radius * camera.fx / width
    top = camera.cy - camera.fy * (PAL.base_height + PAL.pole_height - camera.mount_height) / d
    bottom = camera.cy - camera.fy * (PAL.base_height - camera.mount_height) / d
    x0, x1 = int(u - width / 2) - 1, int(math.ceil(u + width / 2)) + 1
    y0, y1 = int(top) - 1, int(math.ceil(bottom)) + 1
    xs = x0 + (np.arange((x1 - x0) * sub) + 0.5) / sub              # sample centres [px]
    ys = y0 + (np.arange((y1 - y0) * sub) + 0.5) / sub
    crop = np.empty((len(ys), len(xs), 3))
    crop[:] = background
    s = (xs - u) / (0.5 * width)                                    # -1..1 across the pole
    inside = np.abs(s) < 1
    shade = 0.55 + 0.45 * np.sqrt(np.clip(1 - s * s, 0, 1))
    for k, name in enumerate(PAL.codes[kind]):
        z_top = PAL.base_height + (3 - k) * PAL.band_height
        v0 = camera.cy - camera.fy * (z_top - camera.mount_height) / d
        v1 = camera.cy - camera.fy * (z_top - PAL.band_height - camera.mount_height) / d
        rows = (ys >= v0) & (ys < v1)
        crop[np.ix_(rows, inside)] = np.array(PAL.colour(name).bgr, float) * shade[inside][:, None]
    img = np.empty((camera.height, camera.width, 3), np.uint8)
    img[:] = background
    img[y0:y1, x0:x1] = np.clip(crop.reshape(y1 - y0, sub, x1 - x0, sub, 3).mean(axis=(1, 3)) + 0.5, 0, 255)
    return img


def bayer_then_demosaic(bgr: np.ndarray, algorithm: str) -> np.ndarray:
    """Sample an RGGB mosaic (R at even rows and columns) and demosaic it with OpenCV."""
    raw = np.empty(bgr.shape[:2], np.uint8)
    raw[0::2, 0::2] = bgr[0::2, 0::2, 2]
    raw[0::2, 1::2] = bgr[0::2, 1::2, 1]
    raw[1::2, 0::2] = bgr[1::2, 0::2, 1]
    raw[1::2, 1::2] = bgr[1::2, 1::2, 0]
    suffix = {"bilinear": "", "vng": "_VNG", "ea": "_EA"}[algorithm]
    return cv2.cvtColor(raw, getattr(cv2, f"COLOR_BayerBG2BGR{suffix}"))      # OpenCV's name for RGGB


def pillow_jpeg(bgr: np.ndarray, quality: int) -> np.ndarray:
    from PIL import Image
    buf = io.BytesIO()
    Image.fromarray(bgr[:, :, ::-1]).save(buf, format="JPEG", quality=quality)       # 4:2:0, Pillow's default
    return np.asarray(Image.open(io.BytesIO(buf.getvalue())).convert("RGB"))[:, :, ::-1].copy()


DEGRADE = {"bayer bilinear": lambda i: bayer_then_demosaic(i, "bilinear"),
           "bayer vng": lambda i: bayer_then_demosaic(i, "vng"),
           "bayer ea": lambda i: bayer_then_demosaic(i, "ea"),
           "pillow jpeg 60": lambda i: pillow_jpeg(i, 60),
           "pillow jpeg 50": lambda i: pillow_jpeg(i, 50)}


@pytest.mark.parametrize("family", list(DEGRADE))
def test_a_small_shaded_pole_painted_elsewhere_is_read(family):
    """4.5-5 px wide (6.4-7.1 m on a 90-degree camera, where an independent renderer lost
    6 of 50), every kind, at sub-pixel positions across the frame: all read, nothing false."""
    missed, false = read_shaded_poles(36, (4.5, 5.0), 2024, lambda img, rng: DEGRADE[family](img),
                                      side=20, grey=(60, 200))
    assert not missed and not false, (missed, false)


def test_the_sweep_reads_small_poles_under_bayer_and_jpeg():
    """The sweep's own scenes (backgrounds varied), on a seed it was not tuned on: under
    every demosaicing algorithm from 4 px, under JPEG 50-60 from 4.5 px, all read; no false
    decode from 4 px up."""
    from roleswitch_sim.vision.measure.small_poles_bench import small_poles
    res = small_poles(24, seed=7, widths=(4.0, 4.5, 6.0))
    for (family, camera), cells in res.items():
        for width, (found, n, false) in cells.items():
            assert false == 0, (family, camera, width)
            if family.startswith("bayer") or width >= 4.5:
                assert found == n, (family, camera, width, found, n)


def real_camera_chain(bgr: np.ndarray, rng: np.random.Generator, red_gain: float = 1.1) -> np.ndarray:
    """A whole camera, in its order, written here: lens blur (sigma 0.8 px), vignetting
    (a fifth darker in the corners), an RGGB mosaic with sensor noise (sigma 3), bilinear
    demosaicing, a white balance off (red x red_gain, blue x (2 - red_gain)), gamma 1.2,
    Pillow's JPEG 80."""
    img = cv2.GaussianBlur(bgr.astype(np.float32), (0, 0), 0.8)
    h, w = img.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w]
    r2 = ((xx - w / 2) ** 2 + (yy - h / 2) ** 2) / ((w / 2) ** 2 + (h / 2) ** 2)
    img *= (1.0 - 0.2 * r2)[..., None]
    img += rng.normal(0.0, 3.0, img.shape)
    img = bayer_then_demosaic(np.clip(img + 0.5, 0, 255).astype(np.uint8), "bilinear").astype(np.float32)
    img *= np.array([2.0 - red_gain, 1.0, red_gain], np.float32)     # B, G, R gains
    img = 255.0 * (np.clip(img, 0, 255) / 255.0) ** (1 / 1.2)
    return pillow_jpeg(np.clip(img + 0.5, 0, 255).astype(np.uint8), 80)


def read_shaded_poles(n: int, widths: tuple[float, float], seed: int, degrade, side: float = 30,
                      grey: tuple[int, int] = (70, 190)) -> tuple[list, list]:
    """n shaded poles (kinds in turn) of widths in `widths`, at least `side` px from the
    frame's sides, each alone on a plain background near a grey level in `grey`, through
    `degrade(img, rng)`: (the poles missed, the false reads)."""
    rng = np.random.default_rng(seed)
    kinds = sorted(PAL.codes)
    missed, false = [], []
    for s in range(n):
        kind, width = kinds[s % len(kinds)], float(rng.uniform(*widths))
        u = float(rng.uniform(side, CAM90.width - side))
        level = int(rng.integers(*grey))
        bg = tuple(int(np.clip(level + t, 0, 255)) for t in rng.integers(-12, 13, 3))
        img = degrade(shaded_pole(kind, u, width, CAM90, bg), rng)
        bearing = math.atan2(CAM90.cx - u, CAM90.fx)
        dets = DET.detect(img, CAM90)
        hits = [d for d in dets if d.kind == kind and abs(d.bearing - bearing) < math.radians(2)]
        if not hits:
            missed.append((kind, round(width, 2), round(u, 1), bg))
        false += [d.kind for d in dets if d not in hits]
    return missed, false


@pytest.mark.parametrize("red_gain", [1.1, 0.9], ids=["warm", "cool"])
def test_a_4_px_pole_through_a_whole_camera_chain_is_read(red_gain):
    """4-5 px wide poles (8-10 m on the 80-degree camera) through every degradation of a
    real camera at once: a dark middle band between bright ones (ROBOT_DEAD's BLUE between
    YELLOW, BASE's under a cool cast) loses its boundary rows to blur on both sides and must
    still count as a band. The goal: >= 99 % read, no false decode."""
    missed, false = read_shaded_poles(180, (4.0, 5.0), 31, lambda i, r: real_camera_chain(i, r, red_gain))
    assert len(missed) <= 0.01 * 180 and not false, (len(missed), missed[:10], false)
