"""Messages world_sim publishes, built from a world's named read-outs (no node here)."""
from __future__ import annotations

import math

from geometry_msgs.msg import Point, Pose2D, TransformStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from roleswitch_msgs.msg import BehaviourEvent, Blob, Blobs, RobotStatus, Role, WorldStatus
from roleswitch_robot.core.events import EVENT_NAMES, MESSAGE_EVENTS
from roleswitch_robot.core.status import COLOURS, is_alive
from roleswitch_robot.ros.convert import exact_yaw_quaternion

from ..world.state import Worlds

WORLD_FRAME = "world"     # the arena; each robot's odom frame starts there (identity in simulation)
# REP 103 optical frame (z forward, x right, y down) in a body frame (x forward, y left, z up)
OPTICAL_IN_BODY = (-0.5, 0.5, -0.5, 0.5)
SONAR_HEIGHT = 0.2        # [m] the Pioneer's sonar rings above the floor [open: about bumper height]
# /tf_static as tf2's static broadcaster offers it: latched for late listeners
TF_STATIC_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def odom_frame(name: str) -> str:
    return f"{name}/odom"


def base_frame(name: str) -> str:
    return f"{name}/base_link"


def sonar_frame(name: str) -> str:
    """The sonar ring's frame (sonar/cloud's frame_id): base_link raised to the rings' height."""
    return f"{name}/sonar"


def camera_frame(name: str) -> str:
    """The camera's optical frame (the images' and camera_info's frame_id)."""
    return f"{name}/camera"


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def quaternion_product(a, b) -> tuple[float, float, float, float]:
    """a * b for (x, y, z, w) quaternions: first b, then a."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def _transform(stamp, parent: str, child: str, xyz=(0.0, 0.0, 0.0), q=(0.0, 0.0, 0.0, 1.0)) -> TransformStamped:
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, parent, child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (float(v) for v in xyz)
    r = t.transform.rotation
    r.x, r.y, r.z, r.w = (float(v) for v in q)
    return t


def static_transforms(names: list[str], mount_height: float, tilt: float, stamp) -> TFMessage:
    """/tf_static: world -> robotN/odom (identity: the simulated odometry does not drift)
    and robotN/base_link -> robotN/camera (the optical frame, mount_height up, pitched
    down by tilt) and robotN/base_link -> robotN/sonar (the rings, SONAR_HEIGHT up)."""
    pitch = (0.0, math.sin(0.5 * tilt), 0.0, math.cos(0.5 * tilt))
    cam_q = quaternion_product(pitch, OPTICAL_IN_BODY)
    out = TFMessage()
    for n in names:
        out.transforms.append(_transform(stamp, WORLD_FRAME, odom_frame(n)))
        out.transforms.append(_transform(stamp, base_frame(n), camera_frame(n), (0.0, 0.0, mount_height), cam_q))
        out.transforms.append(_transform(stamp, base_frame(n), sonar_frame(n), (0.0, 0.0, SONAR_HEIGHT)))
    return out


def robot_transforms(worlds: Worlds, b: int, names: list[str], stamp) -> TFMessage:
    """/tf: robotN/odom -> robotN/base_link of every robot, from its pose."""
    out = TFMessage()
    for n, (x, y, th) in zip(names, worlds.robot_poses(b)):
        out.transforms.append(_transform(stamp, odom_frame(n), base_frame(n), (x, y, 0.0), yaw_quaternion(float(th))))
    return out


def camera_info(info: dict, stamp, frame: str) -> CameraInfo:
    """A CameraInfo from vision.Camera.camera_info()'s fields."""
    ci = CameraInfo()
    ci.header.stamp, ci.header.frame_id = stamp, frame
    ci.width, ci.height, ci.distortion_model = info["width"], info["height"], info["distortion_model"]
    ci.d, ci.k, ci.r, ci.p = info["d"], info["k"], info["r"], info["p"]
    return ci


