"""world_sim: the world core as a ROS 2 node — what each robot's hardware would give.

Per robot namespace (/robotN): camera/image_raw + camera_info (rendered), pose, sonar/cloud,
status and events out; behaviour_state (the iteration's whole answer) and, in real time,
cmd_vel, electromagnet and marker_request in, as a robot's drivers would. Global:
world_status, /clock, world_markers (RViz), the operator's services (world_services) and
/enemy/cmd_vel with `enemy:=teleop`. `lockstep` steps once every robot has answered the
iteration (a seed is then one run, bit for bit); `realtime` steps at `rate_hz` on the
latest commands. Stamps are sim time (iteration * 0.1 s). The parameters and the modes in
full: docs/REFERENCE.md, "The node graph".
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from roleswitch_msgs.msg import Triggers, WorldStatus
from roleswitch_robot import checkpoint
from roleswitch_robot.core.events import EV_DELIVERED, EV_FIXED, EV_INTERCEPTED, EV_KILLED, EV_STUCK, EVENT_NAMES
from roleswitch_robot.core.teams import homogeneous_team
from roleswitch_robot.ros.convert import bgr_to_image, iteration_of, sonar_to_cloud, stamp_of, trigger_bits
from roleswitch_robot.ros.diagnostics import Rate, publish_diagnostics
from roleswitch_robot.ros.spin import log_at, run_node

from ..vision.render import render_robot_view
from ..world.picture import TrailRecorder
from ..world.run_trace import Trace
from ..world.state import Worlds
from . import world_messages as msgs
from . import world_services
from .robot_io import RobotIO
from .run_metrics import RunMetrics
from .stepping import StepClock
from .trigger_log import TriggerLog
from .world_outputs import checkpoint_world, resume_world, save_trace, trial_row, write_run
from .world_sensors import sensors_of
from .world_sim_params import read_parameters

DT = 0.1     # [s] of sim time per iteration (the stamps, /clock)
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
        self.camera, self.renderer, self.camera_sensor, self.trigger_sensor = sensors_of(p)
        self.clock = StepClock(self.mode, p["lockstep_timeout"], p["resend"], p["cmd_vel_timeout"],
                               p["startup_timeout"], p["time_limit"], time.monotonic(), p["settle"])
        self.robots = [RobotIO(self, f"robot{i + 1}", i, self._on_answer, self.mode == "lockstep",
                               p["camera_participants"] and not self.geometric, DT, blobs=self.geometric)
                       for i in range(self.n)]
        self.p_status = self.create_publisher(WorldStatus, "/world_status", 10)
        self.p_clock = self.create_publisher(Clock, "/clock", 10)
        self.p_markers = self.create_publisher(MarkerArray, "/world_markers", 1)
        self.p_tf = self.create_publisher(TFMessage, "/tf", 100)
        self.p_tf_static = self.create_publisher(TFMessage, "/tf_static", msgs.TF_STATIC_QOS)
        self.p_tf_static.publish(msgs.static_transforms([io.name for io in self.robots], self.camera.mount_height,
                                                        self.camera.tilt, stamp_of(0.0)))
        if self.trace_path:     # the triggers each robot computed, beside the geometric ones (experiments transfer)
            self.trigger_log = TriggerLog(self.n, self.spec.robot_params().array())
            for io in self.robots:
                self.create_subscription(Triggers, f"/{io.name}/triggers",
                                         lambda m, i=io.index: self.trigger_log.robot(i, iteration_of(m.header.stamp, DT),
                                                                                      trigger_bits(m)), 10)
        world_services.offer(self)
        self.enemy = world_services.TeleopEnemy(self) if self.teleop else None
        self.finished_reported = False
        self.step_rate = Rate()
        self.new_world()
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
    def new_world(self) -> None:
        # the robots decide in their nodes: this world's team (all FORAGER) only sets the start
        self.w = Worlds(self.spec, homogeneous_team(self.n), 1, seed=self.seed, max_iterations=self.max_iterations,
                        fov=self.camera.hfov, teleop_enemy=self.teleop, camera_sensor=self.camera_sensor)
        self.trial, self.offset, self.curve = self.first_trial, 0, []
        if self.trials:
            self.w.reset(trial=self.trial, episode=self.trial + 1)
        if self.first_trial:
            path = checkpoint.world_path(self.checkpoint_dir, self.first_trial)
            self.curve = resume_world(self.w, path, self.n)
            self.get_logger().info(f"resuming from {path}: trial {self.trial + 1} of {self.trials} "
                                   f"({len(self.curve)} trials done)")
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

    def _next_trial(self) -> bool:
        """Training: the run just ended; log it, and start the next trial in the next
        episode (False: there is none)."""
        if not self.trials:
            return False
        row, line = trial_row(self.w, self.trial, self.trials, self.metrics.role_time, self.role_time_at_start,
                              [io.name for io in self.robots])
        self.curve.append(row)
        self.get_logger().info(line)
        if self.trial + 1 >= self.trials:
            return False
        self.offset = self.iteration + 1
        self.trial += 1
        self.role_time_at_start = self.metrics.role_time.copy()
        self.w.reset(trial=self.trial, episode=self.trial + 1)
        if self.checkpoint_dir:     # before any robot hears of the trial: theirs follow
            log_at(self, *checkpoint_world(self.checkpoint_dir, self.trial, self.n, self.w, self.curve))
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
        for level, line in self.clock.news(d, names, now):
            log_at(self, level, line)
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
        if self.enemy is not None:
            self.enemy.drive(self.w, self.clock.cmd_timeout, DT)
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
            self.trails.sample()
            for line in write_run(Path(self.out_dir), s, self.w, self.trails, self.curve if self.trials else None):
                self.get_logger().info(line)
        if self.trace_path:
            self.get_logger().info(save_trace(self.trace, self.trigger_log, self.trace_path))
        if self.exit_on_finish:
            rclpy.try_shutdown()


def main(args: list[str] | None = None) -> None:
    run_node(WorldSim, args)


if __name__ == "__main__":
    main()
