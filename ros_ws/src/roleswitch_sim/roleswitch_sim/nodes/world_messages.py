"""Messages world_sim publishes, built from a world's named read-outs (no node here)."""
from __future__ import annotations

import math

from geometry_msgs.msg import Pose2D
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo
from visualization_msgs.msg import Marker, MarkerArray

from roleswitch_msgs.msg import BehaviourEvent, RobotStatus, Role, WorldStatus
from roleswitch_robot.core.events import EVENT_NAMES, MESSAGE_EVENTS
from roleswitch_robot.core.status import COLOURS, is_alive

from ..world.layout import M_STATE, M_X, M_Y, MINE_DELIVERED
from ..world.state import Worlds

WORLD_FRAME = "odom"      # the simulated world: every robot's odom frame is the world's


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def camera_info(info: dict, stamp, frame: str) -> CameraInfo:
    """A CameraInfo from vision.Camera.camera_info()'s fields."""
    ci = CameraInfo()
    ci.header.stamp, ci.header.frame_id = stamp, frame
    ci.width, ci.height, ci.distortion_model = info["width"], info["height"], info["distortion_model"]
    ci.d, ci.k, ci.r, ci.p = info["d"], info["k"], info["r"], info["p"]
    return ci


def robot_status(worlds: Worlds, b: int, i: int, stamp, k: int) -> RobotStatus:
    st = RobotStatus()
    st.header.stamp = stamp
    status = worlds.robot_status(b)[i]
    st.state = int(status)
    st.alive = is_alive(status)
    st.colour = COLOURS[st.state]
    st.holding_mine = bool(worlds.holding(b)[i])
    st.iteration = k
    st.event_count = int(worlds.event_counts(b, i)[list(MESSAGE_EVENTS)].sum())
    return st


def odometry(worlds: Worlds, b: int, i: int, stamp, child_frame: str) -> Odometry:
    x, y, th = worlds.robot_poses(b)[i]
    v, w = worlds.robot_commands(b)[i]
    od = Odometry()
    od.header.stamp, od.header.frame_id, od.child_frame_id = stamp, WORLD_FRAME, child_frame
    od.pose.pose.position.x, od.pose.pose.position.y = float(x), float(y)
    o = od.pose.pose.orientation
    o.x, o.y, o.z, o.w = yaw_quaternion(float(th))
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
    return s


def world_markers(worlds: Worlds, b: int, stamp=None) -> MarkerArray:
    """The world for RViz: a DELETEALL first, so what is gone (delivered mines, removed
    markers) leaves the screen, then one marker per object."""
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
    mines = worlds.mines(b)
    for m in range(worlds.n_mines):
        if mines[m, M_STATE] != MINE_DELIVERED:
            add("mines", m, mines[m, M_X], mines[m, M_Y], 0.05, (0.9, 0.5, 0.0), 0.05)
    for k, x, y in worlds.active_markers(b):
        add("markers", k, x, y, 0.08, (0.0, 0.8, 0.0), 0.5)
    alive, poses = worlds.alive(b), worlds.robot_poses(b)
    for i in range(worlds.N):
        add("robots", i, poses[i, 0], poses[i, 1], worlds.robot_radius,
            (0.1, 0.3, 0.9) if alive[i] else (0.95, 0.85, 0.0), 0.4)
    ex, ey = worlds.enemy_pose(b)
    add("enemy", 0, ex, ey, 0.2, (0.9, 0.0, 0.9) if worlds.enemy_active(b) else (0.5, 0.3, 0.5), 0.4)
    return arr
