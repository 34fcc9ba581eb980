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

from roleswitch_robot.vision import Camera

# the mosaic's colour at (even, even), (even, odd), (odd, even), (odd, odd) -> OpenCV's name
# for it (OpenCV names a pattern by the second row's second and third pixels)
BAYER_CODES = {"RGGB": "BG", "BGGR": "RG", "GRBG": "GB", "GBRG": "GR"}
DEMOSAIC = {"bilinear": "", "vng": "_VNG", "ea": "_EA"}
_CHANNEL = {"B": 0, "G": 1, "R": 2}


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
    # what a given camera does its own way (the widened sweep varies them)
    bayer_pattern: str = "RGGB"                 # the mosaic's phase against the pixel grid: RGGB, BGGR, GRBG, GBRG
    demosaic: str = "bilinear"                  # bilinear | vng | ea (OpenCV's three demosaicing algorithms)
    jpeg_offset: tuple[int, int] = (0, 0)       # [px] the 8x8 JPEG block grid shifted against the image (0-7)
    distortion_k1: float = 0.0                  # radial lens distortion (barrel < 0): plumb_bob k1, as camera_info's D[0]

    def __post_init__(self) -> None:
        checks = (("blur_sigma", 0 <= self.blur_sigma <= 10), ("motion_blur", 0 <= self.motion_blur <= 50),
                  ("vignetting", 0 <= self.vignetting < 1), ("exposure", 0 < self.exposure <= 10),
                  ("white_balance", len(self.white_balance) == 3 and all(0 < g <= 5 for g in self.white_balance)),
                  ("noise_sigma", 0 <= self.noise_sigma <= 100), ("gamma", 0 < self.gamma <= 10),
                  ("jpeg_quality", self.jpeg_quality == 0 or 1 <= self.jpeg_quality <= 100),
                  ("bayer_pattern", self.bayer_pattern in BAYER_CODES), ("demosaic", self.demosaic in DEMOSAIC),
                  ("jpeg_offset", len(self.jpeg_offset) == 2 and all(0 <= int(v) <= 7 for v in self.jpeg_offset)),
                  ("distortion_k1", -0.5 <= self.distortion_k1 <= 0.5))
        for name, ok in checks:
            if not ok:
                raise ValueError(f"camera model {name}: out of range, got {getattr(self, name)!r}")

    @property
    def ideal(self) -> bool:
        return self == CameraModel()

    def calibrated(self, camera: Camera) -> Camera:
        """`camera` as its calibration (camera_info) describes it behind this model's lens."""
        return dataclasses.replace(camera, distortion=(self.distortion_k1,)) if self.distortion_k1 else camera


def degrade(img_bgr: np.ndarray, model: CameraModel, rng: np.random.Generator | None = None,
            camera: Camera | None = None) -> np.ndarray:
    """The image `model`'s camera would deliver of the ideal `img_bgr` (uint8 BGR) that the
    pinhole `camera` (default: the standard camera at the image's size) saw."""
    if model.ideal:
        return img_bgr
    m = model
    f = img_bgr.astype(np.float32)
    if m.distortion_k1:
        h, w = f.shape[:2]
        f = _distort(f, m.calibrated(camera or Camera(width=w, height=h)))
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
        raw = np.empty((h, w), np.float32)                    # e.g. RGGB: R at (even, even), B at (odd, odd)
        pat = m.bayer_pattern
        for k, (r0, c0) in enumerate(((0, 0), (0, 1), (1, 0), (1, 1))):
            raw[r0::2, c0::2] = f[r0::2, c0::2, _CHANNEL[pat[k]]]
        if m.noise_sigma > 0:
            raw += _rng(rng).normal(0.0, m.noise_sigma, raw.shape).astype(np.float32)
        code = getattr(cv2, f"COLOR_Bayer{BAYER_CODES[pat]}2BGR{DEMOSAIC[m.demosaic]}")
        f = cv2.cvtColor(np.clip(raw, 0, 255).astype(np.uint8), code).astype(np.float32)
    elif m.noise_sigma > 0:
        f += _rng(rng).normal(0.0, m.noise_sigma, f.shape).astype(np.float32)
    f = np.clip(f, 0, 255)
    if m.gamma != 1.0:
        f = 255.0 * (f / 255.0) ** (1.0 / m.gamma)
    out = np.clip(f + 0.5, 0, 255).astype(np.uint8)
    if m.jpeg_quality:
        dx, dy = (int(v) for v in m.jpeg_offset)     # the block grid starts dx, dy pixels before the image
        padded = cv2.copyMakeBorder(out, dy, 0, dx, 0, cv2.BORDER_REPLICATE) if dx or dy else out
        ok, buf = cv2.imencode(".jpg", padded, [cv2.IMWRITE_JPEG_QUALITY, int(m.jpeg_quality)])
        out = cv2.imdecode(buf, cv2.IMREAD_COLOR)[dy:, dx:]
    return out


def _distort(f: np.ndarray, lens: Camera) -> np.ndarray:
    """What a lens with `lens.distortion` delivers: each delivered pixel shows the ideal
    picture where the pinhole would have put it (the calibration's own model, so the
    detector's undistortion of camera_info's D inverts it)."""
    h, w = f.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64) + 0.5          # pixel centres
    u, v = lens.undistort(xx, yy)
    return cv2.remap(f, (u - 0.5).astype(np.float32), (v - 0.5).astype(np.float32), cv2.INTER_LINEAR,
                     borderMode=cv2.BORDER_REPLICATE)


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
