"""behaviour: role + blobs + sonar + pose -> cmd_vel, electromagnet, marker requests,
behaviour_state — the role FSAs and motor schemas of the core (`begin_step`,
`update_memory`, `behave`: what the fast engine runs for every robot).

One decision per role message (the role of the blobs with the same stamp). cmd_vel is
published continuously (`cmd_rate`), set to zero when perception goes stale (no blobs for
`perception_timeout` s, the watchdog a Pioneer driver has too) and at shutdown. Every
robot parameter of the core (RobotParams) is a ROS parameter of the same name.
Events (`events`) come from the world in simulation; `self_report_events` makes this
node publish MINE_DELIVERED / ROBOT_FIXED itself from its FSA, for a real robot.
`lockstep` (simulation): iteration k is decided on the blobs, role, pose, sonar, status
and events all stamped k (StampSync), so a seed gives one run whatever the callback order.
"""
from __future__ import annotations

import math
import time

import numpy as np
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Bool, Empty

from roleswitch_msgs.msg import BehaviourEvent, BehaviourState, Blobs, MarkerRequest, RobotStatus, Role

from .. import checkpoint
from ..core import rng
from ..core.fsa import DROP, FSA_NAMES, MARKER_PLACE, MARKER_REMOVE, MOVE_TO_DEAD, initial_state
from ..core.layout import (
    VISITED_CELLS,
    new_robot_row,
)
from ..core.percept import add_obstacle, fold_blobs, new_percept
from ..core.robot import begin_step, behave, update_memory
from ..core.roles import FORAGER, MECHANIC, N_ROLES, ROLES
from ..core.row import RobotRow
from ..core.states import N_STATES
from ..core.status import ALIVE
from ..core.teams import FIXED
from ..ros.convert import (
    EVENTS_QOS,
    MAGNET_QOS,
    MessageError,
    apply_reward_event,
    blob_rows,
    cloud_to_echoes,
    iteration_of,
    yaw_of_quaternion,
)
from ..ros.diagnostics import OK, WARN, Rate, publish_diagnostics
from ..ros.robot_parameters import FIELDS, declare_robot_params, robot_params
from ..ros.spin import param_descriptor, positive_param, run_node, typed_param
from ..ros.stamp_sync import EVENTS, STATUS, StampSync, stamp_key
from ..warm import warm_kernels
from .role_selector import LEARNER_FIELDS


