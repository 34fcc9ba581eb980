"""world_sim: the world core as a ROS 2 node — what each robot's hardware would give.

Per robot namespace (/robot1, /robot2, ...): publishes camera/image_raw + camera/camera_info
(rendered, from a `world_sim_camera` node per robot), pose (nav_msgs/Odometry), sonar/cloud
(16 Pioneer sonars), status and events; subscribes behaviour_state (the iteration's answer,
with the robot's role: the world needs to know who is a SOLDIER or a MECHANIC) and, in
real time, cmd_vel, electromagnet and marker_request, as a robot's drivers would.
Global: world_status, /clock, world_markers (RViz MarkerArray),
services reset, set_dead_pole and set_enemy_shown (teleop), and /enemy/cmd_vel when `enemy:=teleop`.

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

import json
import math
import time
from pathlib import Path

import rclpy
from geometry_msgs.msg import Twist
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool, Trigger
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from roleswitch_msgs.msg import Triggers, WorldStatus
from roleswitch_msgs.srv import SetDeadPole
from roleswitch_robot import checkpoint
from roleswitch_robot.core.events import EV_DELIVERED, EV_FIXED, EV_INTERCEPTED, EV_KILLED, EV_STUCK, EVENT_NAMES
from roleswitch_robot.core.teams import homogeneous_team
from roleswitch_robot.files import atomic_path
from roleswitch_robot.ros.convert import bgr_to_image, iteration_of, sonar_to_cloud, stamp_of, trigger_bits
from roleswitch_robot.ros.diagnostics import Rate, publish_diagnostics
from roleswitch_robot.ros.spin import run_node
from roleswitch_robot.vision import Camera, load_palette

from ..vision.render import Effects, Renderer, render_robot_view
from ..world.camera_sensor import CAMERA_MODELS, camera_sensor
from ..world.picture import TrailRecorder, draw_world
from ..world.state import Worlds
from ..world.trace import Trace
from . import world_messages as msgs
from .robot_io import RobotIO
from .run_metrics import RunMetrics, write_curve
from .stepping import StepClock
from .trigger_log import TriggerLog, triggers_path
from .world_sim_params import read_parameters

DT = 0.1     # [s] of sim time per iteration (the stamps, /clock)
# /tf_static as tf2's static broadcaster offers it: latched for late listeners
TF_STATIC_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
LOGGED_EVENTS = {EVENT_NAMES[e] for e in (EV_DELIVERED, EV_FIXED, EV_INTERCEPTED, EV_KILLED, EV_STUCK)}

class WorldSim(Node):
    driver_topics = ("/enemy/cmd_vel", "/world_markers")     # a teleop node's, RViz's

    def __init__(self) -> None:
        super().__init__("world_sim")
        p = read_parameters(self)
        self.spec, self.n, self.stuck_at = p["map"], p["robots"], p["stuck_at"]
        self.mode, self.seed, self.max_iterations = p["mode"], p["seed"], p["max_iterations"]
        self.teleop = p["enemy"] == "teleop"
        self.exit_on_finish, self.out_dir = p["exit_on_finish"], p["out_dir"]
        self.perception, self.trace_path = p["perception"], p["trace_path"]
        self.geometric = self.perception != "camera"       # blobs from the engine's sensor, no images
        # training on the graph (trials >= 1): trial t plays episode t + 1, as the engine's
        # training does; stamps go on counting across trials (offset), so no node ever sees
        # an iteration's stamp twice
        self.trials, self.trial, self.offset, self.curve = p["trials"], 0, 0, []
        self.first_trial, self.checkpoint_dir = p["first_trial"], p["checkpoint_dir"]
        self.camera = Camera(width=p["camera_width"], height=p["camera_height"], hfov=math.radians(p["camera_hfov"]))
        palette = load_palette(p["palette"] or None)
        self.renderer = Renderer(palette, self.camera, Effects(noise_sigma=p["image_noise"], seed=self.seed),
                                 p["camera_model"])
        try:        # perception camera_sensor: the engine's camera sensor publishes the blobs
            self.camera_sensor = camera_sensor(p["camera_model_name"], self.camera, palette) \
                if p["perception"] == "camera_sensor" else None
        except ValueError as e:
            raise SystemExit(f"world_sim: parameter perception camera_sensor: {e}") from None
        # the trigger log also keeps what the camera sensor of this camera model gives
        self.trigger_sensor = camera_sensor(p["camera_model_name"], self.camera, palette) \
            if p["camera_model_name"] in CAMERA_MODELS else None
        self.clock = StepClock(self.mode, p["lockstep_timeout"], p["resend"], p["cmd_vel_timeout"],
                               p["startup_timeout"], p["time_limit"], time.monotonic(), p["settle"])
        self.robots = [RobotIO(self, f"robot{i + 1}", i, self._on_answer, self.mode == "lockstep",
                               p["camera_participants"] and not self.geometric, DT, blobs=self.geometric)
                       for i in range(self.n)]
        self.p_status = self.create_publisher(WorldStatus, "/world_status", 10)
        self.p_clock = self.create_publisher(Clock, "/clock", 10)
        self.p_markers = self.create_publisher(MarkerArray, "/world_markers", 1)
        self.p_tf = self.create_publisher(TFMessage, "/tf", 100)
        self.p_tf_static = self.create_publisher(TFMessage, "/tf_static", TF_STATIC_QOS)
        self.p_tf_static.publish(msgs.static_transforms([io.name for io in self.robots], self.camera.mount_height,
                                                        self.camera.tilt, stamp_of(0.0)))
        if self.trace_path:     # the triggers each robot computed, beside the geometric ones (experiments transfer)
            self.trigger_log = TriggerLog(self.n, self.spec.robot_params().array())
            for io in self.robots:
                self.create_subscription(Triggers, f"/{io.name}/triggers",
                                         lambda m, i=io.index: self.trigger_log.robot(i, iteration_of(m.header.stamp, DT),
                                                                                      trigger_bits(m)), 10)
        self.create_service(Trigger, "/world_sim/reset", self._reset_srv)
        self.create_service(SetDeadPole, "/world_sim/set_dead_pole", self._dead_pole_srv)
        self.create_service(SetBool, "/world_sim/set_enemy_shown", self._enemy_shown_srv)
        self.enemy_cmd = (0.0, 0.0, -math.inf)
        if self.teleop:
            self.create_subscription(Twist, "/enemy/cmd_vel", self._enemy_cmd, 10)
        self.finished_reported = False
        self.step_rate = Rate()
        self._new_world()
        publish_diagnostics(self, self._diagnostics)
        # lockstep steps on the last answer (in its callback); this timer only watches the
        # timeouts and re-sends, so it can be slow: every wake-up of the executor costs.
        self.rate_hz = p["rate_hz"]
        self.create_timer(1.0 / self.rate_hz if self.mode == "realtime" else 0.02, self._tick)
        self.create_timer(1.0, lambda: self.p_markers.publish(msgs.world_markers(self.w, 0, trails=self.trails.trails())))
        if self.mode == "realtime":     # a world that cannot keep its rate says so while it runs
            self.create_timer(5.0, self._report_behind)
        self.get_logger().info(f"map {self.spec.name}, {self.n} robots, {self.mode}, enemy "
                               f"{'teleop' if self.teleop else 'scripted'}, seed {self.seed}")

    # ------------------------------------------------------------------ world
    def _new_world(self) -> None:
        # the robots decide in their nodes; this world's own team only sets its start (all
        # FORAGER, as every team's) and is never stepped (apply_rules only)
        self.w = Worlds(self.spec, homogeneous_team(self.n), 1, seed=self.seed, max_iterations=self.max_iterations,
                        fov=self.camera.hfov, teleop_enemy=self.teleop, camera_sensor=self.camera_sensor)
        self.trial, self.offset, self.curve = self.first_trial, 0, []
        if self.trials:
            self.w.reset(trial=self.trial, episode=self.trial + 1)
        if self.first_trial:
            self._resume(checkpoint.world_path(self.checkpoint_dir, self.first_trial))
        self.role_time_at_start = None
        for i, it in self.stuck_at.items():
            self.w.set_hazard_at(0, i, it)
        self.trails = TrailRecorder(self.w)
        self.trace = Trace.new(map=self.spec.name, robots=self.n, seed=self.seed, source="world_sim",
                               perception=self.perception, mode=self.mode)
        for io in self.robots:
            io.reset()
        self.metrics = RunMetrics(self.n)
        self.clock.restart(time.monotonic())
        self._publish_iteration()

    @property
    def iteration(self) -> int:
        """The stamp's iteration: the world's, plus every earlier trial's (training)."""
        return self.offset + int(self.w.iteration[0])

    def _resume(self, path) -> None:
        try:
            doc = checkpoint.load_world(path)
            if doc["robots"] != self.n or len(doc["streams"]) != 2 * self.n:
                raise checkpoint.CheckpointError(f"{path}: written for {doc['robots']} robots, this world has {self.n}")
        except checkpoint.CheckpointError as e:
            raise SystemExit(f"world_sim: cannot resume: {e}") from None
        self.w.set_carried_streams(0, doc["streams"])
        self.curve = list(doc["curve"])
        self.get_logger().info(f"resuming from {path}: trial {self.trial + 1} of {self.trials} "
                               f"({len(self.curve)} trials done)")

    def _next_trial(self) -> bool:
        """Training: the run just ended; log it, and start the next trial in the next
        episode (False: there is none)."""
        if not self.trials:
            return False
        c = self.w.counters(0)
        done_time = self.metrics.role_time - (self.role_time_at_start if self.role_time_at_start is not None else 0)
        shares = done_time / done_time.sum(axis=1, keepdims=True).clip(min=1)
        row = {"trial": self.trial, "episode": self.trial + 1, "iterations": c["iterations"], "result": c["result"],
               "cleared": c["cleared"], "deaths": c["deaths"], "end": self.w.end_reason(0),
               "role_shares": shares.round(4).tolist()}
        self.curve.append(row)
        self.get_logger().info(f"trial {self.trial + 1}/{self.trials}: {row['end']} after {c['iterations']} iterations, "
                               f"{c['mines_delivered']}/{self.w.n_mines} mines, {c['deaths']} deaths; roles (F/S/M %) "
                               + "; ".join(f"{io.name} " + "/".join(f"{100 * v:.0f}" for v in shares[io.index])
                                           for io in self.robots))
        if self.trial + 1 >= self.trials:
            return False
        self.offset = self.iteration + 1
        self.trial += 1
        self.role_time_at_start = self.metrics.role_time.copy()
        self.w.reset(trial=self.trial, episode=self.trial + 1)
        if self.checkpoint_dir:     # before any robot hears of the trial: theirs follow
            try:
                path = checkpoint.save_world(self.checkpoint_dir, self.trial, self.n, self.w.carried_streams(0), self.curve)
                self.get_logger().info(f"checkpoint {path}")
            except OSError as e:
                self.get_logger().error(f"checkpoint not written: {e}")
        self.trails = TrailRecorder(self.w)
        self._publish_iteration()
        return True

    def _on_answer(self, io: RobotIO, k: int) -> None:
        if self.clock.waiting:
            return
        self.metrics.answer(k, self.iteration, time.monotonic() - self.clock.sent_first, self.mode == "realtime",
                            io.index)
        if k == self.iteration and not self.w.done[0] and self.clock.all_answered(
                [k if r is io else r.answered for r in self.robots], k):
            io.answered = k
            self._advance([True] * self.n)     # the last answer: step now, not at the next tick

    def _tick(self) -> None:
        if self.w.done[0]:
            if not self.finished_reported and self._next_trial():
                return
            self._finish()
            return
        now = time.monotonic()
        d = self.clock.tick(now, self.iteration, [io.answered for io in self.robots],
                            [now - io.cmd_wall for io in self.robots])
        names = lambda idx: ", ".join(self.robots[i].name for i in idx)  # noqa: E731
        if d.gave_up:
            self.get_logger().warning(f"no answer from {names(d.gave_up)} after {self.clock.startup_timeout:.0f} s: "
                                      "starting without them")
        if d.waiting_for:
            self.get_logger().info(f"waiting for the first answer of {names(d.waiting_for)} "
                                   f"({now - self.clock.started:.0f} s of {self.clock.startup_timeout:.0f} s)")
        if d.started:
            self.get_logger().info("every robot answered: running")
        if d.action == "time_limit":
            self.w.end_run(0)
            self.get_logger().info(f"time limit {self.clock.time_limit:.0f} s reached")
            self._finish()
        elif d.action == "resend":
            self._publish_iteration(only=[self.robots[i] for i in d.resend_to])
        elif d.action == "step":
            if d.silent:
                self.get_logger().warning(f"iteration {self.iteration}: no answer from {names(d.silent)} in "
                                          f"{self.clock.lockstep_timeout} s: stepped without it (the run may not "
                                          "repeat)", throttle_duration_sec=2)
            self._advance(d.fresh)

    def _advance(self, fresh: list[bool]) -> None:
        k = self.iteration
        alive = self.w.alive(0)
        t0 = time.monotonic()
        behind = [io.index for io in self.robots if alive[io.index] and io.answered < k] \
            if self.mode == "realtime" and k > 0 else []
        missed = len(behind)
        self.metrics.missed_robots(behind)
        for io in self.robots:
            if self.mode == "lockstep":
                io.take_answer(fresh[io.index])
            self.w.set_command(0, io.index, *io.commands(fresh[io.index]))
        if self.teleop:
            v, om, wall = self.enemy_cmd
            if time.monotonic() - wall <= self.clock.cmd_timeout:
                self.w.move_teleop_enemy(0, v, om, DT)
        self.metrics.stepping(self.w, 0, [io.role for io in self.robots])
        self.w.apply_rules(0)
        self.step_rate.tick()
        self.metrics.stepped(self.w, 0, missed)
        if self.trace_path:
            self.trace.record(self.w, 0)
        if self.iteration % 10 == 0:
            self.trails.sample()
        self._publish_iteration()
        if self.mode == "realtime":
            self.metrics.world_step(time.monotonic() - t0)

    def _report_behind(self) -> None:
        line = self.metrics.behind([io.name for io in self.robots], 1.0 / self.rate_hz)
        if line:
            self.get_logger().warning(line)

    def _diagnostics(self):
        return msgs.world_diagnostics(self.w, 0, self.metrics, self.clock, self.mode, self.step_rate.per_second())

    def _enemy_cmd(self, m: Twist) -> None:
        if math.isfinite(m.linear.x) and math.isfinite(m.angular.z):
            self.enemy_cmd = (m.linear.x, m.angular.z, time.monotonic())

    # ------------------------------------------------------------------ output
    def _publish_iteration(self, only: list[RobotIO] | None = None) -> None:
        w, k = self.w, self.iteration
        stamp = stamp_of(k * DT)
        first = only is None
        if first:
            if self.trace_path:
                self.trigger_log.world(k, w, 0, None if self.trigger_sensor is None else self.trigger_sensor.row(w.wp))
            self.p_clock.publish(Clock(clock=stamp))
            self._publish_world_status(stamp)
            self.p_tf.publish(msgs.robot_transforms(w, 0, [io.name for io in self.robots], stamp))
        sonar = w.sonar(0)
        info = self.renderer.model.calibrated(self.camera).camera_info()     # the lens, as a calibration gives it
        targets = self.robots if only is None else only
        # every robot's frame first: vision is each robot's longest path, and its process can
        # start on it while this one publishes the small messages
        for io in targets:
            if w.done[0]:
                break               # a finished world is not perceived: no robot decides on it (the engine does not)
            frame = msgs.camera_frame(io.name)
            if self.geometric:      # the engine's own sensor: what its robot perceives, number for number
                io.blobs.publish(msgs.geometric_blobs(w, 0, io.index, stamp, frame, self.camera))
                continue
            io.info.publish(msgs.camera_info(info, stamp, frame))  # before its image: the detector reads it
            io.image.publish(bgr_to_image(render_robot_view(self.renderer, w, 0, io.index), stamp, frame))
        for io in targets:
            if first:
                events = msgs.events(w, 0, io.index, stamp, k)
                io.count_events(events)
                for m in events:
                    if m.event_name in LOGGED_EVENTS:
                        self.get_logger().info(f"iteration {k}: {io.name} {m.event_name}")
                    io.events.publish(m)
            io.status.publish(msgs.robot_status(w, 0, io.index, stamp, int(w.iteration[0]), self.trial))
            io.pose.publish(msgs.odometry(w, 0, io.index, stamp, io.name))
            io.sonar.publish(sonar_to_cloud(sonar[io.index], w.sonar_angles, w.robot_radius, stamp,
                                            msgs.sonar_frame(io.name)))
        self.clock.sent(time.monotonic(), first)

    def _publish_world_status(self, stamp) -> None:
        self.p_status.publish(msgs.world_status(self.w, 0, stamp, [io.name for io in self.robots],
                                                [io.role for io in self.robots]))

    # ------------------------------------------------------------------ services and the end
    def _reset_srv(self, request, response):
        self._new_world()
        self.finished_reported = False
        response.success, response.message = True, f"world reset ({self.spec.name})"
        return response

    def _dead_pole_srv(self, request, response):
        x, y = request.x, request.y
        if math.isnan(x) and math.isnan(y):     # "the usual spot": where it stands, else the map's
            pole, x, y = self.w.dead_pole(0)
            if request.present and not pole and not self.spec.dead_pole:
                response.success = False
                response.message = f"map {self.spec.name} has no dead-pole spot: give x and y"
                return response
        if not (math.isfinite(x) and math.isfinite(y) and 0 <= x <= self.spec.width and 0 <= y <= self.spec.height):
            response.success, response.message = False, f"({request.x}, {request.y}) is outside the arena"
            return response
        self.w.set_dead_pole(0, request.present, x, y)
        response.success = True
        response.message = f"dead-robot pole {'placed at' if request.present else 'removed from'} ({x:.2f}, {y:.2f})"
        self.get_logger().info(response.message)
        return response

    def _enemy_shown_srv(self, request, response):
        if not self.teleop:
            response.success = False
            response.message = ("the enemy is scripted here: start world_sim with enemy:=teleop to put it in and "
                                "take it out by hand")
            return response
        self.w.set_enemy_shown(0, request.data)
        x, y = self.w.enemy_pose(0)
        response.success = True
        response.message = f"enemy {'in the arena' if request.data else 'out of the arena'} at ({x:.1f}, {y:.1f})"
        self.get_logger().info(response.message)
        return response

    def summary(self) -> dict:
        s = self.metrics.summary(self.w, 0, [io.name for io in self.robots], self.mode, self.seed,
                                 time.monotonic() - self.clock.started, self.clock.timeouts,
                                 {io.name: dict(sorted(io.event_counts.items())) for io in self.robots})
        if self.trials:
            s["trials"] = self.curve
        return s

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
            with atomic_path(out / "summary.json") as tmp:
                tmp.write_text(json.dumps(s, indent=2) + "\n")
            self.trails.sample()
            draw_world(self.w, out / "run.png", trails=self.trails.trails())
            self.get_logger().info(f"wrote {out / 'summary.json'} and {out / 'run.png'}")
            if self.trials:
                write_curve(out, self.curve)
                self.get_logger().info(f"wrote the learning curve to {out / 'curve.csv'} and {out / 'curve.png'}")
        if self.trace_path:
            self.trace.save(self.trace_path)
            self.trigger_log.save(triggers_path(self.trace_path))
            self.get_logger().info(f"wrote the trace of {len(self.trace)} iterations to {self.trace_path}")
        if self.exit_on_finish:
            rclpy.try_shutdown()


def main(args: list[str] | None = None) -> None:
    run_node(WorldSim, args)


if __name__ == "__main__":
    main()
