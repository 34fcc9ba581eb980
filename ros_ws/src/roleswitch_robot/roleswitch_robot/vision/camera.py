"""A pinhole camera on the robot: intrinsics, projection of robot-frame points, and the
inverse (bearing and elevation of a pixel), shared by the renderer and the detector.

Frames: robot x forward, y left, z up (REP 103); the camera sits mount_height above the
floor on the robot's axis, pitched down by `tilt`. Pixel (u, v): u right, v down, pixel
j covering [j, j+1), so the principal point of a W x H image is (W/2, H/2) unless a
calibration (camera_info's K) says otherwise. `project` and `ray` are the ideal pinhole; a
real lens bends the picture (camera_info's D, the plumb_bob model): `undistort` takes a
pixel of the delivered image to where the pinhole would have put it, `distort` back.
"""
from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class Camera:
    width: int = 320                     # [px]
    height: int = 240                    # [px]
    hfov: float = math.radians(80.0)     # [rad] a wide-angle lens (the paper's Sony XC999 had one)
    mount_height: float = 0.5            # [m] lens on a short mast on the Pioneer2-DXE deck
    tilt: float = 0.0                    # [rad] pitch down
    centre: tuple[float, float] | None = None     # [px] principal point, if not the image centre
    distortion: tuple[float, ...] = ()            # plumb_bob k1, k2, p1, p2, k3 (camera_info D); () = none

    def __post_init__(self) -> None:
        if not (isinstance(self.width, int) and isinstance(self.height, int) and self.width >= 16 and self.height >= 16):
            raise ValueError(f"Camera: width and height must be integers >= 16, got {self.width}x{self.height}")
        if not 0.0 < self.hfov < math.pi:
            raise ValueError(f"Camera: hfov must be in (0, pi) rad, got {self.hfov}")
        if not (math.isfinite(self.mount_height) and math.isfinite(self.tilt) and abs(self.tilt) < math.pi / 2):
            raise ValueError(f"Camera: bad mount_height {self.mount_height} or tilt {self.tilt}")
        if self.centre is not None and not (len(self.centre) == 2 and all(math.isfinite(c) for c in self.centre)):
            raise ValueError(f"Camera: centre must be two finite pixel coordinates, got {self.centre!r}")
        if len(self.distortion) > 5 or not all(math.isfinite(k) and abs(k) < 10 for k in self.distortion):
            raise ValueError(f"Camera: distortion must be up to 5 plumb_bob coefficients (k1 k2 p1 p2 k3), "
                             f"each finite and < 10, got {self.distortion!r}")

    @classmethod
    def from_camera_info(cls, width: int, height: int, k, d=(), distortion_model: str = "plumb_bob",
                         **mount) -> Camera:
        """A camera from sensor_msgs/CameraInfo's fields (K row-major; ROS puts pixel centres
        at integers, this module at +0.5). Only plumb_bob / rational_polynomial's first five
        coefficients are used; ValueError names a field that cannot be used."""
        fx, fy, cx, cy = float(k[0]), float(k[4]), float(k[2]), float(k[5])
        if not (fx > 0 and math.isfinite(fx)) or not (fy > 0 and math.isfinite(fy)):
            raise ValueError(f"camera_info k: focal lengths must be positive, got fx={fx}, fy={fy}")
        if abs(fy - fx) > 1e-3 * fx:
            raise ValueError(f"camera_info k: fx={fx} and fy={fy} differ (non-square pixels are not supported)")
        d = tuple(float(v) for v in (d or ()))
        if any(d) and distortion_model not in ("plumb_bob", "rational_polynomial"):
            raise ValueError(f"camera_info distortion_model {distortion_model!r}: expected plumb_bob")
        centre = None if (abs(cx + 0.5 - 0.5 * width) < 1e-6 and abs(cy + 0.5 - 0.5 * height) < 1e-6) else \
            (cx + 0.5, cy + 0.5)
        return cls(width=int(width), height=int(height), hfov=2.0 * math.atan(0.5 * width / fx), centre=centre,
                   distortion=d[:5] if any(d) else (), **mount)
    @property
    def fx(self) -> float:
        return 0.5 * self.width / math.tan(0.5 * self.hfov)

    @property
    def fy(self) -> float:
        return self.fx                   # square pixels

    @property
    def cx(self) -> float:
        return 0.5 * self.width if self.centre is None else self.centre[0]

    @property
    def cy(self) -> float:
        return 0.5 * self.height if self.centre is None else self.centre[1]

    def _coefficients(self) -> tuple[float, float, float, float, float]:
        k = tuple(self.distortion) + (0.0,) * (5 - len(self.distortion))
        return k  # type: ignore[return-value]

    def distort(self, u, v):
        """Pinhole pixel -> the pixel a lens with `distortion` shows it at (floats or arrays)."""
        if not any(self.distortion):
            return u, v
        k1, k2, p1, p2, k3 = self._coefficients()
        x, y = (u - self.cx) / self.fx, (v - self.cy) / self.fy
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        return self.cx + self.fx * xd, self.cy + self.fy * yd

    def undistort(self, u, v):
        """A pixel of the delivered image -> where the ideal pinhole would have put it
        (fixed-point iteration of the plumb_bob model; floats or arrays)."""
        if not any(self.distortion):
            return u, v
        k1, k2, p1, p2, k3 = self._coefficients()
        xd, yd = (u - self.cx) / self.fx, (v - self.cy) / self.fy
        x, y = xd, yd
        for _ in range(30):
            r2 = x * x + y * y
            radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
            x = (xd - 2.0 * p1 * x * y - p2 * (r2 + 2.0 * x * x)) / radial
            y = (yd - p1 * (r2 + 2.0 * y * y) - 2.0 * p2 * x * y) / radial
        return self.cx + self.fx * x, self.cy + self.fy * y

    def project(self, x: float, y: float, z: float) -> tuple[float, float, float] | None:
        """Robot-frame point -> (u, v, depth along the optical axis); None behind the lens."""
        ct, st = math.cos(self.tilt), math.sin(self.tilt)
        dz = z - self.mount_height
        depth = x * ct - dz * st
        if depth <= 1e-6:
            return None
        up = x * st + dz * ct
        return self.cx - self.fx * y / depth, self.cy - self.fy * up / depth, depth

    def ray(self, u: float, v: float) -> tuple[float, float, float]:
        """Robot-frame direction (not unit) of the ray through pixel (u, v)."""
        a, b = (u - self.cx) / self.fx, -(v - self.cy) / self.fy
        ct, st = math.cos(self.tilt), math.sin(self.tilt)
        return ct + b * st, -a, -st + b * ct

    def width_px(self, radius: float, range_m: float, bearing: float) -> float:
        """[px] the width in the image of a pole of `radius` at horizontal `range_m` and
        `bearing` (2 fx r / depth)."""
        return 2.0 * self.fx * radius / (range_m * max(1e-9, math.cos(bearing)))

    def bearing(self, u: float, v: float) -> float:
        """[rad] CCW from the robot's heading of the ray through (u, v)."""
        dx, dy, _ = self.ray(u, v)
        return math.atan2(dy, dx)

    def tan_elevation(self, u: float, v: float) -> float:
        dx, dy, dz = self.ray(u, v)
        return dz / math.hypot(dx, dy)

    def camera_info(self, frame_id: str = "camera") -> dict:
        """The sensor_msgs/CameraInfo fields (D = `distortion`, plumb_bob)."""
        fx, fy, cx, cy = self.fx, self.fy, self.cx - 0.5, self.cy - 0.5   # ROS: pixel centres at integers
        return {"header": {"frame_id": frame_id}, "width": self.width, "height": self.height,
                "distortion_model": "plumb_bob", "d": list(self._coefficients()),
                "k": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
                "r": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                "p": [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]}