def geometric_blobs(worlds: Worlds, b: int, i: int, stamp, frame: str, camera) -> Blobs:
    """Robot i's blobs from the engine's geometric sensor (Worlds.blobs_seen: the field of
    view, ranges and occlusion its robots perceive), in the engine's order and with its
    exact numbers: the robot frame position, range and object id; bearing = atan2."""
    out = Blobs()
    out.header.stamp, out.header.frame_id = stamp, frame
    out.image_width, out.image_height = camera.width, camera.height
    for kind, fx, fy, rng, oid in worlds.blobs_seen(b, i).tolist():
        blob = Blob()
        blob.kind, blob.object_id = int(kind), int(oid)
        blob.forward, blob.left, blob.range = fx, fy, rng
        blob.bearing = math.atan2(fy, fx)
        blob.code = ""            # no barcode was read: the world says what it is
        blob.confidence = 1.0
        out.blobs.append(blob)
    return out


def robot_status(worlds: Worlds, b: int, i: int, stamp, k: int, trial: int = 0) -> RobotStatus:
    st = RobotStatus()
    st.trial = trial
    st.header.stamp = stamp
    status = worlds.robot_status(b)[i]
    st.state = int(status)
    st.alive = is_alive(status)
    st.colour = COLOURS[st.state]
    st.holding_mine = bool(worlds.holding(b)[i])
    st.iteration = k
    st.event_count = int(worlds.event_counts(b, i)[list(MESSAGE_EVENTS)].sum())
    return st


def odometry(worlds: Worlds, b: int, i: int, stamp, name: str) -> Odometry:
    """Robot i's pose in its odom frame (REP 105: odom -> base_link), as a Pioneer driver's."""
    x, y, th = worlds.robot_poses(b)[i]
    v, w = worlds.robot_commands(b)[i]
    od = Odometry()
    od.header.stamp, od.header.frame_id, od.child_frame_id = stamp, odom_frame(name), base_frame(name)
    od.pose.pose.position.x, od.pose.pose.position.y = float(x), float(y)
    o = od.pose.pose.orientation
    o.x, o.y, o.z, o.w = exact_yaw_quaternion(float(th))    # behaviour reads back the world's heading exactly
    od.twist.twist.linear.x, od.twist.twist.angular.z = float(v), float(w)
    return od


def events(worlds: Worlds, b: int, i: int, stamp, k: int) -> list[BehaviourEvent]:
    """One BehaviourEvent per event robot i had in world b's last iteration."""
    out = []
    counts = worlds.event_counts(b, i)
    for code in MESSAGE_EVENTS:
        for _ in range(int(counts[code])):
            m = BehaviourEvent()
            m.header.stamp = stamp
            m.event, m.event_name, m.iteration = code, EVENT_NAMES[code], k
            out.append(m)
    return out


def world_status(worlds: Worlds, b: int, stamp, names: list[str], roles: list[int]) -> WorldStatus:
    """roles[i]: the role robot i reported (a dead robot shows Role.NONE)."""
    c = worlds.counters(b)
    s = WorldStatus()
    s.header.stamp = stamp
    s.map_name = worlds.spec.name
    s.iteration = c["iterations"]
    s.mines_total = int(worlds.n_mines)
    s.mines_delivered = c["mines_delivered"]
    s.mines_left = s.mines_total - s.mines_delivered
    s.deaths, s.repairs, s.intercepts = c["deaths"], c["repairs"], c["intercepts"]
    s.finished, s.cleared = bool(worlds.done[b]), c["cleared"]
    status, poses = worlds.robot_status(b), worlds.robot_poses(b)
    s.robot_names = list(names)
    s.robot_states = [int(x) for x in status]
    s.robot_roles = [int(r) if is_alive(status[i]) else Role.NONE for i, r in enumerate(roles)]
    s.robot_poses = [Pose2D(x=float(p[0]), y=float(p[1]), theta=float(p[2])) for p in poses]
    ex, ey = worlds.enemy_pose(b)
    s.enemy_pose = Pose2D(x=ex, y=ey, theta=0.0)
    s.enemy_active = worlds.enemy_active(b)
    pole, px, py = worlds.dead_pole(b)
    s.dead_pole = pole
    s.dead_pole_position.x, s.dead_pole_position.y = px, py
    return s


TRAIL_POINTS = 500    # the newest trail points a marker carries (a long run's would grow without end)


