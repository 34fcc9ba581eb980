"""operator: the human of the paper's lab at a terminal — drives the enemy, places and
removes the dead-robot pole, resets the world, and shows a live status line.

Keys (teleop_twist_keyboard's layout, `operator_keys.HELP`): u i o / j k l / m , . drive,
q z w x e c change speeds, p toggles the pole, E takes the teleop enemy out of the arena
or puts it back (/world_sim/set_enemy_shown), R resets, T ends a trial (every robot's
learner and behaviour on /trial_end: learning on robots), h helps, Ctrl-C quits (and stops
the enemy). Publishes geometry_msgs/Twist on `enemy_topic` (/enemy/cmd_vel: world_sim with
`enemy:=teleop`, or a real AmigoBot's driver) at `rate_hz` while a command is held; calls
/world_sim/set_dead_pole and /world_sim/reset (simulation only: with real robots a person
places the pole by hand). The status line reads /world_status (simulation) and each
robot's `behaviour_state` (simulation and hardware alike).

Reads keys from a terminal in cbreak mode (restored on exit); from a pipe it reads
characters as they come, and after end-of-file it only watches.
"""
from __future__ import annotations

import math
import os
import select
import sys
import termios
import tty

from geometry_msgs.msg import Twist
from rclpy.node import Node
from std_msgs.msg import Empty
from std_srvs.srv import SetBool, Trigger

from roleswitch_msgs.msg import BehaviourState, WorldStatus
from roleswitch_msgs.srv import SetDeadPole
from roleswitch_robot.core.status import ALIVE
from roleswitch_robot.ros.spin import param_descriptor, run_node, typed_param

from .operator_keys import HELP, RobotView, Teleop, role_name, status_line

PARAMETERS = (   # name, default, description
    ("enemy_topic", "/enemy/cmd_vel", "where the enemy's velocity commands go"),
    ("speed", 0.2, "[m/s] starting linear speed (the lab's AmigoBot)"),
    ("turn", 1.0, "[rad/s] starting turn rate"),
    ("max_speed", 1.0, "[m/s] the speed keys stop here"),
    ("max_turn", 3.0, "[rad/s]"),
    ("rate_hz", 10.0, "[Hz] re-send rate of a held command (world_sim stops a silent enemy)"),
    ("pole_x", -1.0, "[m] where p places the pole; negative (both) = the map's dead-pole spot"),
    ("pole_y", -1.0, "[m]"),
    ("robots", [""], "robot namespaces to show, e.g. ['robot1', 'robot2']; empty = those of /world_status"),
    ("status_period", 0.2, "[s] how often the status line is redrawn"),
)


