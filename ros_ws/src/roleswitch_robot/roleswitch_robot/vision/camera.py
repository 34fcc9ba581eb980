"""A pinhole camera on the robot: intrinsics, projection of robot-frame points, and the
inverse (bearing and elevation of a pixel), shared by the renderer and the detector.

Frames: robot x forward, y left, z up (REP 103); the camera sits mount_height above the
floor on the robot's axis, pitched down by `tilt`. Pixel (u, v): u right, v down, pixel
j covering [j, j+1), so the principal point of a W x H image is (W/2, H/2).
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

    def __post_init__(self) -> None:
        if not (isinstance(self.width, int) and isinstance(self.height, int) and self.width >= 16 and self.height >= 16):
            raise ValueError(f"Camera: width and height must be integers >= 16, got {self.width}x{self.height}")
        if not 0.0 < self.hfov < math.pi:
            raise ValueError(f"Camera: hfov must be in (0, pi) rad, got {self.hfov}")
        if not (math.isfinite(self.mount_height) and math.isfinite(self.tilt) and abs(self.tilt) < math.pi / 2):
            raise ValueError(f"Camera: bad mount_height {self.mount_height} or tilt {self.tilt}")

    @property
    def fx(self) -> float:
        return 0.5 * self.width / math.tan(0.5 * self.hfov)

    @property
    def fy(self) -> float:
        return self.fx                   # square pixels

    @property
    def cx(self) -> float:
        return 0.5 * self.width

    @property
    def cy(self) -> float:
        return 0.5 * self.height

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

    def bearing(self, u: float, v: float) -> float:
        """[rad] CCW from the robot's heading of the ray through (u, v)."""
        dx, dy, _ = self.ray(u, v)
        return math.atan2(dy, dx)

    def tan_elevation(self, u: float, v: float) -> float:
        dx, dy, dz = self.ray(u, v)
        return dz / math.hypot(dx, dy)

    def camera_info(self, frame_id: str = "camera") -> dict:
        """The sensor_msgs/CameraInfo fields (no distortion: an ideal pinhole)."""
        fx, fy, cx, cy = self.fx, self.fy, self.cx - 0.5, self.cy - 0.5   # ROS: pixel centres at integers
        return {"header": {"frame_id": frame_id}, "width": self.width, "height": self.height,
                "distortion_model": "plumb_bob", "d": [0.0] * 5,
                "k": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
                "r": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                "p": [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]}