def world_markers(worlds: Worlds, b: int, stamp=None, trails=None) -> MarkerArray:
    """The world for RViz: a DELETEALL first, so what is gone (delivered mines, removed
    markers) leaves the screen, then one marker per object, and each robot's trail
    (trails: (N, T, 2) positions, as TrailRecorder keeps them) as a line strip."""
    arr = MarkerArray()
    clear = Marker()
    clear.header.frame_id = WORLD_FRAME
    clear.action = Marker.DELETEALL
    arr.markers.append(clear)

    def add(ns: str, mid: int, x: float, y: float, r: float, rgb, h: float = 0.3) -> None:
        m = Marker()
        m.header.frame_id = WORLD_FRAME
        if stamp is not None:
            m.header.stamp = stamp
        m.ns, m.id, m.type, m.action = ns, mid, Marker.CYLINDER, Marker.ADD
        m.pose.position.x, m.pose.position.y, m.pose.position.z = float(x), float(y), h / 2
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = 2 * float(r)
        m.scale.z = h
        m.color.r, m.color.g, m.color.b, m.color.a = (*rgb, 1.0)
        arr.markers.append(m)

    spec = worlds.spec
    add("base", 0, spec.base_x, spec.base_y, spec.base_radius, (0.2, 0.4, 1.0), 0.05)
    for k, (x, y, r) in enumerate(worlds.obstacles):
        add("obstacles", k, x, y, r, (0.4, 0.4, 0.45), 1.0)
    for m, x, y in worlds.mines_not_delivered(b):
        add("mines", m, x, y, 0.05, (0.9, 0.5, 0.0), 0.05)
    for k, x, y in worlds.active_markers(b):
        add("markers", k, x, y, 0.08, (0.0, 0.8, 0.0), 0.5)
    alive, poses = worlds.alive(b), worlds.robot_poses(b)
    for i in range(worlds.N):
        add("robots", i, poses[i, 0], poses[i, 1], worlds.robot_radius,
            (0.1, 0.3, 0.9) if alive[i] else (0.95, 0.85, 0.0), 0.4)
    pole, px, py = worlds.dead_pole(b)
    if pole:
        add("dead_pole", 0, px, py, 0.05, (0.95, 0.85, 0.0), 0.8)
    ex, ey = worlds.enemy_pose(b)
    add("enemy", 0, ex, ey, 0.2, (0.9, 0.0, 0.9) if worlds.enemy_active(b) else (0.5, 0.3, 0.5), 0.4)
    for i in range(0 if trails is None else min(len(trails), worlds.N)):
        pts = trails[i][-TRAIL_POINTS:]
        if len(pts) < 2:
            continue
        m = Marker()
        m.header.frame_id = WORLD_FRAME
        if stamp is not None:
            m.header.stamp = stamp
        m.ns, m.id, m.type, m.action = "trails", i, Marker.LINE_STRIP, Marker.ADD
        m.pose.orientation.w = 1.0
        m.scale.x = 0.03
        m.color.r, m.color.g, m.color.b, m.color.a = 0.1, 0.3, 0.9, 0.6
        m.points = [Point(x=float(x), y=float(y), z=0.01) for x, y in pts]
        arr.markers.append(m)
    return arr


def world_diagnostics(worlds: Worlds, b: int, metrics, clock, mode: str, iterations_per_s: float):
    """world_sim's /diagnostics status: (level, message, values)."""
    from roleswitch_robot.ros.diagnostics import OK, WARN
    recent = sorted(metrics.latencies[-50:])
    values = {"iteration": int(worlds.iteration[b]), "iterations_per_s": iterations_per_s, "mode": mode,
              "lockstep_timeouts": clock.timeouts, "late_answers": metrics.late, "missed_deadlines": metrics.missed,
              "answer_latency_ms_p50": 1e3 * recent[len(recent) // 2] if recent else -1.0,
              "mines_left": worlds.mines_left(b)}
    if worlds.done[b]:
        return OK, "run finished", values
    if clock.waiting:
        return WARN, "waiting for every robot's first answer", values
    if clock.timeouts or metrics.missed:
        return WARN, "robots missed answers (the run may not repeat)", values
    return OK, "running", values
