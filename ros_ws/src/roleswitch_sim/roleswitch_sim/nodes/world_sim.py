"""world_sim: the world core as a ROS 2 node — what each robot's hardware would give.

Per robot namespace (/robot1, /robot2, ...): publishes camera/image_raw + camera/camera_info
(rendered, from a `world_sim_camera` node per robot), pose (nav_msgs/Odometry), sonar/cloud
(16 Pioneer sonars), status and events; subscribes behaviour_state (the iteration's answer,
with the robot's role: the world needs to know who is a SOLDIER or a MECHANIC) and, in
real time, cmd_vel, electromagnet and marker_request, as a robot's drivers would.
Global: world_status, /clock, world_markers (RViz MarkerArray),
services reset and set_dead_pole, and /enemy/cmd_vel when `enemy:=teleop`.

Modes: `realtime` steps at `rate_hz` on the latest cmd_vel / electromagnet /
marker_request and the role of the latest answer; `lockstep` advances as soon as every robot, dead or alive, has answered
the current iteration (its behaviour_state carries the iteration's stamp and the whole
answer: command, magnet, role, marker request), or after `lockstep_timeout` s,
re-sending the iteration's sensors every `resend` s meanwhile. With the robot nodes'
`lockstep` on, a seed then gives one run, bit for bit. Both modes start once every robot
has answered iteration 0 (or after `startup_timeout` s), so node start-up is not counted
as missed deadlines. Like a Pioneer driver, a robot whose commands go silent (no answer in
lockstep, no cmd_vel for `cmd_vel_timeout` s in real time) is stopped. Stamps are sim time
(iteration * 0.1 s), also on /clock.
"""
from __future__ import annotations

import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np
import rclpy
from geometry_msgs.msg import Pose2D, Twist
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, PointCloud2
from std_msgs.msg import Bool
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

from roleswitch_msgs.msg import BehaviourEvent, BehaviourState, MarkerRequest, RobotStatus, Role, WorldStatus
from roleswitch_msgs.srv import SetDeadPole
from roleswitch_robot.core.layout import (
    R_HOLDING,
    R_MAGNET,
    R_MARKER_CMD,
    R_MARKER_ID,
    R_MARKER_X,
    R_MARKER_Y,
    R_ROLE,
    R_STATUS,
    R_TH,
    R_V,
    R_W,
    R_X,
    R_Y,
)
from roleswitch_robot.core.roles import NO_ROLE, ROLES
from roleswitch_robot.core.teams import homogeneous_team
from roleswitch_robot.nodes.convert import MAGNET_QOS, bgr_to_image, iteration_of, sonar_to_cloud, stamp_of
from roleswitch_robot.nodes.spin import param_descriptor, run_node, typed_param
from roleswitch_robot.vision import Camera, load_palette

from ..vision.render import Effects, Renderer, render_robot_view
from ..world import kernel
from ..world import layout as L
from ..world.maps import MapError, load_map
from ..world.picture import TrailRecorder, draw_world
from ..world.state import Worlds

DT = 0.1
# world events -> BehaviourEvent constants
EVENT_MSG = {L.EV_PICKED: BehaviourEvent.MINE_PICKED, L.EV_DELIVERED: BehaviourEvent.MINE_DELIVERED,
             L.EV_FIXED: BehaviourEvent.ROBOT_FIXED, L.EV_MARKER_PLACED: BehaviourEvent.MARKER_PLACED,
             L.EV_MARKER_REMOVED: BehaviourEvent.MARKER_REMOVED, L.EV_INTERCEPTED: BehaviourEvent.ENEMY_INTERCEPTED,
             L.EV_KILLED: BehaviourEvent.KILLED, L.EV_STUCK: BehaviourEvent.STUCK,
             L.EV_REPAIRED: BehaviourEvent.REPAIRED}
