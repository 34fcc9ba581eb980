"""One simulated robot's topics on world_sim's side: its sensors out, its answers and
(in real time) its driver commands in, and the latest of each kept for the next step."""
from __future__ import annotations

import math
import time
from collections.abc import Callable

import rclpy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image, PointCloud2
from std_msgs.msg import Bool

from roleswitch_msgs.msg import BehaviourEvent, BehaviourState, Blobs, MarkerRequest, RobotStatus, Role
from roleswitch_robot.core.layout import MARKER_PLACE, MARKER_REMOVE
from roleswitch_robot.core.roles import NO_ROLE, ROLES
from roleswitch_robot.ros.convert import EVENTS_QOS, MAGNET_QOS, iteration_of

from ..world.world_layout import ID_MARKER0


def marker_command(m: MarkerRequest) -> tuple[float, float, float, float]:
    """A MarkerRequest as the world's marker command (command, x, y, marker id or -1)."""
    cmd = MARKER_PLACE if m.action == MarkerRequest.PLACE else MARKER_REMOVE
    return cmd, m.position.x, m.position.y, float(m.marker_id + ID_MARKER0) if m.marker_id else -1.0


class RobotIO:
    """One robot's topics and its latest commands."""

    def __init__(self, node: Node, name: str, index: int, on_answer: Callable[[RobotIO, int], None], lockstep: bool,
                 own_camera: bool, dt: float, blobs: bool = False) -> None:
        self.name, self.index, self.dt = name, index, dt
        self.on_answer = on_answer
        ns = f"/{name}/"
        # A 320x240 frame is 230 kB and Fast DDS gives each participant one 512 kB
        # shared-memory segment: 6 robots' frames from one participant overflow it and
        # recycle buffers still in use, which delays even small reliable messages. So each
        # robot's camera is its own node on its own participant (an rclpy Context), like
        # a camera driver per robot.
        self.camera_ctx: Context | None = None
        self.camera_node = node
        if own_camera:
            self.camera_ctx = Context()
            rclpy.init(args=[], context=self.camera_ctx)
            self.camera_node = Node("world_sim_camera", namespace=f"/{name}", context=self.camera_ctx)
        # geometric perception: the robot's blobs straight from the world (no images, no detector)
        self.blobs = node.create_publisher(Blobs, ns + "blobs", 10) if blobs else None
        self.image = self.camera_node.create_publisher(Image, ns + "camera/image_raw", qos_profile_sensor_data)
        self.info = self.camera_node.create_publisher(CameraInfo, ns + "camera/camera_info", qos_profile_sensor_data)
        self.pose = node.create_publisher(Odometry, ns + "pose", 10)
        self.sonar = node.create_publisher(PointCloud2, ns + "sonar/cloud", qos_profile_sensor_data)
        self.status = node.create_publisher(RobotStatus, ns + "status", 10)
        self.events = node.create_publisher(BehaviourEvent, ns + "events", EVENTS_QOS)
        self.cmd = (0.0, 0.0)
        self.cmd_wall = -math.inf
        self.magnet = False
        self.marker: MarkerRequest | None = None
        self.role = NO_ROLE
        self.answered = -1
        self.answer: BehaviourState | None = None     # lockstep: the answer to `answered`
        self.event_counts: dict[str, int] = {}
        self.lockstep = lockstep
        if not lockstep:        # lockstep takes all of these from the iteration's answer
            node.create_subscription(Twist, ns + "cmd_vel", self._cmd, 10)
            node.create_subscription(Bool, ns + "electromagnet", self._magnet, MAGNET_QOS)
            node.create_subscription(MarkerRequest, ns + "marker_request", self._marker, 10)
        node.create_subscription(BehaviourState, ns + "behaviour_state", self._answer, 10)
        self.logger = node.get_logger()

    def _cmd(self, m: Twist) -> None:
        if math.isfinite(m.linear.x) and math.isfinite(m.angular.z):
            self.cmd, self.cmd_wall = (m.linear.x, m.angular.z), time.monotonic()
        else:
            self.logger.warning(f"{self.name}/cmd_vel with NaN skipped", throttle_duration_sec=5)

    def _magnet(self, m: Bool) -> None:
        self.magnet = bool(m.data)

    def _marker(self, m: MarkerRequest) -> None:
        if m.action == MarkerRequest.PLACE and not (math.isfinite(m.position.x) and math.isfinite(m.position.y)):
            self.logger.warning(f"{self.name}/marker_request with NaN skipped", throttle_duration_sec=5)
            return
        self.marker = m

    def _set_role(self, role: int) -> None:
        if role < len(ROLES) or role == Role.NONE:
            self.role = role

    def _answer(self, m: BehaviourState) -> None:
        k = iteration_of(m.header.stamp, self.dt)
        if k > self.answered:
            self.answer = m
            if not self.lockstep:
                self._set_role(m.role)      # who is a SOLDIER or MECHANIC: the world's rules need it
            self.on_answer(self, k)
        self.answered = max(self.answered, k)

    def reset(self) -> None:
        self.answered = -1
        self.event_counts = {}

    def close(self) -> None:
        if self.camera_ctx is not None:
            self.camera_node.destroy_node()
            rclpy.try_shutdown(context=self.camera_ctx)
            self.camera_ctx = None

    def take_answer(self, fresh: bool) -> None:
        """Lockstep: the commands of this iteration are the answer's (zero when it is missing)."""
        m = self.answer if fresh else None
        self.cmd = (m.cmd.linear.x, m.cmd.angular.z) if m is not None else (0.0, 0.0)
        if not all(math.isfinite(v) for v in self.cmd):
            self.logger.warning(f"{self.name}/behaviour_state cmd with NaN: stopped", throttle_duration_sec=5)
            self.cmd = (0.0, 0.0)
        self.marker = None
        if m is not None:
            self.magnet = bool(m.electromagnet)
            self._set_role(m.role)
            for req in m.marker_requests[:1]:
                self._marker(req)

    def commands(self, fresh: bool) -> tuple[float, float, bool, int | None, tuple | None]:
        """(v, omega, magnet, role or None, marker command or None) for the next step; a
        robot whose commands are not fresh is stopped. The marker request is used once."""
        v, om = self.cmd if fresh else (0.0, 0.0)
        m, self.marker = self.marker, None
        return v, om, self.magnet, self.role if self.role < len(ROLES) else None, \
            marker_command(m) if m is not None else None

    def count_events(self, events: list[BehaviourEvent]) -> None:
        for m in events:
            self.event_counts[m.event_name] = self.event_counts.get(m.event_name, 0) + 1
