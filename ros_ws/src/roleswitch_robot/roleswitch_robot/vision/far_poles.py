"""Far versions of a near pole photo: what the same pole looks like farther away.

A pole far away is small, blurred and darker, and its bands mix with each other and with
the background. A calibration taken only up close sets colour boxes too tight for that.
Here a photo's pole (with the photo's own background round it) is shrunk to a target
width in pixels: blurred to the scale first (the sensor integrates the light of the
smaller image), resampled at several sub-pixel phases, then blurred by the lens (whose
blur, in pixels, does not shrink with the pole). The colours the detector then sees are
read as the small-pole path reads them: the mean of two columns through the pole, at the
middle rows of each band.
"""
from __future__ import annotations

import dataclasses

import cv2
import numpy as np

FAR_WIDTHS = (4.0, 5.0, 6.0, 8.0, 11.0)    # [px] the far poles synthesised (4 px: the smallest read)
PHASES = (0.0, 0.25, 0.5, 0.75)            # [px] sub-pixel positions of the far pole's centre


@dataclasses.dataclass(frozen=True)
class FarPole:
    width: float                    # [px] the pole's width in the small image
    image: np.ndarray               # float32 BGR, the small crop
    u: float                        # [px] the pole's centre column in it
    top: float                      # [px] rows of its top and bottom ends
    bottom: float
    scale: float = 1.0              # its size in the small image over its size in the photo


def lens_blur(img: np.ndarray, box: tuple[int, int, int, int]) -> float:
    """[px] the lens's blur (Gaussian sigma) in a photo, from the sharpness of the pole's
    sides: the 20-80 % rise of the middle band's colour distance to the background, across
    each side, is 1.68 sigma for a blurred step. Clamped to 0.3-2.5 px."""
    x, y, w, h = box
    rows = img[y + int(0.4 * h):y + int(0.6 * h) + 1].astype(np.float32)
    if rows.shape[0] == 0 or w < 6:
        return 0.8
    widths = []
    for row in rows:
        bg = 0.5 * (row[max(0, x - 6)] + row[min(row.shape[0] - 1, x + w + 5)])
        dist = np.linalg.norm(row - bg, axis=1)
        peak = float(dist[x + w // 4:x + w - w // 4].mean()) if w >= 4 else float(dist.max())
        if peak < 30:
            continue
        f = dist / peak
        for side in (range(max(0, x - 6), x + w // 2), range(min(len(f) - 1, x + w + 5), x + w // 2, -1)):
            xs = list(side)
            a = _crossing(f, xs, 0.2)
            b = _crossing(f, xs, 0.8)
            if a is not None and b is not None:
                widths.append(abs(b - a))
    return float(np.clip(np.median(widths) / 1.68, 0.3, 2.5)) if widths else 0.8


def _crossing(f: np.ndarray, xs: list[int], level: float) -> float | None:
    for p, q in zip(xs, xs[1:]):
        if (f[p] - level) * (f[q] - level) <= 0 and f[p] != f[q]:
            return p + (level - f[p]) / (f[q] - f[p]) * (q - p)
    return None


def shrink(img: np.ndarray, box: tuple[int, int, int, int], width: float, phase: float,
           blur: float) -> FarPole | None:
    """The photo's pole at `width` px (None when that is not smaller than it is)."""
    x, y, w, h = box
    scale = width / w
    if scale >= 0.9:
        return None
    m = w + 4                                       # one pole width of its own background on each side
    x0, y0 = max(0, x - m), max(0, y - m)
    x1, y1 = min(img.shape[1], x + w + m), min(img.shape[0], y + h + m)
    crop = img[y0:y1, x0:x1].astype(np.float32)
    crop = cv2.GaussianBlur(crop, (0, 0), 0.5 / scale)          # the pixels of the small image integrate
    shift = np.float32([[scale, 0, phase], [0, scale, 0]])
    size = (max(1, int(np.ceil(crop.shape[1] * scale + 1))), max(1, int(np.ceil(crop.shape[0] * scale + 1))))
    small = cv2.warpAffine(crop, shift, size, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    small = cv2.GaussianBlur(small, (0, 0), blur)
    return FarPole(width, small, (x - x0 + 0.5 * w) * scale + phase, (y - y0) * scale, (y + h - y0) * scale, scale)


def band_profiles(far: FarPole) -> list[np.ndarray]:
    """The colours of the three bands as the small-pole path reads them: per middle row of a
    band, the mean of the two columns nearest the pole's centre (N x 3 float32 BGR each)."""
    c = int(np.floor(far.u - 1.0 + 0.5))
    cols = far.image[:, max(0, c):c + 2].mean(axis=1)
    out = []
    third = (far.bottom - far.top) / 3
    for k in range(3):
        a, b = far.top + k * third, far.top + (k + 1) * third
        lo, hi = int(np.floor(a + 0.3 * third)), int(np.ceil(b - 0.3 * third))
        out.append(cols[lo:max(hi, lo + 1)])
    return out


def compressed(far: FarPole, quality: int, offset: int) -> FarPole:
    """`far` through a JPEG at `quality`, its block grid `offset` px from the crop's corner
    (a far pole's bands are a few pixels: the 2x2 shared chroma and the quantised blocks
    desaturate them, which a near photo's own JPEG does not show)."""
    img = np.clip(far.image + 0.5, 0, 255).astype(np.uint8)
    padded = cv2.copyMakeBorder(img, offset, 0, offset, 0, cv2.BORDER_REPLICATE)
    ok, buf = cv2.imencode(".jpg", padded, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    out = cv2.imdecode(buf, cv2.IMREAD_COLOR)[offset:, offset:].astype(np.float32)
    return dataclasses.replace(far, image=out)


def far_band_samples(img: np.ndarray, box: tuple[int, int, int, int], blur: float,
                     widths=FAR_WIDTHS, jpeg: int = 0) -> dict[float, list[np.ndarray]]:
    """{width: [top, middle, bottom] samples} of the photo's pole shrunk to each width
    (then through a JPEG at quality `jpeg`, when the camera's images are compressed)."""
    out: dict[float, list[np.ndarray]] = {}
    for width in widths:
        per_band: list[list[np.ndarray]] = [[], [], []]
        for k, phase in enumerate(PHASES):
            far = shrink(img, box, width, phase, blur)
            if far is None:
                break
            if jpeg:
                far = compressed(far, jpeg, 2 * k)
            for k, px in enumerate(band_profiles(far)):
                per_band[k].append(px)
        if per_band[0]:
            out[width] = [np.concatenate(p) for p in per_band]
    return out


def place(canvas: np.ndarray, far: FarPole, u: float, top: float) -> float:
    """Paste `far` into the float image `canvas` with its centre near column u and its top
    at row `top` (whole-pixel offsets, so its sub-pixel phase stays); its centre column."""
    dx, dy = int(round(u - far.u)), int(round(top - far.top))
    h, w = far.image.shape[:2]
    x0, y0 = max(0, dx), max(0, dy)
    x1, y1 = min(canvas.shape[1], dx + w), min(canvas.shape[0], dy + h)
    if x1 > x0 and y1 > y0:
        canvas[y0:y1, x0:x1] = far.image[y0 - dy:y1 - dy, x0 - dx:x1 - dx]
    return dx + far.u