class Behaviour(Node):
    driver_topics = ("cmd_vel", "electromagnet", "pose", "sonar/cloud")   # a Pioneer driver's (p2os2 / RosAria)

    def __init__(self, **node_options) -> None:
        super().__init__("behaviour", **node_options)
        warm_kernels()       # loaded now, not at the first blob / echo of a timed run
        d = param_descriptor
        # the learner's parameters are role_selector's (`learning` is a bool there: in one
        # process, robot_stack, both nodes get every -p)
        fields = declare_robot_params(self, (f for f in FIELDS if f not in LEARNER_FIELDS))
        self.declare_parameter("robot_radius", 0.25, d(description="[m] for sonar ranges from the rim"))
        self.declare_parameter("sonar_max_range", 5.0, d(description="[m] echoes at or beyond this are no echo"))
        self.declare_parameter("cmd_rate", 10.0, d(description="[Hz] cmd_vel is republished this often"))
        self.declare_parameter("perception_timeout", 0.5, d(description="[s] no blobs this long: stop"))
        self.declare_parameter("self_report_events", False, d(description="publish reward events from the FSA"))
        self.declare_parameter("seed", 1, d(description="random seed"))
        self.declare_parameter("robot_index", 1, d(description="this robot's number (its random stream)"))
        self.declare_parameter("lockstep", False, d(description="simulation: decide on the inputs stamped with the "
                                                                "same iteration (reproducible runs)"))
        self.declare_parameter("checkpoint_dir", "", d(description="learning on the graph: checkpoint the random "
                                                       "stream here at every trial boundary ('' = none)"))
        self.declare_parameter("resume_from", "", d(description="a behaviour checkpoint to resume its stream from"))
        self.params = robot_params(self, fields)
        self.dt = typed_param(self, "dt", float)
        self.radius, self.sonar_max = positive_param(self, "robot_radius"), positive_param(self, "sonar_max_range")
        self.timeout = positive_param(self, "perception_timeout")
        index = typed_param(self, "robot_index", int, lambda i: i >= 1, "an integer >= 1")
        self.self_report = typed_param(self, "self_report_events", bool)
        # the engine's robot stream of this robot in world 0, past the draws of its initial
        # Q-table (role_selector's): the wander draws what the engine's robot draws
        self.states = rng.stream_states(typed_param(self, "seed", int), [rng.robot_key(0, index - 1)])
        rng.skip(self.states, 0, N_STATES * N_ROLES)
        self.index, self.checkpoint_dir = index, typed_param(self, "checkpoint_dir", str)
        resume = typed_param(self, "resume_from", str)
        if resume:
            try:
                trial, self.states[0] = checkpoint.load_behaviour(resume)
            except checkpoint.CheckpointError as e:
                raise SystemExit(f"behaviour: parameter resume_from: {e}") from None
            self.get_logger().info(f"resuming from checkpoint {resume}: trial {trial}, its random stream")
        self.visited = np.zeros((VISITED_CELLS, VISITED_CELLS), np.uint16)
        self._reset_robot()
        self.world_trial: int | None = None     # the world's trial (RobotStatus.trial), once seen
        self.blobs: Blobs | None = None
        self.pending_role: Role | None = None
        self.echoes: list[tuple[float, float]] = []
        self.last_blobs_wall = -math.inf
        self.done_stamp: tuple[int, int] | None = None
        self.cmd = Twist()
        self.cmd_wall = -math.inf           # when cmd_vel was last published
        self.magnet_sent: bool | None = None
        self.last_state: BehaviourState | None = None
        self.odom_frame = "odom"      # marker positions are in the robot's odom frame: named by its pose
        self.sync = StampSync(("blobs", "role", "pose", "sonar", STATUS), self._iteration_ready,
                              with_events=not self.self_report, on_repeat=self._answer_again) if typed_param(self, "lockstep", bool) else None
        self.p_cmd = self.create_publisher(Twist, "cmd_vel", 10)
        # the magnet is a relay: published when it changes, latched for a driver that (re)starts
        self.p_magnet = self.create_publisher(Bool, "electromagnet", MAGNET_QOS)
        self.p_marker = self.create_publisher(MarkerRequest, "marker_request", 10)
        self.p_state = self.create_publisher(BehaviourState, "behaviour_state", 10)
        self.p_event = self.create_publisher(BehaviourEvent, "events", EVENTS_QOS) if self.self_report else None
        self.create_subscription(Empty, "/trial_end", self._trial_end, 10)   # the operator's "trial ended" (robots)
        for msg_type, topic, name, direct, qos in (
                (Blobs, "blobs", "blobs", self._blobs, 10), (Role, "role", "role", self._role, 10),
                (PointCloud2, "sonar/cloud", "sonar", self._sonar, qos_profile_sensor_data),
                (Odometry, "pose", "pose", self._pose, 10), (RobotStatus, "status", STATUS, self._status, 10),
                (BehaviourEvent, "events", EVENTS, self._event, 50)):
            if name == EVENTS and self.self_report:
                continue
            self.create_subscription(msg_type, topic, direct if self.sync is None else self._gather(name), qos)
        self.cmd_period = 1.0 / positive_param(self, "cmd_rate")
        # twice per period: whatever the decisions' own rhythm, no gap exceeds one period
        self.create_timer(0.5 * self.cmd_period, self._watchdog)
        self.cmd_rate, self.decisions = Rate(), 0
        publish_diagnostics(self, self._diagnostics)

    @property
    def row(self) -> RobotRow:
        """The core's row of this robot, by name."""
        return RobotRow(self.r)

    def _trial_end(self, _msg: Empty) -> None:
        if self.sync is not None:
            return                         # lockstep: the world's trials are the trials
        self.get_logger().info("trial ended by the operator: the robot starts afresh in its start role")
        self._reset_robot()

    def _reset_robot(self) -> None:
        """The robot as the engine starts a trial: a fresh row (memories, FSA in the start
        role's first state), nothing visited; its random stream goes on."""
        self.r = new_robot_row(0.0, 0.0, 0.0, FORAGER, FIXED)
        self.row.fsa = initial_state(FORAGER)
        self.visited[:] = 0

    # ------------------------------------------------------------------ inputs
    def _gather(self, name: str):
        def put(msg) -> None:
            if name == "blobs":
                self.last_blobs_wall = time.monotonic()
            self.sync.put(name, msg)
        return put

    def _iteration_ready(self, key, b: dict) -> None:
        self._status(b[STATUS])          # first: a new trial resets the robot before its pose is read
        self._pose(b["pose"])
        self._sonar(b["sonar"])
        for e in b[EVENTS]:
            self._event(e)
        self.blobs = b["blobs"]
        self._decide(b["role"], b["blobs"])

    def _blobs(self, msg: Blobs) -> None:
        self.blobs = msg
        self.last_blobs_wall = time.monotonic()
        pending, self.pending_role = self.pending_role, None
        if pending is not None:          # its role came first (callbacks of two topics race)
            self._role(pending)

    def _sonar(self, msg: PointCloud2) -> None:
        try:
            self.echoes = cloud_to_echoes(msg, self.radius, self.sonar_max)
        except MessageError as e:
            self.get_logger().warning(f"sonar cloud skipped: {e}", throttle_duration_sec=5)

    def _pose(self, msg: Odometry) -> None:
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        yaw = yaw_of_quaternion(o.x, o.y, o.z, o.w)
        if not all(math.isfinite(v) for v in (p.x, p.y, yaw)):
            self.get_logger().warning("pose with NaN skipped", throttle_duration_sec=5)
            return
        self.row.x, self.row.y, self.row.th = p.x, p.y, yaw
        self.odom_frame = msg.header.frame_id or self.odom_frame   # the driver's name for the odom frame

    def _status(self, msg: RobotStatus) -> None:
        if self.world_trial is None:
            self.world_trial = int(msg.trial)
        elif msg.trial != self.world_trial:      # the world's next trial (learning on the graph)
            self.world_trial = int(msg.trial)
            if self.checkpoint_dir:
                try:
                    checkpoint.save_behaviour(self.checkpoint_dir, self.world_trial, self.index, int(self.states[0]))
                except OSError as e:
                    self.get_logger().error(f"checkpoint not written: {e}")
            self._reset_robot()
        self.row.status = float(msg.state)
        self.row.holding = 1.0 if msg.holding_mine else 0.0

    def _event(self, msg: BehaviourEvent) -> None:
        apply_reward_event(self.r, msg.event)

    # ------------------------------------------------------------------ decision
    def _role(self, msg: Role) -> None:
        b = self.blobs
        if b is None or stamp_key(b) != stamp_key(msg):
            self.pending_role = msg     # the role of blobs not here yet: decide when they come
            return
        if stamp_key(msg) == self.done_stamp:
            # a repeated iteration: the world re-sent it because it has no answer (the first
            # can be lost before its subscription matched ours), so answer again, unchanged
            if self.last_state is not None and stamp_key(self.last_state) == self.done_stamp:
                self.p_state.publish(self.last_state)
            return
        self.done_stamp = stamp_key(msg)
        self._decide(msg, b)

    def _decide(self, msg: Role, b: Blobs) -> None:
        r = self.r
        row = RobotRow(r)
        row.iter = float(iteration_of(msg.header.stamp, self.dt))
        before_fsa, before_role = int(row.fsa), int(row.role)
        if begin_step(r):
            p = new_percept()
            fold_blobs(p, blob_rows(b), self.params)
            for bearing, dist in self.echoes:
                add_obstacle(p, bearing, dist, self.params)
            update_memory(r, p)
            role = int(msg.role) if msg.role < len(ROLES) else int(row.role)
            behave(r, p, role, self.params, self.visited, self.states, 0)
        self._self_report(before_fsa, before_role)
        row.ev_delivered = row.ev_fixed = row.ev_repaired = 0.0
        self.cmd = Twist()
        self.cmd.linear.x, self.cmd.angular.z = float(row.v), float(row.w)
        self._publish_commands(msg)

    def _self_report(self, before_fsa: int, before_role: int) -> None:
        """On a real robot nobody else knows: a drop at the base / a bump of a dead robot."""
        if self.p_event is None:
            return
        row = self.row
        ev = None
        if before_fsa == DROP and row.magnet == 0.0:
            ev = BehaviourEvent.MINE_DELIVERED
        elif before_fsa == MOVE_TO_DEAD and before_role == MECHANIC and int(row.fsa) != MOVE_TO_DEAD:
            ev = BehaviourEvent.ROBOT_FIXED
        if ev is not None:
            e = BehaviourEvent()
            e.header.stamp = self.get_clock().now().to_msg()
            e.event = ev
            e.event_name = "MINE_DELIVERED" if ev == BehaviourEvent.MINE_DELIVERED else "ROBOT_FIXED"
            e.iteration = int(row.iter)
            self.p_event.publish(e)

    def _publish_commands(self, role_msg: Role) -> None:
        row = self.row
        self.decisions += 1
        self._send_cmd()
        self._send_magnet(bool(row.magnet > 0.0))
        s = BehaviourState()
        s.header = role_msg.header       # the answer to this iteration (lockstep)
        if row.marker_cmd in (MARKER_PLACE, MARKER_REMOVE):
            m = MarkerRequest()
            m.header.stamp, m.header.frame_id = role_msg.header.stamp, self.odom_frame
            m.action = MarkerRequest.PLACE if row.marker_cmd == MARKER_PLACE else MarkerRequest.REMOVE
            m.position.x, m.position.y = float(row.marker_x), float(row.marker_y)
            m.marker_id = max(0, int(row.marker_id))
            self.p_marker.publish(m)
            s.marker_requests.append(m)
        s.role_name = ROLES[int(row.role)] if row.status == ALIVE else "NONE"
        s.role = int(row.role) if row.status == ALIVE else Role.NONE
        s.fsa_state = FSA_NAMES[int(row.fsa)]
        s.holding_mine = bool(row.holding > 0.0)
        s.base_known = bool(row.base_known > 0.0)
        s.base_memory.x, s.base_memory.y = float(row.base_x), float(row.base_y)
        s.cmd = self.cmd
        s.electromagnet = bool(row.magnet > 0.0)
        self.last_state = s
        self.p_state.publish(s)

    def _answer_again(self, key, name: str) -> None:
        if name == STATUS and self.last_state is not None and stamp_key(self.last_state) == key:
            self.p_state.publish(self.last_state)

    def _send_cmd(self) -> None:
        self.p_cmd.publish(self.cmd)
        self.cmd_wall = time.monotonic()
        self.cmd_rate.tick(self.cmd_wall)

    def _diagnostics(self):
        age = time.monotonic() - self.last_blobs_wall
        rate = self.cmd_rate.per_second()
        level, message = OK, "running"
        if age > self.timeout:
            level, message = WARN, "perception stale: standing still"
        elif rate < 0.5 / self.cmd_period:
            level, message = WARN, "cmd_vel slower than half of cmd_rate"
        return level, message, {"perception_age_s": age if age < 1e9 else -1.0, "cmd_vel_hz": rate,
                                "decisions": self.decisions, "role": int(self.row.role)}

    def _send_magnet(self, on: bool) -> None:
        if on != self.magnet_sent:
            self.p_magnet.publish(Bool(data=on))
            self.magnet_sent = on

    def _watchdog(self) -> None:
        """Keep cmd_vel flowing at cmd_rate or more when decisions don't (a Pioneer driver
        stops when it goes silent), and zero it when perception is stale. Run every half
        period: it sends when nothing went out in the last half period, so two sends are
        never more than a period apart (decisions slightly slower than cmd_rate would
        otherwise set the rate)."""
        now = time.monotonic()
        if now - self.last_blobs_wall > self.timeout:
            self.cmd = Twist()          # perception stale: stand still
        elif now - self.cmd_wall < 0.5 * self.cmd_period:
            return                      # a decision has just sent it
        self._send_cmd()

    def on_shutdown(self) -> None:
        self.cmd = Twist()
        try:
            self.p_cmd.publish(self.cmd)
            self._send_magnet(False)
        except Exception:  # noqa: BLE001 - the context may already be gone at shutdown
            pass


def main(args: list[str] | None = None) -> None:
    run_node(Behaviour, args)


if __name__ == "__main__":
    main()
