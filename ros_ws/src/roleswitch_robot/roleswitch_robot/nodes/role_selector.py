"""role_selector: triggers + events -> role (the robot's own Q-learner, or a fixed / hand-
coded controller), with the core's `select_role_bits` — the function the fast engine runs.

Parameters: controller (qlearn | handcoded | fixed), role (start / fixed role), policy
(a policy YAML to load; '' = a fresh table), learning (keep learning, or greedy frozen
table: pure transfer), the Q-learning rates, trial (decays apply rate * decay**trial),
seed and robot_index (its random stream), save_path (where the table is saved on the
`save_policy` service and at shutdown; '' = not saved), checkpoint_dir (learning on the
graph: the table and the learner's stream state at every trial boundary, see
roleswitch_robot.checkpoint; a policy that is such a checkpoint resumes its trial and
stream), lockstep (simulation: decide iteration k once its triggers, status and events
are all in — a reproducible run).
"""
from __future__ import annotations

import math
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from std_msgs.msg import Empty
from std_srvs.srv import Trigger

from roleswitch_msgs.msg import BehaviourEvent, RobotStatus, Role, Triggers

from .. import checkpoint
from ..core import qlearner as ql
from ..core import rng
from ..core.layout import (
    REASONS,
    new_robot_row,
)
from ..core.policy import PolicyError, load_policy
from ..core.robot import select_role_bits
from ..core.roles import N_ROLES, ROLES, role_index
from ..core.row import ParamRow, RobotRow
from ..core.states import N_STATES, state_index, state_name
from ..core.status import ALIVE, KILLED, STUCK
from ..core.teams import FIXED, HANDCODED, QLEARN
from ..ros.convert import ROLE_QOS, apply_reward_event, iteration_of, trigger_bits
from ..ros.diagnostics import OK, WARN, publish_diagnostics
from ..ros.robot_parameters import declare_robot_params, robot_params
from ..ros.spin import param_descriptor, run_node, typed_param
from ..ros.stamp_sync import EVENTS, STATUS, StampSync, stamp_key
from ..vision.camera import Camera
from ..warm import warm_kernels

CONTROLLERS = {"fixed": FIXED, "handcoded": HANDCODED, "qlearn": QLEARN}
Q_PARAMS = ("learning_rate", "learning_rate_decay", "exploration_rate", "exploration_decay", "discount",
            "action_timeout", "reward_mine", "reward_fix")
# RobotParams fields that are this node's alone (behaviour leaves them out: `learning` is a bool here)
LEARNER_FIELDS = (*Q_PARAMS, "learning", "q_init_low", "q_init_high")
OWN_FIELDS = (*LEARNER_FIELDS, "dt")      # the RobotParams fields this node declares
LIVE = ("learning", "exploration_rate")   # the parameters `ros2 param set` changes while running
LEARNER_STREAM = 1   # index into self.states: the learner's stream (0: the robot's, for the initial table)