EVENT_NAME = {v: k for k, v in vars(BehaviourEvent).items() if k.isupper() and isinstance(v, int)}
LOGGED_EVENTS = (BehaviourEvent.MINE_DELIVERED, BehaviourEvent.ROBOT_FIXED, BehaviourEvent.ENEMY_INTERCEPTED,
                 BehaviourEvent.KILLED, BehaviourEvent.STUCK)


def _quat(yaw: float):
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


class RobotIO:
    """One robot's topics and its latest commands."""

    def __init__(self, node: Node, name: str, index: int, on_answer, lockstep: bool, own_camera: bool) -> None:
        self.name, self.index = name, index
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
        self.image = self.camera_node.create_publisher(Image, ns + "camera/image_raw", qos_profile_sensor_data)
        self.info = self.camera_node.create_publisher(CameraInfo, ns + "camera/camera_info", qos_profile_sensor_data)
        self.pose = node.create_publisher(Odometry, ns + "pose", 10)
        self.sonar = node.create_publisher(PointCloud2, ns + "sonar/cloud", qos_profile_sensor_data)
        self.status = node.create_publisher(RobotStatus, ns + "status", 10)
        self.events = node.create_publisher(BehaviourEvent, ns + "events", 50)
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
        k = iteration_of(m.header.stamp, DT)
        if k > self.answered:
            self.answer = m
            if not self.lockstep:
                self._set_role(m.role)      # who is a SOLDIER or MECHANIC: the world's rules need it
            self.on_answer(self, k)
        self.answered = max(self.answered, k)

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