class Operator(Node):
    driver_topics = ("/enemy/cmd_vel",)

    def __init__(self) -> None:
        super().__init__("operator")
        for name, default, text in PARAMETERS:
            self.declare_parameter(name, default, param_descriptor(text))
        p = {n: typed_param(self, n, list if isinstance(d, list) else type(d)) for n, d, _ in PARAMETERS}
        for n in ("speed", "turn", "max_speed", "max_turn", "rate_hz", "status_period"):
            if not p[n] > 0:
                raise SystemExit(f"operator: parameter {n}: expected a number > 0, got {p[n]!r}")
        if (p["pole_x"] < 0) != (p["pole_y"] < 0):
            raise SystemExit(f"operator: parameters pole_x, pole_y: give both or neither, got "
                             f"{p['pole_x']!r}, {p['pole_y']!r}")
        self.pole_xy = (p["pole_x"], p["pole_y"]) if p["pole_x"] >= 0 else (math.nan, math.nan)
        self.status_period = p["status_period"]
        self.teleop = Teleop(speed=min(p["speed"], p["max_speed"]), turn=min(p["turn"], p["max_turn"]),
                             max_speed=p["max_speed"], max_turn=p["max_turn"])
        self.keys, self.out = sys.stdin, sys.stdout
        self.draws, self.last_line = 0, None       # status lines to a log: at most one a second
        self.tty_state = None
        if self.keys.isatty():
            self.tty_state = termios.tcgetattr(self.keys.fileno())
            tty.setcbreak(self.keys.fileno())     # keys one by one, no echo; Ctrl-C still a signal
        self.keys_open = True
        self.p_enemy = self.create_publisher(Twist, p["enemy_topic"], 10)
        self.p_trial_end = self.create_publisher(Empty, "/trial_end", 10)
        self.c_pole = self.create_client(SetDeadPole, "/world_sim/set_dead_pole")
        self.c_reset = self.create_client(Trigger, "/world_sim/reset")
        self.c_enemy = self.create_client(SetBool, "/world_sim/set_enemy_shown")
        self.intercepts: int | None = None
        self.world: dict | None = None
        self.robots: dict[str, RobotView] = {}
        self.create_subscription(WorldStatus, "/world_status", self._on_world, 10)
        for name in (r for r in p["robots"] if r):
            self._watch(name.strip("/"))
        self.warned_no_listener = False
        self.warned_hidden = False
        self.create_timer(0.02, self._read_keys)
        self.create_timer(1.0 / p["rate_hz"], self._send_held)
        self.create_timer(p["status_period"], self._draw)
        self._say("roleswitch operator: h for help, Ctrl-C to quit\n" + HELP.rstrip())

    # ------------------------------------------------------------------ input
    def _read_keys(self) -> None:
        if not self.keys_open:
            return
        fd = self.keys.fileno()
        while select.select([fd], [], [], 0)[0]:
            data = os.read(fd, 64)
            if not data:
                self.keys_open = False
                self._say("input closed: watching only")
                return
            for key in data.decode("utf-8", "replace"):
                self._press(key)

    def _press(self, key: str) -> None:
        what = self.teleop.press(key)
        if what in ("moved", "speed"):
            self._send_held()
            if self.world is not None and not self.world["enemy_active"] and not self.warned_hidden:
                self.warned_hidden = True       # it moves, unseen: say so once, not on every key
                self._say("the enemy is out of the arena: it moves, unseen and harmless (E puts it back)")
            if not self.warned_no_listener and self.p_enemy.get_subscription_count() == 0:
                self.warned_no_listener = True
                self._say(f"nobody listens on {self.p_enemy.topic_name}: start world_sim with enemy:=teleop "
                          "(or the AmigoBot's driver)")
        elif what == "toggle_pole":
            present = not (self.world is not None and self.world["dead_pole"])
            self._call(self.c_pole, SetDeadPole.Request(present=present, x=self.pole_xy[0], y=self.pole_xy[1]))
        elif what == "toggle_enemy":
            shown = self.world is not None and self.world["enemy_active"]
            self._call(self.c_enemy, SetBool.Request(data=not shown))
        elif what == "reset":
            self._call(self.c_reset, Trigger.Request())
        elif what == "trial_end":
            n = self.p_trial_end.get_subscription_count()
            self.p_trial_end.publish(Empty())
            self._say(f"trial ended: told {n} learner and behaviour node(s); reset the world by hand" if n else
                      "trial ended, but no robot listens on /trial_end (is robot.sh running, on this ROS_DOMAIN_ID?)")
        elif what == "help":
            self._say(HELP.rstrip())

    def _call(self, client, request) -> None:
        if not client.service_is_ready():
            self._say(f"no {client.srv_name} service: is world_sim running? (with real robots: by hand)")
            return
        client.call_async(request).add_done_callback(
            lambda f: self._say(f.result().message if f.result() is not None else f"{client.srv_name} failed"))

    def _send_held(self) -> None:
        if not self.teleop.moved:
            return
        v, w = self.teleop.command()
        m = Twist()
        m.linear.x, m.angular.z = v, w
        self.p_enemy.publish(m)

    # ------------------------------------------------------------------ status
    def _on_world(self, m: WorldStatus) -> None:
        self.world = {"iteration": m.iteration, "mines_left": m.mines_left, "mines_total": m.mines_total,
                      "enemy_active": m.enemy_active, "enemy_x": m.enemy_pose.x, "enemy_y": m.enemy_pose.y,
                      "dead_pole": m.dead_pole, "finished": m.finished, "cleared": m.cleared}
        if self.intercepts is not None and m.intercepts > self.intercepts:
            self._say(f"a soldier intercepted the enemy at ({m.enemy_pose.x:.1f}, {m.enemy_pose.y:.1f}): "
                      "it is out of the arena (teleop: E puts it back)")
        self.intercepts = m.intercepts
        if m.enemy_active:
            self.warned_hidden = False
        for i, name in enumerate(m.robot_names):
            view = self._watch(name)
            view.state = m.robot_states[i] if i < len(m.robot_states) else ALIVE
            if i < len(m.robot_roles):
                view.role = role_name(m.robot_roles[i]) if view.state == ALIVE else ""

    def _watch(self, name: str) -> RobotView:
        if name not in self.robots:
            self.robots[name] = RobotView()
            self.create_subscription(BehaviourState, f"/{name}/behaviour_state",
                                     lambda m, n=name: self._on_behaviour(n, m), 10)
        return self.robots[name]

    def _on_behaviour(self, name: str, m: BehaviourState) -> None:
        view = self.robots[name]
        view.fsa_state = m.fsa_state
        if self.world is None:      # hardware: no world_status, the robot says its role
            view.role = m.role_name

    def _draw(self) -> None:
        """Redraw the status line in place on a terminal; elsewhere (a log) write it as a
        line of its own when it changed, at most once a second."""
        if self.out.isatty():
            width = os.get_terminal_size(self.out.fileno()).columns
            self.out.write("\r\033[K" + status_line(self.world, self.robots, self.teleop, width - 1))
        else:
            self.draws += 1
            line = status_line(self.world, self.robots, self.teleop, 400)
            if self.draws * self.status_period < 1.0 or line == self.last_line:
                return
            self.draws, self.last_line = 0, line
            self.out.write(line + "\n")
        self.out.flush()

    def _say(self, text: str) -> None:
        """A message above the status line."""
        self.out.write(("\r\033[K" if self.out.isatty() else "") + text + "\n")
        self.out.flush()

    def on_shutdown(self) -> None:
        if self.tty_state is not None:
            termios.tcsetattr(self.keys.fileno(), termios.TCSADRAIN, self.tty_state)
        if self.teleop.moved and self.context.ok():   # leave the enemy standing, not driving off
            self.teleop.direction = (0, 0)
            self._send_held()
        self.out.write("\n")
        self.out.flush()


def main(args: list[str] | None = None) -> None:
    run_node(Operator, args)


if __name__ == "__main__":
    main()