class RoleSelector(Node):
    def __init__(self, **node_options) -> None:
        super().__init__("role_selector", **node_options)
        warm_kernels()       # loaded now, not at the first blob / echo of a timed run
        self._declare_parameters()
        ctrl, role = self._read_parameters()
        self.q = np.zeros((N_STATES, N_ROLES))
        self.decisions = 0       # over the robot's life (checkpointed): R_QL_DECISIONS counts one trial's
        self.provenance: dict = {}
        policy = typed_param(self, "policy", str)
        if policy:
            self._load_table(policy)
        else:
            ql.init_q(self.q, self.params, self.states, 0)
        self.r = new_robot_row(0.0, 0.0, 0.0, role, CONTROLLERS[ctrl])
        ql.start_trial(self.r, self.trial0, self.params)   # (live changes: _set_live)
        self.last_key: tuple[int, int] | None = None
        self.last_role: Role | None = None
        self.last_triggers_wall = -float("inf")
        self.trial = self.trial0
        self.world_trial: int | None = None     # the world's trial (RobotStatus.trial), once seen
        self.world_trial0 = 0                   # ... and the first one seen (a resumed world starts at K)
        self._wire()

    def _declare_parameters(self) -> None:
        d = param_descriptor
        self.declare_parameter("controller", "qlearn", d(description="qlearn | handcoded | fixed"))
        self.declare_parameter("role", "FORAGER", d(description="start role (the role of a fixed controller)"))
        self.declare_parameter("policy", "", d(description="policy YAML to load ('' = fresh random table)"))
        declare_robot_params(self, OWN_FIELDS, live=LIVE, as_bool=("learning",))
        self.declare_parameter("trial", 0, d(description="trial number: rates are rate * decay**trial"))
        self.declare_parameter("seed", 1, d(description="random seed"))
        self.declare_parameter("robot_index", 1, d(description="this robot's number (its random stream)"))
        self.declare_parameter("save_path", "", d(description="save the table here on request and at shutdown"))
        self.declare_parameter("checkpoint_every", 0, d(description="learning on a robot: save the table, trial "
                                                        "and stream to save_path every N decisions (0 = only at "
                                                        "trial ends and shutdown)"))
        self.declare_parameter("checkpoint_dir", "", d(description="learning on the graph: checkpoint table, trial "
                                                       "and random stream here at every trial boundary ('' = none)"))
        self.declare_parameter("camera_hfov", math.degrees(Camera().hfov),
                               d(description="[deg] the camera's field of view (a policy trained otherwise: warned)"))
        self.declare_parameter("lockstep", False, d(description="simulation: decide on the triggers, status and events "
                                                                "stamped with the same iteration"))

    def _read_parameters(self) -> tuple[str, int]:
        """The parameters into the node's state; (controller, start role)."""
        ctrl = typed_param(self, "controller", str).lower()
        if ctrl not in CONTROLLERS:
            raise SystemExit(f"role_selector: parameter controller: expected one of {', '.join(CONTROLLERS)}, got {ctrl!r}")
        try:
            role = role_index(typed_param(self, "role", str))
        except ValueError as e:
            raise SystemExit(f"role_selector: parameter role: {e}") from None
        self.params = robot_params(self, OWN_FIELDS, as_bool=("learning",))
        self.dt = typed_param(self, "dt", float, lambda x: x > 0, "a number > 0")
        self.index = typed_param(self, "robot_index", int, lambda i: i >= 1, "an integer >= 1")
        # the engine's streams of this robot in world 0: [0] its robot stream (the initial
        # table), [1] its learner's (exploration); behaviour draws the wander from [0]
        self.states = rng.stream_states(typed_param(self, "seed", int),
                                        [rng.robot_key(0, self.index - 1), rng.learner_key(0, self.index - 1)])
        self.start_role = role
        self.trial0 = typed_param(self, "trial", int, lambda t: t >= 0, "an integer >= 0")
        self.save_path = typed_param(self, "save_path", str)
        self.checkpoint_dir = typed_param(self, "checkpoint_dir", str)
        self.checkpoint_every = typed_param(self, "checkpoint_every", int, lambda n: n >= 0, "an integer >= 0")
        return ctrl, role

    def _load_table(self, policy: str) -> None:
        """The table of a policy file; a checkpoint's trial, decisions and learner stream go on."""
        try:
            self.q, self.provenance = load_policy(policy)
        except PolicyError as e:
            raise SystemExit(f"role_selector: {e}") from None
        if "learner" in self.provenance:
            try:
                self.trial0, self.states[LEARNER_STREAM], self.decisions = \
                    checkpoint.learner_state(self.provenance, policy)
            except checkpoint.CheckpointError as e:
                raise SystemExit(f"role_selector: {e}") from None
            self.provenance.pop("learner")
            self.get_logger().info(f"resuming from checkpoint {policy}: trial {self.trial0}, "
                                   f"{self.decisions} decisions, its random stream")
        self.get_logger().info(f"policy {policy} loaded ({'learning' if typed_param(self, 'learning', bool) else 'frozen, greedy'})")
        self._check_sensor(policy, typed_param(self, "camera_hfov", float))

    def _wire(self) -> None:
        """Publishers, subscriptions, services and the live-parameter callback."""
        self.pub = self.create_publisher(Role, "role", ROLE_QOS)
        self.sync = StampSync(("triggers", STATUS), self._iteration_ready, with_events=True,
                              on_repeat=self._answer_again) if typed_param(self, "lockstep", bool) else None
        for msg_type, topic, direct, depth in ((Triggers, "triggers", self._triggers, 10),
                                               (BehaviourEvent, EVENTS, self._event, 50),
                                               (RobotStatus, STATUS, self._status, 10)):
            self.create_subscription(msg_type, topic, direct if self.sync is None else
                                     (lambda m, name=topic: self.sync.put(name, m)), depth)
        self.create_service(Trigger, "save_policy", self._save_srv)
        # on robots: the operator's "trial ended" (operator.sh key T) reaches every learner
        self.create_subscription(Empty, "/trial_end", self._trial_end, 10)
        self.add_on_set_parameters_callback(self._set_live)
        publish_diagnostics(self, self._diagnostics)

    def _check_sensor(self, policy: str, hfov_deg: float) -> None:
        """Warn when the policy was trained with another sensor than this robot's camera."""
        fov = self.provenance.get("sensor_fov_deg")
        if fov is None:
            self.get_logger().warning(f"policy {policy} does not say which sensor it was trained with (older than "
                                      "sensor provenance: the paper's all-round sensor)")
        elif abs(float(fov) - hfov_deg) > 0.5:
            self.get_logger().warning(f"policy {policy} was trained with a {float(fov):g} deg sensor "
                                      f"({self.provenance.get('sensor', '?')}); this robot's camera sees {hfov_deg:g} deg")

    @property
    def row(self) -> RobotRow:
        """The core's row of this robot, by name."""
        return RobotRow(self.r)

    def _set_live(self, params) -> SetParametersResult:
        """learning and exploration_rate while running (every other parameter is read-only)."""
        for p in params:
            if p.name == "learning":
                if not isinstance(p.value, bool):
                    return SetParametersResult(successful=False, reason=f"learning must be true or false, got {p.value!r}")
            elif p.name == "exploration_rate":
                if not (isinstance(p.value, (int, float)) and not isinstance(p.value, bool)
                        and 0.0 <= float(p.value) <= 1.0):
                    return SetParametersResult(successful=False,
                                               reason=f"exploration_rate must be a number in [0, 1], got {p.value!r}")
        for p in params:
            if p.name == "learning":
                ParamRow(self.params).learning = 1.0 if p.value else 0.0
            elif p.name == "exploration_rate":
                ParamRow(self.params).exploration_rate = float(p.value)     # this trial's rate, decayed as at start-up
                self.row.ql_exploration_rate = float(p.value) * ParamRow(self.params).exploration_decay ** self.trial
            self.get_logger().info(f"parameter {p.name} set to {p.value!r}")
        return SetParametersResult(successful=True)

    def _diagnostics(self):
        age = time.monotonic() - self.last_triggers_wall
        level, message = (OK, "running") if age < 1.0 else (WARN, "no triggers for a second")
        return level, message, {"triggers_age_s": age if age < 1e9 else -1.0,
                                "decisions": int(self.row.ql_decisions), "explored": int(self.row.ql_explored),
                                "role": ROLES[int(self.row.role)] if self.row.role < len(ROLES) else "NONE",
                                "alive": bool(self.row.status == ALIVE)}

    def _iteration_ready(self, key, b: dict) -> None:
        self._status(b[STATUS])
        for e in b[EVENTS]:
            self._event(e)
        self._triggers(b["triggers"])

    def _answer_again(self, key, name: str) -> None:
        if name == "triggers" and self.last_role is not None and stamp_key(self.last_role) == key:
            self.pub.publish(self.last_role)

    def _status(self, msg: RobotStatus) -> None:
        if self.world_trial is None:
            self.world_trial = self.world_trial0 = int(msg.trial)
        elif msg.trial != self.world_trial:
            self._new_trial(int(msg.trial))
        self.row.status = float(msg.state)

    def _trial_end(self, _msg: Empty) -> None:
        """The operator ended the trial (the world is reset by hand): as a world's next trial."""
        if self.sync is not None:
            self.get_logger().warning("trial_end ignored: in lockstep the world's trials are the trials")
            return
        self.get_logger().info(f"trial {self.trial} ended by the operator")
        self._begin_trial(self.trial + 1, checkpoint_index=None)

    def _new_trial(self, world_trial: int) -> None:
        """The world began its next trial (learning on the graph): checkpoint the table, then
        start the trial as the engine's reset does — a fresh decision process in the start
        role, this trial's rates (rate * decay**trial); the table is kept."""
        self.world_trial = world_trial
        self._begin_trial(self.trial0 + world_trial - self.world_trial0, checkpoint_index=world_trial)

    def _begin_trial(self, trial: int, checkpoint_index: int | None) -> None:
        """Trial `trial` begins: save (save_path; checkpoint_dir/trial_K when given), then
        a fresh decision process in the start role with this trial's rates."""
        self.trial = trial
        if self.save_path:
            try:
                self.save()
            except (OSError, ValueError) as e:
                self.get_logger().error(f"checkpoint not saved: {e}")
        if self.checkpoint_dir and checkpoint_index is not None:
            try:
                path = checkpoint.save_learner(self.checkpoint_dir, checkpoint_index, self.index, self.q,
                                               self._provenance(), int(self.states[LEARNER_STREAM]), self.decisions)
                self.get_logger().info(f"checkpoint {path}")
            except (OSError, ValueError) as e:
                self.get_logger().error(f"checkpoint not written: {e}")
        self.r = new_robot_row(0.0, 0.0, 0.0, self.start_role, int(self.row.controller))
        ql.start_trial(self.r, self.trial, self.params)
        self.get_logger().info(f"trial {self.trial}: learning rate {self.row.ql_learning_rate:.4g}, "
                               f"exploration {self.row.ql_exploration_rate:.4g}")

    def _event(self, msg: BehaviourEvent) -> None:
        if msg.event == BehaviourEvent.REPAIRED:
            ql.restart(self.r)          # as in the engine: a repaired robot starts deciding afresh
            self.row.status = ALIVE
        elif msg.event == BehaviourEvent.KILLED:
            self.row.status = KILLED
        elif msg.event == BehaviourEvent.STUCK:
            self.row.status = STUCK
        else:
            apply_reward_event(self.r, msg.event)

    def _triggers(self, msg: Triggers) -> None:
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if key == self.last_key and self.last_role is not None:
            self.pub.publish(self.last_role)      # the same iteration again (re-sent): same answer
            return
        self.last_key = key
        out = Role()
        out.header = msg.header
        out.iteration = max(0, iteration_of(msg.header.stamp, self.dt))
        self.last_triggers_wall = time.monotonic()
        bits = trigger_bits(msg)
        if self.row.status != ALIVE:       # as the engine's dead robot: no decision, its events dropped
            self.row.ev_delivered = self.row.ev_fixed = 0.0
            out.role, out.role_name, out.reason = Role.NONE, "NONE", "dead"
            self.last_role = out
            self.pub.publish(out)
            return
        explored = self.row.ql_explored
        decisions_before = self.row.ql_decisions
        held = int(self.row.role)          # the state the learner is consulted in: (triggers, role held)
        role = int(select_role_bits(self.r, self.q, self.params, self.states, LEARNER_STREAM, bits))
        self.row.ev_delivered = 0.0
        self.row.ev_fixed = 0.0
        self.row.role = role
        out.role, out.role_name = role, ROLES[role]
        out.state_name = state_name(state_index(bits, held))
        consulted = self.row.ql_decisions > decisions_before
        if consulted:
            self.decisions += 1
            if self.checkpoint_every and self.save_path and self.decisions % self.checkpoint_every == 0 \
                    and ParamRow(self.params).learning > 0:
                try:
                    self.save()
                except (OSError, ValueError) as e:
                    self.get_logger().error(f"checkpoint not saved: {e}", throttle_duration_sec=10)
        out.reason = REASONS[int(self.row.ql_reason)] if consulted else ""
        out.explored = bool(self.row.ql_explored > explored)
        self.last_role = out
        self.pub.publish(out)

    def _provenance(self) -> dict:
        return self.provenance | {"robot_index": self.index, "source": "role_selector", "trial": self.trial,
                                  "learning": bool(ParamRow(self.params).learning > 0)}

    def save(self) -> str:
        """The table as a policy that is also a checkpoint (provenance.learner: the trial, the
        decisions so far and the learner's stream): loading it goes on where it stopped."""
        checkpoint.save_learner_policy(self.save_path, self.q, self._provenance(), self.trial,
                                       int(self.states[LEARNER_STREAM]), self.decisions)
        return self.save_path

    def _save_srv(self, request, response):
        if not self.save_path:
            response.success, response.message = False, "parameter save_path is empty: nothing saved"
            return response
        try:
            response.message = f"saved {self.save()}"
            response.success = True
        except (OSError, ValueError) as e:
            response.success, response.message = False, f"not saved: {e}"
        return response

    def on_shutdown(self) -> None:
        if self.save_path:
            try:
                self.save()
            except (OSError, ValueError) as e:
                self.get_logger().error(f"table not saved: {e}")


def main(args: list[str] | None = None) -> None:
    run_node(RoleSelector, args)


if __name__ == "__main__":
    main()
