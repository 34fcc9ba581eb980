"""world_sim's services and the teleop enemy: the human operator's hands in the world
(reset, the dead-robot pole, the enemy in or out, driving it). Each takes the running
world_sim node."""
from __future__ import annotations

import math
import time

from geometry_msgs.msg import Twist
from std_srvs.srv import SetBool, Trigger

from roleswitch_msgs.srv import SetDeadPole


def offer(sim) -> None:
    """Create the three services on node `sim` (a WorldSim)."""
    sim.create_service(Trigger, "/world_sim/reset", lambda q, a: reset(sim, q, a))
    sim.create_service(SetDeadPole, "/world_sim/set_dead_pole", lambda q, a: set_dead_pole(sim, q, a))
    sim.create_service(SetBool, "/world_sim/set_enemy_shown", lambda q, a: set_enemy_shown(sim, q, a))


def reset(sim, request, response):
    sim.new_world()
    sim.finished_reported = False
    response.success, response.message = True, f"world reset ({sim.spec.name})"
    return response


def set_dead_pole(sim, request, response):
    x, y = request.x, request.y
    if math.isnan(x) and math.isnan(y):     # "the usual spot": where it stands, else the map's
        pole, x, y = sim.w.dead_pole(0)
        if request.present and not pole and not sim.spec.dead_pole:
            response.success = False
            response.message = f"map {sim.spec.name} has no dead-pole spot: give x and y"
            return response
    if not (math.isfinite(x) and math.isfinite(y) and 0 <= x <= sim.spec.width and 0 <= y <= sim.spec.height):
        response.success, response.message = False, f"({request.x}, {request.y}) is outside the arena"
        return response
    sim.w.set_dead_pole(0, request.present, x, y)
    response.success = True
    response.message = f"dead-robot pole {'placed at' if request.present else 'removed from'} ({x:.2f}, {y:.2f})"
    sim.get_logger().info(response.message)
    return response


def set_enemy_shown(sim, request, response):
    if not sim.teleop:
        response.success = False
        response.message = ("the enemy is scripted here: start world_sim with enemy:=teleop to put it in and "
                            "take it out by hand")
        return response
    sim.w.set_enemy_shown(0, request.data)
    x, y = sim.w.enemy_pose(0)
    response.success = True
    response.message = f"enemy {'in the arena' if request.data else 'out of the arena'} at ({x:.1f}, {y:.1f})"
    sim.get_logger().info(response.message)
    return response


class TeleopEnemy:
    """The enemy a human drives (`enemy:=teleop`) on /enemy/cmd_vel; a silent command stops it."""

    def __init__(self, sim) -> None:
        self.cmd = (0.0, 0.0, -math.inf)      # linear, angular, wall time received
        sim.create_subscription(Twist, "/enemy/cmd_vel", self._receive, 10)

    def _receive(self, m: Twist) -> None:
        if math.isfinite(m.linear.x) and math.isfinite(m.angular.z):
            self.cmd = (m.linear.x, m.angular.z, time.monotonic())

    def drive(self, w, cmd_timeout: float, dt: float) -> None:
        """Move world 0's enemy one iteration on the latest command, unless it is older than cmd_timeout."""
        v, om, wall = self.cmd
        if time.monotonic() - wall <= cmd_timeout:
            w.move_teleop_enemy(0, v, om, dt)