class WorldSim(Node):
    driver_topics = ("/enemy/cmd_vel", "/world_markers")     # a teleop node's, RViz's
    def __init__(self) -> None:
        super().__init__("world_sim")
        d = param_descriptor
        for name, default, text in (
            ("map", "lab", "map name or YAML path"), ("robots", 2, "number of robots (/robot1..N)"),
            ("mode", "lockstep", "lockstep | realtime"), ("rate_hz", 10.0, "[Hz] realtime step rate"),
            ("lockstep_timeout", 0.5, "[s] step anyway when a robot has not answered"),
            ("resend", 0.1, "[s] lockstep: re-send the sensors of an unanswered iteration"),
            ("cmd_vel_timeout", 0.6, "[s] realtime: stop a robot whose cmd_vel went silent (RosAria 0.6 s)"),
            ("seed", 1, "random seed of the world"), ("enemy", "scripted", "scripted | teleop (/enemy/cmd_vel)"),
            ("camera_width", 320, "[px]"), ("camera_height", 240, "[px]"),
            ("camera_hfov", math.degrees(Camera().hfov), "[deg] horizontal field of view"),
            ("image_noise", 2.0, "[grey levels] sensor noise of rendered images"),
            ("palette", "", "palette YAML ('' = installed default)"),
            ("max_iterations", 1_000_000, "hard cap of the run"), ("time_limit", 0.0, "[s] wall; 0 = none"),
            ("exit_on_finish", False, "shut down when the run ends"),
            ("startup_timeout", 60.0, "[s] wait this long for every robot's first answer before running"),
            ("stuck_at", [""], "scripted hazards, e.g. ['robot2:300']: robot2 gets stuck at iteration 300"),
            ("out_dir", "", "write summary.json and run.png here when the run ends ('' = no files)"),
            ("camera_participants", True, "publish each robot's camera from its own DDS participant"),
        ):
            self.declare_parameter(name, default, d(description=text))
        try:
            self.spec = load_map(typed_param(self, "map", str))
        except MapError as e:
            raise SystemExit(f"world_sim: parameter map: {e}") from None
        self.n = typed_param(self, "robots", int)
        if not 1 <= self.n <= 50:
            raise SystemExit(f"world_sim: parameter robots must be in 1..50, got {self.n}")
        self.mode = typed_param(self, "mode", str)
        if self.mode not in ("lockstep", "realtime"):
            raise SystemExit(f"world_sim: parameter mode must be lockstep or realtime, got {self.mode!r}")
        self.teleop = typed_param(self, "enemy", str) == "teleop"
        self.seed = typed_param(self, "seed", int)
        self.max_iterations = typed_param(self, "max_iterations", int)
        self.camera = Camera(width=typed_param(self, "camera_width", int), height=typed_param(self, "camera_height", int),
                             hfov=math.radians(typed_param(self, "camera_hfov", float)))
        self.renderer = Renderer(load_palette(typed_param(self, "palette", str) or None), self.camera,
                                 Effects(noise_sigma=typed_param(self, "image_noise", float), seed=self.seed))
        self.timeout, self.resend = typed_param(self, "lockstep_timeout", float), typed_param(self, "resend", float)
        self.cmd_timeout = typed_param(self, "cmd_vel_timeout", float)
        self.time_limit = typed_param(self, "time_limit", float)
        self.exit_on_finish = typed_param(self, "exit_on_finish", bool)
        self.startup_timeout = typed_param(self, "startup_timeout", float)
        self.out_dir = typed_param(self, "out_dir", str)
        self.stuck_at = self._parse_stuck_at([str(x) for x in typed_param(self, "stuck_at", list) if x])
        self.robots = [RobotIO(self, f"robot{i + 1}", i, self._on_answer, self.mode == "lockstep",
                               typed_param(self, "camera_participants", bool)) for i in range(self.n)]
        self.latencies: list[float] = []    # [s] image published -> behaviour_state of that iteration back
        self.missed = 0                     # realtime: answers not there at the next step
        self.late = 0                       # ... of which came later (the rest never came: lost frames)
        self.p_status = self.create_publisher(WorldStatus, "/world_status", 10)
        self.p_clock = self.create_publisher(Clock, "/clock", 10)
        self.p_markers = self.create_publisher(MarkerArray, "/world_markers", 1)
        self.create_service(Trigger, "/world_sim/reset", self._reset_srv)
        self.create_service(SetDeadPole, "/world_sim/set_dead_pole", self._dead_pole_srv)
        self.enemy_cmd = (0.0, 0.0, -math.inf)
        if self.teleop:
            self.create_subscription(Twist, "/enemy/cmd_vel", self._enemy_cmd, 10)
        self.finished_reported = False
        self._new_world()
        # lockstep steps on the last answer (in its callback); this timer only watches the
        # timeouts and re-sends, so it can be slow: every wake-up of the executor costs.
        period = 1.0 / typed_param(self, "rate_hz", float) if self.mode == "realtime" else 0.02
        self.create_timer(period, self._tick)
        self.create_timer(1.0, self._publish_markers)
        self.get_logger().info(f"map {self.spec.name}, {self.n} robots, {self.mode}, enemy "
                               f"{'teleop' if self.teleop else 'scripted'}, seed {self.seed}")

    # ------------------------------------------------------------------ world
    def _new_world(self) -> None:
        self.w = Worlds(self.spec, homogeneous_team(self.n), 1, seed=self.seed, max_iterations=self.max_iterations,
                        fov=self.camera.hfov)
        self.w.wp[L.WP_EN_TELEOP] = 1.0 if self.teleop else 0.0
        for i, it in self.stuck_at.items():
            self.w.H[0, i] = it
        self.trails = TrailRecorder(self.w)
        for io in self.robots:
            io.answered = -1
            io.event_counts = {}
        self.role_time = np.zeros((self.n, len(ROLES)))
        self.digest = hashlib.blake2b(digest_size=12)    # of every iteration's world state: one seed, one digest
        self.timeouts = 0                                # lockstep steps taken without every answer
        self.started = time.monotonic()
        self.waiting = True     # until every robot has answered once (startup_timeout)
        self.waiting_logged = 0.0
        self.sent_wall = self.sent_first = -math.inf
        self._publish_iteration()

    def _parse_stuck_at(self, items: list[str]) -> dict[int, int]:
        out = {}
        for item in items:
            name, _, it = item.partition(":")
            idx = int(name[5:]) - 1 if name.startswith("robot") and name[5:].isdigit() else -1
            if not (0 <= idx < self.n and it.isdigit()):
                raise SystemExit(f"world_sim: parameter stuck_at: expected 'robotN:ITERATION' with N in 1..{self.n}, "
                                 f"got {item!r}")
            out[idx] = int(it)
        return out

    def _on_answer(self, io: RobotIO, k: int) -> None:
        if k < self.iteration and not self.waiting and self.mode == "realtime":
            self.late += 1              # a missed deadline that did come (not a lost frame)
        if k == self.iteration and not self.waiting:
            self.latencies.append(time.monotonic() - self.sent_first)
            if self.mode == "lockstep" and self.w.W[0, L.W_DONE] == 0 and all(
                    r.answered >= k or r is io for r in self.robots):
                io.answered = k
                self._advance(lambda r: r.answered >= k)   # the last answer: step now, not at the next tick

    @property
    def iteration(self) -> int:
        return int(self.w.W[0, L.W_ITER])

    def _tick(self) -> None:
        if self.w.W[0, L.W_DONE] > 0:
            self._finish()
            return
        if self.time_limit > 0 and time.monotonic() - self.started > self.time_limit:
            self.w.W[0, L.W_DONE] = 1.0
            self.w.W[0, L.W_RESULT] = self.iteration
            self.get_logger().info(f"time limit {self.time_limit:.0f} s reached")
            self._finish()
            return
        now = time.monotonic()
        k = self.iteration
        live = self.robots          # dead robots answer too: their nodes' state must stay in step
        if self.waiting and any(io.answered < 0 for io in self.robots):
            if now - self.started > self.startup_timeout:     # start without the missing ones
                missing = [io.name for io in self.robots if io.answered < 0]
                self.get_logger().warning(f"no answer from {', '.join(missing)} after "
                                          f"{self.startup_timeout:.0f} s: starting without them")
                self.waiting = False
            else:
                if now - self.started > self.waiting_logged + 10.0:    # say who keeps the run from starting
                    self.waiting_logged = now - self.started
                    missing = [io.name for io in self.robots if io.answered < 0]
                    self.get_logger().info(f"waiting for the first answer of {', '.join(missing)} "
                                           f"({self.waiting_logged:.0f} s of {self.startup_timeout:.0f} s)")
                if now - self.sent_wall > self.resend:
                    self._publish_iteration(only=[io for io in live if io.answered < k])
            return
        if self.waiting:
            self.waiting = False
            self.started = now
            self.get_logger().info("every robot answered: running")
        if self.mode == "realtime":
            self._advance(lambda io: now - io.cmd_wall <= self.cmd_timeout)
            return
        if all(io.answered >= k for io in live):
            self._advance(lambda io: io.answered >= k)
        elif now - self.sent_first > self.timeout:
            self.timeouts += 1
            silent = ", ".join(io.name for io in live if io.answered < k)
            self.get_logger().warning(f"iteration {k}: no answer from {silent} in {self.timeout} s: "
                                      "stepped without it (the run may not repeat)", throttle_duration_sec=2)
            self._advance(lambda io: io.answered >= k)       # the silent ones are stopped
        elif now - self.sent_wall > self.resend:
            self._publish_iteration(only=[io for io in live if io.answered < k])

    def _advance(self, fresh) -> None:
        R = self.w.R[0]
        if self.mode == "realtime" and self.iteration > 0:
            k = self.iteration
            self.missed += sum(1 for io in self.robots if self.w.R[0, io.index, R_STATUS] == 0.0 and io.answered < k)
        for io in self.robots:
            i = io.index
            if self.mode == "lockstep":
                io.take_answer(fresh(io))
            v, om = io.cmd if fresh(io) else (0.0, 0.0)
            R[i, R_V], R[i, R_W] = v, om
            R[i, R_MAGNET] = 1.0 if io.magnet else 0.0
            if io.role < len(ROLES):
                R[i, R_ROLE] = io.role
                if R[i, R_STATUS] == 0.0:
                    self.role_time[i, io.role] += 1
            R[i, R_MARKER_CMD] = 0.0
            m, io.marker = io.marker, None
            if m is not None:
                R[i, R_MARKER_CMD] = 1.0 if m.action == MarkerRequest.PLACE else 2.0
                R[i, R_MARKER_X], R[i, R_MARKER_Y] = m.position.x, m.position.y
                R[i, R_MARKER_ID] = float(m.marker_id + L.ID_MARKER0) if m.marker_id else -1.0
        if self.teleop:
            self._move_enemy()
        w = self.w
        kernel.world_rules(w.R[0], w.M[0], w.K[0], w.W[0], w.H[0], w.S[0], w.obstacles, w.wp, w.E[0])
        for a in (w.R[0], w.W[0], w.M[0], w.K[0]):
            self.digest.update(a.tobytes())
        if self.iteration % 10 == 0:
            self.trails.sample()
        self._publish_iteration()

    def _move_enemy(self) -> None:
        v, om, wall = self.enemy_cmd
        W = self.w.W[0]
        if time.monotonic() - wall > self.cmd_timeout or W[L.W_EN_MODE] == L.ENEMY_WAIT:
            return
        th = W[L.W_EN_TX]           # the teleop enemy keeps its heading in the (unused) retreat slot
        W[L.W_EN_X] = min(max(W[L.W_EN_X] + v * math.cos(th) * DT, 0.0), self.spec.width)
        W[L.W_EN_Y] = min(max(W[L.W_EN_Y] + v * math.sin(th) * DT, 0.0), self.spec.height)
        W[L.W_EN_TX] = th + om * DT

    def _enemy_cmd(self, m: Twist) -> None:
        if math.isfinite(m.linear.x) and math.isfinite(m.angular.z):
            self.enemy_cmd = (m.linear.x, m.angular.z, time.monotonic())

    # ------------------------------------------------------------------ output
    def _publish_iteration(self, only=None) -> None:
        w, k = self.w, self.iteration
        stamp = stamp_of(k * DT)
        first = only is None
        if first:
            self.p_clock.publish(Clock(clock=stamp))
            self._publish_world_status(stamp)
        sonar = w.sonar(0)
        info = self.camera.camera_info()
        targets = self.robots if only is None else only
        # every robot's frame first: vision is each robot's longest path, and its process can
        # start on it while this one publishes the small messages
        for io in targets:
            ci = CameraInfo()       # before its image: the detector reads its intrinsics from it
            ci.header.stamp, ci.header.frame_id = stamp, f"{io.name}/camera"
            ci.width, ci.height, ci.distortion_model = info["width"], info["height"], info["distortion_model"]
            ci.d, ci.k, ci.r, ci.p = info["d"], info["k"], info["r"], info["p"]
            io.info.publish(ci)
            io.image.publish(bgr_to_image(render_robot_view(self.renderer, w, 0, io.index), stamp,
                                          f"{io.name}/camera"))
        for io in targets:
            i = io.index
            r = w.R[0, i]
            if first:
                self._publish_events(io, stamp, k)
            st = RobotStatus()
            st.header.stamp = stamp
            st.state = int(r[R_STATUS])
            st.alive = st.state == RobotStatus.ALIVE
            st.colour = "blue" if st.alive else "yellow"
            st.holding_mine = bool(r[R_HOLDING] > 0)
            st.iteration = k
            st.event_count = int(w.E[0, i, list(EVENT_MSG)].sum())
            io.status.publish(st)
            od = Odometry()
            od.header.stamp, od.header.frame_id, od.child_frame_id = stamp, "odom", f"{io.name}/base_link"
            od.pose.pose.position.x, od.pose.pose.position.y = float(r[R_X]), float(r[R_Y])
            q = _quat(float(r[R_TH]))
            o = od.pose.pose.orientation
            o.x, o.y, o.z, o.w = q
            od.twist.twist.linear.x, od.twist.twist.angular.z = float(r[R_V]), float(r[R_W])
            io.pose.publish(od)
            io.sonar.publish(sonar_to_cloud(sonar[i], kernel.SONAR_ANGLES, float(w.wp[L.WP_ROBOT_RADIUS]), stamp,
                                            f"{io.name}/base_link"))
        now = time.monotonic()
        self.sent_wall = now
        if first:
            self.sent_first = now

    def _publish_events(self, io: RobotIO, stamp, k: int) -> None:
        E = self.w.E[0, io.index]
        for ev, code in EVENT_MSG.items():
            name = EVENT_NAME.get(code, "")
            if E[ev] > 0:
                io.event_counts[name] = io.event_counts.get(name, 0) + int(E[ev])
                if code in LOGGED_EVENTS:
                    self.get_logger().info(f"iteration {k}: {io.name} {name}")
            for _ in range(int(E[ev])):
                m = BehaviourEvent()
                m.header.stamp = stamp
                m.event, m.event_name, m.iteration = code, name, k
                io.events.publish(m)

    def _publish_world_status(self, stamp) -> None:
        w, W = self.w, self.w.W[0]
        s = WorldStatus()
        s.header.stamp = stamp
        s.map_name = self.spec.name
        s.iteration = self.iteration
        s.mines_total = int(w.n_mines)
        s.mines_delivered = int(W[L.W_DELIVERED])
        s.mines_left = s.mines_total - s.mines_delivered
        s.deaths, s.repairs, s.intercepts = int(W[L.W_DEATHS]), int(W[L.W_REPAIRS]), int(W[L.W_INTERCEPTS])
        s.finished, s.cleared = bool(W[L.W_DONE] > 0), bool(W[L.W_CLEARED] > 0)
        s.robot_names = [io.name for io in self.robots]
        s.robot_states = [int(w.R[0, i, R_STATUS]) for i in range(self.n)]
        s.robot_roles = [int(io.role) if w.R[0, io.index, R_STATUS] == 0 else Role.NONE for io in self.robots]
        s.robot_poses = [Pose2D(x=float(w.R[0, i, R_X]), y=float(w.R[0, i, R_Y]), theta=float(w.R[0, i, R_TH]))
                         for i in range(self.n)]
        s.enemy_pose = Pose2D(x=float(W[L.W_EN_X]), y=float(W[L.W_EN_Y]), theta=0.0)
        s.enemy_active = bool(W[L.W_EN_MODE] != L.ENEMY_WAIT)
        self.p_status.publish(s)

    def _publish_markers(self) -> None:
        w, W = self.w, self.w.W[0]
        arr = MarkerArray()

        def add(ns: str, mid: int, x: float, y: float, r: float, rgb, h: float = 0.3, shape=Marker.CYLINDER):
            m = Marker()
            m.header.frame_id = "odom"
            m.ns, m.id, m.type, m.action = ns, mid, shape, Marker.ADD
            m.pose.position.x, m.pose.position.y, m.pose.position.z = float(x), float(y), h / 2
            m.pose.orientation.w = 1.0
            m.scale.x = m.scale.y = 2 * float(r)
            m.scale.z = h
            m.color.r, m.color.g, m.color.b, m.color.a = (*rgb, 1.0)
            arr.markers.append(m)

        add("base", 0, w.wp[L.WP_BASE_X], w.wp[L.WP_BASE_Y], w.wp[L.WP_BASE_R], (0.2, 0.4, 1.0), 0.05)
        for k, (x, y, r) in enumerate(w.obstacles):
            add("obstacles", k, x, y, r, (0.4, 0.4, 0.45), 1.0)
        for m in range(w.n_mines):
            if w.M[0, m, L.M_STATE] != L.MINE_DELIVERED:
                add("mines", m, w.M[0, m, L.M_X], w.M[0, m, L.M_Y], 0.05, (0.9, 0.5, 0.0), 0.05)
        for k in np.flatnonzero(w.K[0, :, L.K_ACTIVE] > 0):
            add("markers", int(k), w.K[0, k, L.K_X], w.K[0, k, L.K_Y], 0.08, (0.0, 0.8, 0.0), 0.5)
        for i in range(self.n):
            alive = w.R[0, i, R_STATUS] == 0
            add("robots", i, w.R[0, i, R_X], w.R[0, i, R_Y], w.wp[L.WP_ROBOT_RADIUS],
                (0.1, 0.3, 0.9) if alive else (0.95, 0.85, 0.0), 0.4)
        add("enemy", 0, W[L.W_EN_X], W[L.W_EN_Y], 0.2, (0.9, 0.0, 0.9) if W[L.W_EN_MODE] != L.ENEMY_WAIT
            else (0.5, 0.3, 0.5), 0.4)
        self.p_markers.publish(arr)

    # ------------------------------------------------------------------ services and the end
    def _reset_srv(self, request, response):
        self._new_world()
        self.finished_reported = False
        response.success, response.message = True, f"world reset ({self.spec.name})"
        return response

    def _dead_pole_srv(self, request, response):
        if not (math.isfinite(request.x) and math.isfinite(request.y)
                and 0 <= request.x <= self.spec.width and 0 <= request.y <= self.spec.height):
            response.success, response.message = False, f"({request.x}, {request.y}) is outside the arena"
            return response
        W = self.w.W[0]
        W[L.W_DEAD_POLE] = 1.0 if request.present else 0.0
        W[L.W_POLE_X], W[L.W_POLE_Y] = request.x, request.y
        response.success = True
        response.message = f"dead-robot pole {'placed at' if request.present else 'removed from'} " \
                           f"({request.x:.2f}, {request.y:.2f})"
        return response

    def summary(self) -> dict:
        W = self.w.W[0]
        shares = self.role_time / np.maximum(1, self.role_time.sum(axis=1, keepdims=True))
        return {"map": self.spec.name, "robots": self.n, "mode": self.mode, "seed": self.seed,
                "iterations": self.iteration, "cleared": bool(W[L.W_CLEARED] > 0),
                "mines_delivered": int(W[L.W_DELIVERED]), "mines_total": int(self.w.n_mines),
                "intercepts": int(W[L.W_INTERCEPTS]), "repairs": int(W[L.W_REPAIRS]),
                "deaths": int(W[L.W_DEATHS]), "wall_s": round(time.monotonic() - self.started, 2),
                "iterations_per_s": round(self.iteration / max(1e-9, time.monotonic() - self.started), 2),
                "latency_ms_p50": round(1e3 * float(np.percentile(self.latencies, 50)), 2) if self.latencies else None,
                "latency_ms_p99": round(1e3 * float(np.percentile(self.latencies, 99)), 2) if self.latencies else None,
                "missed_deadlines": self.missed if self.mode == "realtime" else None,
                "late_answers": self.late if self.mode == "realtime" else None,
                "lockstep_timeouts": self.timeouts if self.mode == "lockstep" else None,
                "state_digest": self.digest.hexdigest(),
                "role_shares": {io.name: {ROLES[j]: round(float(shares[io.index, j]), 4) for j in range(len(ROLES))}
                                for io in self.robots},
                "events": {io.name: dict(sorted(io.event_counts.items())) for io in self.robots}}

    def on_shutdown(self) -> None:
        for io in self.robots:
            io.close()

    def _finish(self) -> None:
        if self.finished_reported:
            return
        self.finished_reported = True
        self._publish_world_status(stamp_of(self.iteration * DT))
        s = self.summary()
        self.get_logger().info("run finished: " + json.dumps(s))
        if self.out_dir:
            out = Path(self.out_dir)
            out.mkdir(parents=True, exist_ok=True)
            from roleswitch_robot.files import atomic_path
            with atomic_path(out / "summary.json") as tmp:
                tmp.write_text(json.dumps(s, indent=2) + "\n")
            self.trails.sample()
            draw_world(self.w, out / "run.png", trails=self.trails.trails())
            self.get_logger().info(f"wrote {out / 'summary.json'} and {out / 'run.png'}")
        if self.exit_on_finish:
            rclpy.try_shutdown()


def main(args: list[str] | None = None) -> None:
    run_node(WorldSim, args)


if __name__ == "__main__":
    main()
