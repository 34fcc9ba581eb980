"""blob_detector: camera/image_raw (+ camera/camera_info) -> blobs (decoded barcode poles).

Parameters: palette (path; '' = the installed palette), mount_height [m], tilt [rad]
(where the camera sits; the intrinsics come from camera_info). A bad image (wrong
encoding or size, empty) is logged and skipped. `camera/blob_markers` (an ImageMarker
outlining each decoded pole, for Foxglove's and RViz's image views) is published only
while someone subscribes.
"""
from __future__ import annotations

import math

from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import ImageMarker

from roleswitch_msgs.msg import Blob, Blobs

from ..ros.convert import MessageError, blobs_to_image_marker, image_to_bgr
from ..ros.spin import param_descriptor, positive_param, run_node, typed_param
from ..vision import BarcodeDetector, Camera, ImageError, PaletteError


class BlobDetector(Node):
    driver_topics = ("camera/image_raw", "camera/camera_info")   # from a camera driver on a robot

    def __init__(self, **node_options) -> None:
        super().__init__("blob_detector", **node_options)
        d = param_descriptor
        self.declare_parameter("palette", "", d(description="palette YAML ('' = installed default)"))
        self.declare_parameter("mount_height", Camera().mount_height, d(description="[m] lens above the floor"))
        self.declare_parameter("tilt", 0.0, d(description="[rad] camera pitch down"))
        self.declare_parameter("read_cut_ends", True, d(description="read poles cut at the top/bottom (near ones)"))
        self.declare_parameter("min_width_px", 0.0, d(description="[px] refuse poles narrower than this "
                                                                   "(from their read range; 0: none)"))
        floor = typed_param(self, "min_width_px", float, lambda v: math.isfinite(v) and v >= 0.0, "a number >= 0 [px]")
        try:
            self.detector = BarcodeDetector.from_yaml(typed_param(self, "palette", str) or None,
                                                      read_cut_ends=typed_param(self, "read_cut_ends", bool),
                                                      min_width_px=floor)
        except PaletteError as e:
            raise SystemExit(f"blob_detector: parameter palette: {e}") from None
        if floor > 0.0:
            self.get_logger().info(f"refusing poles narrower than {floor:g} px (min_width_px)")
        self.mount = positive_param(self, "mount_height")
        self.tilt = typed_param(self, "tilt", float, lambda t: abs(t) < math.pi / 2, "an angle in (-pi/2, pi/2) rad")
        self.camera: Camera | None = None
        self.pub = self.create_publisher(Blobs, "blobs", 10)
        self.p_overlay = self.create_publisher(ImageMarker, "camera/blob_markers", 10)
        self.create_subscription(CameraInfo, "camera/camera_info", self._info, qos_profile_sensor_data)
        self.create_subscription(Image, "camera/image_raw", self._image, qos_profile_sensor_data)

    def _info(self, msg: CameraInfo) -> None:
        try:
            if not (msg.width >= 16 and msg.height >= 16):
                raise ValueError(f"size {msg.width}x{msg.height} (expected >= 16x16)")
            cam = Camera.from_camera_info(msg.width, msg.height, msg.k, msg.d, msg.distortion_model,
                                          mount_height=self.mount, tilt=self.tilt)
        except ValueError as e:
            self.get_logger().warning(f"camera_info ignored: {e}", throttle_duration_sec=5)
            return
        if cam != self.camera:
            self.camera = cam
            lens = f", distortion {list(cam.distortion)}" if cam.distortion else ""
            centre = f", principal point ({cam.cx - 0.5:.1f}, {cam.cy - 0.5:.1f})" if cam.centre else ""
            self.get_logger().info(f"camera {msg.width}x{msg.height}, hfov {math.degrees(cam.hfov):.1f} deg{centre}{lens}")

    def _image(self, msg: Image) -> None:
        if self.camera is None:
            self.camera = Camera(width=msg.width or 320, height=msg.height or 240, mount_height=self.mount,
                                 tilt=self.tilt) if msg.width >= 16 and msg.height >= 16 else None
            if self.camera is None:
                self.get_logger().warning("image skipped: no camera_info yet and the image is too small",
                                          throttle_duration_sec=5)
                return
        try:
            dets = self.detector.detect(image_to_bgr(msg), self.camera)
        except (MessageError, ImageError) as e:
            self.get_logger().warning(f"image skipped: {e}", throttle_duration_sec=5)
            return
        out = Blobs()
        out.header = msg.header
        out.image_width, out.image_height = msg.width, msg.height
        for det in dets:
            b = Blob()
            b.kind = KIND_OF.get(det.kind, Blob.KIND_UNKNOWN)
            b.code = "-".join(c.lower() for c in det.code)
            b.bearing, b.range = float(det.bearing), float(det.range)
            b.forward, b.left = b.range * math.cos(b.bearing), b.range * math.sin(b.bearing)
            b.x, b.y, b.width, b.height = box_in_frame(det.box, msg.width, msg.height)
            b.area, b.confidence = int(det.area), float(det.confidence)
            out.blobs.append(b)
        self.pub.publish(out)
        if self.p_overlay.get_subscription_count():
            self.p_overlay.publish(blobs_to_image_marker(out))


def box_in_frame(box, width: int, height: int) -> tuple[int, int, int, int]:
    """(x, y, w, h) of a detection's box cut to the image (the message's fields are
    unsigned): a pole so near that its ends leave the frame has a box beyond it."""
    x, y, w, h = (int(v) for v in box)
    x0, y0 = min(max(x, 0), width), min(max(y, 0), height)
    x1, y1 = min(max(x + w, x0), width), min(max(y + h, y0), height)
    return x0, y0, x1 - x0, y1 - y0


KIND_OF = {"ENEMY": Blob.KIND_ENEMY, "BASE": Blob.KIND_BASE, "MINE": Blob.KIND_MINE, "MARKER": Blob.KIND_MARKER,
           "ROBOT_ALIVE": Blob.KIND_ROBOT_ALIVE, "ROBOT_DEAD": Blob.KIND_ROBOT_DEAD}


def main(args: list[str] | None = None) -> None:
    run_node(BlobDetector, args)


if __name__ == "__main__":
    main()
