"""What a real camera does to the ideal picture: the degradations between the scene and
the image a driver publishes, each a parameter (0 / 1.0 / False = off).

In the order light meets them: the lens (optical blur, vignetting), the robot turning
during the exposure (horizontal motion blur), exposure, the sensor (white-balance error
per channel, the RGGB Bayer mosaic, read noise), the camera's processing (demosaicing,
gamma) and the compressed topic (JPEG). Deterministic given the generator: a seed gives the
same frames.
"""
from __future__ import annotations

import dataclasses

import cv2
import numpy as np


@dataclasses.dataclass(frozen=True)
class CameraModel:
    blur_sigma: float = 0.0                     # [px] optical blur (a lens plus an OLPF: 0.5-1.5)
    motion_blur: int = 0                        # [px] horizontal smear (a turning robot: up to 5)
    vignetting: float = 0.0                     # brightness lost in the corners (0.3 = 30 %)
    exposure: float = 1.0                       # light scale (0.5-1.5)
    white_balance: tuple[float, float, float] = (1.0, 1.0, 1.0)   # gains on R, G, B (0.8-1.2)
    bayer: bool = False                         # sample through an RGGB mosaic, demosaic with OpenCV
    noise_sigma: float = 0.0                    # [grey levels] sensor noise (up to 8)
    gamma: float = 1.0                          # out = in ** (1 / gamma)
    jpeg_quality: int = 0                       # 0 = raw; 50-90 as compressed image topics deliver

    def __post_init__(self) -> None:
        checks = (("blur_sigma", 0 <= self.blur_sigma <= 10), ("motion_blur", 0 <= self.motion_blur <= 50),
                  ("vignetting", 0 <= self.vignetting < 1), ("exposure", 0 < self.exposure <= 10),
                  ("white_balance", len(self.white_balance) == 3 and all(0 < g <= 5 for g in self.white_balance)),
                  ("noise_sigma", 0 <= self.noise_sigma <= 100), ("gamma", 0 < self.gamma <= 10),
                  ("jpeg_quality", self.jpeg_quality == 0 or 1 <= self.jpeg_quality <= 100))
        for name, ok in checks:
            if not ok:
                raise ValueError(f"camera model {name}: out of range, got {getattr(self, name)!r}")

    @property
    def ideal(self) -> bool:
        return self == CameraModel()


def degrade(img_bgr: np.ndarray, model: CameraModel, rng: np.random.Generator | None = None) -> np.ndarray:
    """The image `model`'s camera would deliver of the ideal `img_bgr` (uint8 BGR)."""
    if model.ideal:
        return img_bgr
    m = model
    f = img_bgr.astype(np.float32)
    if m.blur_sigma > 0:
        f = cv2.GaussianBlur(f, (0, 0), m.blur_sigma)
    if m.motion_blur > 1:
        f = cv2.blur(f, (int(m.motion_blur), 1))
    h, w = f.shape[:2]
    gain = np.full((h, w), m.exposure, np.float32)
    if m.vignetting > 0:     # cos^4-like fall-off, `vignetting` lost at the corners
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        r2 = ((xx - (w - 1) / 2) ** 2 + (yy - (h - 1) / 2) ** 2) / (((w - 1) / 2) ** 2 + ((h - 1) / 2) ** 2)
        gain *= 1.0 - m.vignetting * r2
    f *= gain[..., None]
    r, g, b = m.white_balance
    f *= np.array([b, g, r], np.float32)                      # BGR order
    if m.bayer:
        raw = np.empty((h, w), np.float32)                    # RGGB: R at (even, even), B at (odd, odd)
        raw[0::2, 0::2] = f[0::2, 0::2, 2]
        raw[0::2, 1::2] = f[0::2, 1::2, 1]
        raw[1::2, 0::2] = f[1::2, 0::2, 1]
        raw[1::2, 1::2] = f[1::2, 1::2, 0]
        if m.noise_sigma > 0:
            raw += _rng(rng).normal(0.0, m.noise_sigma, raw.shape).astype(np.float32)
        # OpenCV names Bayer patterns by the second row's first two pixels: RGGB is "BG"
        f = cv2.cvtColor(np.clip(raw, 0, 255).astype(np.uint8), cv2.COLOR_BayerBG2BGR).astype(np.float32)
    elif m.noise_sigma > 0:
        f += _rng(rng).normal(0.0, m.noise_sigma, f.shape).astype(np.float32)
    f = np.clip(f, 0, 255)
    if m.gamma != 1.0:
        f = 255.0 * (f / 255.0) ** (1.0 / m.gamma)
    out = np.clip(f + 0.5, 0, 255).astype(np.uint8)
    if m.jpeg_quality:
        ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(m.jpeg_quality)])
        out = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    return out


def _rng(rng: np.random.Generator | None) -> np.random.Generator:
    return rng if rng is not None else np.random.default_rng(0)


# The worst setting of each degradation the detector must survive (issue: a real camera),
# and a realistic mixture of milder ones.
WORST = {
    "ideal": CameraModel(),
    "blur 1.5 px": CameraModel(blur_sigma=1.5),
    "motion blur 5 px": CameraModel(motion_blur=5),
    "vignetting 40 %": CameraModel(vignetting=0.4),
    "exposure 0.5": CameraModel(exposure=0.5),
    "exposure 1.5": CameraModel(exposure=1.5),
    "white balance +R-B 20 %": CameraModel(white_balance=(1.2, 1.0, 0.8)),
    "white balance -R+B 20 %": CameraModel(white_balance=(0.8, 1.0, 1.2)),
    "white balance +G 20 %": CameraModel(white_balance=(1.0, 1.2, 1.0)),
    "bayer RGGB": CameraModel(bayer=True),
    "noise 8": CameraModel(noise_sigma=8.0),
    "gamma 0.6": CameraModel(gamma=0.6),
    "gamma 1.6": CameraModel(gamma=1.6),
    "jpeg 50": CameraModel(jpeg_quality=50),
    "real camera": CameraModel(blur_sigma=0.8, vignetting=0.2, white_balance=(1.1, 1.0, 0.9), bayer=True,
                               noise_sigma=3.0, gamma=1.2, jpeg_quality=80),
}


def preset(name: str) -> CameraModel:
    """A named model of WORST ('' = ideal); spaces, underscores and case do not matter
    ('real_camera', 'Blur 1.5 px')."""
    def key(n: str) -> str:
        return n.lower().replace("_", " ").strip()
    if not name.strip():
        return CameraModel()
    for n, m in WORST.items():
        if key(n) == key(name):
            return m
    raise ValueError(f"unknown camera model {name!r}; expected one of: {', '.join(n.replace(' ', '_') for n in WORST)}")
