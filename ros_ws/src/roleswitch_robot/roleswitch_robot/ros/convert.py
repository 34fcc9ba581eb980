"""Message <-> core conversions shared by the nodes (no decisions here).

Every function that reads a message validates it and raises MessageError with what is
wrong; nodes log that and skip the message.
"""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, PointCloud2, PointField

from ..core.percept import KIND_NAMES
from ..core.sonar import echo_of_point, sonar_points
from ..core.states import trigger_bits as state_trigger_bits

SONAR_FIELDS = ("x", "y", "z")
# electromagnet: sent when it changes, so reliable and latched (a driver that starts late
# still gets the current state); a volatile subscriber matches it too
MAGNET_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
# events: rare and each one matters (a reward, a repair), so the publisher keeps the last
# EVENTS_HISTORY for a subscriber that matches late (a logger, a test's observer started
# while discovery is still going on). Robot nodes subscribe volatile: they count the events
# of the current iteration and must not be handed old ones again.
EVENTS_HISTORY = 100
EVENTS_QOS = QoSProfile(depth=EVENTS_HISTORY, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
# role_selector's answers (one per iteration in lockstep): a monitor, or a test, whose
# subscription matches seconds late still gets the last 1,000 (~10 s), as it gets the events
ROLE_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class MessageError(ValueError):
    """A message that cannot be used (wrong encoding, size, NaN...)."""


def stamp_of(seconds: float) -> Time:
    t = Time()
    ns = int(round(seconds * 1e9))
    t.sec, t.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    return t


def seconds_of(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def iteration_of(stamp: Time, dt: float) -> int:
    """The world iteration a sim stamp stands for (stamps are iteration * dt)."""
    return int(round(seconds_of(stamp) / dt))


def yaw_of_quaternion(x: float, y: float, z: float, w: float) -> float:
    """The heading [rad] of an orientation. A pure yaw (x = y = 0, what a Pioneer driver
    sends) is read as 2 atan2(z, w): with exact_yaw_quaternion that gives back the
    world's heading to the last bit; any other orientation is read by the general formula."""
    if x == 0.0 and y == 0.0:
        yaw = 2.0 * math.atan2(z, w)
        if yaw > math.pi:          # w < 0: the same rotation as (-z, -w)
            yaw -= 2.0 * math.pi
        elif yaw < -math.pi:
            yaw += 2.0 * math.pi
        return yaw
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def exact_yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by yaw about z whose yaw_of_quaternion is yaw exactly:
    sin / cos of the half angle, then z or w moved by an ulp where rounding needs it (the
    norm stays 1 within 1e-16). So a heading crosses the pose topic bit for bit."""
    z, w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    if yaw_of_quaternion(0.0, 0.0, z, w) == yaw:
        return 0.0, 0.0, z, w
    for steps in range(1, 5):
        for cz, cw in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            zz, ww = z, w
            for _ in range(steps):
                zz = math.nextafter(zz, cz * math.inf) if cz else zz
                ww = math.nextafter(ww, cw * math.inf) if cw else ww
            if yaw_of_quaternion(0.0, 0.0, zz, ww) == yaw:
                return 0.0, 0.0, zz, ww
    return 0.0, 0.0, z, w          # never reached in tests/test_twin.py's 24,006 headings


def image_to_bgr(msg: Image) -> np.ndarray:
    if msg.encoding not in ("bgr8", "rgb8"):
        raise MessageError(f"image encoding {msg.encoding!r} not supported (bgr8 or rgb8)")
    if msg.width == 0 or msg.height == 0:
        raise MessageError(f"empty image ({msg.width}x{msg.height})")
    if msg.step < 3 * msg.width or len(msg.data) < msg.step * msg.height:
        raise MessageError(f"image data too short: {len(msg.data)} bytes for {msg.width}x{msg.height} "
                           f"step {msg.step}")
    buf = np.frombuffer(bytes(msg.data) if not isinstance(msg.data, (bytes, bytearray)) else msg.data,
                        dtype=np.uint8)
    img = buf[:msg.step * msg.height].reshape(msg.height, msg.step)[:, :3 * msg.width].reshape(
        msg.height, msg.width, 3)
    return np.ascontiguousarray(img[:, :, ::-1]) if msg.encoding == "rgb8" else img


def bgr_to_image(img: np.ndarray, stamp: Time, frame_id: str) -> Image:
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(img.shape[0]), int(img.shape[1])
    msg.encoding = "bgr8"
    msg.is_bigendian = 0
    msg.step = 3 * msg.width
    msg.data = img.tobytes()
    return msg


def sonar_to_cloud(ranges: np.ndarray, angles: np.ndarray, radius: float, stamp: Time, frame_id: str) -> PointCloud2:
    """16 sonar echoes as points in base_link (p2os2 style): each at rim + range along its axis."""
    xy = np.empty((len(ranges), 2))
    sonar_points(np.asarray(angles, np.float64), np.asarray(ranges, np.float64), float(radius), xy)
    pts = np.zeros((len(ranges), 3), np.float32)
    pts[:, :2] = xy
    msg = PointCloud2()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = 1, len(ranges)
    msg.fields = [PointField(name=n, offset=4 * k, datatype=PointField.FLOAT32, count=1)
                  for k, n in enumerate(SONAR_FIELDS)]
    msg.is_bigendian = False
    msg.point_step, msg.row_step = 12, 12 * len(ranges)
    msg.is_dense = True
    msg.data = pts.tobytes()
    return msg


def cloud_to_echoes(msg: PointCloud2, radius: float, max_range: float) -> list[tuple[float, float]]:
    """(bearing, distance from the robot's rim) of every point nearer than max_range."""
    names = {f.name: f for f in msg.fields}
    if "x" not in names or "y" not in names or names["x"].datatype != PointField.FLOAT32:
        raise MessageError("sonar cloud needs float32 x and y fields")
    n = msg.width * msg.height
    if msg.point_step < 8 or len(msg.data) < n * msg.point_step:
        raise MessageError(f"sonar cloud data too short: {len(msg.data)} bytes for {n} points")
    raw = np.frombuffer(bytes(msg.data), dtype=np.uint8)[:n * msg.point_step].reshape(n, msg.point_step)
    x = raw[:, names["x"].offset:names["x"].offset + 4].copy().view(np.float32).ravel()
    y = raw[:, names["y"].offset:names["y"].offset + 4].copy().view(np.float32).ravel()
    out = []
    for xi, yi in zip(x.tolist(), y.tolist()):
        echo, bearing, d = echo_of_point(xi, yi, radius, max_range)   # the engine's reading of a cloud
        if echo:
            out.append((bearing, d))
    return out


def trigger_bits(msg) -> int:
    """A Triggers message's four booleans as the core's trigger bits (core.states)."""
    return state_trigger_bits(msg.detect_enemy, msg.is_invasion, msg.detect_dead, msg.is_dieoff)


def blob_rows(msg) -> list[tuple[int, float, float, float, float]]:
    """(kind, forward, left, range, id) of every usable blob, for core.percept.fold_blobs: the
    position in the robot frame as the blob gives it (world_sim's geometric perception
    gives the engine's own numbers), or from range and bearing when it is unset (forward
    = left = 0, or not finite). Blobs with NaN / negative range or an unknown kind are dropped."""
    out = []
    for b in msg.blobs:
        if not (math.isfinite(b.bearing) and math.isfinite(b.range)) or b.range < 0 or b.kind >= len(KIND_NAMES):
            continue
        fx, fy = float(b.forward), float(b.left)
        if not (math.isfinite(fx) and math.isfinite(fy)) or (fx == 0.0 and fy == 0.0 and b.range > 0.0):
            fx, fy = b.range * math.cos(b.bearing), b.range * math.sin(b.bearing)
        out.append((int(b.kind), fx, fy, float(b.range), float(b.object_id)))
    return out


def apply_reward_event(r: np.ndarray, event: int) -> bool:
    """Fold a BehaviourEvent into the core's event flags of robot row r (what the world sets
    in the engine); True when it was one of them."""
    from roleswitch_msgs.msg import BehaviourEvent

    from ..core.row import RobotRow
    row = RobotRow(r)
    if event == BehaviourEvent.MINE_DELIVERED:
        row.ev_delivered += 1.0
    elif event == BehaviourEvent.ROBOT_FIXED:
        row.ev_fixed += 1.0
    elif event == BehaviourEvent.REPAIRED:
        row.ev_repaired = 1.0
    else:
        return False
    return True


# outline colour of each blob kind in the image overlay (Blob.KIND_*: unknown, enemy, base,
# mine, marker, robot alive, robot dead) — the colours the poles' roles suggest
OVERLAY_RGB = ((0.7, 0.7, 0.7), (1.0, 0.0, 1.0), (0.2, 0.4, 1.0), (1.0, 0.5, 0.0), (0.0, 0.9, 0.0),
               (0.0, 0.9, 0.9), (1.0, 0.9, 0.0))


def blobs_to_image_marker(msg):
    """One visualization_msgs/ImageMarker (LINE_LIST) outlining every blob's pixel box, in
    the image's header: the overlay Foxglove's Image panel and RViz's image display draw."""
    from geometry_msgs.msg import Point
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import ImageMarker
    m = ImageMarker()
    m.header = msg.header
    m.ns, m.id, m.type, m.action, m.scale = "blobs", 0, ImageMarker.LINE_LIST, ImageMarker.ADD, 2.0
    m.outline_color = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
    for b in msg.blobs:
        x0, y0, x1, y1 = float(b.x), float(b.y), float(b.x + b.width), float(b.y + b.height)
        corners = ((x0, y0), (x1, y0), (x1, y1), (x0, y1))
        r, g, bl = OVERLAY_RGB[b.kind] if b.kind < len(OVERLAY_RGB) else OVERLAY_RGB[0]
        for k in range(4):
            for x, y in (corners[k], corners[(k + 1) % 4]):
                m.points.append(Point(x=x, y=y, z=0.0))
                m.outline_colors.append(ColorRGBA(r=r, g=g, b=bl, a=1.0))
    return m
